#include "nn/optim/adamw.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "core/util/check.h"
#include "nn/autograd/kernels.h"

namespace host3r::nn {

AdamW::AdamW(std::vector<Tensor> params, AdamWOptions options) : params_(std::move(params)), options_(options) {
  for (size_t i = 0; i < params_.size(); ++i) {
    const Tensor& p = params_[i];
    if (!p.defined() || !p.requires_grad() || !p.is_leaf() || !p.is_contiguous())
      throw std::invalid_argument(fmt::format("AdamW: parameter {} ({}) must be a contiguous leaf requiring grad", i,
                                              shape_str(p)));
    m_.push_back(Tensor::zeros(p.shape()));
    v_.push_back(Tensor::zeros(p.shape()));
  }
}

void AdamW::set_steps(int64_t steps) {
  HOST3R_CHECK_MSG(steps >= 0, "AdamW step count must be >= 0");
  step_ = steps;
}

void AdamW::step() {
  ++step_;
  const AdamWOptions o = options_;
  const double t = static_cast<double>(step_);
  const float step_size = static_cast<float>(o.lr / (1.0 - std::pow(static_cast<double>(o.beta1), t)));
  const float inv_sqrt_bc2 = static_cast<float>(1.0 / std::sqrt(1.0 - std::pow(static_cast<double>(o.beta2), t)));
  const float decay = 1.0f - o.lr * o.weight_decay;
  for (size_t i = 0; i < params_.size(); ++i) {
    const Tensor g = params_[i].grad();
    if (!g.defined()) continue;
    const Tensor gc = g.is_contiguous() ? g : g.detach().contiguous();
    float* p = params_[i].data();
    float* m = m_[i].data();
    float* v = v_[i].data();
    const float* pg = gc.data();
    kernels::parallel_for(params_[i].numel(), 8, [&](int64_t begin, int64_t end) {
#pragma omp simd
      for (int64_t k = begin; k < end; ++k) {
        const float gk = pg[k];
        m[k] = o.beta1 * m[k] + (1.0f - o.beta1) * gk;
        v[k] = o.beta2 * v[k] + (1.0f - o.beta2) * gk * gk;
        const float denom = std::sqrt(v[k]) * inv_sqrt_bc2 + o.eps;
        p[k] = p[k] * decay - step_size * m[k] / denom;
      }
    });
  }
}

void AdamW::zero_grad() {
  for (Tensor& p : params_) p.zero_grad();
}

}  // namespace host3r::nn
