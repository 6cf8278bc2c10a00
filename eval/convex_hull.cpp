#include "eval/convex_hull.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "core/util/check.h"

namespace host3r::eval {

namespace {

struct Face {
  std::array<int, 3> v;
  std::array<int, 3> neighbor;  // across edge (v[k], v[k+1])
  Eigen::Vector3d n;
  double d = 0;
  std::vector<int> outside;
  bool alive = true;
  int visit = -1;
};

double cross2(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

class QuickHull {
 public:
  explicit QuickHull(const std::vector<Eigen::Vector3d>& p) : p_(p) {}

  ConvexHull3 run() {
    ConvexHull3 out;
    if (p_.size() < 4 || !initial_simplex()) {
      out.degenerate = true;
      return out;
    }
    std::vector<int> stack;
    for (int f = 0; f < static_cast<int>(faces_.size()); ++f) stack.push_back(f);
    int pass = 0;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      if (!faces_[f].alive || faces_[f].outside.empty()) continue;
      int apex = -1;
      double best = -1;
      for (int q : faces_[f].outside) {
        const double dist = distance(faces_[f], p_[q]);
        if (dist > best) best = dist, apex = q;
      }
      add_point(apex, f, ++pass, stack);
    }
    std::vector<char> used(p_.size(), 0);
    for (const auto& f : faces_) {
      if (!f.alive) continue;
      out.faces.emplace_back(f.v[0], f.v[1], f.v[2]);
      out.normals.push_back(f.n);
      for (int k : f.v) used[static_cast<size_t>(k)] = 1;
    }
    for (size_t i = 0; i < used.size(); ++i) {
      if (used[i]) out.vertex_indices.push_back(static_cast<int>(i));
    }
    return out;
  }

 private:
  double distance(const Face& f, const Eigen::Vector3d& x) const { return f.n.dot(x) - f.d; }

  int make_face(int a, int b, int c) {
    Face f;
    f.v = {a, b, c};
    f.neighbor = {-1, -1, -1};
    const Eigen::Vector3d n = (p_[b] - p_[a]).cross(p_[c] - p_[a]);
    const double len = n.norm();
    f.n = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
    f.d = f.n.dot(p_[a]);
    faces_.push_back(std::move(f));
    return static_cast<int>(faces_.size()) - 1;
  }

  bool initial_simplex() {
    Eigen::Vector3d lo = p_[0], hi = p_[0];
    for (const auto& x : p_) lo = lo.cwiseMin(x), hi = hi.cwiseMax(x);
    eps_ = 1e-12 * std::max(1e-300, (hi - lo).norm());
    // Two farthest of the six axis extremes.
    std::array<int, 6> ext{};
    for (int a = 0; a < 3; ++a) {
      for (size_t i = 0; i < p_.size(); ++i) {
        if (p_[i][a] < p_[static_cast<size_t>(ext[2 * a])][a]) ext[2 * a] = static_cast<int>(i);
        if (p_[i][a] > p_[static_cast<size_t>(ext[2 * a + 1])][a]) ext[2 * a + 1] = static_cast<int>(i);
      }
    }
    int i0 = 0, i1 = 0;
    double best = -1;
    for (int a : ext) {
      for (int b : ext) {
        const double d = (p_[a] - p_[b]).squaredNorm();
        if (d > best) best = d, i0 = a, i1 = b;
      }
    }
    if (std::sqrt(best) <= eps_) return false;
    const Eigen::Vector3d dir = (p_[i1] - p_[i0]).normalized();
    int i2 = -1;
    best = eps_;
    for (size_t i = 0; i < p_.size(); ++i) {
      const double d = (p_[i] - p_[i0]).cross(dir).norm();
      if (d > best) best = d, i2 = static_cast<int>(i);
    }
    if (i2 < 0) return false;
    const Eigen::Vector3d n = (p_[i1] - p_[i0]).cross(p_[i2] - p_[i0]).normalized();
    int i3 = -1;
    best = eps_;
    for (size_t i = 0; i < p_.size(); ++i) {
      const double d = std::abs(n.dot(p_[i] - p_[i0]));
      if (d > best) best = d, i3 = static_cast<int>(i);
    }
    if (i3 < 0) return false;
    if (n.dot(p_[i3] - p_[i0]) > 0) std::swap(i1, i2);  // make (i0, i1, i2) face away from i3
    const int f0 = make_face(i0, i1, i2);
    const int f1 = make_face(i0, i3, i1);
    const int f2 = make_face(i1, i3, i2);
    const int f3 = make_face(i2, i3, i0);
    link_all({f0, f1, f2, f3});
    for (size_t i = 0; i < p_.size(); ++i) {
      const int q = static_cast<int>(i);
      if (q == i0 || q == i1 || q == i2 || q == i3) continue;
      for (int f : {f0, f1, f2, f3}) {
        if (distance(faces_[f], p_[i]) > eps_) {
          faces_[f].outside.push_back(q);
          break;
        }
      }
    }
    return true;
  }

  static uint64_t edge_key(int a, int b) { return (static_cast<uint64_t>(static_cast<uint32_t>(a)) << 32) | static_cast<uint32_t>(b); }

  void link_all(const std::vector<int>& ids) {
    std::unordered_map<uint64_t, std::pair<int, int>> edges;
    for (int f : ids) {
      for (int k = 0; k < 3; ++k) edges[edge_key(faces_[f].v[k], faces_[f].v[(k + 1) % 3])] = {f, k};
    }
    for (int f : ids) {
      for (int k = 0; k < 3; ++k) {
        const auto it = edges.find(edge_key(faces_[f].v[(k + 1) % 3], faces_[f].v[k]));
        HOST3R_CHECK(it != edges.end());
        faces_[f].neighbor[k] = it->second.first;
      }
    }
  }

  void add_point(int apex, int start, int pass, std::vector<int>& stack) {
    const Eigen::Vector3d& x = p_[static_cast<size_t>(apex)];
    std::vector<int> visible{start};
    faces_[start].visit = pass;
    for (size_t k = 0; k < visible.size(); ++k) {
      for (int nb : faces_[visible[k]].neighbor) {
        if (faces_[nb].visit == pass) continue;
        if (distance(faces_[nb], x) > eps_) {
          faces_[nb].visit = pass;
          visible.push_back(nb);
        }
      }
    }
    struct HorizonEdge {
      int a, b, outer;
    };
    std::vector<HorizonEdge> horizon;
    for (int f : visible) {
      for (int k = 0; k < 3; ++k) {
        const int nb = faces_[f].neighbor[k];
        if (faces_[nb].visit != pass) horizon.push_back({faces_[f].v[k], faces_[f].v[(k + 1) % 3], nb});
      }
    }
    std::unordered_map<int, int> starting_at, ending_at;
    std::vector<int> created;
    for (const auto& e : horizon) {
      const int nf = make_face(e.a, e.b, apex);
      created.push_back(nf);
      faces_[nf].neighbor[0] = e.outer;
      Face& outer = faces_[e.outer];
      for (int k = 0; k < 3; ++k) {
        if (outer.v[k] == e.b && outer.v[(k + 1) % 3] == e.a) outer.neighbor[k] = nf;
      }
      starting_at[e.a] = nf;
      ending_at[e.b] = nf;
    }
    for (int nf : created) {
      Face& f = faces_[nf];
      const auto s = starting_at.find(f.v[1]);  // the new face (b, c, apex) shares edge (b, apex)
      const auto t = ending_at.find(f.v[0]);    // the new face (c, a, apex) shares edge (apex, a)
      HOST3R_CHECK_MSG(s != starting_at.end() && t != ending_at.end(), "quickhull: horizon is not a cycle");
      f.neighbor[1] = s->second;
      f.neighbor[2] = t->second;
    }
    for (int vf : visible) {
      faces_[vf].alive = false;
      for (int q : faces_[vf].outside) {
        if (q == apex) continue;
        for (int nf : created) {
          if (distance(faces_[nf], p_[static_cast<size_t>(q)]) > eps_) {
            faces_[nf].outside.push_back(q);
            break;
          }
        }
      }
      std::vector<int>().swap(faces_[vf].outside);
    }
    for (int nf : created) {
      if (!faces_[nf].outside.empty()) stack.push_back(nf);
    }
  }

  const std::vector<Eigen::Vector3d>& p_;
  std::vector<Face> faces_;
  double eps_ = 0;
};

}  // namespace

ConvexHull3 convex_hull_3d(const std::vector<Eigen::Vector3d>& points) { return QuickHull(points).run(); }

std::vector<Eigen::Vector2d> convex_hull_2d(std::vector<Eigen::Vector2d> pts) {
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  pts.erase(std::unique(pts.begin(), pts.end()), pts.end());
  if (pts.size() < 3) return pts;
  std::vector<Eigen::Vector2d> hull(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross2(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k - 1);
  return hull;
}

}  // namespace host3r::eval
