#include "infer/focal.h"

#include "core/util/check.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace host3r::infer {

FocalEstimate estimate_focal_weiszfeld(const core::Pointmap& pointmap,
                                       std::span<const uint8_t> mask, const FocalOptions& options) {
  return estimate_focal_weiszfeld(pointmap, Eigen::Vector2d(0.5 * pointmap.width, 0.5 * pointmap.height),
                                  mask, options);
}

FocalEstimate estimate_focal_weiszfeld(const core::Pointmap& pointmap,
                                       const Eigen::Vector2d& principal_point,
                                       std::span<const uint8_t> mask, const FocalOptions& options) {
  HOST3R_CHECK(pointmap.xyz.size() == pointmap.num_pixels() * 3);
  HOST3R_CHECK_MSG(mask.empty() || mask.size() == pointmap.num_pixels(), "mask has {} pixels, pointmap {}",
                   mask.size(), pointmap.num_pixels());
  std::vector<Eigen::Vector2d> rays;
  std::vector<Eigen::Vector2d> pixels;
  rays.reserve(pointmap.num_pixels());
  pixels.reserve(pointmap.num_pixels());
  for (int v = 0; v < pointmap.height; ++v) {
    for (int u = 0; u < pointmap.width; ++u) {
      const size_t i = static_cast<size_t>(v) * pointmap.width + u;
      if (!mask.empty() && !mask[i]) continue;
      const auto p = pointmap.at(u, v);
      Eigen::Vector2d r(static_cast<double>(p.x()) / p.z(), static_cast<double>(p.y()) / p.z());
      if (!std::isfinite(r.x())) r.x() = 0.0;
      if (!std::isfinite(r.y())) r.y() = 0.0;
      rays.push_back(r);
      pixels.push_back(Eigen::Vector2d(u, v) - principal_point);
    }
  }
  FocalEstimate out;
  out.principal_point = principal_point;
  out.pixels_used = static_cast<int>(rays.size());
  if (rays.empty()) return out;
  // The common 1/n of the means cancels in every ratio.
  double num = 0.0, den = 0.0;
  for (size_t k = 0; k < rays.size(); ++k) {
    num += rays[k].dot(pixels[k]);
    den += rays[k].squaredNorm();
  }
  if (!(den > 0.0)) return out;
  double f = num / den;
  out.initial = f;
  for (int it = 0; it < options.iterations; ++it) {
    num = den = 0.0;
    for (size_t k = 0; k < rays.size(); ++k) {
      const double w = 1.0 / std::max((pixels[k] - f * rays[k]).norm(), 1e-8);
      num += w * rays[k].dot(pixels[k]);
      den += w * rays[k].squaredNorm();
    }
    f = num / den;
  }
  out.focal = f;
  return out;
}

}  // namespace host3r::infer
