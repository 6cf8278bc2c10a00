#pragma once
// Relative pose of a pair from pixel matches and each view's own pointmap (the matching head's
// pose, `host3r infer --relative-pose matches`): match k pairs view a's pixel with view b's,
// and the network's X^{a,a} (view a in camera a, order (a, b)) and X^{b,b} (view b in camera
// b, order (b, a)) at those pixels are the same surface point in two frames, up to the scale
// between the two orders' normalisations. The similarity X^{a,a} = s R X^{b,b} + t is found by
// RANSAC over minimal 3-match samples (Umeyama with scale, core/geometry/umeyama.h); a match
// is an inlier when its residual is below inlier_threshold times the spread of view a's matched
// points (the median distance to their median), then Umeyama on the inliers, weighted by the
// match confidences, re-selecting inliers for refine_rounds rounds. (R, t) is cam_a_from_cam_b
// in order (a, b)'s units. No focal is needed; the matches alone carry the cross-view
// information, so the network's cross-view pointmap X^{b,a} is not used.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/rigid3.h"

namespace host3r::infer {

struct MatchPoseOptions {
  double inlier_threshold = 0.1;  // residual bound / spread of view a's matched points
  int max_iterations = 1000;
  double ransac_confidence = 0.9999;
  int min_inliers = 12;           // fewer -> the pair fails
  int refine_rounds = 3;
  uint64_t seed = 0;
  void check() const;  // throws InputError on out-of-range values
};

struct MatchPose {
  bool ok = false;
  std::string failure;             // why, when !ok
  core::Rigid3d cam_a_from_cam_b;  // translation in order (a, b)'s units
  double scale = 0.0;              // s
  int num_matches = 0;             // with finite points
  int num_inliers = 0;
  std::vector<int> inliers;        // indices into the input matches
};

// points_a[k] = X^{a,a} at match k's view-a pixel, points_b[k] = X^{b,b} at its view-b pixel;
// weights: empty (all 1) or one non-negative weight per match. Non-finite points are skipped.
MatchPose relative_pose_from_matches(const std::vector<Eigen::Vector3d>& points_a,
                                     const std::vector<Eigen::Vector3d>& points_b,
                                     const std::vector<double>& weights, const MatchPoseOptions& options = {});

}  // namespace host3r::infer
