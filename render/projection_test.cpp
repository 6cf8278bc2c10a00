#include "render/projection.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace host3r::render {
namespace {

// Window coordinates (x_w, y_w, depth) of a camera-frame point, the way OpenGL computes them
// for a width x height viewport with glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE).
Eigen::Vector3d window_from_camera(const Eigen::Matrix4d& clip_from_cam, const Intrinsics& in, const Eigen::Vector3d& x) {
  const Eigen::Vector4d clip = clip_from_cam * x.homogeneous();
  const Eigen::Vector3d ndc = clip.head<3>() / clip.w();
  return {(ndc.x() + 1) * 0.5 * in.width, (ndc.y() + 1) * 0.5 * in.height, ndc.z()};
}

TEST(ClipFromCamera, PixelCentreMappingMatchesOpenCvProjection) {
  const Intrinsics in{640, 360, 612.5, 540.25, 301.7, 170.2};
  const double near = 0.05, far = 7.0;
  const Eigen::Matrix4d p = clip_from_camera(in, near, far);
  core::Rng rng(7, 0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d x(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(near, far));
    const Eigen::Vector2d uv = in.project(x);
    const Eigen::Vector3d win = window_from_camera(p, in, x);
    // Pixel u has its centre at window x = u + 0.5; row v = window row v (row 0 on top).
    EXPECT_NEAR(win.x(), uv.x() + 0.5, 1e-9);
    EXPECT_NEAR(win.y(), uv.y() + 0.5, 1e-9);
    EXPECT_NEAR(win.z(), near * (far - x.z()) / (x.z() * (far - near)), 1e-12);
  }
}

TEST(ClipFromCamera, ReversedDepthRange) {
  const Intrinsics in{100, 80, 100, 80, 50, 40};
  const Eigen::Matrix4d p = clip_from_camera(in, 0.1, 10.0);
  EXPECT_NEAR(window_from_camera(p, in, {0, 0, 0.1}).z(), 1.0, 1e-12);
  EXPECT_NEAR(window_from_camera(p, in, {0, 0, 10.0}).z(), 0.0, 1e-12);
  // Closer points get larger depth (GL_GREATER test).
  EXPECT_GT(window_from_camera(p, in, {0, 0, 1.0}).z(), window_from_camera(p, in, {0, 0, 1.01}).z());
}

TEST(ClipFromCamera, TopLeftAndBottomRightPixels) {
  const Intrinsics in{128, 96, 200, 150, 63.5, 47.5};
  const Eigen::Matrix4d p = clip_from_camera(in, 0.5, 2.0);
  const Eigen::Vector3d top_left = in.unproject({0, 0}, 1.0);
  const Eigen::Vector3d bottom_right = in.unproject({127, 95}, 1.0);
  EXPECT_NEAR(window_from_camera(p, in, top_left).x(), 0.5, 1e-12);
  EXPECT_NEAR(window_from_camera(p, in, top_left).y(), 0.5, 1e-12);
  EXPECT_NEAR(window_from_camera(p, in, bottom_right).x(), 127.5, 1e-12);
  EXPECT_NEAR(window_from_camera(p, in, bottom_right).y(), 95.5, 1e-12);
}

TEST(NearFar, EnclosesRangeAndClampsBehindCamera) {
  const auto [n, f] = near_far_from_depth_range(0.4, 0.9, 1e-3);
  EXPECT_LT(n, 0.4);
  EXPECT_GT(n, 0.39);
  EXPECT_GT(f, 0.9);
  EXPECT_LT(f, 0.92);
  const auto [n2, f2] = near_far_from_depth_range(-1.0, 3.0, 1e-3);
  EXPECT_EQ(n2, 1e-3);
  EXPECT_GT(f2, 3.0);
  const auto [n3, f3] = near_far_from_depth_range(-2.0, -1.0, 1e-3);
  EXPECT_EQ(n3, 0.0);
  EXPECT_EQ(f3, 0.0);
}

}  // namespace
}  // namespace host3r::render
