#include "nn/optim/adamw.h"

#include <gtest/gtest.h>

#include <cmath>

#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

TEST(AdamW, MatchesTheClosedFormUpdate) {
  Tensor p = Tensor::from_vector({2}, {1.0f, -2.0f}).set_requires_grad();
  AdamWOptions o;
  o.lr = 0.1f;
  o.beta1 = 0.9f;
  o.beta2 = 0.95f;
  o.eps = 1e-8f;
  o.weight_decay = 0.05f;
  AdamW opt({p}, o);
  double ref[2] = {1.0, -2.0}, m[2] = {0, 0}, v[2] = {0, 0};
  for (int t = 1; t <= 3; ++t) {
    opt.zero_grad();
    sum(mul(mul(p, p), 0.5f)).backward();  // grad = p
    double g[2] = {ref[0], ref[1]};
    for (int i = 0; i < 2; ++i) {
      ref[i] *= 1.0 - 0.1 * 0.05;
      m[i] = 0.9 * m[i] + 0.1 * g[i];
      v[i] = 0.95 * v[i] + 0.05 * g[i] * g[i];
      const double denom = std::sqrt(v[i]) / std::sqrt(1.0 - std::pow(0.95, t)) + 1e-8;
      ref[i] -= 0.1 / (1.0 - std::pow(0.9, t)) * m[i] / denom;
    }
    opt.step();
    EXPECT_NEAR(p.at({0}), ref[0], 1e-5);
    EXPECT_NEAR(p.at({1}), ref[1], 1e-5);
  }
  EXPECT_EQ(opt.steps(), 3);
}

TEST(AdamW, RejectsNonParameters) {
  EXPECT_THROW(AdamW({Tensor::zeros({2})}, AdamWOptions{}), std::invalid_argument);
}

}  // namespace
}  // namespace host3r::nn
