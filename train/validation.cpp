#include "train/validation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <span>
#include <utility>

#include "core/geometry/so3.h"
#include "core/util/timer.h"
#include "core/util/stats.h"
#include "infer/focal.h"
#include "infer/pnp.h"
#include "infer/procrustes.h"
#include "train/loss.h"

namespace host3r::train {

namespace {

double median(std::vector<double> v) { return v.empty() ? 0.0 : core::median(std::move(v)); }

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (na < 1e-12 || nb < 1e-12) return 180.0;
  return std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0)) * 180.0 / M_PI;
}

double share_under_15(const std::vector<double>& v) {
  return v.empty() ? 0.0 : double(std::count_if(v.begin(), v.end(), [](double x) { return x < 15.0; })) / v.size();
}

core::Pointmap to_pointmap(const float* xyz, int w, int h) {
  core::Pointmap pm(w, h);
  std::copy(xyz, xyz + 3 * size_t(w) * size_t(h), pm.xyz.begin());
  return pm;
}

// One order (A, B) of a pair, as both pose rules read it: view B's own pointmap (from the
// other order), its points in camera A, their confidences and B's valid pixels.
struct Direction {
  core::Pointmap own_b, b_in_a;
  std::span<const float> conf_b;
  const std::vector<uint8_t>& valid_b;
  Direction(const float* own, const float* other, const float* conf, const std::vector<uint8_t>& valid, int w, int h)
      : own_b(to_pointmap(own, w, h)), b_in_a(to_pointmap(other, w, h)), conf_b(conf, size_t(w) * size_t(h)),
        valid_b(valid) {}
};

// cam_A_from_cam_B by PnP: view B's own pointmap gives its focal by Weiszfeld over B's valid
// pixels, then PnP-RANSAC of b_in_a over those pixels whose confidence exceeds min(3, their
// median) (infer/pnp.h's confidence_threshold and confidence_quantile defaults); nullopt = failed.
std::optional<core::Rigid3d> pnp_pose(const Direction& d) {
  const int w = d.own_b.width, h = d.own_b.height;
  const infer::FocalEstimate f = infer::estimate_focal_weiszfeld(d.own_b, d.valid_b);
  if (!f.ok()) return std::nullopt;
  std::vector<float> conf(d.conf_b.size(), 0.0f);
  for (size_t i = 0; i < conf.size(); ++i) conf[i] = d.valid_b[i] ? d.conf_b[i] : 0.0f;
  const core::PinholeCamera cam{w, h, f.focal, f.focal, w / 2.0, h / 2.0};
  const infer::PnpResult pnp = infer::relative_pose_from_pointmap(d.b_in_a, conf, cam, infer::PnpOptions{});
  if (!pnp.ok) return std::nullopt;
  return pnp.cam1_from_cam2;
}

// As infer --relative-pose procrustes: where PnP succeeded, cam_A_from_cam_B by 3-D alignment
// of view B's own pointmap onto its points in camera A (PnP's pose where the alignment fails).
std::optional<core::Rigid3d> procrustes_pose(const Direction& d, const std::optional<core::Rigid3d>& pnp) {
  if (!pnp) return std::nullopt;
  const infer::ProcrustesPose a = infer::relative_pose_by_alignment(d.own_b, d.b_in_a, d.conf_b, d.valid_b);
  return a.ok ? a.cam_a_from_cam_b : *pnp;
}

// The pair's measurement from its two directions (both as cam_A_from_cam_B): their mean, or
// the one that exists.
std::optional<core::Rigid3d> averaged(const std::optional<core::Rigid3d>& forward,
                                      const std::optional<core::Rigid3d>& backward) {
  if (forward && backward) return infer::mean_relative_pose(*forward, *backward);
  return forward ? forward : backward;
}

std::optional<core::Rigid3d> inverted(const std::optional<core::Rigid3d>& pose) {
  return pose ? std::optional<core::Rigid3d>(pose->inverse()) : std::nullopt;
}

double angle_of_deg(const Eigen::Matrix3d& r) { return Eigen::AngleAxisd(r).angle() * 180.0 / M_PI; }

}  // namespace

PairPoseErrors pair_pose_errors(const PairSample& p, const float* own_a, const float* b_in_a, const float* conf_b,
                                const float* own_b, const float* a_in_b, const float* conf_a) {
  const int w = p.width, h = p.height;
  const Direction ab(own_b, b_in_a, conf_b, p.valid2, w, h), ba(own_a, a_in_b, conf_a, p.valid1, w, h);
  const std::optional<core::Rigid3d> forward = pnp_pose(ab), backward_ba = pnp_pose(ba);
  const std::optional<core::Rigid3d> backward = inverted(backward_ba);
  const Eigen::Matrix3d r_gt = p.cam1_from_cam2.topLeftCorner<3, 3>();
  const Eigen::Vector3d t_gt = p.cam1_from_cam2.topRightCorner<3, 1>();
  PairPoseErrors e;
  e.forward_ok = forward.has_value();
  e.gt_rotation_deg = angle_of_deg(r_gt);
  // Errors of a measurement: rotation, translation direction and its rotation angle.
  auto score = [&](const std::optional<core::Rigid3d>& pose, double& rot, double& trans, double* angle) {
    if (!pose) return;
    rot = core::so3::geodesic_distance(pose->rotation, r_gt) * 180.0 / M_PI;
    trans = angle_deg(pose->translation, t_gt);
    if (angle) *angle = angle_of_deg(pose->rotation);
  };
  score(forward, e.rotation_deg, e.translation_deg, nullptr);
  score(averaged(forward, backward), e.rotation_both_deg, e.translation_both_deg, &e.rotation_both_angle_deg);
  score(averaged(procrustes_pose(ab, forward), inverted(procrustes_pose(ba, backward_ba))), e.rotation_procrustes_deg,
        e.translation_procrustes_deg, &e.rotation_procrustes_angle_deg);
  return e;
}

ValidationResult validate(const nn::PointmapNet& net, const std::vector<PairSample>& pairs, float alpha) {
  core::Timer timer;
  ValidationResult r;
  std::vector<double> rot, trans, rot_both, trans_both, scale_both, rot_proc, trans_proc, scale_proc;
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
    if (cnt > 0 && mag > 0) {
      r.pointmap_rel_error += err / mag;
      r.pointmap_error_mm += err / double(cnt) * 1000.0;
    }
    // Relative pose, both directions: order (A, B) in batch item 0, (B, A) in item 1.
    const nn::Tensor conf2 = out.view2.conf.contiguous();
    const float* c2 = conf2.data();
    const PairPoseErrors e = pair_pose_errors(p, pr1, pr2, c2, pr1 + 3 * n, pr2 + 3 * n, c2 + n);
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
  }
  r.seconds = timer.seconds();
  return r;
}

std::string validation_summary(const ValidationResult& r) {
  return fmt::format(
      "{} pairs: loss {:.4f}, pointmap error {:.4f} (rel) {:.1f} mm, rotation median {:.2f} deg, under 15 deg "
      "{:.1f}%, translation-direction median {:.2f} deg, PnP failures {}; both directions (as infer): rotation "
      "median {:.2f} deg, under 15 deg {:.1f}%, translation-direction median {:.2f} deg, rotation scale "
      "(estimated / true angle, median) {:.2f}; by 3-D alignment (infer --relative-pose procrustes): rotation "
      "median {:.2f} deg, under 15 deg {:.1f}%, translation-direction median {:.2f} deg, rotation scale {:.2f}",
      r.pairs, r.loss, r.pointmap_rel_error, r.pointmap_error_mm, r.rotation_median_deg, 100.0 * r.rotation_under_15,
      r.translation_median_deg, r.pnp_failures, r.rotation_both_median_deg, 100.0 * r.rotation_both_under_15,
      r.translation_both_median_deg, r.rotation_both_scale, r.rotation_procrustes_median_deg,
      100.0 * r.rotation_procrustes_under_15, r.translation_procrustes_median_deg, r.rotation_procrustes_scale);
}

}  // namespace host3r::train
