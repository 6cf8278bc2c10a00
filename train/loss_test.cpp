#include "train/loss.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include <Eigen/Geometry>

#include "core/util/rng.h"
#include "nn/autograd/gradcheck.h"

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


// ---- relative_rotation_loss (optim.pose_weight) ----

// View 2 of two items: GT points on a non-planar set; the prediction is the GT turned by a known
// rotation (item 0: 30 deg about z; item 1: 90 deg about an oblique axis), then scaled and moved,
// which the alignment ignores. Masked pixels hold inf / NaN predictions and arbitrary GT.
// By hand: term_b = ||R_b - I||^2 = 4 (1 - cos theta_b) = 4 (1 - cos 30) = 0.5358983848622454 and
// 4 (1 - cos 90) = 4; loss = (0.5358983848622454 + 4) / 2 = 2.267949192431123.
TEST(RelativeRotationLoss, HandComputedRotations) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const int64_t h = 4, w = 6, n = h * w;
  const Eigen::Matrix3d rot[2] = {
      Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
      Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix()};
  const double scale[2] = {0.4, 3.0};
  const Eigen::Vector3d shift[2] = {{0.1, -0.2, 2.0}, {-1.0, 0.5, 0.3}};
  std::vector<float> pred(2 * n * 3), gt(2 * n * 3), mask(2 * n);
  core::Rng rng(11);
  for (int b = 0; b < 2; ++b)
    for (int64_t i = 0; i < n; ++i) {
      const Eigen::Vector3d g(rng.uniform(-1, 1), rng.uniform(-1, 1), 1.0 + rng.uniform(0, 1));
      const Eigen::Vector3d p = scale[b] * (rot[b] * g) + shift[b];
      const bool valid = i % 4 != 1;
      mask[size_t(b * n + i)] = valid ? 1.0f : 0.0f;
      for (int k = 0; k < 3; ++k) {
        gt[size_t((b * n + i) * 3 + k)] = valid ? float(g(k)) : 50.0f;
        pred[size_t((b * n + i) * 3 + k)] = valid ? float(p(k)) : (k == 0 ? inf : nan);
      }
    }
  Tensor p2 = Tensor::from_vector({2, h, w, 3}, pred);
  p2.set_requires_grad();
  const PoseLossOutput out = relative_rotation_loss(p2, Tensor::from_vector({2, h, w, 3}, gt),
                                                    Tensor::from_vector({2, h, w}, mask));
  EXPECT_NEAR(out.value, 2.267949192431123, 2e-5);
  EXPECT_NEAR(out.mean_angle_deg, 60.0, 1e-2);
  EXPECT_EQ(out.items, 2);
  out.loss.backward();
  const std::vector<float> g = p2.grad().to_vector();
  for (int64_t i = 0; i < 2 * n; ++i)
    for (int k = 0; k < 3; ++k) {
      const float gi = g[size_t(i * 3 + k)];
      if (mask[size_t(i)] == 0.0f)
        EXPECT_EQ(gi, 0.0f) << "masked pixel " << i;
      else
        EXPECT_TRUE(std::isfinite(gi)) << "pixel " << i;
    }
  // A prediction equal to the GT up to scale and shift: zero loss.
  std::vector<float> same(gt.size());
  for (size_t i = 0; i < gt.size(); ++i) same[i] = 2.0f * gt[i] + 0.5f;
  EXPECT_NEAR(relative_rotation_loss(Tensor::from_vector({2, h, w, 3}, same), Tensor::from_vector({2, h, w, 3}, gt),
                                     Tensor::from_vector({2, h, w}, mask))
                  .value,
              0.0, 1e-6);
}

// Items with fewer than kMinPosePixels valid pixels contribute nothing and are not counted; an
// explicit denominator (the global batch of data-parallel training) divides the sum.
TEST(RelativeRotationLoss, SparseItemsAreLeftOutAndTheDenominatorDivides) {
  core::Rng rng(5);
  const int64_t h = 4, w = 6;
  const Tensor p2 = Tensor::randn({2, h, w, 3}, rng), g2 = Tensor::randn({2, h, w, 3}, rng);
  Tensor mask = Tensor::ones({2, h, w});
  for (int64_t i = kMinPosePixels - 1; i < h * w; ++i) mask.data()[h * w + i] = 0.0f;  // item 1: 15 pixels
  const PoseLossOutput both = relative_rotation_loss(p2, g2, mask, 4.0);
  EXPECT_EQ(both.items, 1);
  const PoseLossOutput first =
      relative_rotation_loss(nn::slice(p2, 0, 0, 1), nn::slice(g2, 0, 0, 1), nn::slice(mask, 0, 0, 1));
  EXPECT_NEAR(both.value, first.value / 4.0, 1e-6);
  EXPECT_GT(first.value, 0.0);
  EXPECT_NEAR(both.mean_angle_deg, first.mean_angle_deg, 1e-6);
}

TEST(RelativeRotationLoss, GradientsMatchFiniteDifferences) {
  core::Rng rng(9);
  const int64_t b = 2, h = 4, w = 5;
  // GT on a spread set; prediction = GT turned by ~40 deg plus noise (a well-conditioned alignment).
  const Tensor g2 = Tensor::randn({b, h, w, 3}, rng);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -1, 0.5).normalized()).toRotationMatrix();
  std::vector<float> p(size_t(g2.numel()));
  const float* pg = g2.data();
  for (int64_t i = 0; i < b * h * w; ++i) {
    const Eigen::Vector3d x = r * Eigen::Vector3d(pg[3 * i], pg[3 * i + 1], pg[3 * i + 2]);
    for (int k = 0; k < 3; ++k) p[size_t(3 * i + k)] = float(x(k) + 0.2 * rng.normal());
  }
  Tensor mask = Tensor::ones({b, h, w});
  mask.data()[3] = 0.0f;
  const Tensor p2 = Tensor::from_vector({b, h, w, 3}, p);
  const nn::GradcheckResult res = nn::gradcheck(
      [&](const std::vector<Tensor>& x) { return relative_rotation_loss(x[0], g2, mask).loss; }, {p2}, 1e-3f, 2e-3f);
  EXPECT_TRUE(res.ok) << res.message;
}

}  // namespace
}  // namespace host3r::train
