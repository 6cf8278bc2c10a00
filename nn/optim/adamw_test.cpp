#include "nn/optim/adamw.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/util/rng.h"
#include "nn/autograd/ops.h"
#include "nn/autograd/threads.h"
#include "nn/optim/grad_norm.h"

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

// The global gradient norm equals the double sum over every element (parameters without a
// gradient skipped), bit-identical for one and two threads; scaling multiplies every element
// and leaves gradient-free parameters alone.
TEST(GradNorm, GlobalNormAndScaling) {
  core::Rng rng(3);
  std::vector<Tensor> params;
  for (int64_t n : {1, 7, 4096, 100003, 33}) params.push_back(Tensor::uniform({n}, rng, -1, 1).set_requires_grad());
  Tensor no_grad = Tensor::uniform({5}, rng, -1, 1).set_requires_grad();
  params.push_back(no_grad);
  // grad of sum(p * c) = c for a random c per parameter (all but the last).
  std::vector<Tensor> coef;
  Tensor loss;
  for (size_t i = 0; i + 1 < params.size(); ++i) {
    coef.push_back(Tensor::uniform(params[i].shape(), rng, -2, 2));
    const Tensor term = sum(mul(params[i], coef.back()));
    loss = loss.defined() ? add(loss, term) : term;
  }
  loss.backward();
  double ref = 0.0;
  for (const Tensor& c : coef)
    for (float v : c.to_vector()) ref += static_cast<double>(v) * v;
  const int saved = num_threads();
  set_num_threads(1);
  const double one = grad_norm(params);
  set_num_threads(2);
  const double two = grad_norm(params);
  set_num_threads(saved);
  EXPECT_EQ(one, two);
  EXPECT_NEAR(one, std::sqrt(ref), 1e-12 * std::sqrt(ref));
  EXPECT_EQ(grad_norm({no_grad}), 0.0);
  scale_grads(params, 0.5f);
  for (size_t i = 0; i < coef.size(); ++i) {
    const std::vector<float> g = params[i].grad().to_vector(), c = coef[i].to_vector();
    for (size_t k = 0; k < g.size(); ++k) ASSERT_EQ(g[k], 0.5f * c[k]);
  }
  EXPECT_FALSE(no_grad.grad().defined());
  EXPECT_NEAR(grad_norm(params), 0.5 * std::sqrt(ref), 1e-12 * std::sqrt(ref));
}

}  // namespace
}  // namespace host3r::nn
