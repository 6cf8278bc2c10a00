#pragma once
// Uniform, area-weighted surface sampling of a triangle mesh, as trimesh.sample.sample_surface
// (which the public SHOWMe script uses): a face is drawn with probability area / total area,
// then a point uniformly inside it by the parallelogram-reflection rule
//   (a, b) ~ U[0,1)^2; if a + b > 1: (a, b) = (1 - a, 1 - b); x = v0 + a (v1 - v0) + b (v2 - v0).
// Deterministic: sample k uses the counter-based core::Rng(seed, stream), drawn in order.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace host3r::eval {

struct SurfaceSamples {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> face_normals;  // unit normal of the face each point lies on
  std::vector<int32_t> faces;                 // the face index of each point
};

// Double-precision copy of a mesh's geometry (vertices, faces), the form the metrics work on.
struct MeshD {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;
};
MeshD to_double(const core::TriangleMesh& mesh);

// Total surface area (sum of face areas).
double surface_area(const MeshD& mesh);

// `count` samples. Empty result when the mesh has no face of positive area.
SurfaceSamples sample_surface(const MeshD& mesh, int64_t count, uint64_t seed, uint64_t stream);

}  // namespace host3r::eval
