#pragma once
// Procedural meshes with exactly known geometry, for tests, benchmarks and previews. All are
// centred at the origin, metres, faces counter-clockwise seen from outside, with unit normals
// (analytic: the sphere's vertex normals are its radial directions; the box has flat faces).
#include <Eigen/Core>

#include "core/geometry/triangle_mesh.h"

namespace host3r::render {

// Sphere from a subdivided icosahedron: 20 * 4^subdivisions faces, vertices on the sphere,
// uvs from longitude/latitude (seamless only up to the date-line wrap).
core::TriangleMesh make_icosphere(float radius, int subdivisions);
// Axis-aligned box with the given half extents: 24 vertices (4 per face, flat normals), 12
// faces, per-face uvs covering [0, 1]^2.
core::TriangleMesh make_box(const Eigen::Vector3f& half_extent);
// Rectangle in the z = 0 plane, [-half_x, half_x] x [-half_y, half_y], normal +z, split into
// segments x segments quads; uv (0, 0) at (-half_x, -half_y), (1, 1) at (half_x, half_y).
core::TriangleMesh make_plane(float half_x, float half_y, int segments);
// Capsule along z (cylinder of length `length` between two hemispheres of radius `radius`),
// `slices` around and `stacks` per hemisphere; uvs cylindrical.
core::TriangleMesh make_capsule(float radius, float length, int slices, int stacks);
// RGB8 checkerboard of `cells` x `cells` squares alternating colours a and b (sRGB bytes).
core::TextureImage make_checker_texture(int size, int cells, const Eigen::Vector3i& a, const Eigen::Vector3i& b);

}  // namespace host3r::render
