#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <filesystem>
#include <fstream>

#include "core/io/io_test_util.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "eval/ho3d.h"
#include "core/io/pose_file.h"
#include "eval/showme.h"

namespace host3r::eval {
namespace {

namespace fs = std::filesystem;

using core::testing::TempDir;

void write_text(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

Eigen::Matrix4d test_pose(int i) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.1 * i, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(0.1 * i, -0.2, 0.5);
  return m;
}

// Plain loop: GCC 12 warns (falsely, maybe-uninitialized) on Eigen's AVX-512 maxCoeff here.
double max_abs_diff(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  double m = 0;
  for (int k = 0; k < 16; ++k) m = std::max(m, std::abs(a(k / 4, k % 4) - b(k / 4, k % 4)));
  return m;
}

std::string savetxt(const Eigen::Matrix4d& m) {
  std::string s;
  for (int r = 0; r < 4; ++r) s += fmt::format("{:.18e} {:.18e} {:.18e} {:.18e}\n", m(r, 0), m(r, 1), m(r, 2), m(r, 3));
  return s;
}

TEST(ShowmeReader, ReadsFixtureSequence) {
  TempDir tmp("eval_readers");
  const fs::path seq = tmp.path() / "20220705173214";
  for (int i = 0; i < 5; ++i) write_text(seq / "rgb" / fmt::format("{:010d}.png", i), "");
  // Poses for frames 0, 1, 3 only (fewer than RGB frames), one folder without f_trans.txt.
  for (int i : {0, 1, 3}) write_text(seq / "icp_res" / fmt::format("{:010d}", i) / "f_trans.txt", savetxt(test_pose(i)));
  fs::create_directories(seq / "icp_res" / fmt::format("{:010d}", 4));
  write_text(seq / "registration.json", R"({"object_pose": [[1,0,0,0.1],[0,1,0,0],[0,0,1,0],[0,0,0,1]]})");
  fs::create_directories(tmp.path() / "not_a_sequence");

  EXPECT_EQ(list_showme_sequences(tmp.path()), std::vector<std::string>{"20220705173214"});
  const auto s = read_showme_sequence(seq);
  EXPECT_EQ(s.id, "20220705173214");
  EXPECT_EQ(s.rgb_frames, (std::vector<int64_t>{0, 1, 2, 3, 4}));
  ASSERT_EQ(s.gt_poses.size(), 3u);
  EXPECT_EQ(s.gt_poses[2].id, 3);
  EXPECT_LT(max_abs_diff(s.gt_poses[2].world_from_cam, test_pose(3)), 1e-12);
  ASSERT_TRUE(s.object_pose.has_value());
  EXPECT_DOUBLE_EQ((*s.object_pose)(0, 3), 0.1);
  EXPECT_EQ(s.rgb_path(3), seq / "rgb" / "0000000003.png");
  EXPECT_EQ(s.pose_path(3), seq / "icp_res" / "0000000003" / "f_trans.txt");
  EXPECT_EQ(s.depth_path(3), seq / "depth" / "0000000003.xyz.npz");
  EXPECT_EQ(s.ho_mesh_path(), seq / "gt_mesh" / "ho" / "homesh.obj");
  // The projection rule: K * inv(f_trans)[:3] * X puts the camera centre at f_trans's translation.
  const Eigen::Matrix4d cam_from_obj = s.gt_poses[1].world_from_cam.inverse();
  const Eigen::Vector4d centre = s.gt_poses[1].world_from_cam.col(3);
  EXPECT_LT((cam_from_obj * centre).head<3>().norm(), 1e-12);
  EXPECT_NEAR(s.intrinsics.k()(0, 2), 653.768, 1e-12);
}

TEST(ShowmeReader, MalformedPoseFileNamesTheFile) {
  TempDir tmp("eval_readers");
  const fs::path seq = tmp.path() / "seq";
  write_text(seq / "icp_res" / "0000000000" / "f_trans.txt", "1 0 0 0\n0 1 0 0\n0 0 1\n");
  try {
    read_showme_sequence(seq);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("f_trans.txt"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("16 numbers"), std::string::npos) << e.what();
  }
  Eigen::Matrix4d scaled = test_pose(1);
  scaled.topLeftCorner<3, 3>() *= 2.0;
  write_text(seq / "icp_res" / "0000000000" / "f_trans.txt", savetxt(scaled));
  EXPECT_THROW(read_showme_sequence(seq), core::InputError);
  EXPECT_THROW(read_showme_sequence(tmp.path() / "missing"), core::InputError);
}

TEST(ShowmeReader, MillimetreMeshesAreRescaled) {
  core::TriangleMesh mm;
  mm.vertices = {{0, 0, 0}, {120, 0, 0}, {0, 80, 30}};
  mm.faces = {{0, 1, 2}};
  EXPECT_DOUBLE_EQ(showme_rescale_mesh(mm), 1e-3);
  EXPECT_NEAR(mm.vertices[1].x(), 0.12f, 1e-7);
  core::TriangleMesh m = mm;
  EXPECT_DOUBLE_EQ(showme_rescale_mesh(m), 1.0);
  EXPECT_EQ(m.vertices[1], mm.vertices[1]);
}

TEST(PoseFile, RoundTripAndBothConventions) {
  TempDir tmp("eval_readers");
  std::vector<core::FramePose> poses = {{7, test_pose(1)}, {3, test_pose(2)}};
  core::write_poses_json(tmp.path() / "p.json", poses);
  const auto back = core::read_poses_json(tmp.path() / "p.json");
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].id, 7);
  EXPECT_LT(max_abs_diff(back[1].world_from_cam, poses[1].world_from_cam), 1e-12);

  const Eigen::Matrix4d c = test_pose(3).inverse();
  std::string flat;
  for (int k = 0; k < 16; ++k) flat += fmt::format("{}{:.17g}", k ? ", " : "", c(k / 4, k % 4));
  const auto parsed = core::parse_poses_json(fmt::format(R"({{"frames": [{{"id": "0000000042", "cam_from_obj": [{}]}}]}})", flat), "t");
  ASSERT_EQ(parsed.size(), 1u);
  EXPECT_EQ(parsed[0].id, 42);
  EXPECT_LT(max_abs_diff(parsed[0].world_from_cam, test_pose(3)), 1e-12);
}

TEST(PoseFile, BadInputsAreInputErrors) {
  const std::string eye = "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";
  EXPECT_THROW(core::parse_poses_json("{", "t"), core::InputError);
  EXPECT_THROW(core::parse_poses_json(R"({"poses": []})", "t"), core::InputError);
  EXPECT_THROW(core::parse_poses_json(R"({"frames": [{"id": 1}]})", "t"), core::InputError);
  EXPECT_THROW(core::parse_poses_json(R"({"frames": [{"id": "x1", "world_from_cam": )" + eye + "}]}", "t"), core::InputError);
  EXPECT_THROW(core::parse_poses_json(R"({"frames": [{"id": 1, "world_from_cam": )" + eye + R"(, "cam_from_obj": )" + eye + "}]}", "t"),
               core::InputError);
  EXPECT_THROW(core::parse_poses_json(R"({"frames": [{"id": 1, "world_from_cam": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]})", "t"),
               core::InputError);
  EXPECT_THROW(core::parse_poses_json(R"({"frames": [{"id": 1, "world_from_cam": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]}]})", "t"),
               core::InputError);
  EXPECT_THROW(core::parse_poses_json(R"({"frames": [{"id": 1, "world_from_cam": )" + eye + R"(}, {"id": 1, "world_from_cam": )" + eye + "}]}", "t"),
               core::InputError);
  try {
    core::parse_poses_json(R"({"frames": [{"id": 1, "world_from_cam": [1, 2, 3]}]})", "poses.json");
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("poses.json: frames[0].world_from_cam"), std::string::npos) << e.what();
  }
}

TEST(Ho3dReader, ListsFixtureFrames) {
  TempDir tmp("eval_readers");
  const fs::path seq = tmp.path() / "train" / "ABF10";
  write_text(seq / "rgb" / "0000.png", "");
  write_text(seq / "rgb" / "0002.jpg", "");
  write_text(seq / "rgb" / "0001.png", "");
  write_text(seq / "rgb" / "notes.txt", "");
  const auto frames = list_ho3d_frames(tmp.path(), "train", "ABF10");
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[2].id, 2);
  EXPECT_EQ(frames[2].rgb, seq / "rgb" / "0002.jpg");
  EXPECT_EQ(frames[1].depth, seq / "depth" / "0001.png");
  EXPECT_EQ(frames[1].meta, seq / "meta" / "0001.pkl");
  EXPECT_EQ(list_ho3d_sequences(tmp.path(), "train"), std::vector<std::string>{"ABF10"});
  EXPECT_THROW(list_ho3d_frames(tmp.path(), "test", "ABF10"), core::InputError);
  EXPECT_THROW(list_ho3d_frames(tmp.path(), "train", "MISSING"), core::InputError);
  EXPECT_EQ(ho3d_object_mesh_path("/m", "003_cracker_box"), fs::path("/m/003_cracker_box/textured_simple.obj"));
}

TEST(Ho3dReader, DepthDecodingFormula) {
  // Two RGB pixels: (R, G) = (0, 0) -> 0 m; (200, 3) -> (200 + 768) * scale.
  const std::vector<uint8_t> rgb = {0, 0, 9, 200, 3, 77};
  const auto d = decode_ho3d_depth(rgb, 2, 1, 3);
  EXPECT_EQ(d[0], 0.0f);
  EXPECT_FLOAT_EQ(d[1], static_cast<float>(968 * 0.00012498664727900177));
  const std::vector<uint8_t> rgba = {255, 255, 0, 255};
  EXPECT_FLOAT_EQ(decode_ho3d_depth(rgba, 1, 1, 4)[0], static_cast<float>(65535 * 0.00012498664727900177));
  EXPECT_THROW(decode_ho3d_depth(rgb, 3, 1, 3), core::InputError);
  EXPECT_THROW(decode_ho3d_depth(rgb, 3, 1, 2), core::InputError);
}

TEST(Ho3dReader, OpenGlPoseBecomesOpenCv) {
  Ho3dMeta meta;
  meta.obj_rot = Eigen::Vector3d(0, 0.3, 0);
  meta.obj_trans = Eigen::Vector3d(0.05, 0.02, -0.6);  // in front of a GL camera (looks down -z)
  const Eigen::Matrix4d c = ho3d_cam_from_obj(meta);
  // The object origin lands at (x, -y, -z) = (0.05, -0.02, 0.6): in front of the OpenCV camera.
  EXPECT_LT((c.topRightCorner<3, 1>() - Eigen::Vector3d(0.05, -0.02, 0.6)).norm(), 1e-15);
  const Eigen::Matrix3d r_gl = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Vector3d x_obj(0.01, 0.02, 0.03);
  const Eigen::Vector3d x_gl = r_gl * x_obj + meta.obj_trans;
  const Eigen::Vector3d x_cv = c.topLeftCorner<3, 3>() * x_obj + c.topRightCorner<3, 1>();
  EXPECT_LT((x_cv - Eigen::Vector3d(x_gl.x(), -x_gl.y(), -x_gl.z())).norm(), 1e-15);
  const Eigen::Matrix3d r_cv = c.topLeftCorner<3, 3>();
  EXPECT_NEAR(r_cv.determinant(), 1.0, 1e-12);
  EXPECT_LT(max_abs_diff(opengl_to_opencv(opengl_to_opencv(c)), c), 1e-15);
  const core::FramePose p = ho3d_gt_pose(5, meta);
  EXPECT_LT(max_abs_diff(p.world_from_cam * c, Eigen::Matrix4d::Identity()), 1e-12);
}

}  // namespace
}  // namespace host3r::eval
