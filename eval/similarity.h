#pragma once
// Similarity transforms and the Umeyama / Procrustes fit used by the SHOWMe protocol.
// Private to eval/ until core/geometry's Sim3/Umeyama lands on main; then this header is
// replaced by it (same maths: Umeyama, IEEE TPAMI 13(4), 1991).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <vector>

namespace host3r::eval {

// y = scale * rotation * x + translation.
struct Similarity3 {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Eigen::Vector3d apply(const Eigen::Vector3d& x) const { return scale * (rotation * x) + translation; }
  // 4x4 homogeneous matrix [sR | t; 0 0 0 1].
  Eigen::Matrix4d matrix() const;
  Similarity3 inverse() const;
};

// The similarity (with scale) minimising sum_i |dst_i - (s R src_i + t)|^2 (Umeyama 1991,
// the reflection case fixed by the sign of det(U V^T), as in the public SHOWMe script's
// compute_similarity_transform). Needs >= 1 point; with one point (or all points equal) the
// rotation is the identity, the scale 1 and the translation dst - src. Degenerate sets
// (collinear) give one of the minimisers.
// `with_scale = false` fits a rigid transform (scale fixed to 1), as point-to-point ICP does.
Similarity3 umeyama(const std::vector<Eigen::Vector3d>& src, const std::vector<Eigen::Vector3d>& dst,
                    bool with_scale = true);

// Geodesic angle between two rotations, radians in [0, pi]: the angle of a^T b.
// Computed as atan2(2 sin, 2 cos) from the skew and trace parts of a^T b (accurate near 0 and
// pi); mathematically equal to acos((trace(a^T b) - 1) / 2), the public script's formula
// (roma.rotmat_geodesic_distance_naive).
double rotation_angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b);

}  // namespace host3r::eval
