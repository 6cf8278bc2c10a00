#include "train/correspondences.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <set>

#include "train/pair_data.h"
#include "train/testing/synthetic_shards.h"

namespace host3r::train {
namespace {

namespace fs = std::filesystem;

// Two cameras 10 cm apart along x looking at the plane z = 1 m, 8 x 6 pixels, f = 10 px: view-1
// pixel (u, v) lands exactly on view-2 pixel (u - 1, v). In view 2 the column u2 = 2 sees an
// occluder at half the depth; view-1 pixel (5, 3) and view-2 pixel (6, 0) are invalid.
PairSample plane_pair() {
  PairSample p;
  p.width = 8;
  p.height = 6;
  const int n = 48;
  p.camera1 = p.camera2 = core::PinholeCamera{8, 6, 10.0, 10.0, 3.5, 2.5};
  p.cam1_from_cam2 = Eigen::Matrix4d::Identity();
  p.cam1_from_cam2(0, 3) = 0.1;
  p.pts1.resize(3 * n);
  p.pts2.resize(3 * n);
  p.valid1.assign(n, 1);
  p.valid2.assign(n, 1);
  for (int v = 0; v < 6; ++v)
    for (int u = 0; u < 8; ++u) {
      const int i = v * 8 + u;
      const double z2 = u == 2 ? 0.5 : 1.0;
      const Eigen::Vector3d x1((u - 3.5) / 10.0, (v - 2.5) / 10.0, 1.0);
      const Eigen::Vector3d x2 = Eigen::Vector3d((u - 3.5) / 10.0, (v - 2.5) / 10.0, 1.0) * z2 + Eigen::Vector3d(0.1, 0, 0);
      for (int c = 0; c < 3; ++c) {
        p.pts1[size_t(3 * i + c)] = float(x1[c]);
        p.pts2[size_t(3 * i + c)] = float(x2[c]);
      }
    }
  p.valid1[3 * 8 + 5] = 0;
  p.valid2[0 * 8 + 6] = 0;
  return p;
}

TEST(Correspondences, PlanePairIsExactAndExcludesOccludedAndInvalidPixels) {
  const PairSample p = plane_pair();
  const std::vector<Correspondence> got = ground_truth_correspondences(p);
  std::vector<Correspondence> want;
  for (int v = 0; v < 6; ++v)
    for (int u = 1; u < 8; ++u) {
      if (u == 3) continue;                    // lands on the occluder column
      if (u == 5 && v == 3) continue;          // invalid in view 1
      if (u == 7 && v == 0) continue;          // lands on the invalid view-2 pixel
      want.push_back({v * 8 + u, v * 8 + u - 1});
    }
  EXPECT_EQ(got, want);
  EXPECT_EQ(got.size(), 34u);
  // The other order gives the same matches, swapped.
  EXPECT_EQ(ground_truth_correspondences(p.swapped()).size(), swapped(got).size());
}

TEST(Correspondences, SamplingIsUniqueSortedAndBounded) {
  const std::vector<Correspondence> all = ground_truth_correspondences(plane_pair());
  core::Rng rng(5);
  const std::vector<Correspondence> some = sample_correspondences(all, 10, rng);
  ASSERT_EQ(some.size(), 10u);
  EXPECT_TRUE(std::is_sorted(some.begin(), some.end(),
                             [](const Correspondence& a, const Correspondence& b) { return a.pixel1 < b.pixel1; }));
  std::set<int> seen;
  for (const Correspondence& c : some) {
    EXPECT_TRUE(seen.insert(c.pixel1).second);
    EXPECT_NE(std::find(all.begin(), all.end(), c), all.end());
  }
  core::Rng rng2(5);
  EXPECT_EQ(sample_correspondences(all, 10, rng2), some);  // seeded
  core::Rng rng3(6);
  EXPECT_EQ(sample_correspondences(all, 1000, rng3), all);
}

TEST(Correspondences, PerCellSamplingKeepsOneMatchPerCellOfEachView) {
  const std::vector<Correspondence> all = ground_truth_correspondences(plane_pair());
  core::Rng rng(3);
  const std::vector<Correspondence> some = sample_correspondences_per_cell(all, 8, 4, 100, rng);
  // 8 x 6 pixels in 4 x 4 cells: 2 x 2 cells per view, so at most 4 matches.
  ASSERT_GE(some.size(), 2u);
  ASSERT_LE(some.size(), 4u);
  std::set<int> cells1, cells2;
  for (const Correspondence& c : some) {
    EXPECT_NE(std::find(all.begin(), all.end(), c), all.end());
    EXPECT_TRUE(cells1.insert((c.pixel1 / 8) / 4 * 2 + (c.pixel1 % 8) / 4).second);
    EXPECT_TRUE(cells2.insert((c.pixel2 / 8) / 4 * 2 + (c.pixel2 % 8) / 4).second);
  }
  core::Rng rng1(3);
  EXPECT_EQ(sample_correspondences_per_cell(all, 8, 4, 1, rng1).size(), 1u);
}

// On the analytic ellipsoid shards: every match reprojects within half a pixel on each axis,
// passes the depth test, is one-to-one, and lies on the side of the (convex) surface that
// faces camera 2 - a pixel occluded in view 2 by the ellipsoid itself is never matched. At the
// silhouette the near and far surfaces meet, so the depth test lets points up to a few degrees
// past the limb through (seen: cos -0.025, 1.4 deg); the check allows 3 degrees.
TEST(Correspondences, EllipsoidMatchesReprojectAndAreVisible) {
  const fs::path dir = fs::temp_directory_path() / ("host3r_corr_" + std::to_string(::getpid()));
  testing::write_synthetic_shards(dir, 3, 4, 64, 48, 11, 3);
  {
    const SceneIndex index(dir);
    DataOptions o;
    o.resolutions = {{48, 32}};
    const PairSampler sampler(index, o);
    core::Rng rng(2);
    int pairs_with_matches = 0;
    for (int scene = 0; scene < 3; ++scene)
      for (auto [a, b] : {std::pair{0, 1}, std::pair{1, 2}, std::pair{2, 3}, std::pair{3, 0}}) {
        const PairSample p = sampler.make_pair(scene, a, b, 0, scene == 1 ? &rng : nullptr);
        const std::vector<Correspondence> m = ground_truth_correspondences(p);
        if (m.size() >= 20) ++pairs_with_matches;
        const Eigen::Matrix4d world_from_cam1 = index.scenes()[size_t(scene)].views[size_t(a)].cam_from_world.inverse();
        const Eigen::Matrix4d world_from_cam2 = index.scenes()[size_t(scene)].views[size_t(b)].cam_from_world.inverse();
        const Eigen::Vector3d centre2 = world_from_cam2.topRightCorner<3, 1>();
        const Eigen::Matrix4d cam2_from_cam1 = p.cam1_from_cam2.inverse();
        std::set<int> targets;
        for (const Correspondence& c : m) {
          ASSERT_TRUE(p.valid1[size_t(c.pixel1)] && p.valid2[size_t(c.pixel2)]);
          EXPECT_TRUE(targets.insert(c.pixel2).second) << "view-2 pixel matched twice";
          const size_t i = size_t(c.pixel1);
          const Eigen::Vector3d x1(p.pts1[3 * i], p.pts1[3 * i + 1], p.pts1[3 * i + 2]);
          const Eigen::Vector3d y = cam2_from_cam1.topLeftCorner<3, 3>() * x1 + cam2_from_cam1.topRightCorner<3, 1>();
          const Eigen::Vector2d uv = p.camera2.project(y);
          EXPECT_LE(std::abs(uv.x() - c.pixel2 % p.width), 0.5 + 1e-9);
          EXPECT_LE(std::abs(uv.y() - c.pixel2 / p.width), 0.5 + 1e-9);
          const size_t j = size_t(c.pixel2);
          const Eigen::Vector3d x2(p.pts2[3 * j], p.pts2[3 * j + 1], p.pts2[3 * j + 2]);
          const double z2 = (cam2_from_cam1.topLeftCorner<3, 3>() * x2 + cam2_from_cam1.topRightCorner<3, 1>()).z();
          EXPECT_LE(std::abs(z2 - y.z()), 0.02 * y.z());
          // Outward normal of the ellipsoid (semi-axes 6, 4, 3 cm) faces camera 2.
          const Eigen::Vector3d xw = world_from_cam1.topLeftCorner<3, 3>() * x1 + world_from_cam1.topRightCorner<3, 1>();
          const Eigen::Vector3d normal(xw.x() / (0.06 * 0.06), xw.y() / (0.04 * 0.04), xw.z() / (0.03 * 0.03));
          EXPECT_GT(normal.normalized().dot((centre2 - xw).normalized()), -0.05) << "matched a point on the far side";
        }
      }
    EXPECT_GE(pairs_with_matches, 6);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace host3r::train
