#pragma once
// The one rule that turns a pair's two directed predictions into its relative pose, used by
// `host3r infer` (infer/pipeline.h, stage 2) and by the trainer's validation
// (train/validation.h), so the two always measure the same thing.
//
//  1. Each direction (a, b) alone (measure_direction): PnP RANSAC (infer/pnp.h) of view b's
//     points in camera a against view b's pixels with camera b, on the pixels whose confidence
//     passes PnP's rule and, with a mask, inside view b's mask -> cam_b_from_cam_a.
//  2. relative_pose = kProcrustes (align_direction): a direction whose PnP succeeded takes its
//     pose (rotation and translation, same units) from the 3-D alignment of view b's two
//     pointmaps (infer/procrustes.h: b in camera b from the order (b, a) onto b in camera a
//     from (a, b)); PnP's inliers still verify the pair; a failed alignment keeps PnP's pose
//     (pose_from says which).
//  2'. relative_pose = kMatches (match_direction, instead of 1 and 2): the matching head's
//     reciprocal matches of the order (a, b) inside both masks (infer/matching.h) and the pose
//     from them with view a's own pointmap (order (a, b)) and view b's (order (b, a))
//     (infer/match_pose.h); its inliers and matches stand for PnP's in the statistics.
//  3. Both directions (measure_pair): with EdgeDirection::kMean and both succeeded, the pair's
//     cam_i_from_cam_j is their mean (infer::mean_relative_pose: the geodesic midpoint of the
//     rotations, the mean translation direction at the mean length); otherwise (kBest, or one
//     direction failed) the direction with more inliers. The pair's statistics come from the
//     direction with more inliers either way.
//  4. Optional, before 3 (rotation_gain != 1, `host3r infer --rotation-gain`, the trainer's
//     run.val_rotation_gain): each direction's rotation angle times the gain about the
//     hand-object's centre (gain_rotation), for a network that shrinks its rotations.
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "infer/match_pose.h"
#include "infer/matching.h"
#include "infer/pnp.h"
#include "infer/pair_pointmaps.h"
#include "infer/photometric.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace host3r::infer {

enum class EdgeDirection { kMean, kBest };
const char* edge_direction_name(EdgeDirection d);
enum class RelativePose { kPnp, kProcrustes, kMatches };
const char* relative_pose_name(RelativePose p);

// One direction (a, b) of a pair.
struct DirectedPnp {
  bool ok = false;                   // PnP succeeded (kMatches: the pose from matches did)
  core::Rigid3d cam_b_from_cam_a;    // the direction's pose (from pose_from)
  core::Rigid3d pnp_cam_b_from_cam_a;  // PnP's own pose (ok only)
  int num_correspondences = 0;       // kMatches: the matches
  int num_inliers = 0;
  double mean_confidence = 0.0;      // of views a and b over their masks (all pixels without)
  std::string failure;
  RelativePose pose_from = RelativePose::kPnp;  // what gave cam_b_from_cam_a
  std::string procrustes_failure;               // align_direction ran and failed
  // The pivot of a rotation gain (measure_pair): the mean of view b's points in camera a over
  // b's mask (kMatches: of view a's matched points), i.e. the hand-object's centre.
  Eigen::Vector3d centre_in_a = Eigen::Vector3d::Zero();
  bool has_centre = false;
  // infer --photometric: the refinement's outcome when it ran (ok: cam_b_from_cam_a is its pose).
  std::optional<PhotometricResult> photometric;
};

// b_from_a with its rotation angle times `gain` (same axis), turned about the point centre_a
// (camera a coordinates), which keeps its image in camera b: t' = R c + t - R' c. The
// correction of a network that shrinks its relative rotations by a known factor (1 / gain).
core::Rigid3d gain_rotation(const core::Rigid3d& b_from_a, const Eigen::Vector3d& centre_a, double gain);

// Step 1. masks: H x W, non-zero = in play, or empty (every pixel).
DirectedPnp measure_direction(const PairPointmaps& ab, const core::PinholeCamera& camera_b,
                              const std::vector<uint8_t>& mask_a, const std::vector<uint8_t>& mask_b,
                              const PnpOptions& options);

// Step 2 for direction (a, b), given the predictions of both orders; no-op when PnP failed.
void align_direction(DirectedPnp& d, const PairPointmaps& ab, const PairPointmaps& ba,
                     const std::vector<uint8_t>& mask_b);

// Step 2': direction (a, b) from the matching head; ab must carry descriptors. It is
// reciprocal_matches of ab's two descriptor maps inside the masks, then
// pose_from_pixel_matches on them (which validation also calls with ground-truth matches).
DirectedPnp match_direction(const PairPointmaps& ab, const PairPointmaps& ba, const std::vector<uint8_t>& mask_a,
                            const std::vector<uint8_t>& mask_b, const MatchOptions& matching,
                            const MatchPoseOptions& pose);
DirectedPnp pose_from_pixel_matches(const PairPointmaps& ab, const PairPointmaps& ba,
                                    const std::vector<PixelMatch>& matches, const std::vector<uint8_t>& mask_a,
                                    const std::vector<uint8_t>& mask_b, const MatchPoseOptions& pose);

// Step 3.
struct PairMeasurement {
  bool ok = false;                     // at least one direction succeeded
  core::Rigid3d cam_i_from_cam_j;
  bool used_mean = false;              // the mean of both directions
  // The direction with more inliers (or the only one that succeeded) is (j, i): it gives the
  // pair's statistics, and its pose unless used_mean.
  bool backward_preferred = false;
};
// forward = direction (i, j), backward = (j, i). from = kPnp measures with each direction's PnP
// pose (pnp_cam_b_from_cam_a), kProcrustes with its final pose (cam_b_from_cam_a).
// rotation_gain != 1 (step 4, before step 3's choice or mean): each direction's pose through
// gain_rotation about its centre_in_a (a direction without a centre keeps its pose).
PairMeasurement measure_pair(const DirectedPnp& forward, const DirectedPnp& backward, EdgeDirection direction,
                             RelativePose from = RelativePose::kProcrustes, double rotation_gain = 1.0);

}  // namespace host3r::infer
