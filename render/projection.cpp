#include "render/projection.h"

#include <algorithm>
#include <cmath>

#include "core/util/check.h"

namespace host3r::render {

Eigen::Matrix3d Intrinsics::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

void Intrinsics::check() const {
  const double values[] = {fx, fy, cx, cy};
  const char* names[] = {"fx", "fy", "cx", "cy"};
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(values[i])) core::throw_input_error("intrinsics: {} is {}, expected a finite number", names[i], values[i]);
  }
  if (!(fx > 0) || !(fy > 0)) core::throw_input_error("intrinsics: focal lengths fx={} fy={}, expected > 0", fx, fy);
  if (width <= 0 || height <= 0) {
    core::throw_input_error("intrinsics: image size {}x{}, expected positive width and height", width, height);
  }
}

Eigen::Vector2d Intrinsics::project(const Eigen::Vector3d& x) const {
  return {fx * x.x() / x.z() + cx, fy * x.y() / x.z() + cy};
}

Eigen::Vector3d Intrinsics::unproject(double u, double v, double z) const {
  return {(u - cx) / fx * z, (v - cy) / fy * z, z};
}

Eigen::Matrix4d clip_from_camera(const Intrinsics& in, double near, double far) {
  HOST3R_CHECK_MSG(near > 0 && far > near, "near={} far={}", near, far);
  const double w = in.width;
  const double h = in.height;
  Eigen::Matrix4d p = Eigen::Matrix4d::Zero();
  // x_clip = x_ndc * Z with x_ndc = 2 (fx X/Z + cx + 0.5) / w - 1.
  p(0, 0) = 2.0 * in.fx / w;
  p(0, 2) = 2.0 * (in.cx + 0.5) / w - 1.0;
  p(1, 1) = 2.0 * in.fy / h;
  p(1, 2) = 2.0 * (in.cy + 0.5) / h - 1.0;
  // z_clip = a Z + b with z_ndc = a + b / Z: 1 at near, 0 at far.
  p(2, 2) = -near / (far - near);
  p(2, 3) = near * far / (far - near);
  p(3, 2) = 1.0;
  return p;
}

std::pair<double, double> near_far_from_depth_range(double z_min, double z_max, double min_near) {
  HOST3R_CHECK(min_near > 0);
  if (!(z_max > 0)) return {0.0, 0.0};
  const double far = std::max(z_max * 1.01, min_near * 2.0);
  const double near = std::max(z_min * 0.99, min_near);
  return {near, far};
}

}  // namespace host3r::render
