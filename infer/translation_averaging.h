#pragma once
// Translation averaging, the method's linear objective (shared/spec/pose-averaging.md):
//   min over c_1 .. c_N of sum w_ij |s_ij R_i t_ij - (c_j - c_i)|^2,  c_0 = 0 (anchor)
// where R_i = world_from_cam_i rotation (from rotation averaging), t_ij = translation of
// cam_i_from_cam_j (camera j's centre in camera i's frame) and c_i = camera i's centre in
// the world (world_from_cam_i translation). Normal equations in a BlockSystem (dense for
// dense graphs, sparse LDL^T otherwise); with kMeasured they are the scalar weighted graph
// Laplacian (times I3), solved once for the three coordinates.
// Scale handling (say which in the output):
//  - kMeasured: s_ij = 1, the pairwise translations are taken as metric-consistent.
//  - kPerEdge: one unknown scale per edge, the reference edge's s fixed to 1 (global scale).
//    Each free s_ij is eliminated in closed form, leaving the residual
//    (I - d d^T)(c_j - c_i) with d = R_i t_ij / |R_i t_ij|; afterwards
//    s_ij = d . (c_j - c_i) / |t_ij|. The graph must be parallel-rigid (a complete or window
//    graph of non-collinear cameras is). The reference edge must be trustworthy (the default,
//    the heaviest edge, is the one with the most support); IRLS never reweights it.
//    Tested exact and with noise; with corrupted edges the projected residuals let a wrong
//    direction pull the solution, so per-edge scale + outliers is not claimed robust.
// Robust option: IRLS with a Huber or Geman-McClure kernel whose scale is
// robust_scale x the median edge length |c_j - c_i| of the current solution, annealed from
// robust_start x down to robust_scale x.
#include "infer/robust_kernel.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace host3r::infer {

struct TranslationEdge {
  int i = 0;
  int j = 0;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // t_ij of cam_i_from_cam_j
  double weight = 1.0;
};

enum class TranslationScale { kMeasured, kPerEdge };
const char* translation_scale_name(TranslationScale scale);

struct TranslationAveragingOptions {
  TranslationScale scale = TranslationScale::kMeasured;
  int reference_edge = -1;     // kPerEdge: index of the edge with s = 1; -1 = the heaviest
  RobustKernel robust = RobustKernel::kNone;
  double robust_scale = 0.05;  // final kernel scale, fraction of the median edge length
  double robust_start = 1.0;   // first kernel scale, same unit
  int irls_iterations = 30;
  void check() const;
};

struct TranslationAveragingResult {
  bool ok = false;
  std::string failure;
  std::vector<Eigen::Vector3d> centers;  // c_i, camera centres in the world, c_0 = 0
  std::vector<double> edge_scales;       // s_ij (all 1 for kMeasured)
  std::vector<double> residuals;         // |s R_i t_ij - (c_j - c_i)| per edge
  std::vector<double> edge_weights;      // weights of the final solve
  int reference_edge = -1;
  int irls_iterations = 0;
};

// rotations: world_from_cam_i rotation per frame. The graph must be connected.
TranslationAveragingResult average_translations(int num_frames, const std::vector<Eigen::Matrix3d>& rotations,
                                                const std::vector<TranslationEdge>& edges,
                                                const TranslationAveragingOptions& options = {});

}  // namespace host3r::infer
