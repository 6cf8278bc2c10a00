#pragma once
// Relative pose of a pair from the network's second-view pointmap (shared/spec/
// pointmap-network.md): view 2's pixel grid is matched to pts3d_in_other_view (view 2's points
// in view 1's camera frame); PnP with RANSAC on the confident pixels gives cam2_from_cam1, and
// its inverse cam1_from_cam2 is "view 2's camera pose in view 1's frame".
// Solver: OpenCV calib3d USAC (LO-RANSAC with MSAC scoring, seeded, so a run is reproducible),
// minimal samples by P3P, run on a random subsample of at most ransac_sample correspondences
// (a pointmap pair has tens of thousands, all near-equally informative; scoring every
// hypothesis on all of them is what made 50k correspondences take > 1 s); then the pose is
// refined by Gauss-Newton on the reprojection error of ALL inliers of the full set
// (left-multiplied se(3) steps, step halving when the cost rises), re-selecting the inliers
// after each of refine_rounds rounds.
#include "core/geometry/camera.h"
#include "core/geometry/pointmap.h"
#include "core/geometry/rigid3.h"

#include <Eigen/Core>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace host3r::infer {

struct PnpOptions {
  double confidence_threshold = 3.0;  // pixels with conf > this take part (reference: 3)
  // Adaptive cap of that threshold: the effective threshold is min(confidence_threshold, this
  // quantile of the confidences of the finite pixels with confidence > 0 - 0 marks a pixel
  // left out, e.g. outside the mask), so that a model whose confidences stay low
  // everywhere (the small CPU-trained one peaks near 2) still uses its most confident pixels
  // instead of none; 0 = the absolute threshold alone (the reference's rule).
  double confidence_quantile = 0.5;
  double reprojection_px = 5.0;       // inlier threshold, pixels
  int max_iterations = 10000;
  double ransac_confidence = 0.9999;
  int seed = 0;                       // USAC's random generator state
  int min_correspondences = 6;
  int min_inliers = 12;               // fewer -> the pair fails
  // Subsample the correspondences to at most this many (evenly over the confident pixels;
  // 0 = all). Keeps a 512x384 pair at a bounded cost.
  int max_correspondences = 0;
  // RANSAC runs on at most this many correspondences, drawn uniformly at random (seeded);
  // 0 = all. Inliers and refinement always use every correspondence.
  int ransac_sample = 2000;
  bool refine = true;                 // Gauss-Newton on all inliers after RANSAC
  int refine_rounds = 2;              // refine, re-select inliers, repeat (stops early when unchanged)
  int refine_iterations = 10;         // Gauss-Newton iterations per round
  void check() const;                 // throws InputError on out-of-range values
};

struct PnpResult {
  bool ok = false;
  std::string failure;            // why, when !ok
  core::Rigid3d cam2_from_cam1;   // maps view 1's frame into camera 2
  core::Rigid3d cam1_from_cam2;   // view 2's pose in view 1's frame (the inverse)
  int num_correspondences = 0;    // confident pixels used
  int num_inliers = 0;
  double inlier_ratio = 0.0;      // num_inliers / num_correspondences
  double mean_reprojection_px = 0.0;  // over inliers
  std::vector<int> inlier_pixels; // v * W + u of each inlier
};

// General form: 3-D points (view 1 frame) and their pixels in camera 2.
PnpResult solve_pnp_ransac(const std::vector<Eigen::Vector3d>& points,
                           const std::vector<Eigen::Vector2d>& pixels,
                           const core::PinholeCamera& camera2, const PnpOptions& options = {},
                           const std::vector<int>& pixel_ids = {});

// From a pair: pts3d_in_other_view (view 2's points in view 1's frame, H x W x 3) and view 2's
// confidence (H x W, empty = all confident); camera2 supplies K (the focal estimated for view 2
// with the principal point at (W/2, H/2) in the reference recipe).
PnpResult relative_pose_from_pointmap(const core::Pointmap& pts3d_in_other_view,
                                      std::span<const float> confidence2,
                                      const core::PinholeCamera& camera2,
                                      const PnpOptions& options = {});

// Mean of two measurements of one relative pose (e.g. a pair's two PnP directions, both as
// cam_i_from_cam_j): the geodesic midpoint of the rotations and the mean of the two unit
// translation directions scaled by the mean length (each measurement has its own scale).
// Opposite translation directions have no mean direction: a's translation is kept.
core::Rigid3d mean_relative_pose(const core::Rigid3d& a, const core::Rigid3d& b);

}  // namespace host3r::infer
