#pragma once
// Scalar fields on regular grids and their iso-surfaces.
//
// marching_cubes: Lorensen & Cline, "Marching Cubes: A High Resolution 3D Surface Construction
// Algorithm", SIGGRAPH 1987. The per-configuration triangulation (256 cases) is derived at start
// up rather than typed in: on each cube face the crossing points are joined into oriented
// segments, an ambiguous face (two diagonal inside corners) always separating its inside
// corners; the segments chain into closed polygons that are fanned into triangles. The rule
// depends only on a face's four corner signs, so neighbouring cubes agree and the surface is
// watertight away from the grid border and from unknown (non-finite) samples.
// Convention: inside = value < iso (signed distances negative inside); triangles are
// counter-clockwise seen from the outside (value > iso side), vertex normals point outward.
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

#include "core/geometry/triangle_mesh.h"

namespace host3r::recon {

// Samples at points origin + voxel * (i, j, k), i < nx etc. Values may be NaN (unknown): cubes
// touching an unknown sample produce no triangles.
struct VoxelGrid {
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();  // samples per axis (nx, ny, nz)
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  double voxel = 0.0;  // spacing, same unit as origin
  std::vector<float> values;

  VoxelGrid() = default;
  VoxelGrid(const Eigen::Vector3i& d, const Eigen::Vector3d& o, double v, float fill)
      : dims(d), origin(o), voxel(v), values(static_cast<size_t>(d.prod()), fill) {}
  int64_t index(int i, int j, int k) const { return (int64_t(k) * dims.y() + j) * dims.x() + i; }
  float& at(int i, int j, int k) { return values[index(i, j, k)]; }
  float at(int i, int j, int k) const { return values[index(i, j, k)]; }
  Eigen::Vector3d point(int i, int j, int k) const { return origin + voxel * Eigen::Vector3d(i, j, k); }
  int64_t size() const { return static_cast<int64_t>(values.size()); }
  // Trilinear interpolation at a world point; NaN outside the grid or next to unknown samples.
  float sample(const Eigen::Vector3d& p) const;
};

// The iso-surface value == iso as a triangle mesh with outward vertex normals (from the field's
// gradient, central differences; area-weighted face normals where the gradient is undefined).
core::TriangleMesh marching_cubes(const VoxelGrid& grid, float iso = 0.0f);

// The surface polygons (cycles of cube-edge numbers, counter-clockwise seen from outside) of an
// inside-corner bit mask (bit i = corner (i & 1, i >> 1 & 1, i >> 2 & 1) inside); exposed for
// tests. Polygons are fanned into triangles, around an added centre vertex when a fan diagonal
// would join two points of one cube face (ambiguous faces).
std::vector<std::vector<int>> marching_cubes_case(int config);
// The two corners of cube edge e (0..11).
std::array<int, 2> marching_cubes_edge(int e);

// Keeps the connected components (faces sharing vertices) with at least `min_fraction` of the
// largest component's faces; unused vertices are dropped.
core::TriangleMesh keep_large_components(const core::TriangleMesh& mesh, double min_fraction);

}  // namespace host3r::recon
