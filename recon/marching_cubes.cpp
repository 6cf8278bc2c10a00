#include "recon/marching_cubes.h"

#include <algorithm>
#include <array>
#include <limits>
#include <cmath>
#include <numeric>
#include <unordered_map>

#include "core/util/check.h"

namespace host3r::recon {
namespace {

Eigen::Vector3d corner_pos(int c) { return Eigen::Vector3d(c & 1, (c >> 1) & 1, (c >> 2) & 1); }

struct EdgeTable {
  std::array<std::array<int, 2>, 12> corners{};
  std::array<int, 12> axis{};
  int find(int a, int b) const {
    for (int e = 0; e < 12; ++e)
      if ((corners[e][0] == a && corners[e][1] == b) || (corners[e][0] == b && corners[e][1] == a)) return e;
    HOST3R_CHECK(false);
    return -1;
  }
};

const EdgeTable& edges() {
  static const EdgeTable table = [] {
    EdgeTable t;
    int e = 0;
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 8; ++c)
        if (!(c >> a & 1)) {
          t.corners[e] = {c, c | (1 << a)};
          t.axis[e] = a;
          ++e;
        }
    return t;
  }();
  return table;
}

struct McCase {
  std::vector<std::array<int, 3>> triangles;
  std::vector<std::vector<int>> centred;  // polygons fanned around their centre
};

// True when both edges lie on one cube face (their four corners agree in one coordinate).
bool share_face(int e0, int e1) {
  const EdgeTable& et = edges();
  for (int a = 0; a < 3; ++a) {
    const int bit = et.corners[e0][0] >> a & 1;
    bool same = true;
    for (int c : {et.corners[e0][0], et.corners[e0][1], et.corners[e1][0], et.corners[e1][1]})
      same = same && (c >> a & 1) == bit;
    if (same) return true;
  }
  return false;
}

McCase derive_case(int config) {
  const EdgeTable& et = edges();
  auto inside = [&](int c) { return (config >> c & 1) != 0; };
  std::array<int, 12> next;
  next.fill(-1);
  for (int a = 0; a < 3; ++a) {
    const int b = (a + 1) % 3, cax = (a + 2) % 3;
    for (int s = 0; s < 2; ++s) {
      std::array<int, 4> q;
      const int cyc[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      for (int k = 0; k < 4; ++k) q[k] = (s << a) | (cyc[k][0] << b) | (cyc[k][1] << cax);
      Eigen::Vector3d n = Eigen::Vector3d::Zero();
      n[a] = s ? 1.0 : -1.0;
      Eigen::Vector3d centre = Eigen::Vector3d::Zero();
      for (int k = 0; k < 4; ++k) centre += corner_pos(q[k]) / 4.0;
      std::vector<int> cross;  // k: edge q[k] - q[k+1] crosses
      for (int k = 0; k < 4; ++k)
        if (inside(q[k]) != inside(q[(k + 1) % 4])) cross.push_back(k);
      // Segments as pairs of face-edge slots plus the outside direction on the face.
      std::vector<std::pair<std::array<int, 2>, Eigen::Vector3d>> segs;
      if (cross.size() == 2) {
        Eigen::Vector3d out = Eigen::Vector3d::Zero();
        for (int k = 0; k < 4; ++k) out += (corner_pos(q[k]) - centre) * (inside(q[k]) ? -1.0 : 1.0);
        segs.push_back({{cross[0], cross[1]}, out});
      } else if (cross.size() == 4) {
        for (int k = 0; k < 4; ++k)
          if (inside(q[k])) segs.push_back({{(k + 3) % 4, k}, centre - corner_pos(q[k])});
      }
      for (const auto& [slots, out] : segs) {
        int e0 = et.find(q[slots[0]], q[(slots[0] + 1) % 4]);
        int e1 = et.find(q[slots[1]], q[(slots[1] + 1) % 4]);
        auto mid = [&](int e) -> Eigen::Vector3d { return 0.5 * (corner_pos(et.corners[e][0]) + corner_pos(et.corners[e][1])); };
        const Eigen::Vector3d d = mid(e1) - mid(e0);
        if (n.cross(d).dot(out) < 0) std::swap(e0, e1);
        HOST3R_CHECK(next[e0] == -1);
        next[e0] = e1;
      }
    }
  }
  McCase out;
  std::array<bool, 12> used{};
  for (int start = 0; start < 12; ++start) {
    if (next[start] < 0 || used[start]) continue;
    std::vector<int> loop;
    for (int e = start; !used[e]; e = next[e]) {
      used[e] = true;
      loop.push_back(e);
      HOST3R_CHECK(next[e] >= 0);
    }
    // A fan diagonal between two points of one ambiguous cube face could be created again by
    // the neighbouring cube (an edge of four triangles); such polygons get a centre vertex.
    bool centre = false;
    const int n = static_cast<int>(loop.size());
    for (int i = 0; i < n && !centre; ++i)
      for (int j = i + 2; j < n && !centre; ++j)
        if (!(i == 0 && j == n - 1) && share_face(loop[i], loop[j])) centre = true;
    if (centre) {
      out.centred.push_back(loop);
    } else {
      for (int i = 1; i + 1 < n; ++i) out.triangles.push_back({loop[0], loop[i], loop[i + 1]});
    }
  }
  return out;
}

const std::array<McCase, 256>& case_table() {
  static const auto table = [] {
    std::array<McCase, 256> t;
    for (int c = 0; c < 256; ++c) t[c] = derive_case(c);
    return t;
  }();
  return table;
}

}  // namespace

std::vector<std::vector<int>> marching_cubes_case(int config) {
  HOST3R_CHECK(config >= 0 && config < 256);
  const McCase& c = case_table()[config];
  std::vector<std::vector<int>> polygons = c.centred;
  for (const auto& t : c.triangles) polygons.push_back({t[0], t[1], t[2]});
  return polygons;
}

std::array<int, 2> marching_cubes_edge(int e) { return edges().corners[e]; }

float VoxelGrid::sample(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d g = (p - origin) / voxel;
  const int i = static_cast<int>(std::floor(g.x())), j = static_cast<int>(std::floor(g.y())),
            k = static_cast<int>(std::floor(g.z()));
  if (i < 0 || j < 0 || k < 0 || i + 1 >= dims.x() || j + 1 >= dims.y() || k + 1 >= dims.z())
    return std::numeric_limits<float>::quiet_NaN();
  const double fx = g.x() - i, fy = g.y() - j, fz = g.z() - k;
  double v = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = c >> 1 & 1, dz = c >> 2 & 1;
    v += (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz) * at(i + dx, j + dy, k + dz);
  }
  return static_cast<float>(v);
}

core::TriangleMesh marching_cubes(const VoxelGrid& grid, float iso) {
  HOST3R_CHECK(grid.size() == grid.dims.cast<int64_t>().prod());
  const EdgeTable& et = edges();
  const auto& table = case_table();
  const int nx = grid.dims.x(), ny = grid.dims.y(), nz = grid.dims.z();
  core::TriangleMesh mesh;
  std::vector<Eigen::Vector3f> grads;
  std::unordered_map<int64_t, int> vertex_of_edge;
  auto gradient = [&](int i, int j, int k) {
    Eigen::Vector3f g;
    const int p[3] = {i, j, k};
    for (int a = 0; a < 3; ++a) {
      int lo[3] = {i, j, k}, hi[3] = {i, j, k};
      if (p[a] > 0) --lo[a];
      if (p[a] + 1 < grid.dims[a]) ++hi[a];
      const float flo = grid.at(lo[0], lo[1], lo[2]), fhi = grid.at(hi[0], hi[1], hi[2]);
      g[a] = hi[a] > lo[a] ? (fhi - flo) / float(hi[a] - lo[a]) : 0.0f;
    }
    return g;
  };
  auto vertex = [&](int i, int j, int k, int e) {
    const int c0 = et.corners[e][0], c1 = et.corners[e][1];
    const int i0 = i + (c0 & 1), j0 = j + (c0 >> 1 & 1), k0 = k + (c0 >> 2 & 1);
    const int64_t key = grid.index(i0, j0, k0) * 3 + et.axis[e];
    const auto it = vertex_of_edge.find(key);
    if (it != vertex_of_edge.end()) return it->second;
    const int i1 = i + (c1 & 1), j1 = j + (c1 >> 1 & 1), k1 = k + (c1 >> 2 & 1);
    const float f0 = grid.at(i0, j0, k0), f1 = grid.at(i1, j1, k1);
    const float t = f1 != f0 ? std::clamp((iso - f0) / (f1 - f0), 0.0f, 1.0f) : 0.5f;
    const Eigen::Vector3d p0 = grid.point(i0, j0, k0), p1 = grid.point(i1, j1, k1);
    mesh.vertices.push_back((p0 + double(t) * (p1 - p0)).cast<float>());
    grads.push_back((1 - t) * gradient(i0, j0, k0) + t * gradient(i1, j1, k1));
    const int id = static_cast<int>(mesh.vertices.size()) - 1;
    vertex_of_edge.emplace(key, id);
    return id;
  };
  for (int k = 0; k + 1 < nz; ++k)
    for (int j = 0; j + 1 < ny; ++j)
      for (int i = 0; i + 1 < nx; ++i) {
        int config = 0;
        bool known = true;
        for (int c = 0; c < 8; ++c) {
          const float v = grid.at(i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1));
          if (!std::isfinite(v)) {
            known = false;
            break;
          }
          if (v < iso) config |= 1 << c;
        }
        if (!known || config == 0 || config == 255) continue;
        for (const auto& tri : table[config].triangles)
          mesh.faces.emplace_back(vertex(i, j, k, tri[0]), vertex(i, j, k, tri[1]), vertex(i, j, k, tri[2]));
        for (const auto& loop : table[config].centred) {
          std::vector<int> ids;
          Eigen::Vector3f centre = Eigen::Vector3f::Zero(), grad = Eigen::Vector3f::Zero();
          for (int e : loop) {
            ids.push_back(vertex(i, j, k, e));
            centre += mesh.vertices[ids.back()] / float(loop.size());
            grad += grads[ids.back()] / float(loop.size());
          }
          mesh.vertices.push_back(centre);
          grads.push_back(grad);
          const int c = static_cast<int>(mesh.vertices.size()) - 1;
          for (size_t v = 0; v < ids.size(); ++v) mesh.faces.emplace_back(c, ids[v], ids[(v + 1) % ids.size()]);
        }
      }
  core::compute_vertex_normals(mesh);
  for (size_t v = 0; v < mesh.vertices.size(); ++v) {
    const float len = grads[v].norm();
    if (std::isfinite(len) && len > 0) mesh.normals[v] = grads[v] / len;
  }
  return mesh;
}

core::TriangleMesh keep_large_components(const core::TriangleMesh& mesh, double min_fraction) {
  const int n = static_cast<int>(mesh.vertices.size());
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& f : mesh.faces) {
    const int a = find(f[0]);
    for (int k = 1; k < 3; ++k) {
      const int b = find(f[k]);
      if (a != b) parent[b] = a;
    }
  }
  std::vector<int64_t> faces_per_root(n, 0);
  for (const auto& f : mesh.faces) ++faces_per_root[find(f[0])];
  const int64_t largest = n ? *std::max_element(faces_per_root.begin(), faces_per_root.end()) : 0;
  core::TriangleMesh out;
  out.name = mesh.name;
  std::vector<int> remap(n, -1);
  for (const auto& f : mesh.faces) {
    if (faces_per_root[find(f[0])] < min_fraction * static_cast<double>(largest)) continue;
    Eigen::Vector3i g;
    for (int k = 0; k < 3; ++k) {
      if (remap[f[k]] < 0) {
        remap[f[k]] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(mesh.vertices[f[k]]);
        if (!mesh.normals.empty()) out.normals.push_back(mesh.normals[f[k]]);
        if (!mesh.colors.empty()) out.colors.push_back(mesh.colors[f[k]]);
      }
      g[k] = remap[f[k]];
    }
    out.faces.push_back(g);
  }
  return out;
}

}  // namespace host3r::recon
