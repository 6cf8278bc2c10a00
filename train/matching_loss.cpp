#include "train/matching_loss.h"

#include <fmt/format.h>

#include "core/util/check.h"

namespace host3r::train {

using nn::Tensor;

namespace {

// log sum exp of s [M, M] over `axis`, [M]; the shift by the detached maximum changes no
// value and no gradient.
Tensor logsumexp(const Tensor& s, int axis) {
  const Tensor m = nn::max(s, {axis}, true).detach();
  return nn::squeeze(nn::add(nn::log(nn::sum(nn::exp(nn::sub(s, m)), {axis}, true)), m), axis);
}

}  // namespace

MatchingLossOutput matching_loss(const Tensor& desc1, const Tensor& conf1, const Tensor& desc2, const Tensor& conf2,
                                 const std::vector<std::vector<Correspondence>>& matches,
                                 const MatchingLossOptions& options, double denominator) {
  if (desc1.ndim() != 4 || desc1.shape() != desc2.shape())
    throw nn::ShapeError(fmt::format("matching_loss: descriptors must be [B, H, W, d] of one shape, got {} and {}",
                                     nn::shape_str(desc1), nn::shape_str(desc2)));
  const int64_t b = desc1.size(0), hw = desc1.size(1) * desc1.size(2), d = desc1.size(3);
  HOST3R_CHECK(int64_t(matches.size()) == b);
  const bool with_conf = conf1.defined();
  HOST3R_CHECK(with_conf == conf2.defined());
  const Tensor rows1 = nn::reshape(desc1, {b * hw, d}), rows2 = nn::reshape(desc2, {b * hw, d});
  const Tensor c1 = with_conf ? nn::reshape(conf1, {b * hw}) : Tensor(), c2 = with_conf ? nn::reshape(conf2, {b * hw}) : Tensor();
  MatchingLossOutput out;
  std::vector<Tensor> terms;
  double infonce = 0, correct = 0;
  const float inv_t = 1.0f / options.temperature;
  for (int64_t i = 0; i < b; ++i) {
    const auto& ms = matches[size_t(i)];
    if (ms.empty()) continue;
    std::vector<int64_t> idx1, idx2;
    for (const Correspondence& c : ms) {
      HOST3R_CHECK(c.pixel1 >= 0 && c.pixel1 < hw && c.pixel2 >= 0 && c.pixel2 < hw);
      idx1.push_back(i * hw + c.pixel1);
      idx2.push_back(i * hw + c.pixel2);
    }
    const Tensor d1 = nn::index_rows(rows1, idx1), d2 = nn::index_rows(rows2, idx2);  // [M, d]
    const Tensor s = nn::mul(nn::matmul(d1, nn::transpose(d2, 0, 1)), inv_t);        // [M, M]
    const Tensor diag = nn::mul(nn::sum(nn::mul(d1, d2), {1}), inv_t);               // [M]
    Tensor li = nn::sub(nn::add(logsumexp(s, 0), logsumexp(s, 1)), nn::mul(diag, 2.0f));
    infonce += nn::sum(li.detach()).item();
    // Accuracy: the match is the argmax of its row and of its column.
    const Tensor sc = s.detach().contiguous();
    const int64_t m = int64_t(ms.size());
    const float* ps = sc.data();
    for (int64_t k = 0; k < m; ++k) {
      bool best = true;
      for (int64_t l = 0; l < m && best; ++l)
        if (l != k && (ps[k * m + l] >= ps[k * m + k] || ps[l * m + k] >= ps[k * m + k])) best = false;
      correct += best ? 1.0 : 0.0;
    }
    if (with_conf) {
      const Tensor ci = nn::mul(nn::add(nn::index_rows(c1, idx1), nn::index_rows(c2, idx2)), 0.5f);
      li = nn::sub(nn::mul(li, ci), nn::mul(nn::log(ci), options.alpha));
    }
    terms.push_back(nn::sum(li));
    out.matches += m;
  }
  const double den = denominator > 0 ? denominator : double(std::max<int64_t>(out.matches, 1));
  if (terms.empty()) {
    out.loss = nn::mul(nn::sum(desc1), 0.0f);
  } else {
    Tensor total = terms[0];
    for (size_t k = 1; k < terms.size(); ++k) total = nn::add(total, terms[k]);
    out.loss = nn::mul(total, float(1.0 / den));
  }
  out.value = out.loss.item();
  if (out.matches > 0) {
    out.infonce = infonce / double(out.matches);
    out.accuracy = correct / double(out.matches);
  }
  return out;
}

}  // namespace host3r::train
