// The neural implicit surface on the exactly known sphere scene with perturbed poses (3 deg,
// 5 mm per frame): pose refinement must reduce the rotation error (RRE, by 30 %) and the
// translation error (RTE) and improve the F-score over the same training with the poses held
// fixed. About 60-90 s on 2 cores (label "slow").
#include <gtest/gtest.h>

#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "eval/pose_metrics.h"
#include "eval/recon_metrics.h"
#include "recon/neural_sdf.h"
#include "recon/recon_run.h"
#include "recon/testing/sphere_scene.h"

namespace host3r::recon {
namespace {

std::vector<core::FramePose> frame_poses(const ReconInput& in, const std::vector<core::Rigid3d>* poses = nullptr) {
  std::vector<core::FramePose> out;
  for (size_t i = 0; i < in.frames.size(); ++i)
    out.push_back({in.frames[i].id, (poses ? (*poses)[i] : in.frames[i].world_from_cam).matrix()});
  return out;
}

// The sphere scene with every pose perturbed by 3 deg and 5 mm, and the TSDF of the perturbed
// poses as the initial field with its box.
struct PerturbedSphere {
  testing::SphereScene scene;
  ReconInput gt_input, input;
  VoxelGrid init;
  Box3d box;
  PerturbedSphere() : gt_input(testing::make_sphere_input(scene)), input(gt_input) {
    core::Rng rng(11, 0);
    for (auto& f : input.frames) {
      Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal()), dir(rng.normal(), rng.normal(), rng.normal());
      const core::Rigid3d delta(core::so3::exp(axis.normalized() * (3.0 * M_PI / 180)), dir.normalized() * 0.005);
      f.world_from_cam = f.world_from_cam * delta;
    }
    ReconRunOptions start;
    start.neural_init = "tsdf";
    start.init_resolution = 48;
    NeuralInitField f = neural_init_field(input, start);
    init = std::move(f.field);
    box = f.box;
  }
};

TEST(NeuralSdf, PoseRefinementReducesErrorAndImprovesFscore) {
  const PerturbedSphere sp;
  const testing::SphereScene& scene = sp.scene;
  const ReconInput& gt_input = sp.gt_input;
  const ReconInput& input = sp.input;
  const auto gt_poses = frame_poses(gt_input);
  const auto before = eval::evaluate_poses(gt_poses, frame_poses(input));
  const VoxelGrid& init = sp.init;
  const Box3d& box = sp.box;

  NeuralOptions opt;
  opt.iterations = 300;
  opt.mesh_resolution = 64;
  const NeuralResult refined = neural_reconstruction(input, init, box, opt);
  opt.refine_poses = false;
  const NeuralResult fixed = neural_reconstruction(input, init, box, opt);

  const auto after = eval::evaluate_poses(gt_poses, frame_poses(input, &refined.world_from_cam));
  const auto gt_mesh = testing::sphere_mesh(scene);
  eval::ReconEvalOptions eopt;
  eopt.num_samples = 20000;
  eopt.normal_consistency = false;
  eopt.pred_to_gt = after.est_to_gt;
  const auto f_refined = eval::evaluate_reconstruction(refined.mesh, gt_mesh, eopt);
  eopt.pred_to_gt = before.est_to_gt;
  const auto f_fixed = eval::evaluate_reconstruction(fixed.mesh, gt_mesh, eopt);
  std::printf("RRE %.2f -> %.2f deg, RTE %.2f -> %.2f mm; F-score fixed %.1f%%, refined %.1f%%; train %.1f s\n",
              before.rre_mean_deg, after.rre_mean_deg, before.rte_mean_m * 1e3, after.rte_mean_m * 1e3,
              f_fixed.fscore_percent, f_refined.fscore_percent, refined.stats.seconds_train);
  EXPECT_LT(after.rre_mean_deg, 0.7 * before.rre_mean_deg);
  // Measured: RRE 3.75 -> 1.61 deg, RTE 5.64 -> 5.36 mm, F-score 47.9 % -> 69.5 %. A camera
  // translation is nearly a rotation about the sphere, so the translation gain is small.
  EXPECT_LT(after.rte_mean_m, before.rte_mean_m);
  EXPECT_GT(f_refined.fscore_percent, f_fixed.fscore_percent);
  EXPECT_LT(refined.stats.color_loss.back(), refined.stats.color_loss.front());
  // The per-iteration pose step: zero during the warm-up, positive after it.
  ASSERT_EQ(refined.stats.pose_step_deg.size(), size_t(opt.iterations));
  for (int it = 0; it < opt.iterations; ++it) {
    if (it < opt.pose_warmup) EXPECT_EQ(refined.stats.pose_step_deg[size_t(it)], 0.0) << it;
    else EXPECT_GT(refined.stats.pose_step_deg[size_t(it)], 0.0) << it;
  }
}

// BARF's coarse-to-fine encoding (anneal_iterations): the field starts from the coarsest bands
// and the refinement still reduces the pose error on the same scene; a negative count is an
// error naming the option.
TEST(NeuralSdf, AnnealedEncodingRefinesAndBadCountsAreRefused) {
  const PerturbedSphere sp;
  const ReconInput& gt_input = sp.gt_input;
  const ReconInput& input = sp.input;
  const VoxelGrid& init = sp.init;
  const Box3d& box = sp.box;
  NeuralOptions opt;
  opt.iterations = 300;
  opt.anneal_iterations = 150;
  opt.mesh_resolution = 64;
  const NeuralResult refined = neural_reconstruction(input, init, box, opt);
  const auto before = eval::evaluate_poses(frame_poses(gt_input), frame_poses(input));
  const auto after = eval::evaluate_poses(frame_poses(gt_input), frame_poses(input, &refined.world_from_cam));
  std::printf("annealed: RRE %.2f -> %.2f deg\n", before.rre_mean_deg, after.rre_mean_deg);
  EXPECT_LT(after.rre_mean_deg, 0.7 * before.rre_mean_deg);
  EXPECT_FALSE(refined.mesh.faces.empty());
  EXPECT_LT(refined.stats.color_loss.back(), refined.stats.color_loss.front());
  opt.anneal_iterations = -1;
  try {
    neural_reconstruction(input, init, box, opt);
    ADD_FAILURE() << "anneal_iterations -1 accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("anneal_iterations"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace host3r::recon
