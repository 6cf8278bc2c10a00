#pragma once
// The matching head's loss (MASt3R, shared/spec/matching-head.md "Training loss"): InfoNCE
// "proper" over each pair's sampled ground-truth correspondences (train/correspondences.h),
// negatives from the same pair, with the descriptor confidence of the matched pixels:
//   s_kl = d1_k . d2_l / temperature over the pair's matches k, l;
//   loss_i = -log(exp(s_ii) / sum_k exp(s_ki)) - log(exp(s_ii) / sum_l exp(s_il));
//   conf_i = (c1 at pixel1_i + c2 at pixel2_i) / 2 (c = exp(raw) > 0);
//   loss = sum_i (conf_i loss_i - alpha log conf_i) / denominator  (no confidence: sum_i loss_i / denominator)
// over every match of the batch; denominator = the batch's match count (data-parallel
// training passes the global batch's, as for the regression loss).
#include <cstdint>
#include <vector>

#include "nn/autograd/ops.h"
#include "train/correspondences.h"

namespace host3r::train {

struct MatchingLossOptions {
  float temperature = 0.05f;
  float alpha = 10.0f;
};

struct MatchingLossOutput {
  nn::Tensor loss;           // scalar, differentiable (zero and constant when there is no match)
  double value = 0;
  double infonce = 0;        // mean loss_i, without confidence
  double accuracy = 0;       // share of matches whose row and column argmax are both the match
  int64_t matches = 0;
};

// desc1, desc2 [B, H, W, d]; conf1, conf2 [B, H, W] or undefined (no descriptor confidence);
// matches[b]: pair b's correspondences (pixels v * W + u of its H x W grid).
MatchingLossOutput matching_loss(const nn::Tensor& desc1, const nn::Tensor& conf1, const nn::Tensor& desc2,
                                 const nn::Tensor& conf2, const std::vector<std::vector<Correspondence>>& matches,
                                 const MatchingLossOptions& options, double denominator = 0);

}  // namespace host3r::train
