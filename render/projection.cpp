#include "render/projection.h"

#include <algorithm>

#include "core/util/check.h"

namespace host3r::render {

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
