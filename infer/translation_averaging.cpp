#include "infer/translation_averaging.h"

#include "core/util/check.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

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

using SpMat = Eigen::SparseMatrix<double>;

struct EdgeTerm {
  Eigen::Matrix3d p;  // I or the projection orthogonal to the measured direction
  Eigen::Vector3d b;  // target of P (c_j - c_i)
};

// Solves min sum w |P (c_j - c_i) - b|^2 with c_0 = 0; false when the system is singular.
bool solve(int n, const std::vector<TranslationEdge>& edges, const std::vector<EdgeTerm>& terms,
           const std::vector<double>& w, std::vector<Eigen::Vector3d>* centers) {
  centers->assign(n, Eigen::Vector3d::Zero());
  if (n == 1) return true;
  std::vector<Eigen::Triplet<double>> t;
  t.reserve(edges.size() * 36);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(3 * (n - 1));
  auto add_block = [&](int a, int b, const Eigen::Matrix3d& m) {
    if (a == 0 || b == 0) return;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) t.emplace_back(3 * (a - 1) + r, 3 * (b - 1) + c, m(r, c));
  };
  for (size_t k = 0; k < edges.size(); ++k) {
    const int i = edges[k].i, j = edges[k].j;
    const Eigen::Matrix3d h = w[k] * terms[k].p.transpose() * terms[k].p;
    const Eigen::Vector3d g = w[k] * terms[k].p.transpose() * terms[k].b;
    add_block(i, i, h);
    add_block(j, j, h);
    add_block(i, j, -h);
    add_block(j, i, -h);
    if (j > 0) rhs.segment<3>(3 * (j - 1)) += g;
    if (i > 0) rhs.segment<3>(3 * (i - 1)) -= g;
  }
  SpMat a(3 * (n - 1), 3 * (n - 1));
  a.setFromTriplets(t.begin(), t.end());
  Eigen::SimplicialLDLT<SpMat> ldlt(a);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::VectorXd x = ldlt.solve(rhs);
  if (ldlt.info() != Eigen::Success || !x.allFinite()) return false;
  // A rank-deficient system can still factorise with a (near) zero pivot: check the pivots.
  const Eigen::VectorXd d = ldlt.vectorD();
  double d_max = 0.0, d_min = std::numeric_limits<double>::infinity();
  for (Eigen::Index k = 0; k < d.size(); ++k) {
    d_max = std::max(d_max, std::abs(d[k]));
    d_min = std::min(d_min, std::abs(d[k]));
  }
  if (!(d_min > 1e-12 * d_max)) return false;
  for (int i = 1; i < n; ++i) (*centers)[i] = x.segment<3>(3 * (i - 1));
  return true;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  return v[m];
}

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
  if (!solve(num_frames, edges, terms, w, &centers)) {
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
      if (!solve(num_frames, edges, terms, w, &next)) {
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
