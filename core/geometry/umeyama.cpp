#include "core/geometry/umeyama.h"

#include "core/util/check.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <fmt/format.h>

#include <cmath>

namespace host3r::core {

const char* alignment_status_name(AlignmentStatus status) {
  switch (status) {
    case AlignmentStatus::kOk: return "ok";
    case AlignmentStatus::kTooFewPoints: return "too_few_points";
    case AlignmentStatus::kDegenerate: return "degenerate";
  }
  return "unknown";
}

AlignmentResult umeyama(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                        const UmeyamaOptions& options, const Eigen::VectorXd& weights) {
  HOST3R_CHECK_MSG(src.cols() == dst.cols(), "umeyama: {} source vs {} target points", src.cols(),
                   dst.cols());
  const Eigen::Index n = src.cols();
  HOST3R_CHECK_MSG(weights.size() == 0 || weights.size() == n,
                   "umeyama: {} weights for {} points", weights.size(), n);
  const Eigen::VectorXd w = weights.size() == 0 ? Eigen::VectorXd::Ones(n) : weights;
  HOST3R_CHECK_MSG(w.allFinite() && (w.array() >= 0.0).all(), "umeyama: weights must be finite and >= 0");

  AlignmentResult result;
  // Scalar loops rather than Eigen reductions over VectorXd: GCC 12 reports a false
  // -Wmaybe-uninitialized inside Eigen's AVX-512 reduction kernels.
  Eigen::Index used = 0;
  double w_sum = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    used += w[i] > 0.0 ? 1 : 0;
    w_sum += w[i];
  }
  if (used < 3) {
    result.status = AlignmentStatus::kTooFewPoints;
    result.message = fmt::format("need at least 3 points with positive weight, got {}", used);
    return result;
  }
  Eigen::Vector3d mu_src = Eigen::Vector3d::Zero();
  Eigen::Vector3d mu_dst = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    mu_src += w[i] * src.col(i);
    mu_dst += w[i] * dst.col(i);
  }
  mu_src /= w_sum;
  mu_dst /= w_sum;
  double var_src = 0.0;
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d a = src.col(i) - mu_src;
    const Eigen::Vector3d b = dst.col(i) - mu_dst;
    var_src += w[i] * a.squaredNorm();
    sigma.noalias() += w[i] * b * a.transpose();
  }
  var_src /= w_sum;
  sigma /= w_sum;

  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d d = svd.singularValues();
  if (!(var_src > 0.0) || !(d[0] > 0.0)) {
    result.status = AlignmentStatus::kDegenerate;
    result.message = "points are coincident (zero spread)";
    return result;
  }
  if (d[1] <= options.degenerate_tol * d[0]) {
    result.status = AlignmentStatus::kDegenerate;
    result.message = fmt::format(
        "points are collinear: second singular value of the cross-covariance {:.3g} <= {:.1g} x first {:.3g}",
        d[1], options.degenerate_tol, d[0]);
    return result;
  }
  Eigen::Vector3d s_diag(1.0, 1.0, 1.0);
  if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) {
    s_diag[2] = -1.0;
    // With coplanar points (d[2] = 0) the third singular direction's sign is arbitrary, so
    // flipping it is not a reflection of the data.
    result.reflection_fixed = d[2] > options.degenerate_tol * d[0];
  }
  const Eigen::Matrix3d r = svd.matrixU() * s_diag.asDiagonal() * svd.matrixV().transpose();
  const double scale = options.with_scale ? d.dot(s_diag) / var_src : 1.0;
  const Eigen::Vector3d t = mu_dst - scale * (r * mu_src);

  result.status = AlignmentStatus::kOk;
  result.dst_from_src = Sim3d(scale, r, t);
  double sq = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    sq += w[i] * (dst.col(i) - result.dst_from_src * Eigen::Vector3d(src.col(i))).squaredNorm();
  result.rms_error = std::sqrt(sq / w_sum);
  return result;
}

}  // namespace host3r::core
