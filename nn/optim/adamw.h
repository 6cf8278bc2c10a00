#pragma once
// AdamW (Loshchilov & Hutter, "Decoupled Weight Decay Regularization", ICLR 2019), with the
// exact update order of torch.optim.AdamW (amsgrad off):
//   p *= 1 - lr * wd;  m = b1 m + (1 - b1) g;  v = b2 v + (1 - b2) g^2;
//   p -= lr / (1 - b1^t) * m / (sqrt(v) / sqrt(1 - b2^t) + eps).
// One fused pass per parameter, parallel over elements. Parameters without a gradient are
// skipped (their step count still advances with the optimiser's).
#include <cstdint>
#include <vector>

#include "nn/autograd/tensor.h"

namespace host3r::nn {

struct AdamWOptions {
  float lr = 1e-3f;
  float beta1 = 0.9f;
  float beta2 = 0.999f;
  float eps = 1e-8f;
  float weight_decay = 1e-2f;
};

class AdamW {
 public:
  // Parameters must be contiguous leaves that require grad.
  AdamW(std::vector<Tensor> params, AdamWOptions options);

  void step();
  void zero_grad();
  void set_lr(float lr) { options_.lr = lr; }
  const AdamWOptions& options() const { return options_; }
  int64_t steps() const { return step_; }
  // Restores the step count of a checkpoint (the bias corrections depend on it alone).
  void set_steps(int64_t steps);
  // Moment buffers of parameter i (for checkpoints and tests).
  const Tensor& exp_avg(size_t i) const { return m_[i]; }
  const Tensor& exp_avg_sq(size_t i) const { return v_[i]; }

 private:
  std::vector<Tensor> params_;
  std::vector<Tensor> m_, v_;
  AdamWOptions options_;
  int64_t step_ = 0;
};

}  // namespace host3r::nn
