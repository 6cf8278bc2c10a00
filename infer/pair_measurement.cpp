#include "infer/pair_measurement.h"

#include "infer/procrustes.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/util/check.h"

namespace host3r::infer {

const char* edge_direction_name(EdgeDirection d) { return d == EdgeDirection::kMean ? "mean" : "best"; }
const char* relative_pose_name(RelativePose p) {
  switch (p) {
    case RelativePose::kPnp: return "pnp";
    case RelativePose::kProcrustes: return "procrustes";
    case RelativePose::kMatches: return "matches";
  }
  return "invalid";
}

namespace {
double mean_over_mask(const std::vector<float>& conf, const std::vector<uint8_t>& mask) {
  double s = 0.0;
  int64_t n = 0;
  for (size_t p = 0; p < conf.size(); ++p) {
    if (!mask.empty() && !mask[p]) continue;
    s += conf[p];
    ++n;
  }
  return n > 0 ? s / n : 0.0;
}
// d.centre_in_a: the mean of the finite points of `pts` (camera a) inside the mask.
void set_centre(DirectedPnp& d, const core::Pointmap& pts, const std::vector<uint8_t>& mask) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int64_t n = 0;
  for (size_t p = 0; p < pts.num_pixels(); ++p) {
    if (!mask.empty() && !mask[p]) continue;
    const Eigen::Vector3d x(pts.xyz[3 * p], pts.xyz[3 * p + 1], pts.xyz[3 * p + 2]);
    if (!x.allFinite()) continue;
    sum += x;
    ++n;
  }
  d.has_centre = n > 0;
  d.centre_in_a = n > 0 ? Eigen::Vector3d(sum / double(n)) : Eigen::Vector3d::Zero();
}
}  // namespace

core::Rigid3d gain_rotation(const core::Rigid3d& b_from_a, const Eigen::Vector3d& centre_a, double gain) {
  const Eigen::AngleAxisd aa(b_from_a.rotation);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(gain * aa.angle(), aa.axis()).toRotationMatrix();
  return {r, b_from_a.rotation * centre_a + b_from_a.translation - r * centre_a};
}

DirectedPnp measure_direction(const PairPointmaps& ab, const core::PinholeCamera& camera_b,
                              const std::vector<uint8_t>& mask_a, const std::vector<uint8_t>& mask_b,
                              const PnpOptions& options) {
  std::vector<float> conf = ab.conf_b;
  if (!mask_b.empty())
    for (size_t p = 0; p < conf.size(); ++p)
      if (!mask_b[p]) conf[p] = 0.0f;
  const PnpResult r = relative_pose_from_pointmap(ab.pts_b_in_a, conf, camera_b, options);
  DirectedPnp d;
  d.ok = r.ok;
  d.failure = r.failure;
  d.cam_b_from_cam_a = r.cam2_from_cam1;
  d.pnp_cam_b_from_cam_a = r.cam2_from_cam1;
  d.num_correspondences = r.num_correspondences;
  d.num_inliers = r.num_inliers;
  d.mean_confidence = 0.5 * (mean_over_mask(ab.conf_a, mask_a) + mean_over_mask(ab.conf_b, mask_b));
  set_centre(d, ab.pts_b_in_a, mask_b);
  return d;
}

void align_direction(DirectedPnp& d, const PairPointmaps& ab, const PairPointmaps& ba,
                     const std::vector<uint8_t>& mask_b) {
  if (!d.ok) return;
  const ProcrustesPose a = relative_pose_by_alignment(ba.pts_a, ab.pts_b_in_a, ab.conf_b, mask_b);
  if (!a.ok) {
    d.procrustes_failure = a.failure;
    return;
  }
  d.cam_b_from_cam_a = a.cam_a_from_cam_b.inverse();
  d.pose_from = RelativePose::kProcrustes;
}

DirectedPnp match_direction(const PairPointmaps& ab, const PairPointmaps& ba, const std::vector<uint8_t>& mask_a,
                            const std::vector<uint8_t>& mask_b, const MatchOptions& matching,
                            const MatchPoseOptions& pose_options) {
  HOST3R_CHECK(ab.has_descriptors());
  return pose_from_pixel_matches(ab, ba, reciprocal_matches(ab.desc_a, ab.desc_b, mask_a, mask_b, matching), mask_a,
                                 mask_b, pose_options);
}

DirectedPnp pose_from_pixel_matches(const PairPointmaps& ab, const PairPointmaps& ba, const std::vector<PixelMatch>& m,
                                    const std::vector<uint8_t>& mask_a, const std::vector<uint8_t>& mask_b,
                                    const MatchPoseOptions& pose_options) {
  std::vector<Eigen::Vector3d> pa, pb;
  std::vector<double> w;
  pa.reserve(m.size());
  pb.reserve(m.size());
  for (const PixelMatch& x : m) {
    const size_t i = size_t(x.pixel_a), j = size_t(x.pixel_b);
    pa.emplace_back(ab.pts_a.xyz[3 * i], ab.pts_a.xyz[3 * i + 1], ab.pts_a.xyz[3 * i + 2]);
    pb.emplace_back(ba.pts_a.xyz[3 * j], ba.pts_a.xyz[3 * j + 1], ba.pts_a.xyz[3 * j + 2]);
    w.push_back(x.confidence);
  }
  const MatchPose r = relative_pose_from_matches(pa, pb, w, pose_options);
  DirectedPnp d;
  d.ok = r.ok;
  d.failure = r.ok ? "" : "pose from matches: " + r.failure;
  d.cam_b_from_cam_a = r.cam_a_from_cam_b.inverse();
  d.pnp_cam_b_from_cam_a = d.cam_b_from_cam_a;
  d.num_correspondences = int(m.size());
  d.num_inliers = r.num_inliers;
  d.mean_confidence = 0.5 * (mean_over_mask(ab.conf_a, mask_a) + mean_over_mask(ab.conf_b, mask_b));
  d.pose_from = RelativePose::kMatches;
  if (!pa.empty()) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& x : pa) sum += x;
    d.centre_in_a = sum / double(pa.size());
    d.has_centre = d.centre_in_a.allFinite();
  }
  return d;
}

PairMeasurement measure_pair(const DirectedPnp& forward, const DirectedPnp& backward, EdgeDirection direction,
                             RelativePose from, double rotation_gain) {
  auto pose = [from, rotation_gain](const DirectedPnp& d) {
    const core::Rigid3d p = from == RelativePose::kPnp ? d.pnp_cam_b_from_cam_a : d.cam_b_from_cam_a;
    return rotation_gain != 1.0 && d.has_centre ? gain_rotation(p, d.centre_in_a, rotation_gain) : p;
  };
  PairMeasurement m;
  m.ok = forward.ok || backward.ok;
  m.backward_preferred = backward.ok && (!forward.ok || backward.num_inliers > forward.num_inliers);
  // Forward (a = i, b = j) gives cam_j_from_cam_i; backward (a = j, b = i) gives cam_i_from_cam_j.
  m.cam_i_from_cam_j = m.backward_preferred ? pose(backward) : pose(forward).inverse();
  m.used_mean = direction == EdgeDirection::kMean && forward.ok && backward.ok;
  if (m.used_mean) m.cam_i_from_cam_j = mean_relative_pose(pose(forward).inverse(), pose(backward));
  return m;
}

}  // namespace host3r::infer
