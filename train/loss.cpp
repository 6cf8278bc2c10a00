#include "train/loss.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/util/check.h"

namespace host3r::train {

using nn::Tensor;

namespace {

// Per-sample average distance over both views' valid pixels, [B, 1, 1, 1].
Tensor avg_distance(const Tensor& p1, const Tensor& p2, const Tensor& count) {
  const Tensor d = nn::add(nn::sum(nn::norm(p1, {3}), {1, 2}), nn::sum(nn::norm(p2, {3}), {1, 2}));
  const Tensor z = nn::clamp_min(nn::div(d, count), 1e-8f);
  return nn::reshape(z, {-1, 1, 1, 1});
}

}  // namespace

LossOutput confidence_regression_loss(const Tensor& pts1, const Tensor& conf1, const Tensor& pts2, const Tensor& conf2,
                                      const Tensor& gt1, const Tensor& gt2, const Tensor& mask1, const Tensor& mask2,
                                      float alpha, const LossDenominators* denominators, float cross_view_weight) {
  HOST3R_CHECK(pts1.ndim() == 4 && pts1.size(3) == 3 && pts2.ndim() == 4 && pts2.size(3) == 3);
  HOST3R_CHECK(mask1.ndim() == 3 && mask2.ndim() == 3);
  const Tensor zero = Tensor::zeros({1});
  const Tensor one = Tensor::ones({1});
  const Tensor m1 = nn::unsqueeze(mask1, 3), m2 = nn::unsqueeze(mask2, 3);
  const Tensor p1 = nn::where(m1, pts1, zero), p2 = nn::where(m2, pts2, zero);
  const Tensor g1 = nn::where(m1, gt1, zero), g2 = nn::where(m2, gt2, zero);
  const Tensor count = nn::clamp_min(nn::add(nn::sum(mask1, {1, 2}), nn::sum(mask2, {1, 2})), 1.0f);
  const Tensor zp = avg_distance(p1, p2, count);
  const Tensor zg = avg_distance(g1.detach(), g2.detach(), count);
  const Tensor l1 = nn::norm(nn::sub(nn::div(p1, zp), nn::div(g1.detach(), zg)), {3});
  const Tensor l2 = nn::norm(nn::sub(nn::div(p2, zp), nn::div(g2.detach(), zg)), {3});
  const Tensor c1 = nn::where(mask1, conf1, one), c2 = nn::where(mask2, conf2, one);
  LossOutput out;
  out.valid1 = int64_t(nn::sum(mask1).item() + 0.5f);
  out.valid2 = int64_t(nn::sum(mask2).item() + 0.5f);
  auto term = [alpha](const Tensor& c, const Tensor& l, double n) {
    const Tensor t = nn::sum(nn::sub(nn::mul(c, l), nn::mul(nn::log(c), alpha)));
    return nn::mul(t, float(1.0 / std::max(n, 1.0)));
  };
  const double n1 = denominators ? denominators->view1 : double(out.valid1);
  const double n2 = denominators ? denominators->view2 : double(out.valid2);
  const Tensor t1 = term(c1, l1, n1), t2 = term(c2, l2, n2);
  out.loss = nn::add(t1, nn::mul(t2, cross_view_weight));  // x * 1 is exact: w = 1 is the plain sum
  out.value = out.loss.item();
  out.term1 = t1.item();
  out.term2 = t2.item();
  out.regression1 = nn::sum(l1.detach()).item() / double(std::max<int64_t>(out.valid1, 1));
  out.regression2 = nn::sum(l2.detach()).item() / double(std::max<int64_t>(out.valid2, 1));
  return out;
}

PoseLossOutput relative_rotation_loss(const Tensor& pts2, const Tensor& gt2, const Tensor& mask2, double denominator) {
  HOST3R_CHECK(pts2.ndim() == 4 && pts2.size(3) == 3 && gt2.shape() == pts2.shape());
  HOST3R_CHECK(mask2.ndim() == 3 && mask2.size(0) == pts2.size(0));
  const int64_t B = pts2.size(0);
  const Tensor zero = Tensor::zeros({1});
  const Tensor m = nn::unsqueeze(mask2, 3);
  const Tensor p = nn::where(m, pts2, zero);
  const Tensor g = nn::where(m, gt2, zero).detach();
  const Tensor counts = nn::sum(mask2, {1, 2}).contiguous();  // [B]
  const Tensor n = nn::reshape(nn::clamp_min(counts, 1.0f), {B, 1, 1, 1});
  const Tensor gc = nn::where(m, nn::sub(g, nn::div(nn::sum(g, {1, 2}, true), n)), zero);
  // M_b = sum_i p_i gc_i^T (gc is centred, so p needs no centring); no GEMM, so float32
  // under every GEMM backend.
  const Tensor cross = nn::sum(nn::mul(nn::unsqueeze(p, 4), nn::unsqueeze(gc, 3)), {1, 2});  // [B, 3, 3]
  const Tensor r = nn::polar_rotation(cross);
  const Tensor eye = Tensor::from_vector({3, 3}, {1, 0, 0, 0, 1, 0, 0, 0, 1});
  const Tensor d = nn::sub(r, eye);
  const Tensor chordal = nn::sum(nn::mul(d, d), {1, 2});  // [B]
  std::vector<float> keep(static_cast<size_t>(B));
  const float* pc = counts.data();
  PoseLossOutput out;
  for (int64_t b = 0; b < B; ++b) {
    keep[size_t(b)] = pc[b] >= float(kMinPosePixels) ? 1.0f : 0.0f;
    out.items += int64_t(keep[size_t(b)]);
  }
  const Tensor kept = nn::mul(chordal, Tensor::from_vector({B}, keep));
  out.loss = nn::mul(nn::sum(kept), float(1.0 / (denominator > 0 ? denominator : double(std::max<int64_t>(B, 1)))));
  out.value = out.loss.item();
  const Tensor cd = kept.detach().contiguous();
  double angles = 0;
  for (int64_t b = 0; b < B; ++b)
    if (keep[size_t(b)] > 0)
      angles += std::acos(std::clamp(1.0 - double(cd.data()[b]) / 4.0, -1.0, 1.0)) * 180.0 / std::numbers::pi;
  out.mean_angle_deg = out.items > 0 ? angles / double(out.items) : 0.0;
  return out;
}

}  // namespace host3r::train
