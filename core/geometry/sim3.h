#pragma once
// Similarity transforms of R^3: x_b = scale * R x_a + t, named by direction like Rigid3d
// (b_from_a). Used to align reconstructions with ground truth (Umeyama) and for per-edge
// scale in translation averaging. 4x4 form: [scale * R, t; 0 0 0 1].
#include "core/geometry/rigid3.h"

#include <Eigen/Core>

namespace host3r::core {

struct Sim3d {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Sim3d() = default;
  Sim3d(double s, const Eigen::Matrix3d& r, const Eigen::Vector3d& t)
      : scale(s), rotation(r), translation(t) {}
  explicit Sim3d(const Rigid3d& rigid) : rotation(rigid.rotation), translation(rigid.translation) {}

  static Sim3d identity() { return {}; }

  // a_from_b.inverse() = b_from_a; scale must be non-zero.
  Sim3d inverse() const {
    const Eigen::Matrix3d rt = rotation.transpose();
    return {1.0 / scale, rt, -(rt * translation) / scale};
  }

  // c_from_a = c_from_b * b_from_a.
  Sim3d operator*(const Sim3d& b_from_a) const {
    return {scale * b_from_a.scale, rotation * b_from_a.rotation,
            scale * (rotation * b_from_a.translation) + translation};
  }

  // Applies to a point (3-vector expression) -> Vector3d, or to each column of 3 x N -> Matrix3Xd.
  template <typename Derived>
  auto operator*(const Eigen::MatrixBase<Derived>& p) const {
    static_assert(Derived::RowsAtCompileTime == 3, "Sim3d applies to 3-row points");
    if constexpr (Derived::ColsAtCompileTime == 1)
      return Eigen::Vector3d(scale * (rotation * p) + translation);
    else
      return Eigen::Matrix3Xd((scale * rotation).lazyProduct(p).colwise() + translation);
  }

  // Applies this similarity to a camera pose cam_from_a and returns cam_from_b, the pose of the
  // same camera in the scaled frame b: R' = R_cam R^T, t' = scale * t_cam - R' t.
  Rigid3d transform_pose(const Rigid3d& cam_from_a) const {
    const Eigen::Matrix3d r = cam_from_a.rotation * rotation.transpose();
    return {r, scale * cam_from_a.translation - r * translation};
  }

  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = scale * rotation;
    m.topRightCorner<3, 1>() = translation;
    return m;
  }
};

}  // namespace host3r::core
