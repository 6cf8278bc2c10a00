#pragma once
// Validation of the pointmap network on held-out pairs (each pair evaluated in both orders,
// as one batch of two):
//  - loss: the training loss (train/loss.h) of the pair batch, averaged over pairs;
//  - pointmap error: both views' predicted points (view 1's frame, valid pixels) aligned to
//    the GT by the least-squares scale s = sum(p_hat . p) / sum(p_hat . p_hat), then
//    mean |s p_hat - p| / mean |p| (relative, dimensionless) and in millimetres;
//  - relative pose: focal of view 2 by Weiszfeld (infer/focal.h) on the swapped order's
//    view-1 pointmap over view 2's hand-object pixels, principal point at (W/2, H/2), then
//    PnP-RANSAC (infer/pnp.h) on pts3d_in_other_view over view 2's hand-object pixels whose
//    confidence exceeds min(3, median confidence there); errors against the GT
//    cam1_from_cam2: rotation angle and translation-direction angle, degrees. A failed PnP
//    counts as 180 degrees.
//  - relative pose from both directions, as `host3r infer` measures a pair: the same PnP on
//    the swapped order (view 1's points in view 2's frame, focal of view 1) inverted, and the
//    mean of the two (infer::mean_relative_pose); one direction alone when the other fails,
//    180 degrees when both do. (rotation_median_deg stays the one-direction number of earlier
//    logs.)
//  - relative pose from ground-truth matches (every model): the ground-truth correspondences
//    of the pair (train/correspondences.h) with each view's own predicted pointmap (X^{A,A} of
//    order (A, B), X^{B,B} of order (B, A)), by infer/match_pose.h - the pose a perfect matcher
//    would give with this network's single-view geometry (the bound of the matches route);
//  - relative pose from the matching head (models with one): reciprocal descriptor matches
//    (infer/matching.h, stride 4, inside both views' hand-object masks) of order (A, B), pose
//    as above; match precision = share of those matches within 2 px (each axis) of the
//    ground-truth correspondence of their view-A pixel (pixels without one count as wrong).
#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "nn/model/pointmap_net.h"
#include "train/pair_data.h"

namespace host3r::train {

struct ValidationResult {
  int pairs = 0;
  double loss = 0;
  double pointmap_rel_error = 0;   // mean over pairs
  double pointmap_error_mm = 0;    // mean over pairs
  double rotation_median_deg = 0;
  double rotation_under_15 = 0;    // share of pairs
  double translation_median_deg = 0;
  int pnp_failures = 0;              // of the one-direction PnP
  double rotation_both_median_deg = 0;
  double rotation_both_under_15 = 0;
  double translation_both_median_deg = 0;
  // Median over pairs >= 5 deg apart of (estimated / true) rotation angle, both directions:
  // 1 = unbiased; below 1 = the network shrinks rotations (0 when no pair qualifies).
  double rotation_both_scale = 0;
  // The same pairs measured as `host3r infer --relative-pose procrustes` measures them: each
  // direction whose PnP succeeded takes the 3-D alignment pose (infer/procrustes.h), then
  // both directions averaged.
  double rotation_procrustes_median_deg = 0;
  double rotation_procrustes_under_15 = 0;
  double translation_procrustes_median_deg = 0;
  double rotation_procrustes_scale = 0;
  // Ground-truth matches with the predicted own-view pointmaps (see above); 180 on failure.
  double rotation_gt_matches_median_deg = 0;
  double rotation_gt_matches_under_15 = 0;
  // Matching head only (matching_pairs > 0): the pose from its matches; 180 on failure.
  int matching_pairs = 0;
  double rotation_matches_median_deg = 0;
  double rotation_matches_under_15 = 0;
  double translation_matches_median_deg = 0;
  double rotation_matches_scale = 0;
  double matches_per_pair = 0;   // mean
  double match_precision = 0;    // mean over pairs
  double seconds = 0;
  // Every pair's own numbers, in validation order (`host3r train --eval-only --pairs-out`).
  struct Pair {
    int64_t scene = 0;
    int view1 = 0, view2 = 0;
    double true_rotation_deg = 0;      // angle of the true relative rotation
    double rotation_deg = 180;         // infer's route (rotation_procrustes_*), 180 = no pose
    double rotation_angle_deg = -1;    // the estimate's angle (-1 = no pose)
    double translation_deg = 180;      // translation-direction error of the same route
    double gt_matches_rotation_deg = 180;
    double pointmap_error_mm = 0;
  };
  std::vector<Pair> per_pair;
};

// The pose errors of one pair from its two orders' predictions (H x W x 3 point arrays and
// H x W confidences): order (A, B) gives own_a (A in A), b_in_a and conf_b; order (B, A) gives
// own_b, a_in_b and conf_a. A failed PnP counts as 180 degrees.
struct PairPoseErrors {
  bool forward_ok = false;
  double rotation_deg = 180, translation_deg = 180;            // order (A, B) alone
  double rotation_both_deg = 180, translation_both_deg = 180;  // mean of both directions
  double gt_rotation_deg = 0;         // angle of the true relative rotation
  double rotation_both_angle_deg = -1;  // angle of the both-directions estimate (-1 = both failed)
  // Both directions, each by 3-D alignment where its PnP succeeded (see ValidationResult).
  double rotation_procrustes_deg = 180, translation_procrustes_deg = 180;
  double rotation_procrustes_angle_deg = -1;
};
PairPoseErrors pair_pose_errors(const PairSample& p, const float* own_a, const float* b_in_a, const float* conf_b,
                                const float* own_b, const float* a_in_b, const float* conf_a,
                                double rotation_gain = 1.0);

// rotation_gain: the pair poses (both routes) as infer::measure_pair's rotation gain makes them.
ValidationResult validate(const nn::PointmapNet& net, const std::vector<PairSample>& pairs, float alpha,
                          double rotation_gain = 1.0);

std::string validation_summary(const ValidationResult& r);
// Every field of the result as a JSON object (the log.jsonl "val" record without type and step;
// `host3r train --eval-only` prints it).
nlohmann::json validation_json(const ValidationResult& r);
// ValidationResult::per_pair as JSON lines, one object per pair (the struct's field names).
std::string per_pair_jsonl(const ValidationResult& r);

}  // namespace host3r::train
