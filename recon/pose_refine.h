#pragma once
// Geometric pose refinement from depth: simultaneous multi-view registration of the frames'
// hand-object points, run before fusion (TSDF / visual hull) or before the neural stage.
//
// Each frame contributes up to `points_per_frame` back-projected depth pixels inside its mask,
// with normals from the depth image (cross product of the neighbours' back-projections). Every
// round, each frame's points are matched to the nearest points of its `neighbours` nearest
// frames by viewing direction (one KD-tree per frame; normals within `normal_gate_deg`), and one
// damped Gauss-Newton step of the joint problem moves all frames at once: robust (Cauchy)
// point-to-plane residuals (Chen & Medioni 1992; the plane of n_p + n_q, Rusinkiewicz 2019) plus
// a small point-to-point term so that sliding along planes and cylinders stays determined, each
// correspondence coupling the 6-DoF updates of its two frames (sparse normal equations: the
// simultaneous multi-view registration of Bergevin et al. 1996 / Pulli 1999, solved jointly
// rather than frame by frame, which is what lets consensus form in tens of rounds). The mean
// update is removed each round so the set as a whole keeps its place; at the end the set is
// brought back into the input's frame by the rigid fit of its anchor points to the input poses'.
// The correspondence gate shrinks geometrically from `start_gate` to `end_gate` (fractions of
// the scene radius: the median over frames of the RMS distance of a frame's points to their
// centroid), which is what widens the basin: early rounds see coarse overlap, late rounds the
// fine surface.
//
// Before the rounds, with `recentre`, each camera is turned about its own centre so that its
// points' centroid lies on its line of sight to the consensus centre (the per-axis median of the
// frames' centroids): a camera rotated about its own centre moves the whole scene off the
// others; rotations about the scene are left to the rounds.
//
// Optional pose-graph prior: relative poses measured between frames (infer's edges.json) pull
// frame b's anchor points towards where frame a's pose and the edge put them, with the edge's
// weight (1 = as much as the frame's point terms), both frames moving, with the point terms'
// Cauchy weight (an edge that disagrees by more than the gate fades out).
//
// After the rounds a frame whose final inlier fraction (points within 3 x the final gate of the
// others) is below `min_inlier_fraction` x the median frame's or below `min_inlier_absolute`,
// or whose correction exceeds `max_correction_deg`, is reported as diverged and keeps its input
// pose (halfway through, frames below the relative bound stop serving as targets of the others). When at least `max_diverged_fraction` of the
// frames diverge the whole refinement is rejected and every frame keeps its input pose.
#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/geometry/rigid3.h"
#include "recon/recon_input.h"

namespace host3r::recon {

struct PoseRefineOptions {
  int rounds = 150;
  int points_per_frame = 1500;
  int neighbours = 8;           // frames each frame is aligned to (nearest viewing directions)
  double start_gate = 0.6;      // correspondence distance at the first round, x scene radius
  double end_gate = 0.03;       // at the last round
  double point_weight = 0.1;
  bool symmetric = true;        // plane of n_p + n_q (Rusinkiewicz 2019) instead of n_q
  double normal_gate_deg = 60;  // correspondences whose normals differ more are dropped    // point-to-point term relative to point-to-plane
  double damping = 1e-3;        // Levenberg-Marquardt: diagonal entries scaled by 1 + damping
  double max_step_deg = 5.0;    // per round and frame
  bool recentre = true;
  double min_inlier_fraction = 0.6;  // of the median frame's
  double min_inlier_absolute = 0.3;
  double max_correction_deg = 60.0;
  double max_diverged_fraction = 1.0 / 3;
  uint64_t seed = 0;
  void check() const;
};

// A measured relative pose between two frames (indices into ReconInput::frames):
// a_from_b = cam_a_from_cam_b, with a weight (1 = a frame's worth of point terms).
// rotation_only: only the relative rotation is trusted (infer's edges: their translations have
// a per-pair scale); the prior then keeps the current relative translation.
struct RelativePosePrior {
  int a = 0, b = 0;
  core::Rigid3d a_from_b;
  double weight = 1.0;
  bool rotation_only = false;
};

// The kept edges of a `host3r infer` edges.json ({"format": "host3r.edges", "edges": [{"i",
// "j" (frame ids), "kept", "weight", "cam_i_from_cam_j": {"qw","qx","qy","qz","t"}}]}) as
// rotation-only priors between frames of `input` (edges naming frames it lacks are skipped),
// each with weight `weight` x the edge's weight / the mean edge weight. Throws InputError
// naming the file and key when it is malformed.
std::vector<RelativePosePrior> read_edge_priors(const std::filesystem::path& edges_json, const ReconInput& input,
                                                double weight);

// How far a camera moved between two world_from_cam poses: rotation (degrees) and
// camera-centre displacement (units of the poses).
struct PoseChange {
  double deg = 0, distance = 0;
};
PoseChange pose_change(const core::Rigid3d& from, const core::Rigid3d& to);

struct PoseRefineFrame {
  double correction_deg = 0;   // rotation between input and refined world_from_cam
  double correction_m = 0;     // camera-centre displacement (units of the input)
  double inlier_fraction = 0;  // final, at 3 x end gate
  double rmse = 0;             // final point-to-plane RMS of the inliers
  int points = 0;
  bool diverged = false;
};

struct PoseRefineReport {
  double scene_radius = 0;
  std::vector<double> round_gate;        // correspondence gate per round (input units)
  std::vector<double> round_mean_step_deg;  // mean rotation update per round
  std::vector<double> round_rmse;        // mean inlier point-to-plane RMS per round
  std::vector<PoseRefineFrame> frames;
  int diverged = 0;
  bool rejected = false;  // too many frames diverged: all input poses kept
  double seconds = 0;
};

// Refined world_from_cam per frame of `input` (every frame needs depth; frames without a mask
// use every valid depth pixel). Throws InputError when fewer than two frames have points.
std::vector<core::Rigid3d> refine_poses_from_depth(const ReconInput& input, const PoseRefineOptions& options,
                                                    const std::vector<RelativePosePrior>& priors = {},
                                                    PoseRefineReport* report = nullptr);

}  // namespace host3r::recon
