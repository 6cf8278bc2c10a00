#pragma once
// Rigid transforms of R^3 (rotation + translation), named by direction:
//   Rigid3d cam_from_world;  x_cam = cam_from_world * x_world = R x_world + t
//   cam_from_world = cam_from_obj * obj_from_world;  world_from_cam = cam_from_world.inverse()
// Files store them as 4x4 row-major doubles [R t; 0 0 0 1] (shared/design/ARCHITECTURE.md).
#include <Eigen/Core>

#include <array>
#include <span>
#include <string_view>

namespace host3r::core {

struct Rigid3d {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  Rigid3d() = default;
  Rigid3d(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) : rotation(r), translation(t) {}

  static Rigid3d identity() { return {}; }
  // The [R t] blocks of a 4x4 matrix the project made itself, unchecked (from outside:
  // rigid3_from_matrix).
  static Rigid3d from_matrix(const Eigen::Matrix4d& m) { return {m.topLeftCorner<3, 3>(), m.topRightCorner<3, 1>()}; }

  // a_from_b.inverse() = b_from_a.
  Rigid3d inverse() const {
    const Eigen::Matrix3d rt = rotation.transpose();
    return {rt, -(rt * translation)};
  }

  // c_from_a = c_from_b * b_from_a.
  Rigid3d operator*(const Rigid3d& b_from_a) const {
    return {rotation * b_from_a.rotation, rotation * b_from_a.translation + translation};
  }

  // Applies the transform to a point (a 3-vector expression, not a direction) -> Vector3d, or
  // to each column of a 3 x N expression -> Matrix3Xd.
  template <typename Derived>
  auto operator*(const Eigen::MatrixBase<Derived>& p) const {
    static_assert(Derived::RowsAtCompileTime == 3, "Rigid3d applies to 3-row points");
    if constexpr (Derived::ColsAtCompileTime == 1)
      return Eigen::Vector3d(rotation * p + translation);
    else
      return Eigen::Matrix3Xd(rotation.lazyProduct(p).colwise() + translation);
  }

  // The origin of the source frame expressed in the target frame is `translation`; this is the
  // origin of the target frame in the source frame: for cam_from_world, the camera centre in
  // world coordinates, -R^T t.
  Eigen::Vector3d target_origin_in_source() const { return -(rotation.transpose() * translation); }

  Eigen::Matrix4d matrix() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = rotation;
    m.topRightCorner<3, 1>() = translation;
    return m;
  }
  Eigen::Matrix<double, 3, 4> matrix3x4() const {
    Eigen::Matrix<double, 3, 4> m;
    m << rotation, translation;
    return m;
  }

  // 16 doubles, row-major, bottom row (0, 0, 0, 1).
  std::array<double, 16> to_row_major() const;
};

// From 16 row-major doubles (a 4x4 [R t; 0 0 0 1]). Throws InputError naming `what` (a file and
// key, e.g. "poses.json: frames[3].cam_from_object") when a value is non-finite, the bottom row
// is not (0, 0, 0, 1), or R is not a rotation within `tol` (|R^T R - I|_max, det > 0).
Rigid3d rigid3_from_row_major(std::span<const double> values, std::string_view what,
                              double tol = 1e-6);
// From a 4x4 matrix; the same checks as rigid3_from_row_major.
Rigid3d rigid3_from_matrix(const Eigen::Matrix4d& m, std::string_view what, double tol = 1e-6);
// For transforms written by other tools (pose files, dataset annotations): the checks of
// rigid3_from_matrix with a looser default tolerance, then the rotation replaced by its nearest
// rotation (SVD), so small print-precision errors do not propagate.
Rigid3d rigid3_nearest_from_matrix(const Eigen::Matrix4d& m, std::string_view what, double tol = 1e-3);

// The geodesic angle between the rotations of two transforms (radians)
// and the distance between translations; used by pose-error metrics and tests.
double rotation_distance(const Rigid3d& a, const Rigid3d& b);
double translation_distance(const Rigid3d& a, const Rigid3d& b);

}  // namespace host3r::core
