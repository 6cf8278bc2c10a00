#pragma once
// Rigid hand-object pose evaluation, the SHOWMe protocol (../shared/spec/evaluation.md,
// "Rigid transformation (pose) evaluation"), per sequence and across sequences.
//
// Per sequence, with N GT frames and the M <= N of them the method recovered (matched by id):
//   detection rate        = M / N * 100
//   RRE_ij (deg)          = angle(Rrel_gt_ij^T Rrel_est_ij), Rrel_ij = R_i^-1 R_j, all M x M ordered
//                           pairs, i = j included; R = rotation of world_from_cam
//   camera positions c_i  = translation of world_from_cam (camera centre in the object frame)
//   alignment             = similarity (Umeyama with scale) mapping est positions onto GT
//   absolute trans. error = |c_gt_i - A(c_est_i)|
//   absolute rot. error   = angle(R_gt_i^T R_A R_est_i), R_A the alignment's rotation (deg);
//                           not in evaluation.md's tables, reported beside them
//   RTE_ij (m)            = |(c_gt_i - c_gt_j) - (A(c_est_i) - A(c_est_j))|, all M x M pairs
//                           (on the aligned estimate, as the public script does)
//   threshold score (%)   = #{recovered pairs with RRE < deg and RTE < m} / N^2 * 100 (strict <),
//                           for (deg, m) in (5,.05) (10,.10) (15,.15) (20,.20) (25,.25) (30,.30)
// Across sequences: the mean of the per-sequence values.
//
// Options that change the protocol (first-frame alignment, the public script's position
// source) are recorded by name in SequencePoseResult::deviations.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "core/io/pose_file.h"
#include "core/geometry/sim3.h"

namespace host3r::eval {

enum class PoseAlignment {
  kSimilarity,  // the protocol: Umeyama with scale on all recovered camera positions
  kFirstFrame,  // variant: rotation and position from the first common frame, scale by least squares
};

enum class PositionSource {
  kCameraCentre,          // the protocol (evaluation.md): translation of world_from_cam
  kCamFromObjTranslation, // what the public script eval_colmap_rel_pose_latest.py aligns: the
                          // translation of cam_from_obj = inv(f_trans) (the object origin seen from
                          // the camera); not similarity-invariant
};

struct PoseThreshold {
  double deg = 0;
  double m = 0;
};

// The protocol's six (deg, m) pairs.
std::vector<PoseThreshold> showme_pose_thresholds();

struct PoseEvalOptions {
  PoseAlignment alignment = PoseAlignment::kSimilarity;
  PositionSource positions = PositionSource::kCameraCentre;
  // kFirstFrame only: a fixed est->GT scale (e.g. 1 for metric estimates); <= 0 fits it.
  double first_frame_scale = 0.0;
  std::vector<PoseThreshold> thresholds = showme_pose_thresholds();
  // Extra curve for plots: score at (d deg, d cm) for d = 1..curve_max_deg.
  int curve_max_deg = 60;
  void check() const;  // throws InputError on an invalid option
};

struct ThresholdScore {
  PoseThreshold threshold;
  double score_percent = 0;  // RRE < deg AND RTE < m, over N^2
  double rre_percent = 0;    // RRE < deg alone, over N^2
  double rte_percent = 0;    // RTE < m alone, over N^2
  int64_t pairs = 0;         // number of recovered pairs with both
};

struct SequencePoseResult {
  std::string name;
  int64_t num_gt_frames = 0;         // N
  int64_t num_recovered = 0;         // M
  int64_t num_est_without_gt = 0;    // estimated frames whose id has no GT pose (ignored)
  double detection_rate_percent = 0;
  // NaN when M = 0.
  double rre_mean_deg = 0;
  double rre_median_deg = 0;
  double rte_mean_m = 0;
  double rte_median_m = 0;
  double abs_trans_mean_m = 0;
  double abs_trans_median_m = 0;
  double abs_rot_mean_deg = 0;
  double abs_rot_median_deg = 0;
  std::vector<ThresholdScore> thresholds;
  // (d, score%) for d = 1..curve_max_deg: RRE < d deg and RTE < d cm, over N^2.
  std::vector<std::pair<double, double>> threshold_curve;
  // Histograms of the M x M pair errors (for CDF plots): RRE in 1-degree bins [k, k+1),
  // k = 0..179; RTE in 1 cm bins [k, k+1) cm, k = 0..99, plus one overflow bin.
  std::vector<int64_t> rre_histogram;
  std::vector<int64_t> rte_histogram;
  core::Sim3d est_to_gt;  // the alignment applied to the estimate's positions (and meshes)
  // Per recovered frame, in increasing id order.
  std::vector<int64_t> recovered_ids;
  std::vector<double> frame_rre_mean_deg;  // mean over j of RRE_ij
  std::vector<double> frame_rte_mean_m;    // mean over j of RTE_ij
  std::vector<double> frame_abs_trans_m;
  std::vector<double> frame_abs_rot_deg;
  std::vector<Eigen::Vector3d> gt_positions;           // c_gt_i
  std::vector<Eigen::Vector3d> est_positions_aligned;  // A(c_est_i)
  std::vector<int64_t> missing_ids;  // GT frames without an estimate
  std::vector<std::string> deviations;  // every way this run differs from evaluation.md
  std::vector<std::string> notes;       // facts a reader needs (e.g. how the public script differs)
};

// Evaluates one sequence. GT ids must be unique (InputError otherwise); est frames whose id is
// not in GT are counted in num_est_without_gt, ignored and named in deviations.
SequencePoseResult evaluate_poses(const std::vector<core::FramePose>& gt, const std::vector<core::FramePose>& est,
                                  const PoseEvalOptions& options = {}, std::string name = {});

struct AggregatePoseResult {
  int64_t num_sequences = 0;
  int64_t num_sequences_with_poses = 0;  // M > 0: the sequences the error means are over
  double detection_rate_percent = 0;     // mean over all sequences
  double rre_mean_deg = 0;               // mean over sequences with M > 0 of the per-sequence means
  double rte_mean_m = 0;
  double abs_trans_mean_m = 0;
  double abs_rot_mean_deg = 0;
  std::vector<ThresholdScore> thresholds;  // mean over all sequences (a sequence with M = 0 scores 0)
  std::vector<std::pair<double, double>> threshold_curve;
  std::vector<std::string> deviations;   // union of the sequences' deviations
};

AggregatePoseResult aggregate_poses(const std::vector<SequencePoseResult>& sequences);

}  // namespace host3r::eval
