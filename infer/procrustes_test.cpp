#include "infer/procrustes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/geometry/so3.h"

namespace host3r::infer {
namespace {

// View b's own pointmap (a bumpy surface in front of camera b) and its points in camera a:
// x_a = s R x_b + t.
struct Pair {
  core::Pointmap own_b{32, 24}, b_in_a{32, 24};
  std::vector<float> conf = std::vector<float>(32 * 24, 3.0f);
  Eigen::Matrix3d r;
  Eigen::Vector3d t;
  double s = 0.0;
};

Pair make_pair(double s) {
  Pair p;
  p.r = core::so3::exp(Eigen::Vector3d(0.2, -0.5, 0.3));
  p.t = Eigen::Vector3d(0.1, -0.05, 0.02);
  p.s = s;
  for (int v = 0; v < 24; ++v)
    for (int u = 0; u < 32; ++u) {
      const double x = (u - 16) / 40.0, y = (v - 12) / 40.0;
      const Eigen::Vector3d xb(x, y, 0.5 + 0.05 * std::sin(7 * x) * std::cos(5 * y) + 0.1 * x * x);
      p.own_b.at(u, v) = xb.cast<float>();
      p.b_in_a.at(u, v) = (s * p.r * xb + p.t).cast<float>();
    }
  return p;
}

TEST(Procrustes, RecoversPoseAndScale) {
  const Pair p = make_pair(1.7);
  const ProcrustesPose r = relative_pose_by_alignment(p.own_b, p.b_in_a, p.conf, {});
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LT((r.cam_a_from_cam_b.rotation - p.r).norm(), 1e-5);
  EXPECT_LT((r.cam_a_from_cam_b.translation - p.t).norm(), 1e-5);
  EXPECT_NEAR(r.scale, 1.7, 1e-5);
  EXPECT_EQ(r.num_points, 32 * 24);
  EXPECT_LT(r.rms, 1e-5);
}

TEST(Procrustes, MaskConfidenceAndNonFinitePixelsAreLeftOut) {
  Pair p = make_pair(0.8);
  std::vector<uint8_t> mask(32 * 24, 1);
  // Garbage where the mask is off, where the confidence is at its floor of 1, and NaNs.
  for (size_t k = 0; k < mask.size(); k += 3) {
    mask[k] = 0;
    p.b_in_a.xyz[3 * k] = 5.0f;
  }
  for (size_t k = 1; k < mask.size(); k += 7) {
    p.conf[k] = 1.0f;
    p.b_in_a.xyz[3 * k + 1] = -3.0f;
  }
  p.own_b.xyz[3 * 5 + 2] = std::numeric_limits<float>::quiet_NaN();
  const ProcrustesPose r = relative_pose_by_alignment(p.own_b, p.b_in_a, p.conf, mask);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LT((r.cam_a_from_cam_b.rotation - p.r).norm(), 1e-5);
  EXPECT_NEAR(r.scale, 0.8, 1e-5);
  EXPECT_LT(r.num_points, 32 * 24 * 2 / 3);
  // The same garbage counted (no mask) moves the estimate.
  const ProcrustesPose bad = relative_pose_by_alignment(p.own_b, p.b_in_a, std::vector<float>(32 * 24, 3.0f), {});
  EXPECT_FALSE(bad.ok && (bad.cam_a_from_cam_b.rotation - p.r).norm() < 1e-3);
}

TEST(Procrustes, TooFewConfidentPixelsFail) {
  Pair p = make_pair(1.0);
  std::fill(p.conf.begin(), p.conf.end(), 1.0f);
  for (int k = 0; k < 5; ++k) p.conf[size_t(k * 50)] = 2.0f;
  const ProcrustesPose r = relative_pose_by_alignment(p.own_b, p.b_in_a, p.conf, {});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("5 pixels with positive weight (need 12)"), std::string::npos) << r.failure;
}

}  // namespace
}  // namespace host3r::infer
