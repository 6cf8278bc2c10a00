#pragma once
// The inference pipeline of `host3r infer` (shared/spec/pose-averaging.md,
// pointmap-network.md): pairwise pointmaps -> per-frame focal -> PnP RANSAC per directed pair
// -> edge filter -> largest connected component -> rotation + translation averaging -> per-frame
// depth in the poses' scale.
//
// Stages:
//  1. Focal: every frame's own pointmap from its adjacent pairs (f, f-1) and (f, f+1) (frame
//     order), Weiszfeld (infer/focal.h) on each, the frame's focal = their median; with
//     shared_focal the median over all frames. A frame without a positive estimate takes the
//     median of the others; when no frame has one, every frame fails (nothing else runs). With
//     known_focal > 0 (a calibrated camera) every frame takes it and nothing is estimated. The
//     adjacent predictions are kept for stage 2 and for the depth maps (not recomputed).
//  2. Edges: each selected pair (i, j) goes through the source in both directions (batched)
//     and is measured by the pair rule of infer/pair_measurement.h (PnP per direction with
//     camera b's focal, inside b's mask; 3-D alignment with relative_pose = kProcrustes; with
//     kMatches instead the matching head's matches inside both masks and each view's own
//     pointmap, no PnP; the mean of both directions with direction = kMean). (bench/e2e, phase-3 step-41,000 model:
//     the mean's median edge rotation error was 47.5 / 44.1 / 79.9 deg on three sequences,
//     49.4 / 56.7 / 88.2 kBest.)
//  3. Edge filter (replaces the paper's learned pair classifier; the network's own outputs):
//     drop an edge when PnP failed, when it has < filter.min_inliers inliers or an inlier
//     ratio < filter.min_inlier_ratio, or when its mean confidence over the masks (view a's
//     and view b's confidence averaged over the hand-object pixels, all pixels without masks)
//     is below filter.min_mean_confidence or below relative_confidence x the median of all
//     edges' mean confidences. Edge weight (kappa) = inlier ratio x mean confidence / median
//     mean confidence.
//  4. Largest connected component; other frames are failed. Rotation averaging (consistent
//     tree init, Huber IRLS, certified Shonan on the reweighted problem) and translation averaging with a per-edge scale (pairwise
//     pointmaps are only defined up to scale), world = the component's first frame's camera.
//  5. Depth of frame f: its own pointmap z from an adjacent pair (f, g) with g also posed, in
//     the poses' scale: z x |c_g - c_f| / |t_fg| (t_fg the PnP translation of that direction,
//     in the pair's scale). 0 outside the mask; confidence = view a's confidence.
#include "core/geometry/camera.h"
#include "core/geometry/rigid3.h"
#include "core/io/image.h"
#include "infer/global_poses.h"
#include "infer/pair_measurement.h"
#include "infer/pair_graph.h"
#include "infer/photometric.h"
#include "infer/pnp.h"
#include "infer/pointmap_source.h"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace host3r::infer {

struct InferOptions {
  // Defaults of the command, chosen on the network's own edges (held-out tuning sequences,
  // seeds 2001-2002, not bench/e2e's): plain certified Shonan on the rotations (no IRLS),
  // Huber IRLS on the translations, the pairs' translations taken at their measured scale.
  // The phase-3 step-41,000 model's edges are broadly noisy rather than a few gross
  // outliers, and there Huber IRLS on rotations (annealed to 5 deg) followed a consistent
  // wrong subset (seq_2001: 65.6 deg RRE with it, 47.6 without) and per-edge scales let the
  // centres collapse (RTE 0.48 -> 0.21 m with measured scales on seq_2002). With few gross
  // outliers (bench/infer: 10% corrupted edges) --rotation-robust huber is ~7x more accurate
  // than the plain solve.
  InferOptions() {
    global.translation.scale = TranslationScale::kMeasured;
    global.rotation.robust = RobustKernel::kNone;
    global.translation.robust = RobustKernel::kHuber;
  }
  PairSelection pairs = PairSelection::kComplete;
  int pair_k = 0;              // window / nearest count
  bool shared_focal = false;
  double known_focal = 0.0;    // > 0: every frame's focal, network-input pixels (no estimation)
  EdgeDirection direction = EdgeDirection::kMean;  // see stage 2
  // See stage 2. kProcrustes, measured on the tuning sequences with the shipped model:
  // RRE 39.0 -> 30.6 deg (seq_2001) and 66.6 -> 39.1 deg (seq_2002) against kPnp.
  RelativePose relative_pose = RelativePose::kProcrustes;
  // Each directed pair's rotation angle times this, about the hand-object's centre
  // (infer/pair_measurement.h gain_rotation), before the edge is measured: the correction of a
  // network whose relative rotations come out shrunk by 1 / gain. 1 = off.
  double rotation_gain = 1.0;
  // Direct photometric refinement (infer/photometric.h) of both directions of each pair whose
  // measurement (the mean of its directions) turns by less than photometric_max_deg, from that
  // mean, with each order's own pointmap of its first view; needs the frames' images
  // (run_inference's `images`). Off here; `host3r infer` turns it on with the network
  // (InferCommand::photometric "auto").
  bool photometric = false;
  double photometric_max_deg = 20.0;
  PhotometricOptions photometric_options;
  int batch_size = 8;          // directed pairs per forward pass
  PnpOptions pnp;
  MatchOptions matching;       // kMatches
  MatchPoseOptions match_pose; // kMatches
  EdgeFilterOptions filter;
  double relative_confidence = 0.5;  // see stage 3; 0 = off
  GlobalPoseOptions global;
  bool progress = true;
  void check() const;
};

struct EdgeRecord {
  int i = 0, j = 0;               // frame indices, i < j
  DirectedPnp forward;            // direction (i, j)
  DirectedPnp backward;           // direction (j, i)
  bool backward_preferred = false;  // see PairMeasurement
  bool used_mean = false;           // the measurement is the mean of both directions
  PairEdge edge;                  // the measurement (cam_i_from_cam_j, weight, statistics)
  bool kept = false;
  std::string drop_reason;
  std::string chosen_by;          // how the pair was selected: "selection" (all / window / knn),
                                  // "consecutive" or "similar" (--pairs similar:K)
  double scale = 0.0;             // per-edge scale from translation averaging (kept edges)
  double rotation_residual_deg = 0.0;
  double translation_residual = 0.0;
};

struct FrameResult {
  double focal = 0.0;                          // pixels
  std::optional<core::Rigid3d> cam_from_world; // nullopt = failed
  std::vector<float> depth;                    // H * W in the poses' scale (empty when unknown)
  std::vector<float> confidence;               // H * W
};

struct InferResult {
  int width = 0, height = 0;
  Eigen::Vector2d principal_point = Eigen::Vector2d::Zero();
  std::vector<FrameResult> frames;
  std::vector<EdgeRecord> edges;
  std::vector<int> failed;                     // frame indices
  GlobalPoseResult global;
  TranslationScale translation_scale = TranslationScale::kMeasured;  // options.global.translation.scale
  std::vector<std::pair<std::string, double>> timings;  // stage -> seconds
  core::PinholeCamera camera(int frame) const;
};

// masks: per frame (H x W, non-zero = hand-object) or empty.
// images: the frames as the source sees them (its width x height; the network's input), one per
// mask; needed by options.photometric only (may be empty otherwise).
InferResult run_inference(PointmapSource& source, const std::vector<std::vector<uint8_t>>& masks,
                          const InferOptions& options, const std::vector<core::ImageU8>& images = {});

// "all", "window:K", "knn:K", "similar:K", "ladder:K" -> selection and K; throws InputError otherwise.
void parse_pair_selection(const std::string& text, PairSelection& selection, int& k);

}  // namespace host3r::infer
