#include "train/validation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/util/timer.h"
#include "core/util/stats.h"
#include "infer/focal.h"
#include "infer/pnp.h"
#include "train/loss.h"

namespace host3r::train {

namespace {

double median(std::vector<double> v) { return v.empty() ? 0.0 : core::median(std::move(v)); }

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double na = a.norm(), nb = b.norm();
  if (na < 1e-12 || nb < 1e-12) return 180.0;
  return std::acos(std::clamp(a.dot(b) / (na * nb), -1.0, 1.0)) * 180.0 / M_PI;
}

}  // namespace

ValidationResult validate(const nn::PointmapNet& net, const std::vector<PairSample>& pairs, float alpha) {
  core::Timer timer;
  ValidationResult r;
  std::vector<double> rot, trans;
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
    // Relative pose: focal of view B from the swapped order's first view (B's own frame).
    core::Pointmap own_b(w, h), b_in_a(w, h);
    std::copy(pr1 + 3 * n, pr1 + 6 * n, own_b.xyz.begin());
    std::copy(pr2, pr2 + 3 * n, b_in_a.xyz.begin());
    const infer::FocalEstimate f = infer::estimate_focal_weiszfeld(own_b, p.valid2);
    bool ok = false;
    if (f.ok()) {
      std::vector<float> conf(size_t(n), 0.0f), masked;
      const nn::Tensor conf2 = out.view2.conf.contiguous();
      const float* c2 = conf2.data();
      for (int i = 0; i < n; ++i)
        if (p.valid2[size_t(i)]) masked.push_back(c2[i]);
      if (!masked.empty()) {
        std::nth_element(masked.begin(), masked.begin() + long(masked.size() / 2), masked.end());
        infer::PnpOptions po;
        po.confidence_threshold = std::min(3.0, double(masked[masked.size() / 2]) - 1e-6);
        for (int i = 0; i < n; ++i) conf[size_t(i)] = p.valid2[size_t(i)] ? c2[i] : 0.0f;
        const core::PinholeCamera cam2{w, h, f.focal, f.focal, w / 2.0, h / 2.0};
        const infer::PnpResult pnp = infer::relative_pose_from_pointmap(b_in_a, conf, cam2, po);
        if (pnp.ok) {
          ok = true;
          const Eigen::Matrix3d r_gt = p.cam1_from_cam2.topLeftCorner<3, 3>();
          const Eigen::Matrix3d dr = pnp.cam1_from_cam2.rotation.transpose() * r_gt;
          rot.push_back(std::acos(std::clamp((dr.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI);
          trans.push_back(angle_deg(pnp.cam1_from_cam2.translation, p.cam1_from_cam2.topRightCorner<3, 1>()));
        }
      }
    }
    if (!ok) {
      ++r.pnp_failures;
      rot.push_back(180.0);
      trans.push_back(180.0);
    }
    ++r.pairs;
  }
  if (r.pairs > 0) {
    r.loss /= r.pairs;
    r.pointmap_rel_error /= r.pairs;
    r.pointmap_error_mm /= r.pairs;
    r.rotation_median_deg = median(rot);
    r.translation_median_deg = median(trans);
    r.rotation_under_15 = double(std::count_if(rot.begin(), rot.end(), [](double x) { return x < 15.0; })) / r.pairs;
  }
  r.seconds = timer.seconds();
  return r;
}

std::string validation_summary(const ValidationResult& r) {
  return fmt::format(
      "{} pairs: loss {:.4f}, pointmap error {:.4f} (rel) {:.1f} mm, rotation median {:.2f} deg, under 15 deg "
      "{:.1f}%, translation-direction median {:.2f} deg, PnP failures {}",
      r.pairs, r.loss, r.pointmap_rel_error, r.pointmap_error_mm, r.rotation_median_deg, 100.0 * r.rotation_under_15,
      r.translation_median_deg, r.pnp_failures);
}

}  // namespace host3r::train
