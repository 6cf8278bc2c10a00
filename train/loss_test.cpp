#include "train/loss.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/util/rng.h"

namespace host3r::train {
namespace {

using nn::Tensor;

// One sample, 1 x 2 pixels per view. Worked by hand:
//   valid: view 1 pixel 0, view 2 pixel 0 (view 1 pixel 1 and view 2 pixel 1 masked out).
//   prediction: |(2,0,0)| + |(0,2,0)| = 4 over 2 pixels -> z_hat = 2 -> (1,0,0), (0,1,0)
//   GT:         |(1,0,0)| + |(0,0,3)| = 4 over 2 pixels -> z = 2     -> (0.5,0,0), (0,0,1.5)
//   l1 = 0.5, l2 = sqrt(1 + 2.25) = 1.8027756377319946; C = 2 on both
//   term1 = 2 * 0.5 - 0.2 ln 2 = 0.8613705638880109
//   term2 = 2 * 1.8027756377319946 - 0.2 ln 2 = 3.4669218393759783
//   loss = 4.328292403263989
TEST(ConfidenceRegressionLoss, HandComputedExample) {
  const float inf = std::numeric_limits<float>::infinity();
  const Tensor p1 = Tensor::from_vector({1, 1, 2, 3}, {2, 0, 0, 7, -3, 9});
  const Tensor p2 = Tensor::from_vector({1, 1, 2, 3}, {0, 2, 0, inf, 0, 1});
  const Tensor c1 = Tensor::from_vector({1, 1, 2}, {2, 5});
  const Tensor c2 = Tensor::from_vector({1, 1, 2}, {2, 100});
  const Tensor g1 = Tensor::from_vector({1, 1, 2, 3}, {1, 0, 0, 4, 4, 4});
  const Tensor g2 = Tensor::from_vector({1, 1, 2, 3}, {0, 0, 3, 1, 1, 1});
  const Tensor m1 = Tensor::from_vector({1, 1, 2}, {1, 0});
  const Tensor m2 = Tensor::from_vector({1, 1, 2}, {1, 0});
  const LossOutput out = confidence_regression_loss(p1, c1, p2, c2, g1, g2, m1, m2, 0.2f);
  EXPECT_NEAR(out.term1, 0.8613705638880109, 1e-6);
  EXPECT_NEAR(out.term2, 3.4669218393759783, 1e-6);
  EXPECT_NEAR(out.value, 4.328292403263989, 1e-6);
  EXPECT_NEAR(out.regression2, 1.8027756377319946, 1e-6);
  EXPECT_EQ(out.valid1, 1);
  EXPECT_EQ(out.valid2, 1);
}

// optim.cross_view_weight: loss = term1 + w term2 on the same example; view 2's confidence enters
// term2 only, so its gradient scales by w exactly, and view 1's confidence gradient is unchanged.
TEST(ConfidenceRegressionLoss, CrossViewWeightScalesTheSecondTerm) {
  const Tensor p1 = Tensor::from_vector({1, 1, 2, 3}, {2, 0, 0, 7, -3, 9});
  const Tensor p2 = Tensor::from_vector({1, 1, 2, 3}, {0, 2, 0, 1, 0, 1});
  Tensor c1 = Tensor::from_vector({1, 1, 2}, {2, 5}), c2 = Tensor::from_vector({1, 1, 2}, {2, 100});
  const Tensor g1 = Tensor::from_vector({1, 1, 2, 3}, {1, 0, 0, 4, 4, 4});
  const Tensor g2 = Tensor::from_vector({1, 1, 2, 3}, {0, 0, 3, 1, 1, 1});
  const Tensor m1 = Tensor::from_vector({1, 1, 2}, {1, 0}), m2 = Tensor::from_vector({1, 1, 2}, {1, 0});
  std::vector<float> gc1[2], gc2[2];
  for (const float w : {1.0f, 2.5f}) {
    c1.set_requires_grad();
    c2.set_requires_grad();
    const LossOutput out = confidence_regression_loss(p1, c1, p2, c2, g1, g2, m1, m2, 0.2f, nullptr, w);
    EXPECT_NEAR(out.term1, 0.8613705638880109, 1e-6);
    EXPECT_NEAR(out.term2, 3.4669218393759783, 1e-6);  // the terms are reported unweighted
    EXPECT_NEAR(out.value, 0.8613705638880109 + w * 3.4669218393759783, 1e-5);
    out.loss.backward();
    gc1[w != 1.0f] = c1.grad().to_vector();
    gc2[w != 1.0f] = c2.grad().to_vector();
    c1 = Tensor::from_vector({1, 1, 2}, {2, 5});
    c2 = Tensor::from_vector({1, 1, 2}, {2, 100});
  }
  // d term2 / d C (pixel 0) = l2 - alpha / C = 1.8027756 - 0.1.
  EXPECT_NEAR(gc2[0][0], 1.7027756377319946, 1e-6);
  EXPECT_NEAR(gc2[1][0], 2.5 * 1.7027756377319946, 1e-5);
  EXPECT_FLOAT_EQ(gc1[1][0], gc1[0][0]);
}

TEST(ConfidenceRegressionLoss, MaskedPixelsGetExactlyZeroGradient) {
  core::Rng rng(3);
  const int64_t b = 2, h = 3, w = 4;
  Tensor p1 = Tensor::randn({b, h, w, 3}, rng), p2 = Tensor::randn({b, h, w, 3}, rng);
  Tensor c1 = Tensor::uniform({b, h, w}, rng, 1.0f, 3.0f), c2 = Tensor::uniform({b, h, w}, rng, 1.0f, 3.0f);
  const Tensor g1 = Tensor::randn({b, h, w, 3}, rng), g2 = Tensor::randn({b, h, w, 3}, rng);
  Tensor m1 = Tensor::zeros({b, h, w}), m2 = Tensor::zeros({b, h, w});
  for (int64_t i = 0; i < b * h * w; ++i) {
    m1.data()[i] = i % 3 != 0;
    m2.data()[i] = i % 4 != 1;
    // Masked-out predictions are garbage: they must not leak into the loss or the gradients.
    if (i % 3 == 0) {
      p1.data()[3 * i] = std::numeric_limits<float>::quiet_NaN();
      c1.data()[i] = std::numeric_limits<float>::infinity();
    }
    if (i % 4 == 1) p2.data()[3 * i + 2] = std::numeric_limits<float>::infinity();
  }
  for (Tensor* t : {&p1, &p2, &c1, &c2}) t->set_requires_grad();
  const LossOutput out = confidence_regression_loss(p1, c1, p2, c2, g1, g2, m1, m2, 0.2f);
  ASSERT_TRUE(std::isfinite(out.value));
  out.loss.backward();
  const auto gp1 = p1.grad().to_vector(), gp2 = p2.grad().to_vector();
  const auto gc1 = c1.grad().to_vector(), gc2 = c2.grad().to_vector();
  int nonzero = 0;
  for (int64_t i = 0; i < b * h * w; ++i) {
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(std::isfinite(gp1[size_t(3 * i + c)]) && std::isfinite(gp2[size_t(3 * i + c)]));
      if (!m1.data()[i]) {
        EXPECT_EQ(gp1[size_t(3 * i + c)], 0.0f) << "pixel " << i;
      }
      if (!m2.data()[i]) {
        EXPECT_EQ(gp2[size_t(3 * i + c)], 0.0f) << "pixel " << i;
      }
      nonzero += gp1[size_t(3 * i + c)] != 0.0f;
    }
    if (!m1.data()[i]) {
      EXPECT_EQ(gc1[size_t(i)], 0.0f);
    }
    if (!m2.data()[i]) {
      EXPECT_EQ(gc2[size_t(i)], 0.0f);
    }
  }
  EXPECT_GT(nonzero, 20);  // valid pixels do get gradients
}

}  // namespace
}  // namespace host3r::train
