#include "infer/match_pose.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/geometry/umeyama.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "core/util/stats.h"

namespace host3r::infer {

void MatchPoseOptions::check() const {
  if (!(inlier_threshold > 0)) core::throw_input_error("match pose inlier_threshold must be > 0, got {}", inlier_threshold);
  if (max_iterations < 1) core::throw_input_error("match pose max_iterations must be >= 1, got {}", max_iterations);
  if (!(ransac_confidence > 0 && ransac_confidence < 1))
    core::throw_input_error("match pose ransac_confidence must be in (0, 1), got {}", ransac_confidence);
  if (min_inliers < 3) core::throw_input_error("match pose min_inliers must be >= 3, got {}", min_inliers);
  if (refine_rounds < 0) core::throw_input_error("match pose refine_rounds must be >= 0, got {}", refine_rounds);
}

namespace {

core::AlignmentResult fit(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                          const std::vector<int>& use, const std::vector<double>* weights) {
  Eigen::Matrix3Xd src(3, use.size()), dst(3, use.size());
  Eigen::VectorXd w;
  if (weights) w.resize(Eigen::Index(use.size()));
  for (size_t k = 0; k < use.size(); ++k) {
    src.col(Eigen::Index(k)) = b[size_t(use[k])];
    dst.col(Eigen::Index(k)) = a[size_t(use[k])];
    if (weights) w[Eigen::Index(k)] = (*weights)[size_t(use[k])];
  }
  return core::umeyama(src, dst, core::UmeyamaOptions{}, w);
}

}  // namespace

MatchPose relative_pose_from_matches(const std::vector<Eigen::Vector3d>& points_a,
                                     const std::vector<Eigen::Vector3d>& points_b, const std::vector<double>& weights,
                                     const MatchPoseOptions& o) {
  o.check();
  HOST3R_CHECK(points_a.size() == points_b.size());
  HOST3R_CHECK(weights.empty() || weights.size() == points_a.size());
  MatchPose out;
  std::vector<int> finite;
  for (size_t k = 0; k < points_a.size(); ++k)
    if (points_a[k].allFinite() && points_b[k].allFinite() && (weights.empty() || weights[k] > 0))
      finite.push_back(int(k));
  out.num_matches = int(finite.size());
  if (out.num_matches < o.min_inliers) {
    out.failure = fmt::format("{} usable matches (need {})", out.num_matches, o.min_inliers);
    return out;
  }
  // Spread of view a's matched points: median distance to their coordinate-wise median.
  Eigen::Vector3d centre;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> v;
    for (int k : finite) v.push_back(points_a[size_t(k)][c]);
    centre[c] = core::median(std::move(v));
  }
  std::vector<double> dist;
  for (int k : finite) dist.push_back((points_a[size_t(k)] - centre).norm());
  const double spread = core::median(std::move(dist));
  if (!(spread > 0)) {
    out.failure = "view a's matched points coincide";
    return out;
  }
  const double thr2 = std::pow(o.inlier_threshold * spread, 2);
  auto inliers_of = [&](const core::Sim3d& s) {
    std::vector<int> in;
    for (int k : finite) {
      const Eigen::Vector3d r = points_a[size_t(k)] - (s.scale * (s.rotation * points_b[size_t(k)]) + s.translation);
      if (r.squaredNorm() < thr2) in.push_back(k);
    }
    return in;
  };
  core::Rng rng(o.seed, 11);
  std::vector<int> best;
  int64_t needed = o.max_iterations;
  const int n = int(finite.size());
  for (int64_t it = 0; it < needed; ++it) {
    int s[3];
    s[0] = int(rng.uniform_int(0, n - 1));
    do s[1] = int(rng.uniform_int(0, n - 1)); while (s[1] == s[0]);
    do s[2] = int(rng.uniform_int(0, n - 1)); while (s[2] == s[0] || s[2] == s[1]);
    const core::AlignmentResult a = fit(points_a, points_b, {finite[size_t(s[0])], finite[size_t(s[1])], finite[size_t(s[2])]}, nullptr);
    if (!a.ok() || !(a.dst_from_src.scale > 0)) continue;
    std::vector<int> in = inliers_of(a.dst_from_src);
    if (in.size() > best.size()) {
      best = std::move(in);
      const double w = double(best.size()) / n;
      const double miss = 1.0 - w * w * w;
      if (miss <= 0) break;
      needed = std::min<int64_t>(o.max_iterations,
                                 int64_t(std::ceil(std::log(1.0 - o.ransac_confidence) / std::log(miss))) + 1);
    }
  }
  if (int(best.size()) < std::max(3, o.min_inliers)) {
    out.failure = fmt::format("{} inliers of {} matches (need {})", best.size(), n, o.min_inliers);
    return out;
  }
  core::AlignmentResult model;
  for (int round = 0; round <= o.refine_rounds; ++round) {
    model = fit(points_a, points_b, best, weights.empty() ? nullptr : &weights);
    if (!model.ok() || !(model.dst_from_src.scale > 0)) {
      out.failure = "alignment on the inliers: " + (model.ok() ? std::string("non-positive scale") : model.message);
      return out;
    }
    std::vector<int> in = inliers_of(model.dst_from_src);
    if (in == best || int(in.size()) < o.min_inliers) break;
    best = std::move(in);
  }
  out.ok = true;
  out.cam_a_from_cam_b = core::Rigid3d(model.dst_from_src.rotation, model.dst_from_src.translation);
  out.scale = model.dst_from_src.scale;
  out.num_inliers = int(best.size());
  out.inliers = std::move(best);
  return out;
}

}  // namespace host3r::infer
