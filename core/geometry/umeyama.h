#pragma once
// Least-squares alignment of corresponding point sets (Umeyama, "Least-squares estimation of
// transformation parameters between two point patterns", IEEE TPAMI 13(4), 1991):
//   min over (s, R, t) of sum_i w_i |dst_i - (s R src_i + t)|^2,  R in SO(3)
// with s fixed to 1 for the rigid variant. The reflection case (det(U) det(V) < 0) is handled
// by flipping the smallest singular direction, so R is always a proper rotation.
#include "core/geometry/sim3.h"

#include <Eigen/Core>

#include <string>

namespace host3r::core {

enum class AlignmentStatus {
  kOk,
  kTooFewPoints,   // fewer than 3 points with positive weight
  kDegenerate,     // coincident or collinear points: the rotation is not determined
};
const char* alignment_status_name(AlignmentStatus status);

struct AlignmentResult {
  AlignmentStatus status = AlignmentStatus::kTooFewPoints;
  std::string message;      // why, when status != kOk
  Sim3d dst_from_src;       // identity unless kOk; scale == 1 for the rigid variant
  double rms_error = 0.0;   // sqrt(sum w |residual|^2 / sum w) after alignment
  bool reflection_fixed = false;  // the unconstrained optimum was a reflection (non-coplanar data)
  bool ok() const { return status == AlignmentStatus::kOk; }
};

struct UmeyamaOptions {
  bool with_scale = true;
  // Collinearity test: the second singular value of the weighted cross-covariance must exceed
  // this fraction of the first.
  double degenerate_tol = 1e-10;
};

// src and dst are 3 x N with column i corresponding; weights is empty (all 1) or has N
// non-negative finite entries. Sizes are caller invariants (checked, abort on violation).
AlignmentResult umeyama(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                        const UmeyamaOptions& options = {},
                        const Eigen::VectorXd& weights = Eigen::VectorXd());

}  // namespace host3r::core
