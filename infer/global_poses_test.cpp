#include "infer/global_poses.h"

#include "core/geometry/so3.h"
#include "core/util/rng.h"
#include "infer/pnp.h"
#include "infer/testing/synthetic_scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

namespace host3r::infer {
namespace {

// Worst frame after the similarity alignment of the SHOWMe protocol.
struct PoseErrors {
  double rotation_deg = 0.0;
  double position = 0.0;
};

PoseErrors aligned_errors(const std::vector<std::optional<core::Rigid3d>>& est,
                          const std::vector<core::Rigid3d>& gt) {
  const AlignedPoseErrors a = aligned_pose_errors(est, gt);
  EXPECT_TRUE(a.aligned);
  return {*std::max_element(a.rotation_deg.begin(), a.rotation_deg.end()),
          *std::max_element(a.position.begin(), a.position.end())};
}

double scene_size(const std::vector<core::Rigid3d>& cams) {
  double s = 0.0;
  for (const auto& a : cams)
    for (const auto& b : cams) s = std::max(s, (a.target_origin_in_source() - b.target_origin_in_source()).norm());
  return s;
}

TEST(GlobalPoses, ExactPointmapsGiveExactPoses) {
  // The whole geometric chain without a network: exact sphere pointmaps of view j in view i's
  // frame -> PnP RANSAC -> pair graph -> Shonan -> translation averaging.
  core::Rng rng(1);
  OrbitSceneOptions scene;
  scene.num_frames = 8;
  const std::vector<core::Rigid3d> cams = make_orbit_cameras(scene, rng);
  const core::PinholeCamera camera{64, 48, 60.0, 60.0, 32.0, 24.0};
  std::vector<PairEdge> edges;
  for (const auto& [i, j] : select_pairs(scene.num_frames, PairSelection::kComplete)) {
    const core::Pointmap pm_j = sphere_pointmap(camera, cams[j], Eigen::Vector3d::Zero(), 0.15);
    const core::Pointmap in_i = core::pointmap_in_other_view(pm_j, cams[j], cams[i]);
    std::vector<float> conf(camera.width * camera.height, 1.0f);
    const std::vector<uint8_t> valid = core::pointmap_valid_mask(pm_j);
    for (size_t k = 0; k < conf.size(); ++k) conf[k] = valid[k] ? 5.0f : 1.0f;
    const PnpResult r = relative_pose_from_pointmap(in_i, conf, camera);
    ASSERT_TRUE(r.ok) << i << " " << j << ": " << r.failure;
    const core::Rigid3d gt = cams[i] * cams[j].inverse();
    EXPECT_LT(core::rotation_distance(r.cam1_from_cam2, gt), 1e-6);
    EXPECT_LT(core::translation_distance(r.cam1_from_cam2, gt), 1e-6);
    PairEdge e;
    e.i = i;
    e.j = j;
    e.cam_i_from_cam_j = r.cam1_from_cam2;
    e.num_inliers = r.num_inliers;
    e.num_correspondences = r.num_correspondences;
    e.inlier_ratio = r.inlier_ratio;
    e.weight = r.num_inliers;
    edges.push_back(e);
  }
  const EdgeFilterResult kept = filter_edges(edges, {});
  EXPECT_TRUE(kept.dropped.empty());
  const GlobalPoseResult g = estimate_global_poses(scene.num_frames, kept.kept);
  ASSERT_TRUE(g.ok);
  EXPECT_TRUE(g.failed_frames.empty());
  EXPECT_TRUE(g.rotation.shonan.certified);
  // World = frame 0's camera: compare directly (metric translations, no alignment needed).
  for (int i = 0; i < scene.num_frames; ++i) {
    const core::Rigid3d gt = cams[i] * cams[0].inverse();
    EXPECT_LT(core::rotation_distance(*g.cam_from_world[i], gt), 1e-6) << i;
    EXPECT_LT(core::translation_distance(*g.cam_from_world[i], gt), 1e-6) << i;
  }
}

TEST(GlobalPoses, WithNoiseAndOutliers) {
  // 40 frames, window graph of 8 (252 edges), 1 deg / 2% noise, 30% corrupted edges, robust
  // rotation and translation averaging. Acceptance tolerance: rotations within 2 deg and
  // positions within 2% of the scene size after similarity alignment.
  core::Rng rng(2);
  OrbitSceneOptions scene;
  scene.num_frames = 40;
  const std::vector<core::Rigid3d> cams = make_orbit_cameras(scene, rng);
  EdgeCorruption c;
  c.rotation_sigma_deg = 1.0;
  c.translation_sigma = 0.02;
  c.outlier_fraction = 0.3;
  std::vector<char> outlier;
  const std::vector<PairEdge> edges =
      make_relative_edges(cams, select_pairs(scene.num_frames, PairSelection::kWindow, 8), c, rng, &outlier);
  GlobalPoseOptions o;
  o.rotation.robust = RobustKernel::kGemanMcClure;
  o.translation.robust = RobustKernel::kGemanMcClure;
  const GlobalPoseResult g = estimate_global_poses(scene.num_frames, edges, o);
  ASSERT_TRUE(g.ok);
  const PoseErrors e = aligned_errors(g.cam_from_world, cams);
  EXPECT_LT(e.rotation_deg, 2.0);
  EXPECT_LT(e.position, 0.02 * scene_size(cams));
  EXPECT_TRUE(g.rotation.shonan.certified);
}

TEST(GlobalPoses, IsolatedFramesAreReported) {
  core::Rng rng(3);
  OrbitSceneOptions scene;
  scene.num_frames = 6;
  const std::vector<core::Rigid3d> cams = make_orbit_cameras(scene, rng);
  std::vector<PairEdge> edges = make_relative_edges(cams, select_pairs(6, PairSelection::kComplete), {}, rng);
  std::erase_if(edges, [](const PairEdge& e) { return e.i == 2 || e.j == 2; });
  const GlobalPoseResult g = estimate_global_poses(6, edges);
  ASSERT_TRUE(g.ok);
  EXPECT_EQ(g.failed_frames, (std::vector<int>{2}));
  EXPECT_FALSE(g.cam_from_world[2].has_value());
  EXPECT_TRUE(g.cam_from_world[5].has_value());
  // World = frame 0.
  EXPECT_LT(core::rotation_distance(*g.cam_from_world[0], core::Rigid3d()), 1e-12);
  EXPECT_LT(core::translation_distance(*g.cam_from_world[5], cams[5] * cams[0].inverse()), 1e-9);
}

TEST(GlobalPoses, CollinearCentresFallBackToMeasuredTranslations) {
  // Camera centres on one line: every pair direction is parallel, so per-edge-scale translation
  // averaging is not parallel-rigid (singular); the measured pair translations pin the
  // (exact) solution down, and the result says that it fell back.
  std::vector<core::Rigid3d> cams;
  for (int i = 0; i < 5; ++i) {
    const Eigen::Matrix3d r = core::so3::exp(Eigen::Vector3d(0.0, 0.05 * i, 0.0));
    cams.emplace_back(r, -r * Eigen::Vector3d(0.1 * i, 0.0, -0.5));  // centre (0.1 i, 0, -0.5)
  }
  core::Rng rng(4);
  const std::vector<PairEdge> edges = make_relative_edges(cams, select_pairs(5, PairSelection::kComplete), {}, rng);
  GlobalPoseOptions o;
  o.translation.scale = TranslationScale::kPerEdge;
  const GlobalPoseResult g = estimate_global_poses(5, edges, o);
  ASSERT_TRUE(g.ok);
  EXPECT_TRUE(g.translation_fallback);
  for (int i = 0; i < 5; ++i) {
    const core::Rigid3d expected = cams[i] * cams[0].inverse();
    EXPECT_LT(core::rotation_distance(*g.cam_from_world[i], expected), 1e-9);
    EXPECT_LT(core::translation_distance(*g.cam_from_world[i], expected), 1e-9);
  }
  // Not collinear (the ExactPointmaps scene): no fallback.
  GlobalPoseOptions plain;
  plain.translation.scale = TranslationScale::kPerEdge;
  OrbitSceneOptions scene;
  scene.num_frames = 6;
  const std::vector<core::Rigid3d> orbit = make_orbit_cameras(scene, rng);
  const GlobalPoseResult h =
      estimate_global_poses(6, make_relative_edges(orbit, select_pairs(6, PairSelection::kComplete), {}, rng), plain);
  ASSERT_TRUE(h.ok);
  EXPECT_FALSE(h.translation_fallback);
}

TEST(GlobalPoses, DeterministicSeed) {
  auto run = [] {
    core::Rng rng(4);
    OrbitSceneOptions scene;
    scene.num_frames = 15;
    const auto cams = make_orbit_cameras(scene, rng);
    EdgeCorruption c{2.0, 0.02, 0.2};
    const auto edges = make_relative_edges(cams, select_pairs(15, PairSelection::kComplete), c, rng);
    GlobalPoseOptions o;
    o.rotation.robust = RobustKernel::kGemanMcClure;
    o.translation.robust = RobustKernel::kHuber;
    return estimate_global_poses(15, edges, o);
  };
  const GlobalPoseResult a = run(), b = run();
  for (int i = 0; i < 15; ++i) {
    const Eigen::Matrix4d ma = a.cam_from_world[i]->matrix(), mb = b.cam_from_world[i]->matrix();
    EXPECT_EQ(0, std::memcmp(ma.data(), mb.data(), sizeof(double) * 16));
  }
}

}  // namespace
}  // namespace host3r::infer
