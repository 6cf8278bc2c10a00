#include "eval/mesh_sampling.h"

#include <algorithm>

#include "core/util/rng.h"

namespace host3r::eval {

MeshD to_double(const core::TriangleMesh& mesh) {
  MeshD out;
  out.vertices.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) out.vertices.push_back(v.cast<double>());
  out.faces = mesh.faces;
  return out;
}

namespace {
double face_area(const MeshD& m, const Eigen::Vector3i& f) {
  return 0.5 * (m.vertices[f[1]] - m.vertices[f[0]]).cross(m.vertices[f[2]] - m.vertices[f[0]]).norm();
}
}  // namespace

double surface_area(const MeshD& mesh) {
  double a = 0;
  for (const auto& f : mesh.faces) a += face_area(mesh, f);
  return a;
}

SurfaceSamples sample_surface(const MeshD& mesh, int64_t count, uint64_t seed, uint64_t stream) {
  SurfaceSamples out;
  std::vector<double> cumulative(mesh.faces.size());
  double total = 0;
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    total += face_area(mesh, mesh.faces[i]);
    cumulative[i] = total;
  }
  if (!(total > 0) || count <= 0) return out;
  core::Rng rng(seed, stream);
  out.points.reserve(static_cast<size_t>(count));
  out.face_normals.reserve(static_cast<size_t>(count));
  out.faces.reserve(static_cast<size_t>(count));
  for (int64_t k = 0; k < count; ++k) {
    const double r = rng.uniform() * total;
    // First face whose cumulative area exceeds r: zero-area faces are never chosen.
    size_t face = static_cast<size_t>(std::upper_bound(cumulative.begin(), cumulative.end(), r) - cumulative.begin());
    face = std::min(face, cumulative.size() - 1);
    const Eigen::Vector3i& f = mesh.faces[face];
    const Eigen::Vector3d& v0 = mesh.vertices[f[0]];
    const Eigen::Vector3d e1 = mesh.vertices[f[1]] - v0;
    const Eigen::Vector3d e2 = mesh.vertices[f[2]] - v0;
    double a = rng.uniform(), b = rng.uniform();
    if (a + b > 1.0) {
      a = 1.0 - a;
      b = 1.0 - b;
    }
    out.points.push_back(v0 + a * e1 + b * e2);
    out.face_normals.push_back(e1.cross(e2).normalized());
    out.faces.push_back(static_cast<int32_t>(face));
  }
  return out;
}

}  // namespace host3r::eval
