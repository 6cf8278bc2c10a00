#pragma once
// The oriented bounding box of the GT mesh that the SHOWMe script crops with
// (trimesh.bounds.oriented_bounds in evaluation/eval_recon.py): the minimum-volume box among
// boxes with one face parallel to a face of the convex hull. Computed as trimesh does:
//  1. convex hull of all mesh vertices (3D quickhull);
//  2. hull face normals flipped into the upper hemisphere (z > 0, or z = 0 and y > 0, or
//     z = y = 0 and x > 0; |c| <= 1e-12 counts as 0), written as spherical angles
//     (atan2(y, x), acos(z)), grouped by those angles rounded to 1 decimal (0.1 rad); the
//     first hull face of each group is the candidate direction;
//  3. per candidate normal n: hull vertices projected onto the plane orthogonal to n; the
//     minimum-area enclosing rectangle of their 2D hull (one side along a hull edge, every
//     edge tried); volume = area * extent along n; the smallest volume wins.
// Not PCA: Open3D's get_oriented_bounding_box is PCA of the hull vertices; the public SHOWMe
// script uses trimesh. Ties and the face order of the hull may select a different one of
// several equal-volume boxes than trimesh/qhull does.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace host3r::eval {

struct OrientedBox {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();  // columns: unit box axes (a rotation)
  Eigen::Vector3d extents = Eigen::Vector3d::Zero();    // full side lengths along the axes
  // Box frame coordinates: axes^T (x - center); the box is [-extents/2, extents/2].
  Eigen::Vector3d to_box(const Eigen::Vector3d& x) const { return axes.transpose() * (x - center); }
  double volume() const { return extents.prod(); }
};

// Throws core::InputError (naming `what`) when the points span less than 3 dimensions.
OrientedBox oriented_bounds(const std::vector<Eigen::Vector3d>& points, const char* what = "mesh");

}  // namespace host3r::eval
