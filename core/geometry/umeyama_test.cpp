#include "core/geometry/umeyama.h"

#include "core/geometry/so3.h"
#include "core/util/rng.h"

#include <gtest/gtest.h>

#include <cstring>

namespace host3r::core {
namespace {

Eigen::Matrix3Xd random_points(Rng& rng, int n) {
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
  return p;
}

Sim3d random_similarity(Rng& rng) {
  return {std::exp(rng.uniform(-2.0, 2.0)), so3::random_rotation(rng),
          Eigen::Vector3d(rng.normal(0, 5), rng.normal(0, 5), rng.normal(0, 5))};
}

TEST(Umeyama, WithoutNoise) {
  Rng rng(21);
  for (int trial = 0; trial < 20; ++trial) {
    const Sim3d gt = random_similarity(rng);
    const Eigen::Matrix3Xd src = random_points(rng, 3 + trial * 5);
    const Eigen::Matrix3Xd dst = gt * src;
    const AlignmentResult r = umeyama(src, dst);
    ASSERT_TRUE(r.ok()) << r.message;
    EXPECT_NEAR(r.dst_from_src.scale, gt.scale, 1e-9 * gt.scale);
    EXPECT_LT((r.dst_from_src.rotation - gt.rotation).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((r.dst_from_src.translation - gt.translation).norm(), 1e-9);
    EXPECT_LT(r.rms_error, 1e-9);
    EXPECT_FALSE(r.reflection_fixed);

    // Rigid variant on a rigid motion.
    const Rigid3d rigid(gt.rotation, gt.translation);
    const AlignmentResult rr = umeyama(src, rigid * src, {.with_scale = false});
    ASSERT_TRUE(rr.ok());
    EXPECT_EQ(rr.dst_from_src.scale, 1.0);
    EXPECT_LT((rr.dst_from_src.rotation - gt.rotation).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((rr.dst_from_src.translation - gt.translation).norm(), 1e-9);
  }
}

TEST(Umeyama, WithNoiseAndOutliers) {
  // 200 points, noise sigma 0.01, 10% outliers given weight 0: the weighted fit ignores the
  // outliers exactly, and the error is at the noise level (stated tolerance: 2e-3 rad, 1%).
  Rng rng(22);
  const Sim3d gt = random_similarity(rng);
  const int n = 200;
  const Eigen::Matrix3Xd src = random_points(rng, n);
  Eigen::Matrix3Xd dst = gt * src;
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  for (int i = 0; i < n; ++i) {
    dst.col(i) += gt.scale * 0.01 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
    if (i % 10 == 0) {
      dst.col(i) = 100.0 * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
      w[i] = 0.0;
    }
  }
  const AlignmentResult r = umeyama(src, dst, {}, w);
  ASSERT_TRUE(r.ok());
  EXPECT_LT(so3::geodesic_distance(r.dst_from_src.rotation, gt.rotation), 2e-3);
  EXPECT_NEAR(r.dst_from_src.scale / gt.scale, 1.0, 1e-2);
  EXPECT_LT((r.dst_from_src.translation - gt.translation).norm(), 0.05 * gt.scale + 1e-2);
  EXPECT_NEAR(r.rms_error / gt.scale, 0.01 * std::sqrt(3.0), 0.004);
  // Unweighted, the outliers dominate: the fit is far off (the weights do matter).
  const AlignmentResult bad = umeyama(src, dst);
  ASSERT_TRUE(bad.ok());
  EXPECT_GT(bad.rms_error, 10.0 * r.rms_error);
}

TEST(Umeyama, DeterministicSeed) {
  auto run = [] {
    Rng rng(23);
    const Sim3d gt = random_similarity(rng);
    const Eigen::Matrix3Xd src = random_points(rng, 50);
    Eigen::Matrix3Xd dst = gt * src + 0.01 * random_points(rng, 50);
    return umeyama(src, dst).dst_from_src.matrix();
  };
  const Eigen::Matrix4d a = run(), b = run();
  EXPECT_EQ(0, std::memcmp(a.data(), b.data(), sizeof(double) * 16));
}

TEST(Umeyama, ReflectionIsFixed) {
  // dst is a mirror image of src: the best proper rotation is returned, flagged.
  Rng rng(24);
  const Eigen::Matrix3Xd src = random_points(rng, 30);
  Eigen::Matrix3Xd dst = src;
  dst.row(0) *= -1.0;
  const AlignmentResult r = umeyama(src, dst);
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r.reflection_fixed);
  EXPECT_TRUE(so3::is_rotation(r.dst_from_src.rotation, 1e-12));
  EXPECT_GT(r.rms_error, 0.1);
}

TEST(Umeyama, DegenerateInputIsReported) {
  Eigen::Matrix3Xd two(3, 2);
  two << 0, 1, 0, 0, 0, 0;
  AlignmentResult r = umeyama(two, two);
  EXPECT_EQ(r.status, AlignmentStatus::kTooFewPoints);
  EXPECT_NE(r.message.find("got 2"), std::string::npos);

  Eigen::Matrix3Xd line(3, 5);
  for (int i = 0; i < 5; ++i) line.col(i) = Eigen::Vector3d(1, 2, 3) * i + Eigen::Vector3d(0.5, 0, 0);
  r = umeyama(line, line);
  EXPECT_EQ(r.status, AlignmentStatus::kDegenerate);
  EXPECT_NE(r.message.find("collinear"), std::string::npos);
  EXPECT_STREQ(alignment_status_name(r.status), "degenerate");

  const Eigen::Matrix3Xd same = Eigen::Matrix3Xd::Ones(3, 4);
  EXPECT_EQ(umeyama(same, same).status, AlignmentStatus::kDegenerate);

  // Four points but only two with positive weight.
  Rng rng(25);
  const Eigen::Matrix3Xd p = random_points(rng, 4);
  EXPECT_EQ(umeyama(p, p, {}, Eigen::Vector4d(1, 0, 0, 1)).status, AlignmentStatus::kTooFewPoints);
}

}  // namespace
}  // namespace host3r::core
