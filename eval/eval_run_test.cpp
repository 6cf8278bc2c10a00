// End to end through the readers, the pose evaluation, its similarity and the mesh evaluation,
// on a SHOWMe-layout fixture built in a temp folder.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <filesystem>
#include <fstream>

#include "core/io/mesh_io.h"
#include "eval/pose_eval_run.h"
#include "eval/recon_eval_run.h"

namespace host3r::eval {
namespace {

namespace fs = std::filesystem;

core::TriangleMesh box_mesh(const Eigen::Vector3d& half, const Eigen::Vector3d& centre) {
  core::TriangleMesh m;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d s((i & 1) ? 1 : -1, (i & 2) ? 1 : -1, (i & 4) ? 1 : -1);
    m.vertices.push_back((centre + s.cwiseProduct(half)).cast<float>());
  }
  m.faces = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
             {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

TEST(EvalRun, ShowmeRootPosesThenMeshesThroughTheSimilarity) {
  const fs::path root = fs::temp_directory_path() / fmt::format("host3r_eval_run_{}", ::getpid());
  fs::remove_all(root);
  const fs::path showme = root / "showme", est_dir = root / "est";
  core::Sim3d est_from_gt(2.0, Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix(),
                          Eigen::Vector3d(0.3, -0.1, 1.0));
  std::vector<core::FramePose> est;
  for (int i = 0; i < 12; ++i) {
    const double a = 2 * M_PI * i / 12;
    Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
    t.topLeftCorner<3, 3>() = Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix();
    t.topRightCorner<3, 1>() = Eigen::Vector3d(0.4 * std::sin(a), 0.05 * i / 12.0, -0.4 * std::cos(a));
    const fs::path d = showme / "seqA" / "icp_res" / fmt::format("{:010d}", i);
    fs::create_directories(d);
    std::ofstream f(d / "f_trans.txt");
    for (int r = 0; r < 4; ++r) f << fmt::format("{} {} {} {}\n", t(r, 0), t(r, 1), t(r, 2), t(r, 3));
    if (i == 4) continue;  // one missed frame
    core::FramePose p{i, t};
    p.world_from_cam.topLeftCorner<3, 3>() = est_from_gt.rotation * t.topLeftCorner<3, 3>();
    p.world_from_cam.topRightCorner<3, 1>() = est_from_gt * Eigen::Vector3d(t.topRightCorner<3, 1>());
    est.push_back(p);
  }
  fs::create_directories(showme / "seqB" / "icp_res" / "0000000000");
  std::ofstream(showme / "seqB" / "icp_res" / "0000000000" / "f_trans.txt") << "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  core::write_poses_json(est_dir / "seqA.json", est);

  // GT scan in millimetres (the SHOWMe rule rescales it); the prediction lives in the estimate's frame.
  const core::TriangleMesh gt_m = box_mesh({0.06, 0.04, 0.02}, {0.01, 0.0, 0.02});
  core::TriangleMesh gt_mm = gt_m;
  for (auto& v : gt_mm.vertices) v *= 1000.0f;
  fs::create_directories(showme / "seqA" / "gt_mesh" / "ho");
  core::save_mesh(showme / "seqA" / "gt_mesh" / "ho" / "homesh.obj", gt_mm);
  core::TriangleMesh pred = gt_m;
  for (auto& v : pred.vertices) v = (est_from_gt * Eigen::Vector3d(v.cast<double>())).cast<float>();
  core::save_mesh(est_dir / "seqA.ply", pred);

  EvalReport report = run_pose_evaluation(showme_root_inputs(showme, est_dir), PoseEvalOptions{}, "test");
  ASSERT_EQ(report.poses.size(), 2u);
  const auto& a = report.poses[0];
  EXPECT_EQ(a.name, "seqA");
  EXPECT_EQ(a.num_gt_frames, 12);
  EXPECT_EQ(a.num_recovered, 11);
  EXPECT_NEAR(a.rre_mean_deg, 0.0, 1e-6);
  EXPECT_NEAR(a.rte_mean_m, 0.0, 1e-9);
  EXPECT_NEAR(a.thresholds[0].score_percent, 100.0 * 121.0 / 144.0, 1e-9);
  EXPECT_EQ(report.poses[1].num_recovered, 0);

  std::map<std::string, core::Sim3d> sims;
  for (const auto& s : report.poses) {
    if (s.num_recovered > 0) sims[s.name] = s.est_to_gt;
  }
  std::vector<ReconSequenceInput> inputs = {
      {"seqA", showme / "seqA" / "gt_mesh" / "ho" / "homesh.obj", true, find_sequence_mesh(est_dir, "seqA")},
      {"seqB", showme / "seqB" / "gt_mesh" / "ho" / "homesh.obj", true, find_sequence_mesh(est_dir, "seqB")}};
  ReconEvalOptions o;
  o.num_samples = 20000;
  run_recon_evaluation(inputs, o, sims, report);
  ASSERT_EQ(report.recons.size(), 2u);
  EXPECT_TRUE(report.recons[0].has_mesh);
  EXPECT_DOUBLE_EQ(report.recons[0].fscore_percent, 100.0);
  EXPECT_LT(report.recons[0].accuracy_cm, 0.1);
  EXPECT_FALSE(report.recons[1].has_mesh);
  EXPECT_DOUBLE_EQ(aggregate_reconstructions(report.recons).reconstruction_rate_percent, 50.0);

  write_report(report, root / "out");
  const auto sims_back = read_pose_similarities(root / "out" / "results.json");
  ASSERT_EQ(sims_back.count("seqA"), 1u);
  EXPECT_NEAR(sims_back.at("seqA").scale, 0.5, 1e-9);
  EXPECT_EQ(sims_back.count("seqB"), 0u);
  fs::remove_all(root);
}

}  // namespace
}  // namespace host3r::eval
