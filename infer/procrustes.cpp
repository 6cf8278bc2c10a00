#include "infer/procrustes.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/geometry/umeyama.h"
#include "core/util/check.h"

namespace host3r::infer {

ProcrustesPose relative_pose_by_alignment(const core::Pointmap& own_b, const core::Pointmap& b_in_a,
                                          std::span<const float> conf_b, std::span<const uint8_t> mask_b,
                                          const ProcrustesOptions& options) {
  const size_t n = own_b.num_pixels();
  HOST3R_CHECK(b_in_a.width == own_b.width && b_in_a.height == own_b.height);
  HOST3R_CHECK(conf_b.size() == n);
  HOST3R_CHECK(mask_b.empty() || mask_b.size() == n);
  std::vector<size_t> use;
  use.reserve(n);
  for (size_t p = 0; p < n; ++p) {
    if (!mask_b.empty() && !mask_b[p]) continue;
    const float w = conf_b[p] - 1.0f;
    if (!(w > 0.0f) || !std::isfinite(w)) continue;
    bool finite = true;
    for (int c = 0; c < 3; ++c)
      finite = finite && std::isfinite(own_b.xyz[3 * p + c]) && std::isfinite(b_in_a.xyz[3 * p + c]);
    if (finite) use.push_back(p);
  }
  ProcrustesPose out;
  out.num_points = static_cast<int>(use.size());
  if (out.num_points < options.min_points) {
    out.failure = fmt::format("{} pixels with positive weight (need {})", out.num_points, options.min_points);
    return out;
  }
  Eigen::Matrix3Xd src(3, use.size()), dst(3, use.size());
  Eigen::VectorXd weights(use.size());
  for (size_t k = 0; k < use.size(); ++k) {
    const size_t p = use[k];
    for (int c = 0; c < 3; ++c) {
      src(c, k) = own_b.xyz[3 * p + c];
      dst(c, k) = b_in_a.xyz[3 * p + c];
    }
    weights[k] = conf_b[p] - 1.0;
  }
  const core::AlignmentResult a = core::umeyama(src, dst, core::UmeyamaOptions{}, weights);
  if (!a.ok()) {
    out.failure = "alignment: " + a.message;
    return out;
  }
  if (!(a.dst_from_src.scale > 0.0) || !std::isfinite(a.dst_from_src.scale)) {
    out.failure = fmt::format("alignment scale {} (expected > 0)", a.dst_from_src.scale);
    return out;
  }
  out.ok = true;
  out.cam_a_from_cam_b = core::Rigid3d(a.dst_from_src.rotation, a.dst_from_src.translation);
  out.scale = a.dst_from_src.scale;
  out.rms = a.rms_error;
  return out;
}

}  // namespace host3r::infer
