// Reconstruction of a rendered Multi-View ObMan sequence (datagen/mv_sequence.h) with GT poses,
// scored against its GT hand + object mesh (SHOWMe protocol, eval/recon_metrics.h).
// Needs EGL (label "render").
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <unistd.h>

#include <optional>

#include "core/io/config.h"
#include "core/io/mesh_io.h"
#include "datagen/mv_obman.h"
#include "datagen/mv_sequence.h"
#include "eval/recon_metrics.h"
#include "core/geometry/umeyama.h"
#include "recon/frame_ops.h"
#include "recon/pose_refine.h"
#include "recon/recon_input.h"
#include "recon/testing/sphere_scene.h"
#include "recon/tsdf.h"
#include "recon/visual_hull.h"
#include "render/renderer.h"

namespace host3r::recon {
namespace {

// Measured on this sequence (scene 0 of configs/datagen/mv_obman.yaml, 24 frames, 256 x 192,
// resolution 128): vh 96.8 %, tsdf 97.1 %; the thresholds leave a margin of about 5 points.
constexpr double kVhMinFscore = 90.0;
constexpr double kTsdfMinFscore = 92.0;

class RenderedSequence : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = std::filesystem::temp_directory_path() / fmt::format("recon_sequence_test_{}", ::getpid());
    std::filesystem::remove_all(dir_);
    auto options = core::load_config<datagen::MvObmanOptions>(std::filesystem::path(HOST3R_TEST_SOURCE_DIR) /
                                                              "configs/datagen/mv_obman.yaml");
    options.sequence.frames = 24;
    options.sequence.resolution = {256, 192};
    const datagen::MvSceneGenerator generator(options);
    render::Renderer renderer;
    datagen::write_mv_sequence(generator, renderer, dir_);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }

  static eval::ReconResult score(const core::TriangleMesh& mesh, std::optional<core::Sim3d> to_gt = {}) {
    eval::ReconEvalOptions opt;
    opt.pred_to_gt = to_gt;
    opt.num_samples = 50000;
    opt.normal_consistency = false;
    return eval::evaluate_reconstruction(mesh, core::load_mesh(dir_ / "gt_mesh/ho/homesh.obj"), opt, "sequence");
  }
  static std::filesystem::path dir_;
};
std::filesystem::path RenderedSequence::dir_;

TEST_F(RenderedSequence, VisualHullWithGtPoses) {
  ReadInputOptions read;
  read.read_depth = false;
  const ReconInput input = read_recon_input(dir_, read);
  ASSERT_EQ(input.frames.size(), 24u);
  VisualHullOptions opt;
  opt.resolution = 128;
  const auto r = score(visual_hull(input, opt));
  std::printf("vh: F %.1f%%  acc %.3f cm  comp %.3f cm\n", r.fscore_percent, r.accuracy_cm, r.completion_cm);
  EXPECT_GT(r.fscore_percent, kVhMinFscore);
}

TEST_F(RenderedSequence, TsdfWithGtPoses) {
  const ReconInput input = read_recon_input(dir_);
  ASSERT_TRUE(input.has_depth());
  TsdfOptions opt;
  opt.resolution = 128;
  const auto r = score(tsdf_fusion(input, opt));
  std::printf("tsdf: F %.1f%%  acc %.3f cm  comp %.3f cm\n", r.fscore_percent, r.accuracy_cm, r.completion_cm);
  EXPECT_GT(r.fscore_percent, kTsdfMinFscore);
}

// The refinement ladder on the rendered hand-object (GT depth): every frame orbited by a
// fixed angle about a random axis through the scene centre, plus 3 mm; refined poses scored by
// the mean pair rotation error and the TSDF F-score in the refined poses (the set keeps the
// input's mean place: the mesh is placed by the rigid fit of the refined camera centres to the
// GT's, as the evaluation's pose alignment places a reconstruction).
// Measured here (150 rounds): 10 / 15 / 20 deg -> 0.020 deg, F-score 97.0-97.1 % (GT poses: 97.1 %).
TEST_F(RenderedSequence, PoseRefinementLadder) {
  const ReconInput gt = read_recon_input(dir_);
  const Eigen::Vector3d centre = depth_bounds(gt, 0.0).center();
  for (const double deg : {10.0, 15.0, 20.0}) {
    ReconInput input = gt;
    testing::perturb_poses(input, centre, deg, 0.003, 3);
    PoseRefineReport report;
    const auto refined = refine_poses_from_depth(input, {}, {}, &report);
    const double before = testing::mean_pair_rotation_error_deg(testing::poses_of(input), gt);
    const double after = testing::mean_pair_rotation_error_deg(refined, gt);
    Eigen::Matrix3Xd est_c(3, long(refined.size())), gt_c(3, long(refined.size()));
    for (size_t i = 0; i < refined.size(); ++i) {
      input.frames[i].world_from_cam = refined[i];
      est_c.col(long(i)) = refined[i].translation;
      gt_c.col(long(i)) = gt.frames[i].world_from_cam.translation;
    }
    const core::AlignmentResult fit = core::umeyama(est_c, gt_c, {.with_scale = false});
    ASSERT_TRUE(fit.ok());
    TsdfOptions opt;
    opt.resolution = 128;
    const auto r = score(tsdf_fusion(input, opt), fit.dst_from_src);
    std::printf("refine %.0f deg: RRE %.2f -> %.3f deg, F %.1f%%, %d diverged, %.1f s\n", deg, before, after,
                r.fscore_percent, report.diverged, report.seconds);
    EXPECT_LT(after, 0.5) << deg << " deg";
    EXPECT_EQ(report.diverged, 0) << deg << " deg";
    EXPECT_GT(r.fscore_percent, kTsdfMinFscore - 5) << deg << " deg";
  }
}

}  // namespace
}  // namespace host3r::recon
