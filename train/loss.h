#pragma once
// The training loss of the method (DUSt3R's confidence-weighted regression restricted to
// hand-object pixels; shared/spec/pointmap-network.md "Loss used to train DUSt3R"):
//   valid pixels V_v of view v: mask (hand-object label and valid depth);
//   per sample b: z_b = sum_{V_1 u V_2} |x| / (n_1 + n_2), separately for prediction and GT;
//   l_i = | x_hat_i / z_hat_b - x_i / z_b |  (Euclidean);
//   term_v = sum_{b, i in V_v} (C_i l_i - alpha log C_i) / sum_b |V_v|,  C = 1 + exp(raw);
//   loss = term_1 + w term_2  (w: cross_view_weight, 1 = DUSt3R's loss).
// Masked-out pixels never enter the graph (their predictions are replaced by constants with
// `where`), so they get exactly zero gradient even when their values are inf or NaN.
#include <cstdint>

#include "nn/autograd/ops.h"
#include "nn/model/pointmap_net.h"

namespace host3r::train {

struct LossOutput {
  nn::Tensor loss;              // scalar, differentiable
  double value = 0;             // loss.item()
  double term1 = 0, term2 = 0;  // the two views' terms
  double regression1 = 0, regression2 = 0;  // mean l over valid pixels (no confidence), per view
  int64_t valid1 = 0, valid2 = 0;           // valid pixels in the batch
};

// pts [B, H, W, 3] (view 1: own frame; view 2: view 1's frame), conf [B, H, W] (>= 1),
// gt [B, H, W, 3] in view 1's frame, mask [B, H, W] with 1 = valid, 0 = ignored.
// denominators: the valid-pixel counts that divide each view's sum (default: this batch's,
// i.e. sum_b |V_v|). Data-parallel training passes the counts of the whole global batch, so
// that the ranks' losses add up to the loss of the global batch and summed gradients are
// exactly its gradient.
struct LossDenominators {
  double view1 = 0, view2 = 0;
};
LossOutput confidence_regression_loss(const nn::Tensor& pts1, const nn::Tensor& conf1, const nn::Tensor& pts2,
                                      const nn::Tensor& conf2, const nn::Tensor& gt1, const nn::Tensor& gt2,
                                      const nn::Tensor& mask1, const nn::Tensor& mask2, float alpha,
                                      const LossDenominators* denominators = nullptr, float cross_view_weight = 1.0f);

inline LossOutput confidence_regression_loss(const nn::PairOutput& out, const nn::Tensor& gt1, const nn::Tensor& gt2,
                                             const nn::Tensor& mask1, const nn::Tensor& mask2, float alpha,
                                             const LossDenominators* denominators = nullptr,
                                             float cross_view_weight = 1.0f) {
  return confidence_regression_loss(out.view1.pts3d, out.view1.conf, out.view2.pts3d, out.view2.conf, gt1, gt2, mask1,
                                    mask2, alpha, denominators, cross_view_weight);
}

// The relative-rotation term (optim.pose_weight), against the shrinkage of the rotations that
// infer reads from a pair. Per batch item b: R_b is the rotation that best aligns view 2's GT
// points (in view 1's frame) with its predicted ones, over view 2's valid pixels (Kabsch:
// both sets centred, unweighted; scale-free, so the two sets' normalisations do not matter);
// term_b = ||R_b - I||_F^2 = 4 (1 - cos theta_b), theta_b the angle of R_b. When view 2's own-frame
// geometry is right, theta_b is the error of the relative rotation that the 3-D alignment route
// (infer --relative-pose procrustes) takes from the pair. loss = sum_b term_b / denominator
// (default: the batch size; data-parallel training passes the global batch size, so that the
// ranks' losses add up). Items with fewer than kMinPosePixels valid pixels of view 2 contribute 0.
inline constexpr int64_t kMinPosePixels = 16;
struct PoseLossOutput {
  nn::Tensor loss;            // scalar, differentiable
  double value = 0;           // loss.item()
  double mean_angle_deg = 0;  // mean theta_b over the items that count
  int64_t items = 0;          // items with >= kMinPosePixels valid pixels
};
// pts2 [B, H, W, 3] (view 2, predicted in view 1's frame), gt2 the same in GT, mask2 [B, H, W].
PoseLossOutput relative_rotation_loss(const nn::Tensor& pts2, const nn::Tensor& gt2, const nn::Tensor& mask2,
                                      double denominator = 0);

}  // namespace host3r::train
