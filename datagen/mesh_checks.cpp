#include "datagen/mesh_checks.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>

#include "core/io/mesh_io.h"
#include "core/util/check.h"

namespace host3r::datagen {

namespace {

struct PositionKey {
  float x, y, z;
  bool operator<(const PositionKey& o) const {
    if (x != o.x) return x < o.x;
    if (y != o.y) return y < o.y;
    return z < o.z;
  }
};

}  // namespace

WeldedMesh weld_by_position(const core::TriangleMesh& mesh) {
  WeldedMesh w;
  std::map<PositionKey, int> index;
  w.remap.resize(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    // +0.0f folds -0 onto 0 so that both weld.
    const PositionKey key{v.x() + 0.0f, v.y() + 0.0f, v.z() + 0.0f};
    const auto [it, inserted] = index.try_emplace(key, static_cast<int>(w.vertices.size()));
    if (inserted) w.vertices.push_back(v);
    w.remap[i] = it->second;
  }
  w.faces.reserve(mesh.faces.size());
  for (const auto& f : mesh.faces) w.faces.emplace_back(w.remap[f[0]], w.remap[f[1]], w.remap[f[2]]);
  return w;
}

ClosedMeshReport analyze_closed_mesh(const core::TriangleMesh& mesh) {
  const WeldedMesh w = weld_by_position(mesh);
  ClosedMeshReport r;
  // Directed edge counts per undirected edge.
  std::unordered_map<uint64_t, std::pair<int, int>> edges;  // key (min,max) -> (#min->max, #max->min)
  edges.reserve(w.faces.size() * 2);
  for (const auto& f : w.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[2] == f[0]) {
      ++r.degenerate_faces;
      continue;
    }
    for (int c = 0; c < 3; ++c) {
      const int a = f[c], b = f[(c + 1) % 3];
      const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | static_cast<uint32_t>(std::max(a, b));
      auto& e = edges[key];
      (a < b ? e.first : e.second)++;
    }
    const Eigen::Vector3d p0 = w.vertices[f[0]].cast<double>(), p1 = w.vertices[f[1]].cast<double>(),
                          p2 = w.vertices[f[2]].cast<double>();
    r.volume += p0.dot(p1.cross(p2)) / 6.0;
    r.area += 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }
  r.edges = edges.size();
  for (const auto& [key, e] : edges) {
    const int total = e.first + e.second;
    if (total == 1) ++r.boundary_edges;
    else if (total > 2) ++r.nonmanifold_edges;
    else if (e.first != 1) ++r.misoriented_edges;
  }
  return r;
}

void normalize_to_diagonal(core::TriangleMesh& mesh, double diagonal) {
  core::validate_mesh(mesh, mesh.name.empty() ? std::string("<unnamed mesh>") : mesh.name);
  HOST3R_CHECK(diagonal > 0);
  const core::Aabb3f box = core::bounds(mesh);
  const Eigen::Vector3f c = box.center();
  const float s = static_cast<float>(diagonal / box.extent().norm());
  for (auto& v : mesh.vertices) v = (v - c) * s;
}

}  // namespace host3r::datagen
