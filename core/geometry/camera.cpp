#include "core/geometry/camera.h"

#include "core/util/check.h"

#include <cmath>

namespace host3r::core {

void PinholeCamera::check(std::string_view what) const {
  if (width <= 0 || height <= 0)
    throw_input_error("{}: camera size must be positive, got {} x {}", what, width, height);
  if (!(std::isfinite(fx) && std::isfinite(fy) && fx > 0.0 && fy > 0.0))
    throw_input_error("{}: focal lengths must be finite and > 0, got fx = {}, fy = {}", what, fx, fy);
  if (!(std::isfinite(cx) && std::isfinite(cy)))
    throw_input_error("{}: principal point must be finite, got ({}, {})", what, cx, cy);
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return k;
}

Eigen::Matrix3d PinholeCamera::K_inverse() const {
  Eigen::Matrix3d k;
  k << 1.0 / fx, 0.0, -cx / fx, 0.0, 1.0 / fy, -cy / fy, 0.0, 0.0, 1.0;
  return k;
}

PinholeCamera PinholeCamera::from_K(const Eigen::Matrix3d& k, int width, int height) {
  return {width, height, k(0, 0), k(1, 1), k(0, 2), k(1, 2)};
}

PinholeCamera PinholeCamera::from_fov_x(int width, int height, double fov_x) {
  const double f = focal_from_fov(fov_x, width);
  return {width, height, f, f, 0.5 * (width - 1), 0.5 * (height - 1)};
}

Eigen::Matrix<double, 2, 3> PinholeCamera::project_jacobian_point(const Eigen::Vector3d& p) const {
  const double iz = 1.0 / p.z();
  const double iz2 = iz * iz;
  Eigen::Matrix<double, 2, 3> j;
  j << fx * iz, 0.0, -fx * p.x() * iz2, 0.0, fy * iz, -fy * p.y() * iz2;
  return j;
}

Eigen::Matrix<double, 2, 4> PinholeCamera::project_jacobian_intrinsics(const Eigen::Vector3d& p) const {
  const double iz = 1.0 / p.z();
  Eigen::Matrix<double, 2, 4> j;
  j << p.x() * iz, 0.0, 1.0, 0.0, 0.0, p.y() * iz, 0.0, 1.0;
  return j;
}

PinholeCamera PinholeCamera::resized(int new_width, int new_height) const {
  HOST3R_CHECK(new_width > 0 && new_height > 0 && width > 0 && height > 0);
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  return {new_width, new_height, fx * sx, fy * sy, sx * (cx + 0.5) - 0.5, sy * (cy + 0.5) - 0.5};
}

PinholeCamera PinholeCamera::cropped(int x0, int y0, int w, int h) const {
  HOST3R_CHECK(w > 0 && h > 0);
  return {w, h, fx, fy, cx - x0, cy - y0};
}

double PinholeCamera::fov_x() const {
  return std::atan((cx + 0.5) / fx) + std::atan((width - 0.5 - cx) / fx);
}

double PinholeCamera::fov_y() const {
  return std::atan((cy + 0.5) / fy) + std::atan((height - 0.5 - cy) / fy);
}

double focal_from_fov(double fov, int size) {
  HOST3R_CHECK(fov > 0.0 && fov < 3.14159265358979 && size > 0);
  return 0.5 * size / std::tan(0.5 * fov);
}

}  // namespace host3r::core
