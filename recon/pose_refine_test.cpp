// Depth-based multi-view pose refinement (pose_refine.h) on an exactly known scene: a lumpy
// hand-object-like mesh seen by a ring of cameras, depth from the z-buffer. Every frame's GT
// pose is perturbed by a rotation of a fixed angle about a random axis (the camera orbits the
// scene centre: the object appears turned, as with a wrong network pose) and a translation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "core/geometry/angles.h"
#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/rng.h"
#include "recon/pose_refine.h"
#include "recon/testing/sphere_scene.h"

namespace host3r::recon {
namespace {

testing::SphereScene ladder_scene() {
  testing::SphereScene s;
  s.frames = 24;
  s.width = 160;
  s.height = 120;
  s.focal = 150;
  return s;
}

// Unit random direction.
Eigen::Vector3d random_axis(core::Rng& rng) {
  Eigen::Vector3d a(rng.normal(), rng.normal(), rng.normal());
  return a.normalized();
}

using testing::mean_pair_rotation_error_deg;
using testing::perturb_poses;
using testing::poses_of;

// The tests run 60 rounds (the default is 150): enough on this scene, and 2.5x faster.
PoseRefineOptions test_options() {
  PoseRefineOptions o;
  o.rounds = 60;
  return o;
}

struct Rung {
  double deg;
  double bound;  // refined mean RRE must be below
};

// Measured (24 frames, 60 rounds): 2 / 5 / 10 deg -> 0.04 deg each; 15 deg -> 9.4 and
// 20 deg -> 15.3: on this scene, mostly a sphere (a rotation about its centre moves nothing), the
// basin ends between 10 and 15 deg, while on a rendered hand-object it reaches ~25 deg
// (recon_sequence_test.cpp). The 15 / 20 deg rungs must still not get worse.

TEST(PoseRefine, PerturbationLadderConverges) {
  const testing::SphereScene s = ladder_scene();
  const ReconInput gt = testing::make_mesh_input(testing::lumpy_mesh(s), s);
  for (const Rung rung : {Rung{2, 0.3}, Rung{5, 0.3}, Rung{10, 0.3}, Rung{15, 0}, Rung{20, 0}}) {
    ReconInput input = gt;
    perturb_poses(input, s.centre, rung.deg, 0.003, 7);
    PoseRefineReport report;
    const auto refined = refine_poses_from_depth(input, test_options(), {}, &report);
    const double before = mean_pair_rotation_error_deg(poses_of(input), gt), after = mean_pair_rotation_error_deg(refined, gt);
    std::printf("ladder %4.1f deg: RRE %.3f -> %.3f deg, %d diverged, %.1f s\n", rung.deg, before, after,
                report.diverged, report.seconds);
    ASSERT_EQ(report.frames.size(), gt.frames.size());
    if (rung.bound > 0) {
      EXPECT_LT(after, rung.bound) << rung.deg << " deg";
      EXPECT_EQ(report.diverged, 0) << rung.deg << " deg";
      for (const auto& f : report.frames) EXPECT_GT(f.inlier_fraction, 0.5);
    } else {
      EXPECT_LT(after, before) << rung.deg << " deg";
    }
  }
}

// The coarse-to-fine gate is what widens the basin: at 10 deg a fixed fine gate stalls.
TEST(PoseRefine, CoarseToFineGateWidensTheBasin) {
  const testing::SphereScene s = ladder_scene();
  const ReconInput gt = testing::make_mesh_input(testing::lumpy_mesh(s), s);
  ReconInput input = gt;
  perturb_poses(input, s.centre, 10, 0.003, 11);
  PoseRefineOptions fixed = test_options();
  fixed.start_gate = fixed.end_gate;
  fixed.min_inlier_fraction = 0;  // keep every frame: compare the poses the two schedules reach
  PoseRefineOptions annealed = fixed;
  annealed.start_gate = PoseRefineOptions{}.start_gate;
  const double before = mean_pair_rotation_error_deg(poses_of(input), gt);
  const double rre_fixed = mean_pair_rotation_error_deg(refine_poses_from_depth(input, fixed), gt);
  const double rre_annealed = mean_pair_rotation_error_deg(refine_poses_from_depth(input, annealed), gt);
  std::printf("10 deg: RRE %.3f -> fixed gate %.3f, coarse-to-fine %.3f deg\n", before, rre_fixed, rre_annealed);
  EXPECT_LT(rre_annealed, 0.3);
  EXPECT_GT(rre_fixed, 3 * rre_annealed);
}

// A camera rotated about its own centre moves the whole scene in its view; recentring
// brings it back before ICP.
TEST(PoseRefine, CameraCentredPerturbationRecentred) {
  const testing::SphereScene s = ladder_scene();
  const ReconInput gt = testing::make_mesh_input(testing::lumpy_mesh(s), s);
  ReconInput input = gt;
  perturb_poses(input, s.centre, 10, 0.003, 5, /*object_centred=*/false);
  PoseRefineReport report;
  const double after = mean_pair_rotation_error_deg(refine_poses_from_depth(input, test_options(), {}, &report), gt);
  std::printf("camera-centred 10 deg: RRE %.3f -> %.3f deg\n", mean_pair_rotation_error_deg(poses_of(input), gt), after);
  EXPECT_LT(after, 0.5);
  EXPECT_EQ(report.diverged, 0);
}

// One frame 90 deg off among frames 5 deg off: reported as diverged and left at its input
// pose; the others still converge.
TEST(PoseRefine, GrossOutlierReportedAsDiverged) {
  const testing::SphereScene s = ladder_scene();
  const ReconInput gt = testing::make_mesh_input(testing::lumpy_mesh(s), s);
  ReconInput input = gt;
  perturb_poses(input, s.centre, 5, 0.003, 3);
  const int bad = 7;
  const Eigen::Matrix3d r90 = core::so3::exp(core::deg_to_rad(90) * Eigen::Vector3d(0.3, 1, 0.2).normalized());
  input.frames[bad].world_from_cam = core::Rigid3d(r90, s.centre - r90 * s.centre) * gt.frames[bad].world_from_cam;
  PoseRefineReport report;
  const auto refined = refine_poses_from_depth(input, test_options(), {}, &report);
  std::printf("90 deg frame: correction %.1f deg, inliers %.2f, error after %.2f deg, diverged %d\n",
              report.frames[bad].correction_deg, report.frames[bad].inlier_fraction,
              core::rad_to_deg(core::rotation_distance(refined[bad], gt.frames[bad].world_from_cam)),
              int(report.frames[bad].diverged));
  EXPECT_TRUE(report.frames[bad].diverged);
  EXPECT_EQ(report.diverged, 1);
  EXPECT_FALSE(report.rejected);
  const Eigen::Matrix4d kept = refined[bad].matrix(), given = input.frames[bad].world_from_cam.matrix();
  EXPECT_EQ(kept, given);
  std::vector<core::Rigid3d> rest;
  ReconInput gt_rest;
  for (size_t i = 0; i < refined.size(); ++i)
    if (int(i) != bad) {
      rest.push_back(refined[i]);
      gt_rest.frames.push_back(gt.frames[i]);
    }
  EXPECT_LT(mean_pair_rotation_error_deg(rest, gt_rest), 0.5);
}

// Half the frames with depth that fits nothing (a flat plate 15 cm behind the object): they
// diverge, and with a third or more of the frames diverged the refinement is rejected as a
// whole: every pose kept as given.
TEST(PoseRefine, ManyDivergedFramesRejectTheRefinement) {
  const testing::SphereScene s = ladder_scene();
  const ReconInput gt = testing::make_mesh_input(testing::lumpy_mesh(s), s);
  ReconInput input = gt;
  perturb_poses(input, s.centre, 5, 0.003, 3);
  for (size_t i = 0; i < input.frames.size(); i += 2)
    for (size_t p = 0; p < input.frames[i].depth.size(); ++p)
      if (input.frames[i].mask[p]) input.frames[i].depth[p] = float(s.distance + 0.15);
  PoseRefineReport report;
  const auto refined = refine_poses_from_depth(input, test_options(), {}, &report);
  std::printf("12 frames with plate depth: %d diverged, rejected %d\n", report.diverged, int(report.rejected));
  EXPECT_GE(report.diverged, 8);
  EXPECT_TRUE(report.rejected);
  for (size_t i = 0; i < refined.size(); ++i) {
    const Eigen::Matrix4d kept = refined[i].matrix(), given = input.frames[i].world_from_cam.matrix();
    EXPECT_EQ(kept, given) << "frame " << i;
  }
}

// Measured relative poses as a prior: exact edges between consecutive frames bring the
// refinement closer to the truth than the depth alone.
TEST(PoseRefine, RelativePosePriorPullsTowardsEdges) {
  const testing::SphereScene s = ladder_scene();
  const ReconInput gt = testing::make_mesh_input(testing::lumpy_mesh(s), s);
  ReconInput input = gt;
  perturb_poses(input, s.centre, 8, 0.003, 9);
  std::vector<RelativePosePrior> edges;
  for (size_t i = 0; i + 1 < gt.frames.size(); ++i)
    edges.push_back({int(i), int(i + 1),
                     gt.frames[i].world_from_cam.inverse() * gt.frames[i + 1].world_from_cam, 1.0});
  PoseRefineOptions o = test_options();
  o.rounds = 40;
  const double without = mean_pair_rotation_error_deg(refine_poses_from_depth(input, o), gt);
  const double with = mean_pair_rotation_error_deg(refine_poses_from_depth(input, o, edges), gt);
  std::printf("8 deg: RRE without prior %.3f, with exact edges %.3f deg\n", without, with);
  EXPECT_LT(with, without);
  EXPECT_LT(with, 0.3);
}

TEST(PoseRefine, BadInputsNamed) {
  const testing::SphereScene s = ladder_scene();
  ReconInput input = testing::make_mesh_input(testing::lumpy_mesh(s), s);
  PoseRefineOptions o;
  o.end_gate = 1.0;
  EXPECT_THROW(refine_poses_from_depth(input, o), core::InputError);
  ReconInput no_depth = input;
  for (auto& f : no_depth.frames) f.depth.clear();
  try {
    refine_poses_from_depth(no_depth, {});
    ADD_FAILURE() << "no error without depth";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs depth"), std::string::npos) << e.what();
  }
  ReconInput empty = input;
  for (auto& f : empty.frames) std::fill(f.depth.begin(), f.depth.end(), 0.0f);
  EXPECT_THROW(refine_poses_from_depth(empty, {}), core::InputError);
  std::vector<RelativePosePrior> bad_edge{{0, 99, core::Rigid3d{}, 1.0}};
  EXPECT_THROW(refine_poses_from_depth(input, {}, bad_edge), core::InputError);
}

}  // namespace
}  // namespace host3r::recon
