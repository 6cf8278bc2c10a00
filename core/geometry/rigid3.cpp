#include "core/geometry/rigid3.h"

#include "core/geometry/so3.h"
#include "core/util/check.h"

#include <Eigen/LU>
#include <cmath>

namespace host3r::core {

std::array<double, 16> Rigid3d::to_row_major() const {
  std::array<double, 16> out{};
  const Eigen::Matrix4d m = matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out[4 * r + c] = m(r, c);
  return out;
}

Rigid3d rigid3_from_matrix(const Eigen::Matrix4d& m, std::string_view what, double tol) {
  if (!m.allFinite()) throw_input_error("{}: 4x4 transform has non-finite entries", what);
  const Eigen::RowVector4d bottom = m.row(3);
  if ((bottom - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > tol)
    throw_input_error("{}: bottom row of the 4x4 transform must be (0, 0, 0, 1), got ({}, {}, {}, {})",
                      what, bottom[0], bottom[1], bottom[2], bottom[3]);
  const Eigen::Matrix3d r = m.topLeftCorner<3, 3>();
  if (!so3::is_rotation(r, tol)) {
    const double err = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    throw_input_error("{}: top-left 3x3 block must be a rotation (|R^T R - I| <= {}, det > 0), "
                      "got |R^T R - I| = {:.3g}, det = {:.6g}",
                      what, tol, err, r.determinant());
  }
  return {r, m.topRightCorner<3, 1>()};
}

Rigid3d rigid3_nearest_from_matrix(const Eigen::Matrix4d& m, std::string_view what, double tol) {
  Rigid3d t = rigid3_from_matrix(m, what, tol);
  t.rotation = so3::project_to_rotation(t.rotation);
  return t;
}

Rigid3d rigid3_from_row_major(std::span<const double> values, std::string_view what, double tol) {
  if (values.size() != 16)
    throw_input_error("{}: expected 16 values (4x4 row-major), got {}", what, values.size());
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m(r, c) = values[4 * r + c];
  return rigid3_from_matrix(m, what, tol);
}

double rotation_distance(const Rigid3d& a, const Rigid3d& b) {
  return so3::geodesic_distance(a.rotation, b.rotation);
}

double translation_distance(const Rigid3d& a, const Rigid3d& b) {
  return (a.translation - b.translation).norm();
}

}  // namespace host3r::core
