#pragma once
// Convex hulls for the oriented bounding box: 3D quickhull (Barber, Dobkin, Huhdanpaa, ACM TOMS
// 22(4), 1996) and 2D monotone chain (Andrew 1979). Double precision; points closer than
// eps = 1e-12 * (bounding-box diagonal) to a face plane count as on it.
#include <Eigen/Core>

#include <vector>

namespace host3r::eval {

struct ConvexHull3 {
  std::vector<int> vertex_indices;     // input points on the hull (each once)
  std::vector<Eigen::Vector3i> faces;  // triangles, indices into the input points, CCW seen from outside
  std::vector<Eigen::Vector3d> normals;  // unit outward normal per face
  bool degenerate = false;  // true when the input spans less than 3 dimensions (no hull)
};

ConvexHull3 convex_hull_3d(const std::vector<Eigen::Vector3d>& points);

// Counter-clockwise hull vertices (no repeated first point, collinear points dropped).
std::vector<Eigen::Vector2d> convex_hull_2d(std::vector<Eigen::Vector2d> points);

}  // namespace host3r::eval
