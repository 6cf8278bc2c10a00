#include "infer/focal.h"

#include "core/util/rng.h"
#include "infer/testing/synthetic_scene.h"

#include <gtest/gtest.h>

namespace host3r::infer {
namespace {

// The reference convention: principal point at (W/2, H/2).
core::PinholeCamera reference_camera(double f) { return {64, 48, f, f, 32.0, 24.0}; }

core::Pointmap test_pointmap(double f) {
  // A sphere filling most of the view, seen from 0.35 m.
  const core::Rigid3d cam_from_world(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01, -0.02, 0.35));
  return sphere_pointmap(reference_camera(f), cam_from_world, Eigen::Vector3d::Zero(), 0.2);
}

TEST(FocalWeiszfeld, WithoutNoise) {
  for (double f : {40.0, 57.3, 120.0}) {
    const core::Pointmap pm = test_pointmap(f);
    const FocalEstimate est = estimate_focal_weiszfeld(pm);
    ASSERT_TRUE(est.ok());
    EXPECT_NEAR(est.focal, f, 1e-4 * f);
    EXPECT_NEAR(est.initial, f, 1e-4 * f);
    EXPECT_EQ(est.pixels_used, 64 * 48);
    EXPECT_EQ(est.principal_point, Eigen::Vector2d(32, 24));
  }
}

TEST(FocalWeiszfeld, WithNoiseAndOutliers) {
  // 0.5% relative noise on every point and 15% of the valid pixels replaced by points on
  // random rays: the L1 (Weiszfeld) focal stays within 1% where the least-squares start is
  // pulled away by more.
  const double f = 60.0;
  core::Pointmap pm = test_pointmap(f);
  core::Rng rng(5);
  for (int i = 0; i < 64 * 48; ++i) {
    float* p = pm.xyz.data() + 3 * i;
    if (p[2] == 0.0f) continue;
    if (rng.bernoulli(0.15)) {  // a point on a random ray of the field of view
      p[0] = static_cast<float>(p[2] * rng.uniform(-0.5, 0.5));
      p[1] = static_cast<float>(p[2] * rng.uniform(-0.4, 0.4));
      continue;
    }
    for (int c = 0; c < 3; ++c) p[c] *= static_cast<float>(1.0 + 0.005 * rng.normal());
  }
  const FocalEstimate est = estimate_focal_weiszfeld(pm);
  EXPECT_NEAR(est.focal, f, 0.01 * f) << "least squares: " << est.initial;
  EXPECT_GT(std::abs(est.initial - f), std::abs(est.focal - f));
  // Restricting to a mask changes the pixel count.
  std::vector<uint8_t> mask(64 * 48, 0);
  for (int i = 0; i < 100; ++i) mask[1000 + i] = 1;
  EXPECT_EQ(estimate_focal_weiszfeld(pm, mask).pixels_used, 100);
}

TEST(FocalWeiszfeld, DeterministicSeed) {
  const core::Pointmap pm = test_pointmap(75.0);
  const double a = estimate_focal_weiszfeld(pm).focal, b = estimate_focal_weiszfeld(pm).focal;
  EXPECT_EQ(a, b);
}

TEST(FocalWeiszfeld, EmptyInputIsNotOk) {
  const core::Pointmap pm(8, 6);  // all invalid
  EXPECT_FALSE(estimate_focal_weiszfeld(pm).ok());
}

}  // namespace
}  // namespace host3r::infer
