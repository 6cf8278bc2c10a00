#include "train/validation.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <utility>

#include "core/geometry/angles.h"
#include "core/geometry/so3.h"
#include "core/util/timer.h"
#include "core/util/stats.h"
#include "infer/focal.h"
#include "infer/matching.h"
#include "infer/pair_measurement.h"
#include "train/correspondences.h"
#include "train/loss.h"

namespace host3r::train {

namespace {

double median(std::vector<double> v) { return v.empty() ? 0.0 : core::median(std::move(v)); }

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (na < 1e-12 || nb < 1e-12) return 180.0;
  return core::rad_to_deg(std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0)));
}

double share_under_15(const std::vector<double>& v) {
  return v.empty() ? 0.0 : double(std::count_if(v.begin(), v.end(), [](double x) { return x < 15.0; })) / v.size();
}

core::Pointmap to_pointmap(const float* xyz, int w, int h) {
  core::Pointmap pm(w, h);
  std::copy(xyz, xyz + 3 * size_t(w) * size_t(h), pm.xyz.begin());
  return pm;
}

// One order (A, B) of a pair as infer's pair rule reads it: view A's own pointmap, view B's
// points in camera A and their confidences (view A's confidences are not used by the rule's
// pose, only by infer's edge statistics: left empty).
infer::PairPointmaps directed(const float* own_a, const float* b_in_a, const float* conf_b, int w, int h) {
  infer::PairPointmaps pm;
  pm.pts_a = to_pointmap(own_a, w, h);
  pm.pts_b_in_a = to_pointmap(b_in_a, w, h);
  pm.conf_b.assign(conf_b, conf_b + size_t(w) * size_t(h));
  return pm;
}

// Direction (A, B) by infer's pair rule (infer/pair_measurement.h), PnP with infer/pnp.h's
// defaults; camera B's focal by Weiszfeld on view B's own pointmap (from the order (B, A)) over
// its valid pixels, principal point (W/2, H/2). A failed focal fails the direction.
infer::DirectedPnp measure(const infer::PairPointmaps& ab, const infer::PairPointmaps& ba,
                           const std::vector<uint8_t>& valid_a, const std::vector<uint8_t>& valid_b) {
  const int w = ab.pts_a.width, h = ab.pts_a.height;
  const infer::FocalEstimate f = infer::estimate_focal_weiszfeld(ba.pts_a, valid_b);
  if (!f.ok()) return {};
  const core::PinholeCamera camera_b{w, h, f.focal, f.focal, w / 2.0, h / 2.0};
  return infer::measure_direction(ab, camera_b, valid_a, valid_b, infer::PnpOptions{});
}

std::optional<core::Rigid3d> cam_a_from_cam_b(const infer::PairMeasurement& m) {
  return m.ok ? std::optional<core::Rigid3d>(m.cam_i_from_cam_j) : std::nullopt;
}

double angle_of_deg(const Eigen::Matrix3d& r) { return core::rad_to_deg(Eigen::AngleAxisd(r).angle()); }

// Errors of an estimated cam1_from_cam2 against the pair's truth: rotation and
// translation-direction error and the estimate's rotation angle, degrees; 180 / 180 / -1 (the
// failure values of the metrics) when there is no estimate.
struct PoseErrors {
  double rotation = 180, translation = 180, angle = -1;
};
PoseErrors pose_errors(const PairSample& p, const std::optional<core::Rigid3d>& cam1_from_cam2) {
  PoseErrors e;
  if (!cam1_from_cam2) return e;
  e.rotation = core::rad_to_deg(core::so3::geodesic_distance(cam1_from_cam2->rotation, p.cam1_from_cam2.topLeftCorner<3, 3>()));
  e.translation = angle_deg(cam1_from_cam2->translation, p.cam1_from_cam2.topRightCorner<3, 1>());
  e.angle = angle_of_deg(cam1_from_cam2->rotation);
  return e;
}

infer::DescriptorMap descriptor_map(const nn::Tensor& desc, const nn::Tensor& conf, int item) {
  return infer::descriptor_map(int(desc.size(2)), int(desc.size(1)), int(desc.size(3)), desc.data(),
                               conf.defined() ? conf.data() : nullptr, size_t(item));
}

}  // namespace

PairPoseErrors pair_pose_errors(const PairSample& p, const float* own_a, const float* b_in_a, const float* conf_b,
                                const float* own_b, const float* a_in_b, const float* conf_a, double rotation_gain) {
  const int w = p.width, h = p.height;
  const infer::PairPointmaps ab = directed(own_a, b_in_a, conf_b, w, h), ba = directed(own_b, a_in_b, conf_a, w, h);
  infer::DirectedPnp forward = measure(ab, ba, p.valid1, p.valid2), backward = measure(ba, ab, p.valid2, p.valid1);
  PairPoseErrors e;
  e.forward_ok = forward.ok;
  e.gt_rotation_deg = angle_of_deg(p.cam1_from_cam2.topLeftCorner<3, 3>());
  // Errors of a measurement: rotation, translation direction and its rotation angle.
  auto score = [&](const std::optional<core::Rigid3d>& pose, double& rot, double& trans, double* angle) {
    if (!pose) return;
    const PoseErrors pe = pose_errors(p, pose);
    rot = pe.rotation;
    trans = pe.translation;
    if (angle) *angle = pe.angle;
  };
  if (forward.ok) score(forward.pnp_cam_b_from_cam_a.inverse(), e.rotation_deg, e.translation_deg, nullptr);
  score(cam_a_from_cam_b(infer::measure_pair(forward, backward, infer::EdgeDirection::kMean, infer::RelativePose::kPnp,
                                                   rotation_gain)),
        e.rotation_both_deg, e.translation_both_deg, &e.rotation_both_angle_deg);
  infer::align_direction(forward, ab, ba, p.valid2);
  infer::align_direction(backward, ba, ab, p.valid1);
  score(cam_a_from_cam_b(
            infer::measure_pair(forward, backward, infer::EdgeDirection::kMean, infer::RelativePose::kProcrustes,
                                rotation_gain)),
        e.rotation_procrustes_deg, e.translation_procrustes_deg, &e.rotation_procrustes_angle_deg);
  return e;
}

ValidationResult validate(const nn::PointmapNet& net, const std::vector<PairSample>& pairs, float alpha,
                          double rotation_gain) {
  core::Timer timer;
  ValidationResult r;
  std::vector<double> rot, trans, rot_both, trans_both, scale_both, rot_proc, trans_proc, scale_proc;
  std::vector<double> rot_gtm, rot_m, trans_m, scale_m;
  double match_count = 0, match_precision = 0;
  for (const PairSample& p : pairs) {
    const Batch b = collate({p, p.swapped()}, false);
    const nn::PairOutput out = net.infer(b.img1, b.img2);
    const LossOutput loss = confidence_regression_loss(out, b.gt1, b.gt2, b.mask1, b.mask2, alpha);
    r.loss += loss.value;
    const int w = p.width, h = p.height, n = w * h;
    const nn::Tensor pts1 = out.view1.pts3d.contiguous(), pts2 = out.view2.pts3d.contiguous();
    const float* pr1 = pts1.data();
    const float* pr2 = pts2.data();
    // Scale-aligned pointmap error of order (A, B), over both views' valid pixels.
    auto for_each_valid = [&](auto&& f) {
      for (int pass = 0; pass < 2; ++pass) {
        const float* pr = pass == 0 ? pr1 : pr2;
        const auto& gt = pass == 0 ? p.pts1 : p.pts2;
        const auto& valid = pass == 0 ? p.valid1 : p.valid2;
        for (int i = 0; i < n; ++i)
          if (valid[size_t(i)])
            f(Eigen::Vector3d(pr[3 * i], pr[3 * i + 1], pr[3 * i + 2]),
              Eigen::Vector3d(gt[size_t(3 * i)], gt[size_t(3 * i + 1)], gt[size_t(3 * i + 2)]));
      }
    };
    double num = 0, den = 0;
    for_each_valid([&](const Eigen::Vector3d& a, const Eigen::Vector3d& g) {
      num += a.dot(g);
      den += a.squaredNorm();
    });
    const double s = den > 0 ? num / den : 0;
    double err = 0, mag = 0;
    int64_t cnt = 0;
    for_each_valid([&](const Eigen::Vector3d& a, const Eigen::Vector3d& g) {
      err += (s * a - g).norm();
      mag += g.norm();
      ++cnt;
    });
    ValidationResult::Pair record;
    record.scene = p.scene;
    record.view1 = p.view1;
    record.view2 = p.view2;
    if (cnt > 0 && mag > 0) {
      r.pointmap_rel_error += err / mag;
      r.pointmap_error_mm += err / double(cnt) * 1000.0;
      record.pointmap_error_mm = err / double(cnt) * 1000.0;
    }
    // Relative pose, both directions: order (A, B) in batch item 0, (B, A) in item 1.
    const nn::Tensor conf2 = out.view2.conf.contiguous();
    const float* c2 = conf2.data();
    const PairPoseErrors e = pair_pose_errors(p, pr1, pr2, c2, pr1 + 3 * n, pr2 + 3 * n, c2 + n, rotation_gain);
    if (!e.forward_ok) ++r.pnp_failures;
    rot.push_back(e.rotation_deg);
    trans.push_back(e.translation_deg);
    rot_both.push_back(e.rotation_both_deg);
    trans_both.push_back(e.translation_both_deg);
    rot_proc.push_back(e.rotation_procrustes_deg);
    trans_proc.push_back(e.translation_procrustes_deg);
    // Estimated / true angle, for pairs at least 5 deg apart whose measurement exists.
    for (auto [angle, scales] : {std::pair{e.rotation_both_angle_deg, &scale_both},
                                 std::pair{e.rotation_procrustes_angle_deg, &scale_proc}})
      if (e.gt_rotation_deg >= 5.0 && angle >= 0.0) scales->push_back(angle / e.gt_rotation_deg);
    // Pose from matches with the own-view pointmaps, as infer::match_direction measures a
    // direction: X^{A,A} = item 0 view 1, X^{B,B} = item 1 view 1. Ground-truth matches first
    // (every model), then the matching head's (both orders, their mean, as infer does).
    infer::PairPointmaps ab = directed(pr1, pr2, c2, w, h), ba = directed(pr1 + 3 * n, pr2 + 3 * n, c2 + n, w, h);
    const infer::MatchPoseOptions pose_options;
    const std::vector<Correspondence> gt = ground_truth_correspondences(p);
    std::vector<infer::PixelMatch> gt_matches;
    for (const Correspondence& c : gt) gt_matches.push_back({c.pixel1, c.pixel2, 1.0f});
    const infer::DirectedPnp oracle = infer::pose_from_pixel_matches(ab, ba, gt_matches, p.valid1, p.valid2, pose_options);
    rot_gtm.push_back(
        pose_errors(p, oracle.ok ? std::optional(oracle.cam_b_from_cam_a.inverse()) : std::nullopt).rotation);
    record.true_rotation_deg = e.gt_rotation_deg;
    record.rotation_deg = e.rotation_procrustes_deg;
    record.rotation_angle_deg = e.rotation_procrustes_angle_deg;
    record.translation_deg = e.translation_procrustes_deg;
    record.gt_matches_rotation_deg = rot_gtm.back();
    r.per_pair.push_back(record);
    if (out.view1.desc.defined()) {
      const nn::Tensor d1 = out.view1.desc.contiguous(), d2 = out.view2.desc.contiguous();
      const nn::Tensor q1 = out.view1.desc_conf.defined() ? out.view1.desc_conf.contiguous() : nn::Tensor();
      const nn::Tensor q2 = out.view2.desc_conf.defined() ? out.view2.desc_conf.contiguous() : nn::Tensor();
      ab.desc_a = descriptor_map(d1, q1, 0);
      ab.desc_b = descriptor_map(d2, q2, 0);
      ba.desc_a = descriptor_map(d1, q1, 1);
      ba.desc_b = descriptor_map(d2, q2, 1);
      const infer::MatchOptions match_options;
      const std::vector<infer::PixelMatch> m =
          infer::reciprocal_matches(ab.desc_a, ab.desc_b, p.valid1, p.valid2, match_options);
      const infer::DirectedPnp forward = infer::pose_from_pixel_matches(ab, ba, m, p.valid1, p.valid2, pose_options);
      const infer::DirectedPnp backward = infer::match_direction(ba, ab, p.valid2, p.valid1, match_options, pose_options);
      const PoseErrors e =
          pose_errors(p, cam_a_from_cam_b(infer::measure_pair(forward, backward, infer::EdgeDirection::kMean)));
      rot_m.push_back(e.rotation);
      trans_m.push_back(e.translation);
      const double gt_angle = angle_of_deg(p.cam1_from_cam2.topLeftCorner<3, 3>());
      if (gt_angle >= 5.0 && e.angle >= 0.0) scale_m.push_back(e.angle / gt_angle);
      // Precision of order (A, B)'s matches against the ground truth.
      std::vector<int> gt_of(size_t(n), -1);
      for (const Correspondence& c : gt) gt_of[size_t(c.pixel1)] = c.pixel2;
      int correct = 0;
      for (const infer::PixelMatch& x : m) {
        const int g = gt_of[size_t(x.pixel_a)];
        if (g >= 0 && std::abs(g % w - x.pixel_b % w) <= 2 && std::abs(g / w - x.pixel_b / w) <= 2) ++correct;
      }
      match_count += double(m.size());
      match_precision += m.empty() ? 0.0 : double(correct) / double(m.size());
      ++r.matching_pairs;
    }
    ++r.pairs;
  }
  if (r.pairs > 0) {
    r.loss /= r.pairs;
    r.pointmap_rel_error /= r.pairs;
    r.pointmap_error_mm /= r.pairs;
    r.rotation_median_deg = median(rot);
    r.translation_median_deg = median(trans);
    r.rotation_under_15 = share_under_15(rot);
    r.rotation_both_median_deg = median(rot_both);
    r.rotation_both_under_15 = share_under_15(rot_both);
    r.translation_both_median_deg = median(trans_both);
    r.rotation_both_scale = median(scale_both);
    r.rotation_procrustes_median_deg = median(rot_proc);
    r.rotation_procrustes_under_15 = share_under_15(rot_proc);
    r.translation_procrustes_median_deg = median(trans_proc);
    r.rotation_procrustes_scale = median(scale_proc);
    r.rotation_gt_matches_median_deg = median(rot_gtm);
    r.rotation_gt_matches_under_15 = share_under_15(rot_gtm);
  }
  if (r.matching_pairs > 0) {
    r.rotation_matches_median_deg = median(rot_m);
    r.rotation_matches_under_15 = share_under_15(rot_m);
    r.translation_matches_median_deg = median(trans_m);
    r.rotation_matches_scale = median(scale_m);
    r.matches_per_pair = match_count / r.matching_pairs;
    r.match_precision = match_precision / r.matching_pairs;
  }
  r.seconds = timer.seconds();
  return r;
}

std::string per_pair_jsonl(const ValidationResult& r) {
  std::string out;
  for (const ValidationResult::Pair& p : r.per_pair)
    out += nlohmann::json{{"scene", p.scene},
                          {"view1", p.view1},
                          {"view2", p.view2},
                          {"true_rotation_deg", p.true_rotation_deg},
                          {"rotation_deg", p.rotation_deg},
                          {"rotation_angle_deg", p.rotation_angle_deg},
                          {"translation_deg", p.translation_deg},
                          {"gt_matches_rotation_deg", p.gt_matches_rotation_deg},
                          {"pointmap_error_mm", p.pointmap_error_mm}}
               .dump() +
           "\n";
  return out;
}

nlohmann::json validation_json(const ValidationResult& v) {
  return {{"pairs", v.pairs},
          {"loss", v.loss},
          {"pointmap_rel_error", v.pointmap_rel_error},
          {"pointmap_error_mm", v.pointmap_error_mm},
          {"rotation_median_deg", v.rotation_median_deg},
          {"rotation_under_15", v.rotation_under_15},
          {"translation_median_deg", v.translation_median_deg},
          {"pnp_failures", v.pnp_failures},
          {"rotation_both_median_deg", v.rotation_both_median_deg},
          {"rotation_both_under_15", v.rotation_both_under_15},
          {"translation_both_median_deg", v.translation_both_median_deg},
          {"rotation_both_scale", v.rotation_both_scale},
          {"rotation_procrustes_median_deg", v.rotation_procrustes_median_deg},
          {"rotation_procrustes_under_15", v.rotation_procrustes_under_15},
          {"translation_procrustes_median_deg", v.translation_procrustes_median_deg},
          {"rotation_procrustes_scale", v.rotation_procrustes_scale},
          {"rotation_gt_matches_median_deg", v.rotation_gt_matches_median_deg},
          {"rotation_gt_matches_under_15", v.rotation_gt_matches_under_15},
          {"matching_pairs", v.matching_pairs},
          {"rotation_matches_median_deg", v.rotation_matches_median_deg},
          {"rotation_matches_under_15", v.rotation_matches_under_15},
          {"translation_matches_median_deg", v.translation_matches_median_deg},
          {"rotation_matches_scale", v.rotation_matches_scale},
          {"matches_per_pair", v.matches_per_pair},
          {"match_precision", v.match_precision},
          {"seconds", v.seconds}};
}

std::string validation_summary(const ValidationResult& r) {
  std::string text = fmt::format(
      "{} pairs: loss {:.4f}, pointmap error {:.4f} (rel) {:.1f} mm, rotation median {:.2f} deg, under 15 deg "
      "{:.1f}%, translation-direction median {:.2f} deg, PnP failures {}; both directions (as infer): rotation "
      "median {:.2f} deg, under 15 deg {:.1f}%, translation-direction median {:.2f} deg, rotation scale "
      "(estimated / true angle, median) {:.2f}; by 3-D alignment (infer --relative-pose procrustes): rotation "
      "median {:.2f} deg, under 15 deg {:.1f}%, translation-direction median {:.2f} deg, rotation scale {:.2f}",
      r.pairs, r.loss, r.pointmap_rel_error, r.pointmap_error_mm, r.rotation_median_deg, 100.0 * r.rotation_under_15,
      r.translation_median_deg, r.pnp_failures, r.rotation_both_median_deg, 100.0 * r.rotation_both_under_15,
      r.translation_both_median_deg, r.rotation_both_scale, r.rotation_procrustes_median_deg,
      100.0 * r.rotation_procrustes_under_15, r.translation_procrustes_median_deg, r.rotation_procrustes_scale);
  text += fmt::format("; from ground-truth matches with the own-view pointmaps: rotation median {:.2f} deg, under 15 deg {:.1f}%",
                      r.rotation_gt_matches_median_deg, 100.0 * r.rotation_gt_matches_under_15);
  if (r.matching_pairs > 0)
    text += fmt::format("; from the matching head (infer --relative-pose matches): rotation median {:.2f} deg, under 15 "
                        "deg {:.1f}%, translation-direction median {:.2f} deg, rotation scale {:.2f}, {:.0f} matches "
                        "per pair, precision {:.1f}%",
                        r.rotation_matches_median_deg, 100.0 * r.rotation_matches_under_15,
                        r.translation_matches_median_deg, r.rotation_matches_scale, r.matches_per_pair,
                        100.0 * r.match_precision);
  return text;
}

}  // namespace host3r::train
