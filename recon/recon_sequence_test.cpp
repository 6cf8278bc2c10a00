// Reconstruction of a rendered Multi-View ObMan sequence (datagen/mv_sequence.h) with GT poses,
// scored against its GT hand + object mesh (SHOWMe protocol, eval/recon_metrics.h).
// Needs EGL (label "render").
#include <gtest/gtest.h>

#include <fmt/format.h>
#include <unistd.h>

#include "core/io/config.h"
#include "core/io/mesh_io.h"
#include "datagen/mv_obman.h"
#include "datagen/mv_sequence.h"
#include "eval/recon_metrics.h"
#include "recon/recon_input.h"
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

  static eval::ReconResult score(const core::TriangleMesh& mesh) {
    eval::ReconEvalOptions opt;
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

}  // namespace
}  // namespace host3r::recon
