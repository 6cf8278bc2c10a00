#include "datagen/mesh_sdf.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "core/util/check.h"
#include "datagen/mesh_checks.h"

namespace host3r::datagen {

namespace {

using Eigen::Vector3d;

// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection 5.1.5).
// feature: 0..2 vertex a/b/c, 3..5 edge ab/bc/ca, 6 interior.
Vector3d closest_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c,
                             int& feature) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return feature = 0, a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return feature = 1, b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    feature = 3;
    return a + (d1 / (d1 - d3)) * ab;
  }
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return feature = 2, c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    feature = 5;
    return a + (d2 / (d2 - d6)) * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    feature = 4;
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  feature = 6;
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double box_distance_sq(const Vector3d& p, const Vector3d& lo, const Vector3d& hi) {
  const Vector3d d = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
  return d.squaredNorm();
}

}  // namespace

MeshSdf::MeshSdf(const core::TriangleMesh& mesh) {
  const WeldedMesh w = weld_by_position(mesh);
  vertices_.reserve(w.vertices.size());
  for (const auto& v : w.vertices) vertices_.push_back(v.cast<double>());
  for (const auto& f : w.faces)
    if (f[0] != f[1] && f[1] != f[2] && f[2] != f[0]) faces_.push_back(f);
  HOST3R_CHECK_MSG(!faces_.empty(), "{}: no faces for a distance query", mesh.name);
  const size_t nf = faces_.size();
  face_normals_.resize(nf);
  vertex_normals_.assign(vertices_.size(), Vector3d::Zero());
  std::unordered_map<uint64_t, Vector3d> edge_sum;
  auto edge_key = [](int a, int b) {
    return (static_cast<uint64_t>(std::min(a, b)) << 32) | static_cast<uint32_t>(std::max(a, b));
  };
  for (size_t i = 0; i < nf; ++i) {
    const auto& f = faces_[i];
    const Vector3d n = (vertices_[f[1]] - vertices_[f[0]]).cross(vertices_[f[2]] - vertices_[f[0]]);
    face_normals_[i] = n.norm() > 0 ? Vector3d(n.normalized()) : Vector3d::UnitZ();
    for (int k = 0; k < 3; ++k) {
      const Vector3d e1 = (vertices_[f[(k + 1) % 3]] - vertices_[f[k]]).normalized();
      const Vector3d e2 = (vertices_[f[(k + 2) % 3]] - vertices_[f[k]]).normalized();
      const double angle = std::acos(std::clamp(e1.dot(e2), -1.0, 1.0));
      vertex_normals_[f[k]] += angle * face_normals_[i];
      // Explicit zero: operator[] would default-construct an Eigen vector, which is uninitialised.
      edge_sum.try_emplace(edge_key(f[k], f[(k + 1) % 3]), Vector3d::Zero()).first->second += face_normals_[i];
    }
  }
  for (auto& n : vertex_normals_) n.normalize();
  edge_normals_.resize(nf);
  for (size_t i = 0; i < nf; ++i)
    for (int k = 0; k < 3; ++k)
      edge_normals_[i][k] = edge_sum.at(edge_key(faces_[i][k], faces_[i][(k + 1) % 3])).normalized();

  std::vector<Vector3d> centroids(nf);
  for (size_t i = 0; i < nf; ++i)
    centroids[i] = (vertices_[faces_[i][0]] + vertices_[faces_[i][1]] + vertices_[faces_[i][2]]) / 3.0;
  order_.resize(nf);
  for (size_t i = 0; i < nf; ++i) order_[i] = static_cast<int>(i);
  nodes_.reserve(2 * nf / 2 + 1);
  build(0, static_cast<int>(nf), centroids);
  lower_ = nodes_[0].lo;
  upper_ = nodes_[0].hi;
}

int MeshSdf::build(int first, int count, std::vector<Vector3d>& centroids) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::max()), hi = -lo;
  Vector3d clo = lo, chi = hi;
  for (int i = first; i < first + count; ++i) {
    const auto& f = faces_[order_[i]];
    for (int k = 0; k < 3; ++k) {
      lo = lo.cwiseMin(vertices_[f[k]]);
      hi = hi.cwiseMax(vertices_[f[k]]);
    }
    clo = clo.cwiseMin(centroids[order_[i]]);
    chi = chi.cwiseMax(centroids[order_[i]]);
  }
  nodes_[index].lo = lo;
  nodes_[index].hi = hi;
  if (count <= 4) {
    nodes_[index].first = first;
    nodes_[index].count = count;
    return index;
  }
  int axis = 0;
  (chi - clo).maxCoeff(&axis);
  const int mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](int a, int b) { return centroids[a][axis] < centroids[b][axis]; });
  const int left = build(first, mid - first, centroids);
  const int right = build(mid, first + count - mid, centroids);
  nodes_[index].left = left;
  nodes_[index].right = right;
  return index;
}

MeshSdf::Result MeshSdf::query(const Vector3d& p, double max_distance) const {
  Result r;
  double best_sq = max_distance * max_distance;
  int best_face = -1, best_feature = 6;
  Vector3d best_point = Vector3d::Zero();
  int stack[128];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& node = nodes_[stack[--top]];
    if (box_distance_sq(p, node.lo, node.hi) >= best_sq) continue;
    if (node.left < 0) {
      for (int i = node.first; i < node.first + node.count; ++i) {
        const auto& f = faces_[order_[i]];
        int feature = 6;
        const Vector3d q = closest_on_triangle(p, vertices_[f[0]], vertices_[f[1]], vertices_[f[2]], feature);
        const double d = (p - q).squaredNorm();
        if (d < best_sq) {
          best_sq = d;
          best_face = order_[i];
          best_feature = feature;
          best_point = q;
        }
      }
      continue;
    }
    const double dl = box_distance_sq(p, nodes_[node.left].lo, nodes_[node.left].hi);
    const double dr = box_distance_sq(p, nodes_[node.right].lo, nodes_[node.right].hi);
    HOST3R_CHECK(top + 2 <= 128);
    // Push the farther child first so the nearer one is searched first.
    if (dl < dr) {
      if (dr < best_sq) stack[top++] = node.right;
      if (dl < best_sq) stack[top++] = node.left;
    } else {
      if (dl < best_sq) stack[top++] = node.left;
      if (dr < best_sq) stack[top++] = node.right;
    }
  }
  if (best_face < 0) {
    r.distance = max_distance;
    return r;
  }
  const auto& f = faces_[best_face];
  Vector3d pseudo;
  if (best_feature < 3) pseudo = vertex_normals_[f[best_feature]];
  else if (best_feature < 6) pseudo = edge_normals_[best_face][best_feature - 3];
  else pseudo = face_normals_[best_face];
  const Vector3d diff = p - best_point;
  const double dist = std::sqrt(best_sq);
  const double sign = diff.dot(pseudo) < 0 ? -1.0 : 1.0;
  r.distance = sign * dist;
  r.point = best_point;
  r.normal = dist > 1e-12 ? Vector3d(sign * diff / dist) : pseudo;
  r.face = best_face;
  return r;
}

}  // namespace host3r::datagen
