#include "infer/match_pose.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace host3r::infer {
namespace {

struct Truth {
  double scale = 1.7;
  Eigen::Matrix3d r;
  Eigen::Vector3d t{0.05, -0.12, 0.3};
};

// View b's points in a 10 cm box 0.4 m ahead, view a's = s R b + t.
void make(int n, uint64_t seed, Truth& truth, std::vector<Eigen::Vector3d>& a, std::vector<Eigen::Vector3d>& b) {
  core::Rng rng(seed);
  truth.r = Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.3, -1.0, 0.4).normalized()).toRotationMatrix();
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d x(rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05), 0.4 + rng.uniform(-0.05, 0.05));
    b.push_back(x);
    a.push_back(truth.scale * (truth.r * x) + truth.t);
  }
}

void expect_exact(const MatchPose& p, const Truth& truth, double tol) {
  ASSERT_TRUE(p.ok) << p.failure;
  EXPECT_NEAR(p.scale, truth.scale, tol);
  EXPECT_LT((p.cam_a_from_cam_b.rotation - truth.r).norm(), tol);
  EXPECT_LT((p.cam_a_from_cam_b.translation - truth.t).norm(), tol);
}

TEST(MatchPose, ExactOnExactPoints) {
  Truth truth;
  std::vector<Eigen::Vector3d> a, b;
  make(60, 1, truth, a, b);
  const MatchPose p = relative_pose_from_matches(a, b, {});
  expect_exact(p, truth, 1e-9);
  EXPECT_EQ(p.num_inliers, 60);
}

TEST(MatchPose, ExactWithThirtyPercentWrongMatches) {
  Truth truth;
  std::vector<Eigen::Vector3d> a, b;
  make(100, 2, truth, a, b);
  core::Rng rng(9);
  // 30 wrong matches: view a's point moved 5-30 cm away from the truth.
  for (int k = 0; k < 30; ++k) a[size_t(k)] += Eigen::Vector3d(rng.uniform(0.05, 0.2), rng.uniform(-0.2, 0.2), 0.1);
  const MatchPose p = relative_pose_from_matches(a, b, {});
  expect_exact(p, truth, 1e-9);
  EXPECT_EQ(p.num_inliers, 70);
  for (int k : p.inliers) EXPECT_GE(k, 30);
}

TEST(MatchPose, NoisyPointsStayClose) {
  Truth truth;
  std::vector<Eigen::Vector3d> a, b;
  make(200, 3, truth, a, b);
  core::Rng rng(4);
  for (auto& x : a) x += Eigen::Vector3d(rng.normal(0, 0.002), rng.normal(0, 0.002), rng.normal(0, 0.002));
  const MatchPose p = relative_pose_from_matches(a, b, std::vector<double>(200, 2.0));
  ASSERT_TRUE(p.ok) << p.failure;
  EXPECT_LT(Eigen::AngleAxisd(p.cam_a_from_cam_b.rotation * truth.r.transpose()).angle(), 0.02);
}

TEST(MatchPose, FailsClearly) {
  Truth truth;
  std::vector<Eigen::Vector3d> a, b;
  make(8, 5, truth, a, b);
  const MatchPose few = relative_pose_from_matches(a, b, {});
  EXPECT_FALSE(few.ok);
  EXPECT_NE(few.failure.find("8 usable matches"), std::string::npos) << few.failure;
  MatchPoseOptions bad;
  bad.inlier_threshold = 0;
  EXPECT_THROW(relative_pose_from_matches(a, b, {}, bad), core::InputError);
}

}  // namespace
}  // namespace host3r::infer
