#include "eval/pose_metrics.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/rng.h"

namespace host3r::eval {
namespace {

std::vector<core::FramePose> make_trajectory(int n, uint64_t seed) {
  core::Rng rng(seed);
  std::vector<core::FramePose> poses;
  for (int i = 0; i < n; ++i) {
    core::FramePose p;
    p.id = 100 + i;
    p.world_from_cam.topLeftCorner<3, 3>() = core::so3::random_rotation(rng);
    p.world_from_cam.topRightCorner<3, 1>() = Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 0.4;
    poses.push_back(p);
  }
  return poses;
}

void expect_perfect(const SequencePoseResult& r, double tol) {
  EXPECT_NEAR(r.rre_mean_deg, 0.0, tol);
  EXPECT_NEAR(r.rte_mean_m, 0.0, tol);
  EXPECT_NEAR(r.abs_trans_mean_m, 0.0, tol);
  EXPECT_NEAR(r.abs_rot_mean_deg, 0.0, tol);
  EXPECT_DOUBLE_EQ(r.detection_rate_percent, 100.0);
  for (const auto& t : r.thresholds) EXPECT_DOUBLE_EQ(t.score_percent, 100.0);
}

TEST(PoseMetrics, IdenticalPosesScoreZeroErrorAndFullScores) {
  const auto gt = make_trajectory(12, 1);
  const auto r = evaluate_poses(gt, gt);
  EXPECT_EQ(r.num_gt_frames, 12);
  EXPECT_EQ(r.num_recovered, 12);
  expect_perfect(r, 1e-9);
  EXPECT_NEAR(r.est_to_gt.scale, 1.0, 1e-12);
  EXPECT_TRUE(r.deviations.empty());
  EXPECT_EQ(r.thresholds.size(), 6u);
}

TEST(PoseMetrics, KnownRotationOffsetOnOneFrameGivesHandComputedRre) {
  // Frame k rotated by theta about an axis (camera-side, right-multiplied): RRE_kj = RRE_jk = theta
  // for every j != k, 0 elsewhere; mean = 2 (M - 1) theta / M^2.
  const int m = 5;
  const double theta_deg = 20.0;
  const auto gt = make_trajectory(m, 2);
  auto est = gt;
  const Eigen::Matrix3d offset =
      Eigen::AngleAxisd(theta_deg * M_PI / 180.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  est[2].world_from_cam.topLeftCorner<3, 3>() = gt[2].world_from_cam.topLeftCorner<3, 3>() * offset;
  const auto r = evaluate_poses(gt, est);
  EXPECT_NEAR(r.rre_mean_deg, 2.0 * (m - 1) * theta_deg / (m * m), 1e-9);
  EXPECT_NEAR(r.frame_rre_mean_deg[2], (m - 1) * theta_deg / m, 1e-9);
  EXPECT_NEAR(r.frame_rre_mean_deg[0], theta_deg / m, 1e-9);
  // Positions are untouched, so the alignment is the identity and only frame 2 has an
  // absolute rotation error, theta.
  EXPECT_NEAR(r.frame_abs_rot_deg[2], theta_deg, 1e-9);
  EXPECT_NEAR(r.frame_abs_rot_deg[0], 0.0, 1e-9);
  EXPECT_NEAR(r.abs_rot_mean_deg, theta_deg / m, 1e-9);
  EXPECT_NEAR(r.rte_mean_m, 0.0, 1e-9);  // positions untouched
  // 20 deg: pairs touching frame 2 fail at 5, 10 and 15 deg, pass at 25 and 30; at 20 the strict
  // "<" decides on rounding, so it is not asserted.
  const double pass_rest = 100.0 * (m * m - 2 * (m - 1)) / (m * m);
  EXPECT_NEAR(r.thresholds[0].score_percent, pass_rest, 1e-9);
  EXPECT_NEAR(r.thresholds[2].score_percent, pass_rest, 1e-9);
  EXPECT_NEAR(r.thresholds[4].score_percent, 100.0, 1e-9);
  EXPECT_NEAR(r.thresholds[5].score_percent, 100.0, 1e-9);
  EXPECT_NEAR(r.thresholds[0].rte_percent, 100.0, 1e-9);
}

TEST(PoseMetrics, MissingFramesLowerDetectionAndDivideByNSquared) {
  const auto gt = make_trajectory(10, 3);
  std::vector<core::FramePose> est;
  for (int i = 0; i < 10; ++i) {
    if (i != 3 && i != 7) est.push_back(gt[static_cast<size_t>(i)]);
  }
  const auto r = evaluate_poses(gt, est);
  EXPECT_EQ(r.num_recovered, 8);
  EXPECT_DOUBLE_EQ(r.detection_rate_percent, 80.0);
  EXPECT_NEAR(r.rre_mean_deg, 0.0, 1e-9);
  for (const auto& t : r.thresholds) {
    EXPECT_DOUBLE_EQ(t.score_percent, 100.0 * 64.0 / 100.0);
    EXPECT_EQ(t.pairs, 64);
  }
  ASSERT_EQ(r.missing_ids.size(), 2u);
  EXPECT_EQ(r.missing_ids[0], 103);
  EXPECT_EQ(r.missing_ids[1], 107);
}

TEST(PoseMetrics, SimilarityOfGtScoresZero) {
  const auto gt = make_trajectory(9, 4);
  core::Rng rng(5);
  const Eigen::Matrix3d q = core::so3::random_rotation(rng);
  const double s = 3.7;
  const Eigen::Vector3d u(1.0, -2.0, 0.5);
  auto est = gt;
  for (auto& p : est) {
    // world' = s Q world + u: positions map by the similarity, orientations by Q.
    p.world_from_cam.topLeftCorner<3, 3>() = q * p.world_from_cam.topLeftCorner<3, 3>();
    p.world_from_cam.topRightCorner<3, 1>() = s * q * p.world_from_cam.topRightCorner<3, 1>() + u;
  }
  const auto r = evaluate_poses(gt, est);
  expect_perfect(r, 1e-8);
  EXPECT_NEAR(r.est_to_gt.scale, 1.0 / s, 1e-9);
}

TEST(PoseMetrics, SimilarityInvarianceOfNoisyEstimate) {
  const auto gt = make_trajectory(15, 6);
  core::Rng rng(7);
  auto est = gt;
  for (auto& p : est) {
    p.world_from_cam.topLeftCorner<3, 3>() =
        p.world_from_cam.topLeftCorner<3, 3>() *
        Eigen::AngleAxisd(0.2 * rng.normal(), Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized())
            .toRotationMatrix();
    p.world_from_cam.topRightCorner<3, 1>() += Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()) * 0.05;
  }
  const auto base = evaluate_poses(gt, est);
  EXPECT_GT(base.rre_mean_deg, 1.0);
  EXPECT_GT(base.rte_mean_m, 0.01);
  const Eigen::Matrix3d q = core::so3::random_rotation(rng);
  auto moved = est;
  for (auto& p : moved) {
    p.world_from_cam.topLeftCorner<3, 3>() = q * p.world_from_cam.topLeftCorner<3, 3>();
    p.world_from_cam.topRightCorner<3, 1>() = 0.25 * q * p.world_from_cam.topRightCorner<3, 1>() + Eigen::Vector3d(4, 5, 6);
  }
  const auto r = evaluate_poses(gt, moved);
  EXPECT_NEAR(r.rre_mean_deg, base.rre_mean_deg, 1e-8);
  EXPECT_NEAR(r.rte_mean_m, base.rte_mean_m, 1e-8);
  EXPECT_NEAR(r.abs_trans_mean_m, base.abs_trans_mean_m, 1e-8);
  for (size_t k = 0; k < r.thresholds.size(); ++k) {
    EXPECT_DOUBLE_EQ(r.thresholds[k].score_percent, base.thresholds[k].score_percent);
  }
}

TEST(PoseMetrics, RteByHandAfterAlignment) {
  // Three collinear GT camera centres and an estimate with the middle one displaced
  // orthogonally: the alignment is not identity, so compare with a direct computation.
  std::vector<core::FramePose> gt(4), est(4);
  const Eigen::Vector3d c[4] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int i = 0; i < 4; ++i) {
    gt[i].id = est[i].id = i;
    gt[i].world_from_cam.topRightCorner<3, 1>() = c[i];
    est[i].world_from_cam.topRightCorner<3, 1>() = c[i];
  }
  est[1].world_from_cam(0, 3) = 1.2;
  const auto r = evaluate_poses(gt, est);
  double sum = 0;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      const Eigen::Vector3d a = r.est_to_gt * Eigen::Vector3d(est[i].world_from_cam.topRightCorner<3, 1>());
      const Eigen::Vector3d b = r.est_to_gt * Eigen::Vector3d(est[j].world_from_cam.topRightCorner<3, 1>());
      sum += ((c[i] - c[j]) - (a - b)).norm();
    }
  }
  EXPECT_NEAR(r.rte_mean_m, sum / 16.0, 1e-12);
  EXPECT_GT(r.rte_mean_m, 0.01);
  EXPECT_NEAR(r.rre_mean_deg, 0.0, 1e-12);
}

TEST(PoseMetrics, FirstFrameVariantIsNamedAndExactOnSimilarity) {
  const auto gt = make_trajectory(6, 8);
  auto est = gt;
  for (auto& p : est) p.world_from_cam.topRightCorner<3, 1>() *= 2.0;  // scale only, about the origin
  PoseEvalOptions opt;
  opt.alignment = PoseAlignment::kFirstFrame;
  const auto r = evaluate_poses(gt, est, opt);
  expect_perfect(r, 1e-9);
  EXPECT_NEAR(r.est_to_gt.scale, 0.5, 1e-12);
  ASSERT_EQ(r.deviations.size(), 1u);
  EXPECT_NE(r.deviations[0].find("first-frame"), std::string::npos);
}

TEST(PoseMetrics, ExtraEstimatesAreIgnoredAndNamed) {
  const auto gt = make_trajectory(4, 9);
  auto est = gt;
  core::FramePose extra = gt[0];
  extra.id = 999;
  est.push_back(extra);
  const auto r = evaluate_poses(gt, est);
  EXPECT_EQ(r.num_est_without_gt, 1);
  EXPECT_EQ(r.num_recovered, 4);
  ASSERT_EQ(r.deviations.size(), 1u);
}

TEST(PoseMetrics, NoRecoveredFrame) {
  const auto gt = make_trajectory(4, 10);
  const auto r = evaluate_poses(gt, {});
  EXPECT_EQ(r.detection_rate_percent, 0.0);
  EXPECT_TRUE(std::isnan(r.rre_mean_deg));
  for (const auto& t : r.thresholds) EXPECT_EQ(t.score_percent, 0.0);
}

TEST(PoseMetrics, AggregateIsMeanOfSequenceMeans) {
  const auto gt_a = make_trajectory(4, 11);
  const auto gt_b = make_trajectory(5, 12);
  auto est_b = gt_b;
  est_b[1].world_from_cam.topLeftCorner<3, 3>() =
      est_b[1].world_from_cam.topLeftCorner<3, 3>() * Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  std::vector<core::FramePose> est_a(gt_a.begin(), gt_a.begin() + 2);
  const auto a = evaluate_poses(gt_a, est_a, {}, "a");
  const auto b = evaluate_poses(gt_b, est_b, {}, "b");
  const auto c = evaluate_poses(gt_a, {}, {}, "c");
  const auto agg = aggregate_poses({a, b, c});
  EXPECT_EQ(agg.num_sequences, 3);
  EXPECT_EQ(agg.num_sequences_with_poses, 2);
  EXPECT_NEAR(agg.rre_mean_deg, 0.5 * (a.rre_mean_deg + b.rre_mean_deg), 1e-12);
  EXPECT_NEAR(agg.detection_rate_percent, (50.0 + 100.0 + 0.0) / 3.0, 1e-12);
  EXPECT_NEAR(agg.thresholds[5].score_percent,
              (a.thresholds[5].score_percent + b.thresholds[5].score_percent) / 3.0, 1e-12);
  EXPECT_FALSE(agg.deviations.empty());
}

TEST(PoseMetrics, DuplicateGtIdIsInputError) {
  auto gt = make_trajectory(3, 13);
  gt[2].id = gt[0].id;
  EXPECT_THROW(evaluate_poses(gt, gt), core::InputError);
}

TEST(PoseMetrics, TwoFramesAlignExactly) {
  // M = 2: Umeyama's rotation is not unique; any minimiser maps both centres exactly.
  const auto gt = make_trajectory(2, 15);
  auto est = gt;
  for (auto& p : est) p.world_from_cam.topRightCorner<3, 1>() = 3.0 * p.world_from_cam.topRightCorner<3, 1>() + Eigen::Vector3d(1, 0, 0);
  const auto r = evaluate_poses(gt, est);
  EXPECT_NEAR(r.rte_mean_m, 0.0, 1e-12);
  EXPECT_NEAR(r.abs_trans_mean_m, 0.0, 1e-12);
  EXPECT_NEAR(r.est_to_gt.scale, 1.0 / 3.0, 1e-12);
  EXPECT_TRUE(r.deviations.empty());
}

}  // namespace
}  // namespace host3r::eval
