#include "core/geometry/camera.h"

#include "core/util/check.h"
#include "core/util/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace host3r::core {
namespace {

// Non-square pixels and an off-centre principal point.
PinholeCamera test_camera() { return {640, 480, 525.0, 610.0, 301.5, 257.25}; }

TEST(PinholeCamera, ProjectUnprojectRoundTrip) {
  const PinholeCamera cam = test_camera();
  Rng rng(31);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector2d uv(rng.uniform(-0.5, 639.5), rng.uniform(-0.5, 479.5));
    const double depth = rng.uniform(0.1, 10.0);
    const Eigen::Vector3d p = cam.unproject(uv, depth);
    EXPECT_DOUBLE_EQ(p.z(), depth);
    EXPECT_LT((cam.project(p) - uv).norm(), 1e-10);
    EXPECT_TRUE(cam.in_image(uv));
    // K-matrix form.
    const Eigen::Vector3d h = cam.K() * p;
    EXPECT_LT((h.head<2>() / h.z() - uv).norm(), 1e-10);
    EXPECT_LT((cam.K_inverse() * Eigen::Vector3d(uv.x() * depth, uv.y() * depth, depth) - p).norm(), 1e-12);
  }
  // Principal point projects from the optical axis; pixel (0, 0) centre is at integer coords.
  EXPECT_LT((cam.project(Eigen::Vector3d(0, 0, 2)) - Eigen::Vector2d(cam.cx, cam.cy)).norm(), 1e-15);
  EXPECT_FALSE(cam.in_image(Eigen::Vector2d(-0.6, 3)));
  EXPECT_FALSE(cam.in_image(Eigen::Vector2d(639.5, 3)));
}

TEST(PinholeCamera, JacobiansMatchCentralDifferences) {
  const PinholeCamera cam = test_camera();
  const Eigen::Vector3d p(0.3, -0.2, 1.7);
  const double h = 1e-6;
  Eigen::Matrix<double, 2, 3> jp;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
    jp.col(k) = (cam.project(p + e) - cam.project(p - e)) / (2 * h);
  }
  EXPECT_LT((jp - cam.project_jacobian_point(p)).cwiseAbs().maxCoeff(), 1e-6);
  Eigen::Matrix<double, 2, 4> ji;
  for (int k = 0; k < 4; ++k) {
    PinholeCamera a = cam, b = cam;
    double* pa[] = {&a.fx, &a.fy, &a.cx, &a.cy};
    double* pb[] = {&b.fx, &b.fy, &b.cx, &b.cy};
    *pa[k] += h;
    *pb[k] -= h;
    ji.col(k) = (a.project(p) - b.project(p)) / (2 * h);
  }
  EXPECT_LT((ji - cam.project_jacobian_intrinsics(p)).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(PinholeCamera, ResizeAndCropKeepRays) {
  const PinholeCamera cam = test_camera();
  // Halving: pixel (1, 1) of the small image covers pixels 2..3 of the big one, centre 2.5.
  const PinholeCamera half = cam.resized(320, 240);
  EXPECT_LT((half.ray(Eigen::Vector2d(1, 1)) - cam.ray(Eigen::Vector2d(2.5, 2.5))).norm(), 1e-12);
  // The image edges stay the image edges.
  EXPECT_LT((half.ray(Eigen::Vector2d(-0.5, -0.5)) - cam.ray(Eigen::Vector2d(-0.5, -0.5))).norm(), 1e-12);
  EXPECT_LT((half.ray(Eigen::Vector2d(319.5, 239.5)) - cam.ray(Eigen::Vector2d(639.5, 479.5))).norm(), 1e-12);
  EXPECT_NEAR(half.fov_x(), cam.fov_x(), 1e-12);
  // Anisotropic resize.
  const PinholeCamera odd = cam.resized(512, 384 + 17);
  EXPECT_LT((odd.ray(Eigen::Vector2d(511.5, 400.5)) - cam.ray(Eigen::Vector2d(639.5, 479.5))).norm(), 1e-12);
  // Crop: pixel (0, 0) of the crop is pixel (x0, y0) of the original.
  const PinholeCamera crop = cam.cropped(64, 32, 512, 384);
  EXPECT_EQ(crop.width, 512);
  EXPECT_LT((crop.ray(Eigen::Vector2d(0, 0)) - cam.ray(Eigen::Vector2d(64, 32))).norm(), 1e-15);
  EXPECT_LT((crop.ray(Eigen::Vector2d(100.25, 7)) - cam.ray(Eigen::Vector2d(164.25, 39))).norm(), 1e-15);
}

TEST(PinholeCamera, FieldOfView) {
  const double fov = 60.0 * std::numbers::pi / 180.0;
  const PinholeCamera cam = PinholeCamera::from_fov_x(512, 384, fov);
  EXPECT_NEAR(cam.fov_x(), fov, 1e-14);
  EXPECT_DOUBLE_EQ(cam.fx, 256.0 / std::tan(fov / 2));
  EXPECT_DOUBLE_EQ(cam.cx, 255.5);
  EXPECT_NEAR(cam.fov_y(), 2 * std::atan(192.0 / cam.fy), 1e-14);
  // Off-centre: the sum of the two half-angles.
  const PinholeCamera off = test_camera();
  EXPECT_NEAR(off.fov_x(), std::atan(302.0 / 525.0) + std::atan(338.0 / 525.0), 1e-14);
  const PinholeCamera k = PinholeCamera::from_K(off.K(), 640, 480);
  EXPECT_EQ(k.fy, off.fy);
  EXPECT_EQ(k.cy, off.cy);
}

TEST(PinholeCamera, CheckNamesTheSource) {
  PinholeCamera cam = test_camera();
  EXPECT_NO_THROW(cam.check("cameras.txt"));
  cam.fy = -1.0;
  try {
    cam.check("cameras.txt: camera 2");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cameras.txt: camera 2"), std::string::npos);
  }
  cam = test_camera();
  cam.width = 0;
  EXPECT_THROW(cam.check("x"), InputError);
}

}  // namespace
}  // namespace host3r::core
