#include "infer/pnp.h"

#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "infer/testing/synthetic_scene.h"

#include <gtest/gtest.h>

#include <cstring>

namespace host3r::infer {
namespace {

struct PairFixture {
  core::PinholeCamera camera{64, 48, 60.0, 60.0, 32.0, 24.0};
  core::Rigid3d cam1_from_world, cam2_from_world;
  core::Pointmap pts3d_in_other_view;  // view 2's points in view 1's frame
  std::vector<float> conf2;
};

PairFixture make_pair(uint64_t seed) {
  core::Rng rng(seed);
  OrbitSceneOptions o;
  o.num_frames = 2;
  o.distance = 0.5;
  PairFixture p;
  // Two cameras about 30 degrees apart around the object.
  const std::vector<core::Rigid3d> cams = make_orbit_cameras(o, rng);
  p.cam1_from_world = cams[0];
  const core::Rigid3d world_from_cam1 = cams[0].inverse();
  const Eigen::Matrix3d turn = core::so3::exp(Eigen::Vector3d(0.0, 0.5, 0.1));
  const core::Rigid3d world_from_cam2(turn * world_from_cam1.rotation, turn * world_from_cam1.translation);
  p.cam2_from_world = world_from_cam2.inverse();
  const core::Pointmap pm2 = sphere_pointmap(p.camera, p.cam2_from_world, Eigen::Vector3d::Zero(), 0.15);
  p.pts3d_in_other_view = core::transform_pointmap(pm2, p.cam1_from_world * world_from_cam2);
  p.conf2.assign(64 * 48, 1.0f);
  const std::vector<uint8_t> valid = core::pointmap_valid_mask(pm2);
  for (int i = 0; i < 64 * 48; ++i)
    if (valid[i]) p.conf2[i] = 10.0f;
  return p;
}

TEST(PnpRansac, WithoutNoise) {
  const PairFixture p = make_pair(1);
  const PnpResult r = relative_pose_from_pointmap(p.pts3d_in_other_view, p.conf2, p.camera);
  ASSERT_TRUE(r.ok) << r.failure;
  const core::Rigid3d gt = p.cam2_from_world * p.cam1_from_world.inverse();
  EXPECT_LT(core::rotation_distance(r.cam2_from_cam1, gt), 1e-6);
  EXPECT_LT(core::translation_distance(r.cam2_from_cam1, gt), 1e-6);
  EXPECT_LT(core::translation_distance(r.cam1_from_cam2, gt.inverse()), 1e-6);
  EXPECT_EQ(r.num_inliers, r.num_correspondences);
  EXPECT_GT(r.num_correspondences, 500);
  EXPECT_LT(r.mean_reprojection_px, 1e-3);
  EXPECT_DOUBLE_EQ(r.inlier_ratio, 1.0);
}

TEST(PnpRansac, WithNoiseAndOutliers) {
  // 40% of the confident pixels get random 3-D points, the rest 1 mm noise; 10% are below the
  // confidence threshold and must not count. Stated tolerance: 0.5 deg, 1 cm.
  PairFixture p = make_pair(2);
  core::Rng rng(3);
  int confident = 0, outliers = 0;
  for (int i = 0; i < 64 * 48; ++i) {
    if (p.conf2[i] < 3.0f) continue;
    float* x = p.pts3d_in_other_view.xyz.data() + 3 * i;
    if (rng.bernoulli(0.1)) {
      p.conf2[i] = 2.0f;
      continue;
    }
    ++confident;
    if (rng.bernoulli(0.4)) {
      ++outliers;
      x[0] = static_cast<float>(rng.uniform(-0.3, 0.3));
      x[1] = static_cast<float>(rng.uniform(-0.3, 0.3));
      x[2] = static_cast<float>(rng.uniform(0.2, 0.8));
    } else {
      for (int c = 0; c < 3; ++c) x[c] += static_cast<float>(0.001 * rng.normal());
    }
  }
  const PnpResult r = relative_pose_from_pointmap(p.pts3d_in_other_view, p.conf2, p.camera);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.num_correspondences, confident);
  const core::Rigid3d gt = p.cam2_from_world * p.cam1_from_world.inverse();
  EXPECT_LT(core::rotation_distance(r.cam2_from_cam1, gt) * 180 / M_PI, 0.5);
  EXPECT_LT(core::translation_distance(r.cam2_from_cam1, gt), 0.01);
  EXPECT_NEAR(r.inlier_ratio, 1.0 - static_cast<double>(outliers) / confident, 0.05);
  // Subsampling keeps the answer.
  PnpOptions sub;
  sub.max_correspondences = 300;
  const PnpResult rs = relative_pose_from_pointmap(p.pts3d_in_other_view, p.conf2, p.camera, sub);
  ASSERT_TRUE(rs.ok);
  EXPECT_EQ(rs.num_correspondences, 300);
  EXPECT_LT(core::rotation_distance(rs.cam2_from_cam1, gt) * 180 / M_PI, 1.0);
}

TEST(PnpRansac, DeterministicSeed) {
  PairFixture p = make_pair(4);
  core::Rng rng(5);
  for (size_t i = 0; i < p.pts3d_in_other_view.xyz.size(); ++i)
    if (rng.bernoulli(0.1)) p.pts3d_in_other_view.xyz[i] += 0.2f;
  const PnpResult a = relative_pose_from_pointmap(p.pts3d_in_other_view, p.conf2, p.camera);
  const PnpResult b = relative_pose_from_pointmap(p.pts3d_in_other_view, p.conf2, p.camera);
  ASSERT_TRUE(a.ok && b.ok);
  const Eigen::Matrix4d ma = a.cam2_from_cam1.matrix(), mb = b.cam2_from_cam1.matrix();
  EXPECT_EQ(0, std::memcmp(ma.data(), mb.data(), sizeof(double) * 16));
  EXPECT_EQ(a.inlier_pixels, b.inlier_pixels);
}

TEST(PnpRansac, LowConfidenceModelKeepsItsMostConfidentHalf) {
  // Every confidence below the absolute threshold (3): the quantile cap keeps the upper half of
  // the pixels in play (confidence > 0), so the pose is still found; pixels at 0 stay out.
  PairFixture p = make_pair(6);
  std::vector<float> conf(64 * 48, 0.0f);
  const std::vector<uint8_t> valid = core::pointmap_valid_mask(p.pts3d_in_other_view);
  int in_play = 0;
  for (int i = 0; i < 64 * 48; ++i)
    if (valid[i]) conf[i] = 1.2f + 0.0001f * float(in_play++);
  const PnpResult r = relative_pose_from_pointmap(p.pts3d_in_other_view, conf, p.camera);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_EQ(r.num_correspondences, in_play - in_play / 2);  // from the median up
  const core::Rigid3d gt = p.cam2_from_world * p.cam1_from_world.inverse();
  EXPECT_LT(core::rotation_distance(r.cam2_from_cam1, gt), 1e-6);
  PnpOptions absolute;
  absolute.confidence_quantile = 0.0;
  const PnpResult none = relative_pose_from_pointmap(p.pts3d_in_other_view, conf, p.camera, absolute);
  EXPECT_FALSE(none.ok);
}

TEST(PnpRansac, FailuresAreReported) {
  PairFixture p = make_pair(6);
  std::vector<float> low(64 * 48, 1.0f);
  PnpOptions absolute;
  absolute.confidence_quantile = 0.0;
  const PnpResult r = relative_pose_from_pointmap(p.pts3d_in_other_view, low, p.camera, absolute);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("correspondences"), std::string::npos);
  PnpOptions bad;
  bad.reprojection_px = -1.0;
  EXPECT_THROW(relative_pose_from_pointmap(p.pts3d_in_other_view, p.conf2, p.camera, bad), core::InputError);
}

TEST(MeanRelativePose, MidpointRotationAndMeanDirection) {
  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, -1).normalized();
  const core::Rigid3d a(core::so3::exp(0.7 * axis), Eigen::Vector3d(2, 0, 0));
  const core::Rigid3d b(core::so3::exp(0.1 * axis), Eigen::Vector3d(0, 4, 0));
  const core::Rigid3d m = mean_relative_pose(a, b);
  EXPECT_LT(core::so3::geodesic_distance(m.rotation, core::so3::exp(0.4 * axis)), 1e-12);
  EXPECT_LT((m.translation - 3.0 * Eigen::Vector3d(1, 1, 0).normalized()).norm(), 1e-12);
  // Symmetric in its arguments; the mean of a pose with itself is that pose.
  EXPECT_LT(core::so3::geodesic_distance(mean_relative_pose(b, a).rotation, m.rotation), 1e-12);
  const core::Rigid3d same = mean_relative_pose(a, a);
  EXPECT_LT(core::so3::geodesic_distance(same.rotation, a.rotation), 1e-12);
  EXPECT_LT((same.translation - a.translation).norm(), 1e-12);
  // Opposite directions: no mean direction, a's translation stays.
  const core::Rigid3d c(a.rotation, Eigen::Vector3d(-1, 0, 0));
  EXPECT_EQ(mean_relative_pose(a, c).translation, a.translation);
}

}  // namespace
}  // namespace host3r::infer
