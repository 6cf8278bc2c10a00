// HO3D meta pickles and depth PNGs on a fixture folder built at test time: the pickles are
// written by /usr/bin/python3 with numpy (tools/make_ho3d_fixture.py: protocols 2 and 4, a
// Python 2 opcode stream, None fields), the depth PNG by core/io.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <cstdlib>
#include <filesystem>

#include "core/io/image.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "eval/ho3d.h"
#include "eval/pose_eval_run.h"

#ifndef HOST3R_EVAL_TOOLS_DIR
#error "HOST3R_EVAL_TOOLS_DIR must name eval/tools"
#endif

namespace host3r::eval {
namespace {

namespace fs = std::filesystem;

class Ho3dFixture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / fmt::format("host3r_eval_ho3d_{}", ::getpid());
    fs::remove_all(root_);
    seq_ = root_ / "train" / "MC1";
    fs::create_directories(seq_ / "rgb");
    fs::create_directories(seq_ / "depth");
    for (int k = 0; k < 4; ++k) core::write_file_atomic(seq_ / "rgb" / fmt::format("{:04d}.jpg", k), "jpg");
    const std::string cmd = fmt::format("/usr/bin/python3 {}/make_ho3d_fixture.py '{}'", HOST3R_EVAL_TOOLS_DIR, seq_.string());
    status_ = std::system(cmd.c_str());
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  void SetUp() override { ASSERT_EQ(status_, 0) << "the fixture script failed (needs /usr/bin/python3 with numpy)"; }

  static Eigen::Vector3d rot(int k) { return {0.1 * (k + 1), -0.2, 0.3}; }
  static Eigen::Vector3d trans(int k) { return {0.02 * k, -0.05, -0.5 - 0.01 * k}; }
  static Eigen::Matrix3d cam() {
    Eigen::Matrix3d c;
    c << 614.627, 0.0, 320.262, 0.0, 614.101, 238.469, 0.0, 0.0, 1.0;
    return c;
  }

  static inline fs::path root_, seq_;
  static inline int status_ = -1;
};

TEST_F(Ho3dFixture, Protocol2Float32WithColumnRotation) {
  const Ho3dMeta m = read_ho3d_meta(seq_ / "meta" / "0000.pkl");
  EXPECT_TRUE(m.has_object_pose);
  EXPECT_LT((m.cam_mat - cam()).norm(), 1e-4);  // float32
  EXPECT_LT((m.obj_rot - rot(0)).norm(), 1e-7);
  EXPECT_LT((m.obj_trans - trans(0)).norm(), 1e-7);
  EXPECT_EQ(m.obj_name, "006_mustard_bottle");
  ASSERT_EQ(m.hand_pose.size(), 48u);
  EXPECT_NEAR(m.hand_pose[47], 0.47, 1e-6);
  ASSERT_EQ(m.hand_beta.size(), 10u);
  EXPECT_NEAR(m.hand_beta[0], -0.5, 1e-7);
  EXPECT_NEAR(m.hand_trans.z(), -0.45, 1e-7);
  ASSERT_EQ(m.hand_joints3d.size(), 21u);
  EXPECT_NEAR(m.hand_joints3d[20].z(), 0.062, 1e-7);
}

TEST_F(Ho3dFixture, Protocol4Float64AndPythonLists) {
  const Ho3dMeta m = read_ho3d_meta(seq_ / "meta" / "0001.pkl");
  EXPECT_LT((m.cam_mat - cam()).norm(), 1e-12);
  EXPECT_LT((m.obj_rot - rot(1)).norm(), 1e-15);
  EXPECT_LT((m.obj_trans - trans(1)).norm(), 1e-15);
  ASSERT_EQ(m.hand_beta.size(), 10u);
  EXPECT_NEAR(m.hand_beta[9], 0.4, 1e-15);
}

TEST_F(Ho3dFixture, NoneFieldsOfTheEvaluationSplit) {
  const Ho3dMeta m = read_ho3d_meta(seq_ / "meta" / "0002.pkl");
  EXPECT_FALSE(m.has_object_pose);
  EXPECT_TRUE(m.hand_pose.empty());
  EXPECT_TRUE(m.hand_beta.empty());
  ASSERT_EQ(m.hand_joints3d.size(), 1u);
  EXPECT_NEAR(m.hand_joints3d[0].z(), -0.4, 1e-15);
}

TEST_F(Ho3dFixture, Python2Pickle) {
  const Ho3dMeta m = read_ho3d_meta(seq_ / "meta" / "0003.pkl");
  EXPECT_TRUE(m.has_object_pose);
  EXPECT_LT((m.cam_mat - cam()).norm(), 1e-12);
  EXPECT_LT((m.obj_rot - rot(3)).norm(), 1e-15);
  EXPECT_LT((m.obj_trans - trans(3)).norm(), 1e-15);
  EXPECT_EQ(m.obj_name, "006_mustard_bottle");
}

TEST_F(Ho3dFixture, SequenceGtPosesAreTheFlippedObjectPoses) {
  ASSERT_TRUE(is_ho3d_sequence(seq_));
  const auto poses = read_gt_poses(seq_);  // through the generic GT entry point
  ASSERT_EQ(poses.size(), 3u);             // frame 2 has no object pose
  EXPECT_EQ(poses[0].id, 0);
  EXPECT_EQ(poses[1].id, 1);
  EXPECT_EQ(poses[2].id, 3);
  for (size_t i = 0; i < poses.size(); ++i) {
    const int k = static_cast<int>(poses[i].id);
    // X_cv = diag(1,-1,-1) (R X + t): the object origin sits at (tx, -ty, -tz) in the camera, so
    // the camera centre in the object frame is -R_cv^T t_cv.
    const Eigen::Matrix3d r_gl = Eigen::AngleAxisd(rot(k).norm(), rot(k).normalized()).toRotationMatrix();
    const Eigen::Matrix3d r_cv = Eigen::Vector3d(1, -1, -1).asDiagonal() * r_gl;
    const Eigen::Vector3d t_cv(trans(k).x(), -trans(k).y(), -trans(k).z());
    const Eigen::Vector3d centre = -r_cv.transpose() * t_cv;
    EXPECT_LT((poses[i].world_from_cam.topRightCorner<3, 1>() - centre).norm(), 1e-6) << k;
    EXPECT_LT((poses[i].world_from_cam.topLeftCorner<3, 3>() - r_cv.transpose()).norm(), 1e-6) << k;
    EXPECT_GT(t_cv.z(), 0.0);  // in front of the OpenCV camera
  }
}

TEST_F(Ho3dFixture, DepthPngDecodes) {
  core::ImageU8 png(3, 2, 3, 0);
  png.at(0, 0, 0) = 200, png.at(0, 0, 1) = 3;   // 968 units
  png.at(2, 1, 0) = 255, png.at(2, 1, 1) = 31;  // 8191 units
  png.at(1, 0, 2) = 99;                         // blue is ignored
  core::write_image(seq_ / "depth" / "0000.png", png);
  const Ho3dDepth d = read_ho3d_depth(seq_ / "depth" / "0000.png");
  ASSERT_EQ(d.width, 3);
  ASSERT_EQ(d.height, 2);
  EXPECT_FLOAT_EQ(d.metres[0], static_cast<float>(968 * kHo3dDepthScale));
  EXPECT_FLOAT_EQ(d.metres[5], static_cast<float>(8191 * kHo3dDepthScale));
  EXPECT_EQ(d.metres[1], 0.0f);
  core::write_image(seq_ / "depth" / "grey.png", core::ImageU8(2, 2, 1, 7));
  EXPECT_THROW(read_ho3d_depth(seq_ / "depth" / "grey.png"), core::InputError);
}

TEST_F(Ho3dFixture, MalformedMetaNamesFileAndKey) {
  core::write_file_atomic(seq_ / "meta_bad.pkl", "");
  const std::string cmd = fmt::format(
      "/usr/bin/python3 -c \"import pickle, numpy as np; "
      "pickle.dump({{'camMat': np.eye(3), 'objRot': np.zeros(4), 'objTrans': np.zeros(3)}}, open('{}', 'wb'), protocol=2)\"",
      (seq_ / "meta_bad.pkl").string());
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  try {
    read_ho3d_meta(seq_ / "meta_bad.pkl");
    ADD_FAILURE() << "expected InputError";
  } catch (const core::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("meta_bad.pkl"), std::string::npos) << what;
    EXPECT_NE(what.find("'objRot'"), std::string::npos) << what;
    EXPECT_NE(what.find("expected 3"), std::string::npos) << what;
  }
  fs::remove(seq_ / "meta_bad.pkl");
}

}  // namespace
}  // namespace host3r::eval
