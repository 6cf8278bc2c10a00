// COLMAP text models (fixture files written here) and their conversion to frame poses.
#include "eval/colmap_model.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "core/util/check.h"
#include "core/util/fs.h"
#include "eval/pose_metrics.h"

namespace host3r::eval {
namespace {

namespace fs = std::filesystem;

class ColmapModelTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fmt::format("host3r_eval_colmap_{}_{}", ::getpid(),
                                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  void write(const char* name, const std::string& text) { core::write_file_atomic(dir_ / name, text); }
  fs::path dir_;
};

// A rotation of 90 degrees about z: q = (cos 45, 0, 0, sin 45).
constexpr const char* kImages =
    "# Image list with two lines of data per image:\n"
    "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n"
    "#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
    "# Number of images: 2, mean observations per image: 1\n"
    "1 0.7071067811865476 0 0 0.7071067811865476 0.1 0.2 0.3 1 0000000012.png\n"
    "10.5 20.5 7 30 40 -1\n"
    "2 1 0 0 0 0 0 1 1 0000000003.png\n"
    "\n";

TEST_F(ColmapModelTest, ReadsTextModelAndConvertsCamFromWorld) {
  write("cameras.txt", "# Camera list\n1 SIMPLE_RADIAL 320 240 301.5 160.25 119.75 0.01\n");
  write("images.txt", kImages);
  write("points3D.txt", "# 3D point list\n7 0.5 -0.25 2 255 128 0 0.8 1 0\n");
  const ColmapModel m = read_colmap_text_model(dir_);
  ASSERT_EQ(m.cameras.size(), 1u);
  const ColmapCamera& c = m.cameras.at(1);
  EXPECT_EQ(c.model, "SIMPLE_RADIAL");
  EXPECT_EQ(c.width, 320);
  EXPECT_DOUBLE_EQ(c.fx(), 301.5);
  EXPECT_DOUBLE_EQ(c.fy(), 301.5);
  EXPECT_DOUBLE_EQ(c.cx(), 160.25);
  EXPECT_DOUBLE_EQ(c.cy(), 119.75);
  ASSERT_EQ(m.images.size(), 2u);  // the empty POINTS2D line of image 2 is not an image
  ASSERT_EQ(m.points.size(), 1u);
  EXPECT_EQ(m.points[0].rgb[1], 128);
  EXPECT_DOUBLE_EQ(m.points[0].xyz.z(), 2.0);

  const ColmapPoses p = colmap_frame_poses(m);
  ASSERT_EQ(p.poses.size(), 2u);
  EXPECT_EQ(p.poses[0].id, 3);
  EXPECT_EQ(p.poses[1].id, 12);
  // Image 1: cam_from_world = [Rz(90) | t]; the camera centre is -R^T t.
  const Eigen::Matrix3d rz = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d t(0.1, 0.2, 0.3);
  EXPECT_LT((p.poses[1].world_from_cam.topLeftCorner<3, 3>() - rz.transpose()).norm(), 1e-12);
  EXPECT_LT((p.poses[1].world_from_cam.topRightCorner<3, 1>() - (-rz.transpose() * t)).norm(), 1e-12);
  // A world point X maps to R X + t in the camera: check with the pose's inverse.
  const Eigen::Vector3d x(0.3, -0.4, 2.0);
  const Eigen::Vector4d xc = p.poses[1].world_from_cam.inverse() * x.homogeneous();
  EXPECT_LT((xc.head<3>() - (rz * x + t)).norm(), 1e-12);
  EXPECT_LT((p.poses[0].world_from_cam.topRightCorner<3, 1>() - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);

  write_points_ply(dir_ / "points.ply", m.points);
  const std::string ply = core::read_file_text(dir_ / "points.ply");
  EXPECT_NE(ply.find("element vertex 1\n"), std::string::npos);
  EXPECT_NE(ply.find("\n0.5 -0.25 2 255 128 0\n"), std::string::npos);
}

TEST_F(ColmapModelTest, PinholeLayoutAndAUnknownModel) {
  ColmapCamera c{1, "PINHOLE", 64, 48, {100, 110, 31.5, 23.5}};
  EXPECT_DOUBLE_EQ(c.fy(), 110);
  EXPECT_DOUBLE_EQ(c.cx(), 31.5);
  EXPECT_DOUBLE_EQ(c.cy(), 23.5);
  ColmapCamera odd{2, "WEIRD", 64, 48, {1, 2, 3}};
  EXPECT_THROW(odd.cx(), core::InputError);
}

TEST_F(ColmapModelTest, MalformedLinesNameFileAndLine) {
  write("cameras.txt", "1 SIMPLE_PINHOLE 320 240 300 160 120\n");
  write("images.txt", "# c\n1 1 0 0 0 0 0 0 9 0000000001.png\n\n");
  write("points3D.txt", "");
  try {
    read_colmap_text_model(dir_);
    ADD_FAILURE() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("images.txt:2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("camera 9"), std::string::npos) << e.what();
  }
  write("images.txt", "1 1 0 0 0 0 0 0 1 0000000001.png\n\n");
  write("points3D.txt", "5 0 0 zero 1 2 3 0.1\n");
  try {
    read_colmap_text_model(dir_);
    ADD_FAILURE() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("points3D.txt:1"), std::string::npos) << e.what();
  }
}

TEST_F(ColmapModelTest, ASimilarityOfTheGtScoresZeroThroughThePoseMetrics) {
  // A COLMAP-style model of a GT trajectory in another similarity frame: the evaluator sees no error.
  std::vector<core::FramePose> gt;
  std::string images;
  const core::Sim3d colmap_from_gt(3.0, Eigen::AngleAxisd(1.1, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix(),
                                   Eigen::Vector3d(2, 0, -1));
  for (int i = 0; i < 8; ++i) {
    core::FramePose g{i, Eigen::Matrix4d::Identity()};
    g.world_from_cam.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.3 * i, Eigen::Vector3d::UnitY()).toRotationMatrix();
    g.world_from_cam.topRightCorner<3, 1>() = Eigen::Vector3d(0.4 * std::sin(0.3 * i), 0.01 * i, -0.4 * std::cos(0.3 * i));
    gt.push_back(g);
    if (i == 5) continue;  // not registered
    const Eigen::Matrix3d r_wc = colmap_from_gt.rotation * g.world_from_cam.topLeftCorner<3, 3>();
    const Eigen::Vector3d c = colmap_from_gt * Eigen::Vector3d(g.world_from_cam.topRightCorner<3, 1>());
    const Eigen::Quaterniond q(r_wc.transpose());
    const Eigen::Vector3d t = -(r_wc.transpose() * c);
    images += fmt::format("{} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} {:.17g} 1 {:010d}.png\n\n", i + 1, q.w(), q.x(),
                          q.y(), q.z(), t.x(), t.y(), t.z(), i);
  }
  write("cameras.txt", "1 SIMPLE_RADIAL 320 240 301.5 160 120 0\n");
  write("images.txt", images);
  write("points3D.txt", "");
  const auto est = colmap_frame_poses(read_colmap_text_model(dir_)).poses;
  ASSERT_EQ(est.size(), 7u);
  const auto r = evaluate_poses(gt, est);
  EXPECT_NEAR(r.rre_mean_deg, 0.0, 1e-6);
  EXPECT_NEAR(r.rte_mean_m, 0.0, 1e-9);
  EXPECT_NEAR(r.detection_rate_percent, 87.5, 1e-12);
  EXPECT_NEAR(r.thresholds[0].score_percent, 100.0 * 49.0 / 64.0, 1e-9);
}

}  // namespace
}  // namespace host3r::eval
