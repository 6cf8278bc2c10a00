#include "core/geometry/rigid3.h"

#include "core/geometry/sim3.h"
#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/rng.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace host3r::core {
namespace {

// Scalar loop: GCC 12 warns falsely inside Eigen's AVX-512 reductions of 4x4 matrices.
double max_abs_diff(const Eigen::Matrix4d& a, const Eigen::Matrix4d& b) {
  double m = 0.0;
  for (int i = 0; i < 16; ++i) m = std::max(m, std::abs(a.data()[i] - b.data()[i]));
  return m;
}

Rigid3d random_rigid(Rng& rng) {
  return {so3::random_rotation(rng), Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal())};
}

TEST(Rigid3, ComposeByDirectionAndInverse) {
  Rng rng(11);
  const Rigid3d cam_from_obj = random_rigid(rng);
  const Rigid3d obj_from_world = random_rigid(rng);
  const Rigid3d cam_from_world = cam_from_obj * obj_from_world;
  const Eigen::Vector3d x_world(0.3, -1.2, 2.0);
  EXPECT_LT((cam_from_world * x_world - cam_from_obj * (obj_from_world * x_world)).norm(), 1e-14);
  const Rigid3d world_from_cam = cam_from_world.inverse();
  EXPECT_LT(max_abs_diff((world_from_cam * cam_from_world).matrix(), Eigen::Matrix4d::Identity()), 1e-14);
  // The camera centre in world coordinates maps to the camera origin.
  EXPECT_LT((cam_from_world * cam_from_world.target_origin_in_source()).norm(), 1e-14);
  EXPECT_LT((world_from_cam.translation - cam_from_world.target_origin_in_source()).norm(), 1e-15);
  Eigen::Matrix3Xd pts = Eigen::Matrix3Xd::Random(3, 5);
  const Eigen::Matrix3Xd moved = cam_from_world * pts;
  for (int i = 0; i < 5; ++i)
    EXPECT_LT((moved.col(i) - cam_from_world * Eigen::Vector3d(pts.col(i))).norm(), 1e-15);
}

TEST(Rigid3, RowMajorRoundTrip) {
  Rng rng(12);
  const Rigid3d t = random_rigid(rng);
  const std::array<double, 16> rm = t.to_row_major();
  EXPECT_EQ(rm[3], t.translation.x());  // row 0, column 3
  EXPECT_EQ(rm[4], t.rotation(1, 0));
  EXPECT_EQ(rm[15], 1.0);
  const Rigid3d back = rigid3_from_row_major(rm, "test");
  EXPECT_EQ(back.rotation, t.rotation);
  EXPECT_EQ(back.translation, t.translation);
  EXPECT_EQ(t.matrix3x4().rightCols<1>(), t.translation);
}

TEST(Rigid3, BadMatricesNameTheSource) {
  std::array<double, 16> m = Rigid3d().to_row_major();
  m[0] = 2.0;
  try {
    rigid3_from_row_major(m, "poses.json: frames[3]");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("poses.json: frames[3]"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("rotation"), std::string::npos);
  }
  m = Rigid3d().to_row_major();
  m[14] = 0.5;
  EXPECT_THROW(rigid3_from_row_major(m, "x"), InputError);
  EXPECT_THROW(rigid3_from_row_major(std::span<const double>(m.data(), 12), "x"), InputError);
  m = Rigid3d().to_row_major();
  m[0] = m[5] = m[10] = -1.0;  // -I: orthonormal, det -1
  EXPECT_THROW(rigid3_from_row_major(m, "x"), InputError);
  m[10] = 1.0;  // diag(-1, -1, 1) is a rotation
  EXPECT_NO_THROW(rigid3_from_row_major(m, "x"));
}

TEST(Sim3, ComposeInverseApply) {
  Rng rng(13);
  const Sim3d c_from_b(1.7, so3::random_rotation(rng), Eigen::Vector3d(1, 2, 3));
  const Sim3d b_from_a(0.4, so3::random_rotation(rng), Eigen::Vector3d(-1, 0.5, 0));
  const Sim3d c_from_a = c_from_b * b_from_a;
  const Eigen::Vector3d x(0.2, 0.1, -0.7);
  EXPECT_LT((c_from_a * x - c_from_b * (b_from_a * x)).norm(), 1e-14);
  EXPECT_LT(max_abs_diff(c_from_a.matrix(), c_from_b.matrix() * b_from_a.matrix()), 1e-14);
  EXPECT_LT(max_abs_diff((c_from_a.inverse() * c_from_a).matrix(), Eigen::Matrix4d::Identity()), 1e-14);
  const Eigen::Matrix3Xd pts = Eigen::Matrix3Xd::Random(3, 4);
  EXPECT_LT(((c_from_a * pts).col(2) - c_from_a * Eigen::Vector3d(pts.col(2))).norm(), 1e-15);
}

TEST(Sim3, TransformPoseKeepsProjections) {
  // A camera sees the same normalised image coordinates of a point before and after both the
  // point and the camera are moved by a similarity.
  Rng rng(14);
  const Sim3d b_from_a(2.5, so3::random_rotation(rng), Eigen::Vector3d(0.3, -0.2, 1.0));
  const Rigid3d cam_from_a = random_rigid(rng);
  const Rigid3d cam_from_b = b_from_a.transform_pose(cam_from_a);
  const Eigen::Vector3d x_a(0.1, 0.4, 0.9);
  const Eigen::Vector3d p1 = cam_from_a * x_a;
  const Eigen::Vector3d p2 = cam_from_b * (b_from_a * x_a);
  EXPECT_LT((p2 - 2.5 * p1).norm(), 1e-13);
}

}  // namespace
}  // namespace host3r::core
