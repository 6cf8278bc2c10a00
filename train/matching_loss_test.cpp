#include "train/matching_loss.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/util/rng.h"
#include "nn/autograd/gradcheck.h"

namespace host3r::train {
namespace {

using nn::Tensor;

// One pair of 1 x 3 pixels, d = 2, temperature 0.5; matches (0 -> 1), (1 -> 0), (2 -> 2):
//   matched descriptors d1 = (1,0), (0,1), (0.6,0.8); d2 = (1,0), (0,1), (0.8,0.6)
//   s = 2 [[1, 0, 0.8], [0, 1, 0.6], [0.6, 0.8, 0.96]]
//   loss_i = lse(row i) + lse(column i) - 2 s_ii = 1.0512961427693543, 1.0512961427693543,
//            1.5886089136717354; mean 1.2304003997368147
//   with confidences c1 = (2, 1, 4), c2 = (1, 3, 0.5): conf_i = (2.5, 1, 2.25), alpha 0.5:
//   sum_i (conf_i loss_i - 0.5 ln conf_i) / 3 = 2.1300986938029673
TEST(MatchingLoss, HandComputedExample) {
  const Tensor desc1 = Tensor::from_vector({1, 1, 3, 2}, {1, 0, 0, 1, 0.6f, 0.8f});
  const Tensor desc2 = Tensor::from_vector({1, 1, 3, 2}, {0, 1, 1, 0, 0.8f, 0.6f});
  const Tensor conf1 = Tensor::from_vector({1, 1, 3}, {2, 1, 4});
  const Tensor conf2 = Tensor::from_vector({1, 1, 3}, {1, 3, 0.5f});
  const std::vector<std::vector<Correspondence>> matches = {{{0, 1}, {1, 0}, {2, 2}}};
  const MatchingLossOptions o{0.5f, 0.5f};
  const MatchingLossOutput plain = matching_loss(desc1, Tensor(), desc2, Tensor(), matches, o);
  EXPECT_NEAR(plain.value, 1.2304003997368147, 1e-6);
  EXPECT_NEAR(plain.infonce, 1.2304003997368147, 1e-6);
  EXPECT_EQ(plain.matches, 3);
  EXPECT_DOUBLE_EQ(plain.accuracy, 1.0);
  const MatchingLossOutput weighted = matching_loss(desc1, conf1, desc2, conf2, matches, o);
  EXPECT_NEAR(weighted.value, 2.1300986938029673, 1e-6);
  EXPECT_NEAR(weighted.infonce, 1.2304003997368147, 1e-6);
  // A given denominator replaces the match count.
  EXPECT_NEAR(matching_loss(desc1, conf1, desc2, conf2, matches, o, 6.0).value, 2.1300986938029673 / 2, 1e-6);
}

TEST(MatchingLoss, WrongNearestNeighbourLowersAccuracy) {
  // Pixel 0 of view 1 is nearer to view 2's pixel 1 than to its own match (pixel 0).
  const Tensor desc1 = Tensor::from_vector({1, 1, 2, 2}, {1, 0, 0, 1});
  const Tensor desc2 = Tensor::from_vector({1, 1, 2, 2}, {0.6f, 0.8f, 1, 0});
  const MatchingLossOutput out =
      matching_loss(desc1, Tensor(), desc2, Tensor(), {{{0, 0}, {1, 1}}}, MatchingLossOptions{});
  EXPECT_DOUBLE_EQ(out.accuracy, 0.0);
  EXPECT_GT(out.infonce, 1.0);
}

TEST(MatchingLoss, NoMatchesGivesZeroWithAGraph) {
  core::Rng rng(3);
  Tensor desc1 = Tensor::randn({2, 2, 3, 4}, rng);
  desc1.set_requires_grad();
  const MatchingLossOutput out = matching_loss(desc1, Tensor(), desc1, Tensor(), {{}, {}}, MatchingLossOptions{});
  EXPECT_EQ(out.value, 0.0);
  EXPECT_EQ(out.matches, 0);
  out.loss.backward();
  for (float g : desc1.grad().to_vector()) EXPECT_EQ(g, 0.0f);
}

TEST(MatchingLoss, GradientsMatchFiniteDifferences) {
  core::Rng rng(7);
  const int64_t b = 2, h = 3, w = 4, d = 5;
  // Descriptors need not be unit length for the loss itself; confidences positive.
  const Tensor desc1 = Tensor::randn({b, h, w, d}, rng, 0.5f), desc2 = Tensor::randn({b, h, w, d}, rng, 0.5f);
  const Tensor conf1 = Tensor::uniform({b, h, w}, rng, 0.5f, 2.0f), conf2 = Tensor::uniform({b, h, w}, rng, 0.5f, 2.0f);
  const std::vector<std::vector<Correspondence>> matches = {{{0, 5}, {3, 2}, {7, 11}, {10, 0}}, {{1, 1}, {6, 9}}};
  const MatchingLossOptions o{0.3f, 0.7f};
  const nn::GradcheckResult r = nn::gradcheck(
      [&](const std::vector<Tensor>& x) { return matching_loss(x[0], x[1], x[2], x[3], matches, o).loss; },
      {desc1, conf1, desc2, conf2}, 1e-3f, 2e-3f);
  EXPECT_TRUE(r.ok) << r.message;
  const nn::GradcheckResult plain = nn::gradcheck(
      [&](const std::vector<Tensor>& x) { return matching_loss(x[0], Tensor(), x[1], Tensor(), matches, o).loss; },
      {desc1, desc2}, 1e-3f, 2e-3f);
  EXPECT_TRUE(plain.ok) << plain.message;
}

}  // namespace
}  // namespace host3r::train
