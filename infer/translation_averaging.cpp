#include "infer/translation_averaging.h"

#include "core/util/check.h"
#include "core/util/stats.h"
#include "infer/block_system.h"

#include <algorithm>
#include <cmath>

namespace host3r::infer {

const char* translation_scale_name(TranslationScale scale) {
  switch (scale) {
    case TranslationScale::kMeasured: return "measured";
    case TranslationScale::kPerEdge: return "per_edge";
  }
  return "unknown";
}

void TranslationAveragingOptions::check() const {
  if (robust != RobustKernel::kNone) {
    if (!(robust_scale > 0.0))
      core::throw_input_error("translation_averaging.robust_scale: expected > 0, got {}", robust_scale);
    if (!(robust_start >= robust_scale))
      core::throw_input_error("translation_averaging.robust_start: expected >= robust_scale ({}), got {}",
                              robust_scale, robust_start);
    if (irls_iterations < 1)
      core::throw_input_error("translation_averaging.irls_iterations: expected >= 1, got {}", irls_iterations);
  }
}

namespace {

struct EdgeTerm {
  Eigen::Matrix3d p;  // I or the projection orthogonal to the measured direction
  Eigen::Vector3d b;  // target of P (c_j - c_i)
};

// Solves min sum w |P (c_j - c_i) - b|^2 with c_0 = 0; false when the system is singular.
// With every P = I (isotropic) the normal equations are the weighted graph Laplacian times I3:
// one n - 1 scalar system with three right-hand sides instead of a 3 (n - 1) one.
bool solve(int n, const std::vector<TranslationEdge>& edges, const std::vector<EdgeTerm>& terms,
           const std::vector<double>& w, bool isotropic, std::vector<Eigen::Vector3d>* centers) {
  centers->assign(n, Eigen::Vector3d::Zero());
  if (n == 1) return true;
  const int block = isotropic ? 1 : 3;
  BlockSystem a(n - 1, block, static_cast<int64_t>(edges.size()));
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero((n - 1) * block, isotropic ? 3 : 1);
  // rhs row block of node f (> 0) gets +-g: one row of 3 (isotropic) or a 3-vector.
  const auto add_rhs = [&](int f, const Eigen::Vector3d& g) {
    if (isotropic)
      rhs.row(f - 1) += g.transpose();
    else
      rhs.block<3, 1>(3 * (f - 1), 0) += g;
  };
  for (size_t k = 0; k < edges.size(); ++k) {
    const int i = edges[k].i, j = edges[k].j;
    const Eigen::Vector3d g = w[k] * terms[k].p.transpose() * terms[k].b;
    if (isotropic) {
      if (i > 0) a.add_scaled_identity(i - 1, i - 1, w[k]);
      if (j > 0) a.add_scaled_identity(j - 1, j - 1, w[k]);
      if (i > 0 && j > 0) a.add_scaled_identity(i - 1, j - 1, -w[k]);
    } else {
      const Eigen::Matrix3d h = w[k] * terms[k].p.transpose() * terms[k].p;
      if (i > 0) a.add_diagonal(i - 1, h);
      if (j > 0) a.add_diagonal(j - 1, h);
      if (i > 0 && j > 0) a.add_pair(i - 1, j - 1, -h);
    }
    if (j > 0) add_rhs(j, g);
    if (i > 0) add_rhs(i, -g);
  }
  a.finalize();
  // A rank-deficient system can still factorise with a (near) zero pivot: factorize checks them.
  if (!a.factorize()) return false;
  const Eigen::MatrixXd x = a.solve(rhs);
  if (!x.allFinite()) return false;
  for (int f = 1; f < n; ++f)
    (*centers)[f] = isotropic ? Eigen::Vector3d(x.row(f - 1).transpose()) : Eigen::Vector3d(x.block<3, 1>(3 * (f - 1), 0));
  return true;
}

double median(std::vector<double> v) { return v.empty() ? 0.0 : core::upper_median(std::move(v)); }

}  // namespace

TranslationAveragingResult average_translations(int num_frames, const std::vector<Eigen::Matrix3d>& rotations,
                                                const std::vector<TranslationEdge>& edges,
                                                const TranslationAveragingOptions& options) {
  options.check();
  HOST3R_CHECK(static_cast<int>(rotations.size()) == num_frames && num_frames >= 1);
  TranslationAveragingResult result;
  const size_t m = edges.size();
  for (const TranslationEdge& e : edges)
    HOST3R_CHECK_MSG(e.i >= 0 && e.j >= 0 && e.i < num_frames && e.j < num_frames && e.i != e.j &&
                         e.weight > 0.0,
                     "edge ({}, {}) weight {} with {} frames", e.i, e.j, e.weight, num_frames);
  std::vector<EdgeTerm> terms(m);
  std::vector<Eigen::Vector3d> direction(m);
  int reference = -1;
  if (options.scale == TranslationScale::kPerEdge) {
    reference = options.reference_edge;
    if (reference < 0) {
      for (size_t k = 0; k < m; ++k)
        if (reference < 0 || edges[k].weight > edges[reference].weight) reference = static_cast<int>(k);
    }
    HOST3R_CHECK_MSG(reference >= 0 && reference < static_cast<int>(m), "reference edge {} of {}", reference, m);
  }
  for (size_t k = 0; k < m; ++k) {
    const Eigen::Vector3d d = rotations[edges[k].i] * edges[k].translation;
    direction[k] = d.norm() > 0.0 ? Eigen::Vector3d(d / d.norm()) : Eigen::Vector3d::Zero();
    if (options.scale == TranslationScale::kMeasured || static_cast<int>(k) == reference) {
      terms[k] = {Eigen::Matrix3d::Identity(), d};
    } else {
      terms[k] = {Eigen::Matrix3d::Identity() - direction[k] * direction[k].transpose(), Eigen::Vector3d::Zero()};
    }
  }
  std::vector<double> w(m);
  for (size_t k = 0; k < m; ++k) w[k] = edges[k].weight;
  auto residuals_of = [&](const std::vector<Eigen::Vector3d>& c) {
    std::vector<double> r(m);
    for (size_t k = 0; k < m; ++k)
      r[k] = (terms[k].p * (c[edges[k].j] - c[edges[k].i]) - terms[k].b).norm();
    return r;
  };
  auto median_length = [&](const std::vector<Eigen::Vector3d>& c) {
    std::vector<double> len(m);
    for (size_t k = 0; k < m; ++k) len[k] = (c[edges[k].j] - c[edges[k].i]).norm();
    return median(len);
  };
  std::vector<Eigen::Vector3d> centers;
  const bool isotropic = options.scale == TranslationScale::kMeasured;
  if (!solve(num_frames, edges, terms, w, isotropic, &centers)) {
    result.failure = "translation system is singular (graph not connected or not parallel-rigid)";
    return result;
  }
  if (options.robust != RobustKernel::kNone) {
    double rel = options.robust_start;
    for (int it = 0; it < options.irls_iterations; ++it) {
      const std::vector<double> r = residuals_of(centers);
      const double c = rel * std::max(median_length(centers), 1e-12);
      // The reference edge fixes the global scale; reweighting it away would leave the scale free.
      for (size_t k = 0; k < m; ++k)
        if (static_cast<int>(k) != reference)
          w[k] = edges[k].weight * std::max(robust_weight(options.robust, r[k], c), 1e-12);
      std::vector<Eigen::Vector3d> next;
      if (!solve(num_frames, edges, terms, w, isotropic, &next)) {
        result.failure = fmt::format("translation system became singular at IRLS iteration {}", it);
        return result;
      }
      double change = 0.0;
      for (int i = 0; i < num_frames; ++i) change = std::max(change, (next[i] - centers[i]).norm());
      centers.swap(next);
      result.irls_iterations = it + 1;
      if (rel <= options.robust_scale && change <= 1e-12 * std::max(1.0, median_length(centers))) break;
      rel = std::max(options.robust_scale, 0.5 * rel);
    }
  }
  result.ok = true;
  result.centers = centers;
  result.reference_edge = reference;
  result.edge_weights = w;
  result.edge_scales.assign(m, 1.0);
  result.residuals.resize(m);
  for (size_t k = 0; k < m; ++k) {
    const Eigen::Vector3d delta = centers[edges[k].j] - centers[edges[k].i];
    const Eigen::Vector3d d = rotations[edges[k].i] * edges[k].translation;
    if (options.scale == TranslationScale::kPerEdge && static_cast<int>(k) != reference && d.norm() > 0.0)
      result.edge_scales[k] = direction[k].dot(delta) / d.norm();
    result.residuals[k] = (result.edge_scales[k] * d - delta).norm();
  }
  return result;
}

}  // namespace host3r::infer
