#include "core/geometry/pointmap.h"

#include "core/geometry/so3.h"
#include "core/util/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace host3r::core {
namespace {

TEST(Pointmap, DepthToPointmapHandComputed) {
  // 3 x 2 image, fx = 2, fy = 4, cx = 1, cy = 0.5.
  const PinholeCamera cam{3, 2, 2.0, 4.0, 1.0, 0.5};
  const std::vector<float> depth = {1.0f, 2.0f, 0.0f,  //
                                    4.0f, std::numeric_limits<float>::quiet_NaN(), 0.5f};
  const Pointmap pm = depth_to_pointmap(depth, 3, 2, cam);
  ASSERT_EQ(pm.xyz.size(), 18u);
  // (u, v) = (0, 0), d = 1: X = ((0 - 1) / 2, (0 - 0.5) / 4, 1) = (-0.5, -0.125, 1).
  EXPECT_EQ(pm.at(0, 0), Eigen::Vector3f(-0.5f, -0.125f, 1.0f));
  // (1, 0), d = 2: (0, -0.25, 2).
  EXPECT_EQ(pm.at(1, 0), Eigen::Vector3f(0.0f, -0.25f, 2.0f));
  // (2, 0), d = 0: invalid -> 0.
  EXPECT_EQ(pm.at(2, 0), Eigen::Vector3f::Zero());
  // (0, 1), d = 4: (-2, 0.5, 4).
  EXPECT_EQ(pm.at(0, 1), Eigen::Vector3f(-2.0f, 0.5f, 4.0f));
  EXPECT_EQ(pm.at(1, 1), Eigen::Vector3f::Zero());
  // (2, 1), d = 0.5: (0.25, 0.0625, 0.5).
  EXPECT_EQ(pm.at(2, 1), Eigen::Vector3f(0.25f, 0.0625f, 0.5f));
  // Row-major layout: (v * W + u) * 3 + c.
  EXPECT_EQ(pm.xyz[(1 * 3 + 2) * 3 + 2], 0.5f);

  const std::vector<uint8_t> expected = {1, 1, 0, 1, 0, 1};
  EXPECT_EQ(depth_valid_mask(depth, 3, 2), expected);
  EXPECT_EQ(pointmap_valid_mask(pm), expected);
  const std::vector<float> z = pointmap_depth(pm);
  EXPECT_EQ(z[0], 1.0f);
  EXPECT_EQ(z[4], 0.0f);
  std::vector<int> index;
  const Eigen::Matrix3Xd pts = pointmap_points(pm, {}, &index);
  ASSERT_EQ(pts.cols(), 4);
  EXPECT_EQ(index, (std::vector<int>{0, 1, 3, 5}));
  EXPECT_EQ(pts.col(2), Eigen::Vector3d(-2.0, 0.5, 4.0));
}

TEST(Pointmap, TransformBetweenViewsMatchesRendering) {
  // A plane seen by two cameras: view n's pointmap moved into camera m equals the points
  // computed directly in camera m.
  Rng rng(41);
  const PinholeCamera cam{16, 12, 20.0, 22.0, 7.3, 5.9};
  const Rigid3d cam_n_from_world(so3::exp(Eigen::Vector3d(0.1, -0.2, 0.05)), Eigen::Vector3d(0.1, 0, 2));
  const Rigid3d cam_m_from_world(so3::random_perturbation(rng, 0.3), Eigen::Vector3d(-0.3, 0.2, 2.5));
  std::vector<float> depth(16 * 12);
  for (int v = 0; v < 12; ++v)
    for (int u = 0; u < 16; ++u) depth[v * 16 + u] = (u + v) % 7 == 0 ? 0.0f : 1.5f + 0.01f * u;
  const Pointmap pm_n = depth_to_pointmap(depth, 16, 12, cam);
  const Pointmap pm_nm = pointmap_in_other_view(pm_n, cam_n_from_world, cam_m_from_world);
  const Rigid3d m_from_n = cam_m_from_world * cam_n_from_world.inverse();
  for (int v = 0; v < 12; ++v) {
    for (int u = 0; u < 16; ++u) {
      if (depth[v * 16 + u] == 0.0f) {
        EXPECT_EQ(pm_nm.at(u, v), Eigen::Vector3f::Zero());
        continue;
      }
      const Eigen::Vector3d x_world = cam_n_from_world.inverse() * Eigen::Vector3d(pm_n.at(u, v).cast<double>());
      const Eigen::Vector3d expected = cam_m_from_world * x_world;
      EXPECT_LT((pm_nm.at(u, v).cast<double>() - expected).norm(), 1e-5);
      EXPECT_LT((pm_nm.at(u, v).cast<double>() - m_from_n * Eigen::Vector3d(pm_n.at(u, v).cast<double>())).norm(), 1e-6);
    }
  }
  EXPECT_EQ(pointmap_valid_mask(pm_nm), depth_valid_mask(depth, 16, 12));
  // An explicit mask overrides: only pixel 1 kept.
  std::vector<uint8_t> mask(16 * 12, 0);
  mask[1] = 1;
  const Pointmap one = transform_pointmap(pm_n, m_from_n, mask);
  EXPECT_EQ(pointmap_points(one).cols(), 1);
}

}  // namespace
}  // namespace host3r::core
