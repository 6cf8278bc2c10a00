// The synthetic-sequence reader and `eval run`-style evaluation of a `host3r datagen sequence`
// folder (fixture built here in that layout) against an estimate in the `host3r infer` layout.
#include "eval/synthetic.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <fstream>

#include "core/io/mesh_io.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "eval/pose_eval_run.h"
#include "eval/recon_eval_run.h"

namespace host3r::eval {
namespace {

namespace fs = std::filesystem;

core::TriangleMesh tetra_mesh() {
  core::TriangleMesh m;
  m.vertices = {{0.05f, 0.f, 0.f}, {-0.03f, 0.04f, 0.01f}, {-0.02f, -0.05f, 0.02f}, {0.f, 0.f, 0.07f}};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  return m;
}

struct Fixture {
  fs::path root, seq, infer, recon;
  std::vector<core::FramePose> gt;
  core::Sim3d est_from_gt;
};

// GT: 10 frames turning about the object; estimate: world = first camera, scale 0.3, frame 6
// failed (omitted and listed in "failed").
Fixture make_fixture(const std::string& tag) {
  Fixture f;
  f.root = fs::temp_directory_path() / fmt::format("host3r_eval_synth_{}_{}", tag, ::getpid());
  fs::remove_all(f.root);
  f.seq = f.root / "seq_0007";
  f.infer = f.root / "infer";
  f.recon = f.root / "recon";
  for (const char* d : {"rgb", "gt_mesh/ho"}) fs::create_directories(f.seq / d);
  fs::create_directories(f.infer);
  fs::create_directories(f.recon);
  for (int i = 0; i < 10; ++i) {
    const double a = 2 * M_PI * i / 10;
    Eigen::Matrix4d obj_from_cam = Eigen::Matrix4d::Identity();
    obj_from_cam.topLeftCorner<3, 3>() = Eigen::AngleAxisd(a, Eigen::Vector3d(0.1, 1, 0).normalized()).toRotationMatrix();
    obj_from_cam.topRightCorner<3, 1>() = obj_from_cam.topLeftCorner<3, 3>() * Eigen::Vector3d(0, 0, -0.45);
    f.gt.push_back({i, obj_from_cam});
    std::ofstream(f.seq / "rgb" / fmt::format("{:010d}.png", i)) << "png";
  }
  core::write_poses_json(f.seq / "poses.json", f.gt);
  core::write_file_atomic(f.seq / "intrinsics.json",
                          R"({"width": 96, "height": 72, "fx": 110.5, "fy": 110.5, "cx": 48, "cy": 36,)"
                          R"( "K": [[110.5, 0, 48], [0, 110.5, 36], [0, 0, 1]]})");
  core::write_file_atomic(f.seq / "sequence.json", R"({"format": "host3r.mv_obman.sequence", "seed": 7})");
  core::save_mesh(f.seq / "gt_mesh" / "ho" / "homesh.obj", tetra_mesh());

  // est_world = first GT camera frame, scaled: est_from_gt = S(0.3) * inv(T_gt[0]).
  const Eigen::Matrix4d cam0_from_obj = f.gt[0].world_from_cam.inverse();
  f.est_from_gt = core::Sim3d(0.3, cam0_from_obj.topLeftCorner<3, 3>(), 0.3 * cam0_from_obj.topRightCorner<3, 1>());
  std::vector<core::FramePose> est;
  for (const auto& g : f.gt) {
    if (g.id == 6) continue;
    core::FramePose p{g.id, Eigen::Matrix4d::Identity()};
    p.world_from_cam.topLeftCorner<3, 3>() = f.est_from_gt.rotation * g.world_from_cam.topLeftCorner<3, 3>();
    p.world_from_cam.topRightCorner<3, 1>() = f.est_from_gt * Eigen::Vector3d(g.world_from_cam.topRightCorner<3, 1>());
    est.push_back(p);
  }
  core::write_poses_json(f.infer / "poses.json", est);
  core::TriangleMesh pred = tetra_mesh();
  for (auto& v : pred.vertices) v = (f.est_from_gt * Eigen::Vector3d(v.cast<double>())).cast<float>();
  core::save_mesh(f.recon / "mesh.ply", pred);
  return f;
}

TEST(Synthetic, ReadsTheDatagenSequenceLayout) {
  const Fixture f = make_fixture("read");
  ASSERT_TRUE(is_synthetic_sequence(f.seq));
  const GtSequence s = read_gt_sequence(f.seq);
  EXPECT_EQ(s.layout, GtLayout::kSynthetic);
  EXPECT_EQ(s.name, "seq_0007");
  EXPECT_FALSE(s.mesh_in_showme_units);
  EXPECT_EQ(s.intrinsics.width, 96);
  EXPECT_EQ(s.intrinsics.height, 72);
  EXPECT_DOUBLE_EQ(s.intrinsics.fx, 110.5);
  EXPECT_DOUBLE_EQ(s.intrinsics.cy, 36.0);
  ASSERT_EQ(s.gt_poses.size(), 10u);
  EXPECT_EQ(s.rgb_frames.size(), 10u);
  EXPECT_TRUE(s.gt_poses[3].world_from_cam.isApprox(f.gt[3].world_from_cam, 1e-9));
  EXPECT_EQ(s.ho_mesh_path, f.seq / "gt_mesh" / "ho" / "homesh.obj");
  EXPECT_EQ(list_gt_sequences(f.root), std::vector<std::string>{"seq_0007"});
  EXPECT_EQ(*resolve_estimate_poses(f.infer.string()), f.infer / "poses.json");
  EXPECT_EQ(*resolve_estimate_mesh(f.recon.string()), f.recon / "mesh.ply");
  EXPECT_FALSE(resolve_estimate_poses("-").has_value());
  EXPECT_THROW(resolve_estimate_mesh(f.infer.string()), core::InputError);
  fs::remove_all(f.root);
}

TEST(Synthetic, MalformedFilesNameFileAndKey) {
  const Fixture f = make_fixture("bad");
  core::write_file_atomic(f.seq / "intrinsics.json", R"({"width": 96, "height": 72, "fx": 0, "fy": 1, "cx": 1, "cy": 1})");
  try {
    read_synthetic_sequence(f.seq);
    ADD_FAILURE() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("intrinsics.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("'fx'"), std::string::npos) << e.what();
  }
  core::write_file_atomic(f.seq / "sequence.json", R"({"format": "something.else"})");
  EXPECT_FALSE(is_synthetic_sequence(f.seq));
  EXPECT_THROW(read_synthetic_sequence(f.seq), core::InputError);
  fs::remove_all(f.root);
}

TEST(Synthetic, InferLayoutEstimateOfASimilarityScoresZeroAndTheMissedFrameCounts) {
  const Fixture f = make_fixture("run");
  const GtSequence seq = read_gt_sequence(f.seq);
  EvalReport report = run_pose_evaluation({{seq.name, f.seq, resolve_estimate_poses(f.infer.string())}},
                                          PoseEvalOptions{}, "test");
  ASSERT_EQ(report.poses.size(), 1u);
  const auto& p = report.poses[0];
  EXPECT_EQ(p.num_gt_frames, 10);
  EXPECT_EQ(p.num_recovered, 9);
  EXPECT_EQ(p.missing_ids, std::vector<int64_t>{6});
  EXPECT_NEAR(p.rre_mean_deg, 0.0, 1e-6);
  EXPECT_NEAR(p.rte_mean_m, 0.0, 1e-9);
  EXPECT_NEAR(p.abs_rot_mean_deg, 0.0, 1e-6);
  for (const auto& t : p.thresholds) EXPECT_NEAR(t.score_percent, 81.0, 1e-9);  // 9^2 / 10^2
  EXPECT_NEAR(p.est_to_gt.scale, 1.0 / 0.3, 1e-9);

  std::map<std::string, core::Sim3d> sims{{seq.name, p.est_to_gt}};
  ReconEvalOptions o;
  o.num_samples = 20000;
  run_recon_evaluation({{seq.name, seq.ho_mesh_path, seq.mesh_in_showme_units, resolve_estimate_mesh(f.recon.string())}},
                       o, sims, report);
  ASSERT_EQ(report.recons.size(), 1u);
  EXPECT_DOUBLE_EQ(report.recons[0].fscore_percent, 100.0);
  EXPECT_LT(report.recons[0].accuracy_cm, 0.05);
  fs::remove_all(f.root);
}

}  // namespace
}  // namespace host3r::eval
