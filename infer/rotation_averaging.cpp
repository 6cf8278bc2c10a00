#include "infer/rotation_averaging.h"

#include "core/geometry/angles.h"
#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "infer/block_system.h"
#include "infer/pair_graph.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <Spectra/SymEigsSolver.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <numbers>
#include <optional>
#include <thread>
#include <unordered_map>

namespace host3r::infer {

using Mat = Eigen::MatrixXd;

void ShonanOptions::check() const {
  if (p_min < 3 || p_max < p_min)
    core::throw_input_error("shonan: need 3 <= p_min <= p_max, got p_min = {}, p_max = {}", p_min, p_max);
  if (!(certificate_tol >= 0.0))
    core::throw_input_error("shonan.certificate_tol: expected >= 0, got {}", certificate_tol);
  if (max_iterations < 1 || max_inner_iterations < 1)
    core::throw_input_error("shonan: iteration limits must be >= 1, got {} and {}", max_iterations,
                            max_inner_iterations);
  if (!(gradient_tol > 0.0)) core::throw_input_error("shonan.gradient_tol: expected > 0, got {}", gradient_tol);
}

void RotationAveragingOptions::check() const {
  shonan_options.check();
  if (init == RotationInit::kConsistentTree && (!(triangle_threshold_deg > 0.0) || max_triangles < 1))
    core::throw_input_error("rotation_averaging: triangle_threshold_deg must be > 0 and max_triangles >= 1, got {} and {}",
                            triangle_threshold_deg, max_triangles);
  if (robust != RobustKernel::kNone) {
    if (!(robust_scale_deg > 0.0))
      core::throw_input_error("rotation_averaging.robust_scale_deg: expected > 0, got {}", robust_scale_deg);
    if (!(robust_start_deg >= robust_scale_deg))
      core::throw_input_error("rotation_averaging.robust_start_deg: expected >= robust_scale_deg ({}), got {}",
                              robust_scale_deg, robust_start_deg);
    if (irls_iterations < 1)
      core::throw_input_error("rotation_averaging.irls_iterations: expected >= 1, got {}", irls_iterations);
  }
}

namespace {

// Scalar loops for the reductions: GCC 12 reports false -Wmaybe-uninitialized warnings inside
// Eigen's AVX-512 reduction kernels.
double inner(const Mat& a, const Mat& b) {
  const double* pa = a.data();
  const double* pb = b.data();
  double s = 0.0;
  for (Eigen::Index k = 0; k < a.size(); ++k) s += pa[k] * pb[k];
  return s;
}

void check_graph(int n, const std::vector<RotationEdge>& edges) {
  HOST3R_CHECK(n >= 1);
  DisjointSets sets(n);
  int components = n;
  for (const RotationEdge& e : edges) {
    HOST3R_CHECK_MSG(e.i >= 0 && e.j >= 0 && e.i < n && e.j < n && e.i != e.j, "edge ({}, {}) with {} frames",
                     e.i, e.j, n);
    HOST3R_CHECK_MSG(e.weight > 0.0 && std::isfinite(e.weight), "edge ({}, {}) weight {}", e.i, e.j, e.weight);
    if (sets.unite(e.i, e.j)) --components;
  }
  HOST3R_CHECK_MSG(components == 1, "rotation averaging needs a connected graph (keep the largest component first)");
}

BlockSystem connection_laplacian(int n, const std::vector<RotationEdge>& edges, double scale) {
  BlockSystem l(n, 3, static_cast<int64_t>(edges.size()));
  std::vector<double> degree(n, 0.0);
  for (const RotationEdge& e : edges) {
    const double w = e.weight * scale;
    degree[e.i] += w;
    degree[e.j] += w;
    l.add_pair(e.i, e.j, -w * e.rotation);
  }
  for (int i = 0; i < n; ++i) l.add_scaled_identity(i, i, degree[i]);
  l.finalize();
  return l;
}

Eigen::Matrix3d sym(const Eigen::Matrix3d& m) { return 0.5 * (m + m.transpose()); }

Mat project_tangent(const Mat& y, const Mat& v) {
  Mat out = v;
  for (Eigen::Index i = 0; i < y.cols() / 3; ++i) {
    const auto yi = y.middleCols(3 * i, 3);
    const Eigen::Matrix3d s = sym(yi.transpose() * v.middleCols(3 * i, 3));
    out.middleCols(3 * i, 3).noalias() -= yi * s;
  }
  return out;
}

Mat retract(const Mat& y, const Mat& v) {
  Mat out(y.rows(), y.cols());
  for (Eigen::Index i = 0; i < y.cols() / 3; ++i) {
    const Mat m = y.middleCols(3 * i, 3) + v.middleCols(3 * i, 3);
    const Eigen::JacobiSVD<Mat> svd(m, Eigen::ComputeThinU | Eigen::ComputeThinV);
    out.middleCols(3 * i, 3) = svd.matrixU() * svd.matrixV().transpose();
  }
  return out;
}

// Lambda_i = sym(Y_i^T (Y L)_i), stored as 3 x 3N.
Mat lambda_blocks(const Mat& y, const Mat& yl) {
  Mat lam(3, y.cols());
  for (Eigen::Index i = 0; i < y.cols() / 3; ++i)
    lam.middleCols(3 * i, 3) = sym(y.middleCols(3 * i, 3).transpose() * yl.middleCols(3 * i, 3));
  return lam;
}

// Riemannian Hessian: Proj(2 (V L - V_i Lambda_i)).
Mat hessian(const Mat& y, const BlockSystem& l, const Mat& lam, const Mat& v) {
  Mat e = l.right_multiply(v);
  for (Eigen::Index i = 0; i < y.cols() / 3; ++i)
    e.middleCols(3 * i, 3) -= v.middleCols(3 * i, 3) * lam.middleCols(3 * i, 3);
  return project_tangent(y, 2.0 * e);
}

double cost(const Mat& y, const BlockSystem& l) { return inner(y, l.right_multiply(y)); }

ShonanLevel optimize_level(Mat& y, const BlockSystem& l, const ShonanOptions& o) {
  const int n = static_cast<int>(y.cols() / 3);
  const double delta_max = 2.0 * std::sqrt(3.0 * n);
  double delta = delta_max / 8.0;
  ShonanLevel level;
  level.p = static_cast<int>(y.rows());
  const double g_tol = o.gradient_tol * std::sqrt(static_cast<double>(n));
  Mat yl = l.right_multiply(y);
  double f = inner(y, yl);
  int it = 0;
  for (; it < o.max_iterations; ++it) {
    const Mat g = project_tangent(y, 2.0 * yl);
    const double g_norm = std::sqrt(inner(g, g));
    level.gradient_norm = g_norm;
    if (g_norm <= g_tol) break;
    const Mat lam = lambda_blocks(y, yl);
    // Steihaug-Toint truncated CG on the trust-region model.
    Mat eta = Mat::Zero(y.rows(), y.cols());
    Mat h_eta = eta;
    Mat r = g;
    Mat d = -r;
    double rr = g_norm * g_norm;
    for (int k = 0; k < o.max_inner_iterations; ++k) {
      const Mat hd = hessian(y, l, lam, d);
      const double dhd = inner(d, hd);
      const double alpha = rr / dhd;
      const double ed = inner(eta, d), dd = inner(d, d), ee = inner(eta, eta);
      const double ee_next = ee + 2.0 * alpha * ed + alpha * alpha * dd;
      if (dhd <= 0.0 || ee_next >= delta * delta) {
        const double tau = (-ed + std::sqrt(ed * ed + dd * (delta * delta - ee))) / dd;
        eta += tau * d;
        h_eta += tau * hd;
        break;
      }
      eta += alpha * d;
      h_eta += alpha * hd;
      r += alpha * hd;
      const double rr_new = inner(r, r);
      if (std::sqrt(rr_new) <= g_norm * std::min(g_norm, 0.1)) break;
      d = project_tangent(y, -r + (rr_new / rr) * d);
      rr = rr_new;
    }
    const double model_decrease = -(inner(g, eta) + 0.5 * inner(eta, h_eta));
    // The model promises less than rounding can resolve: converged to machine precision.
    if (model_decrease <= 1e-15 * std::max(1.0, f)) break;
    const Mat y_new = retract(y, eta);
    const Mat yl_new = l.right_multiply(y_new);
    const double f_new = inner(y_new, yl_new);
    // Regularised ratio (as in Manopt) so that steps at the rounding level are not rejected.
    const double reg = 1e3 * std::numeric_limits<double>::epsilon() * std::max(1.0, std::abs(f));
    const double rho = (f - f_new + reg) / (model_decrease + reg);
    const double eta_norm = std::sqrt(inner(eta, eta));
    if (rho < 0.25)
      delta *= 0.25;
    else if (rho > 0.75 && eta_norm >= 0.99 * delta)
      delta = std::min(2.0 * delta, delta_max);
    if (rho > 0.1 && model_decrease >= 0.0) {
      y = y_new;
      yl = yl_new;
      f = f_new;
    }
    if (delta < 1e-14) break;
  }
  level.iterations = it;
  level.cost = f;
  return level;
}

// sigma I - A with A = L - blockdiag(Lambda), matrix-free: L's product plus the 3 x 3 blocks.
// sigma >= lambda_max(A) (Gershgorin on L plus the largest |eigenvalue| of the Lambda blocks),
// so the largest eigenvalue of this operator is sigma - lambda_min(A).
class ShiftedCertificateOp {
 public:
  using Scalar = double;
  ShiftedCertificateOp(const BlockSystem& l, const Mat& lam, double sigma) : l_(l), lam_(lam), sigma_(sigma) {}
  Eigen::Index rows() const { return l_.size(); }
  Eigen::Index cols() const { return l_.size(); }
  void perform_op(const double* x_in, double* y_out) const {
    l_.multiply(x_in, y_out);
    Eigen::Map<const Eigen::VectorXd> x(x_in, l_.size());
    Eigen::Map<Eigen::VectorXd> y(y_out, l_.size());
    for (Eigen::Index i = 0; i < l_.size() / 3; ++i) {
      const Eigen::Vector3d lx = Eigen::Matrix3d(lam_.middleCols(3 * i, 3)) * x.segment<3>(3 * i);
      y.segment<3>(3 * i) = sigma_ * x.segment<3>(3 * i) - y.segment<3>(3 * i) + lx;
    }
  }

 private:
  const BlockSystem& l_;
  const Mat& lam_;
  double sigma_;
};

double certificate_from(const Mat& y, const BlockSystem& l, int dense_max, Eigen::VectorXd* vec) {
  const Mat lam = lambda_blocks(y, l.right_multiply(y));
  const Eigen::Index n = y.cols() / 3;
  if (l.size() <= dense_max) {
    Mat a = l.to_dense();
    for (Eigen::Index i = 0; i < n; ++i) a.block(3 * i, 3 * i, 3, 3) -= lam.middleCols(3 * i, 3);
    const Eigen::SelfAdjointEigenSolver<Mat> es(a);
    HOST3R_CHECK(es.info() == Eigen::Success);
    if (vec) *vec = es.eigenvectors().col(0);
    return es.eigenvalues()[0];
  }
  double lam_bound = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    lam_bound = std::max(lam_bound, Eigen::Matrix3d(lam.middleCols(3 * i, 3)).cwiseAbs().rowwise().sum().maxCoeff());
  const double sigma = l.max_abs_row_sum() + lam_bound + 1.0;
  ShiftedCertificateOp op(l, lam, sigma);
  const int ncv = static_cast<int>(std::min<Eigen::Index>(l.size(), 40));
  Spectra::SymEigsSolver<ShiftedCertificateOp> eigs(op, 1, ncv);
  eigs.init();
  eigs.compute(Spectra::SortRule::LargestAlge, 5000, 1e-10);
  HOST3R_CHECK_MSG(eigs.info() == Spectra::CompInfo::Successful, "Lanczos did not converge for lambda_min");
  if (vec) *vec = eigs.eigenvectors().col(0);
  return sigma - eigs.eigenvalues()[0];
}

std::vector<Eigen::Matrix3d> round_to_rotations(const Mat& y) {
  const Eigen::Index n = y.cols() / 3;
  const Mat yyt = y * y.transpose();
  const Eigen::SelfAdjointEigenSolver<Mat> es(yyt);
  const Mat u3 = es.eigenvectors().rightCols(3);  // top-3 left singular vectors of Y
  Mat r = u3.transpose() * y;                     // 3 x 3N
  int positive = 0;
  for (Eigen::Index i = 0; i < n; ++i) positive += Eigen::Matrix3d(r.middleCols(3 * i, 3)).determinant() > 0 ? 1 : 0;
  if (2 * positive < n) r.row(2) *= -1.0;
  std::vector<Eigen::Matrix3d> out(n);
  for (Eigen::Index i = 0; i < n; ++i) out[i] = core::so3::project_to_rotation(r.middleCols(3 * i, 3));
  const Eigen::Matrix3d r0t = out[0].transpose();
  for (auto& ri : out) ri = r0t * ri;
  return out;
}

double mean_weight(const std::vector<RotationEdge>& edges) {
  double s = 0.0;
  for (const RotationEdge& e : edges) s += e.weight;
  return edges.empty() ? 1.0 : s / edges.size();
}

}  // namespace

double certificate_lambda_min(int num_frames, const std::vector<RotationEdge>& edges, const Eigen::MatrixXd& y,
                              int dense_eigen_max, Eigen::VectorXd* eigenvector) {
  check_graph(num_frames, edges);
  HOST3R_CHECK(y.cols() == 3 * num_frames && y.rows() >= 3);
  const BlockSystem l = connection_laplacian(num_frames, edges, 1.0 / mean_weight(edges));
  return certificate_from(y, l, dense_eigen_max, eigenvector);
}

ShonanResult shonan_averaging(int num_frames, const std::vector<RotationEdge>& edges,
                              const std::vector<Eigen::Matrix3d>& initial, const ShonanOptions& options) {
  options.check();
  check_graph(num_frames, edges);
  HOST3R_CHECK(static_cast<int>(initial.size()) == num_frames);
  const int n = num_frames;
  const double w_mean = mean_weight(edges);
  const BlockSystem l = connection_laplacian(n, edges, 1.0 / w_mean);
  Mat y = Mat::Zero(options.p_min, 3 * n);
  for (int i = 0; i < n; ++i) y.block(0, 3 * i, 3, 3) = initial[i];
  ShonanResult result;
  for (int p = options.p_min;; ++p) {
    ShonanLevel level = optimize_level(y, l, options);
    Eigen::VectorXd v;
    level.lambda_min = certificate_from(y, l, options.dense_eigen_max, &v);
    result.levels.push_back(level);
    result.lambda_min = level.lambda_min;
    result.p = p;
    if (level.lambda_min >= -options.certificate_tol) {
      result.certified = true;
      break;
    }
    if (p == options.p_max) break;
    // Escape the saddle along the negative-curvature direction [0; v^T] of the lifted problem.
    Mat y_lift = Mat::Zero(p + 1, 3 * n);
    y_lift.topRows(p) = y;
    Mat y_dot = Mat::Zero(p + 1, 3 * n);
    y_dot.row(p) = v.transpose();
    const double f0 = cost(y_lift, l);
    double alpha = std::sqrt(static_cast<double>(n));
    bool moved = false;
    for (int k = 0; k < 60; ++k, alpha *= 0.5) {
      const Mat y_try = retract(y_lift, alpha * y_dot);
      if (cost(y_try, l) < f0 - 1e-12 * std::max(1.0, f0)) {
        y = y_try;
        moved = true;
        break;
      }
    }
    if (!moved) break;
  }
  result.relaxed_cost = cost(y, l) * w_mean;
  result.rotations = round_to_rotations(y);
  result.cost = rotation_cost(edges, result.rotations);
  return result;
}

namespace {
// The chordal relaxation's linear solve, with what IRLS re-solves of the same graph reuse:
// x, the raw solution (3 (n - 1) x 3, the X_i^T), from which conjugate gradients start when the
// system is large, and the system's storage.
struct ChordalWorkspace {
  Mat x;
  std::optional<BlockSystem> system;
};

std::vector<Eigen::Matrix3d> chordal_solve(int num_frames, const std::vector<RotationEdge>& edges,
                                           ChordalWorkspace* ws) {
  const int n = num_frames;
  std::vector<Eigen::Matrix3d> out(n, Eigen::Matrix3d::Identity());
  if (n == 1) return out;
  // Unknowns: X_i^T for i >= 1 (rows 3 (i - 1) ..), with X_0 = I moved to the right-hand side.
  if (ws->system && ws->system->nodes() == n - 1)
    ws->system->reset();
  else
    ws->system.emplace(n - 1, 3, static_cast<int64_t>(edges.size()));
  BlockSystem& a = *ws->system;
  Mat* x = &ws->x;
  Mat rhs = Mat::Zero(3 * (n - 1), 3);
  std::vector<double> degree(n, 0.0);
  const double scale = 1.0 / mean_weight(edges);
  for (const RotationEdge& e : edges) {
    const double w = e.weight * scale;
    degree[e.i] += w;
    degree[e.j] += w;
    // Block (i, j) of L is -w R_ij, block (j, i) is -w R_ij^T.
    if (e.i > 0 && e.j > 0) {
      a.add_pair(e.i - 1, e.j - 1, -w * e.rotation);
    } else if (e.i == 0) {
      rhs.middleRows(3 * (e.j - 1), 3) += w * e.rotation.transpose();
    } else {
      rhs.middleRows(3 * (e.i - 1), 3) += w * e.rotation;
    }
  }
  for (int i = 1; i < n; ++i) a.add_scaled_identity(i - 1, i - 1, degree[i]);
  a.finalize();
  constexpr int kIterativeMin = 600;  // below this size a factorisation costs less than CG
  const bool warm = x->rows() == rhs.rows() && x->cols() == 3 && a.size() >= kIterativeMin;
  if (!warm || a.solve_cg(rhs, x) < 0) {
    HOST3R_CHECK_MSG(a.factorize(), "chordal rotation system is singular");
    *x = a.solve(rhs);
  }
  for (int i = 1; i < n; ++i) out[i] = core::so3::project_to_rotation(x->middleRows(3 * (i - 1), 3).transpose());
  return out;
}
}  // namespace

std::vector<Eigen::Matrix3d> chordal_rotations(int num_frames, const std::vector<RotationEdge>& edges) {
  check_graph(num_frames, edges);
  ChordalWorkspace ws;
  return chordal_solve(num_frames, edges, &ws);
}

namespace {
std::vector<Eigen::Matrix3d> compose_tree(int num_frames, const std::vector<RotationEdge>& edges,
                                          const std::vector<double>& score) {
  std::vector<PairEdge> pe;
  pe.reserve(edges.size());
  for (size_t k = 0; k < edges.size(); ++k) pe.push_back({.i = edges[k].i, .j = edges[k].j, .weight = score[k]});
  const std::vector<int> tree = maximum_spanning_tree(num_frames, pe);
  std::vector<std::vector<int>> adjacent(num_frames);
  for (int k : tree) {
    adjacent[edges[k].i].push_back(k);
    adjacent[edges[k].j].push_back(k);
  }
  std::vector<Eigen::Matrix3d> out(num_frames, Eigen::Matrix3d::Identity());
  std::vector<char> seen(num_frames, 0);
  std::deque<int> queue = {0};
  seen[0] = 1;
  while (!queue.empty()) {
    const int a = queue.front();
    queue.pop_front();
    for (int k : adjacent[a]) {
      const RotationEdge& e = edges[k];
      const int b = e.i == a ? e.j : e.i;
      if (seen[b]) continue;
      seen[b] = 1;
      out[b] = e.i == a ? Eigen::Matrix3d(out[a] * e.rotation) : Eigen::Matrix3d(out[a] * e.rotation.transpose());
      queue.push_back(b);
    }
  }
  return out;
}
}  // namespace

std::vector<Eigen::Matrix3d> spanning_tree_rotations(int num_frames, const std::vector<RotationEdge>& edges) {
  check_graph(num_frames, edges);
  std::vector<double> score(edges.size());
  for (size_t k = 0; k < edges.size(); ++k) score[k] = edges[k].weight;
  return compose_tree(num_frames, edges, score);
}

std::vector<Eigen::Matrix3d> consistent_tree_rotations(int num_frames, const std::vector<RotationEdge>& edges,
                                                       double triangle_threshold_deg, int max_triangles) {
  check_graph(num_frames, edges);
  // Edge lookup by frame pair: a dense n x n table up to kDenseIndexMax frames (4 bytes per
  // pair: 64 MB at the limit), a hash map beyond.
  constexpr int kDenseIndexMax = 4096;
  const bool dense_index = num_frames <= kDenseIndexMax;
  std::vector<int> table;
  std::unordered_map<uint64_t, int> index;
  const auto key = [](int a, int b) { return (static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(b); };
  if (dense_index)
    table.assign(static_cast<size_t>(num_frames) * num_frames, -1);
  else
    index.reserve(2 * edges.size());
  std::vector<std::vector<int>> neighbours(num_frames);
  for (size_t k = 0; k < edges.size(); ++k) {
    if (dense_index)
      table[static_cast<size_t>(edges[k].i) * num_frames + edges[k].j] = static_cast<int>(k);
    else
      index[key(edges[k].i, edges[k].j)] = static_cast<int>(k);
    neighbours[edges[k].i].push_back(edges[k].j);
    neighbours[edges[k].j].push_back(edges[k].i);
  }
  const auto find = [&](int a, int b) {
    if (dense_index) return table[static_cast<size_t>(a) * num_frames + b];
    const auto it = index.find(key(a, b));
    return it == index.end() ? -1 : it->second;
  };
  // cam_a_from_cam_b rotation of an edge in either direction.
  const auto relative = [&](int a, int b, Eigen::Matrix3d* r) {
    int k = find(a, b);
    if (k >= 0) {
      *r = edges[k].rotation;
      return true;
    }
    k = find(b, a);
    if (k < 0) return false;
    *r = edges[k].rotation.transpose();
    return true;
  };
  // angle(R) < threshold <=> trace(R) > 1 + 2 cos(threshold); trace(A B^T) = <A, B>_F.
  const double min_trace = 1.0 + 2.0 * std::cos(core::deg_to_rad(triangle_threshold_deg));
  std::vector<double> score(edges.size());
  const auto vote = [&](size_t lo, size_t hi) {
    for (size_t k = lo; k < hi; ++k) {
      const RotationEdge& e = edges[k];
      int tried = 0, consistent = 0;
      for (int c : neighbours[e.i]) {
        if (c == e.j) continue;
        Eigen::Matrix3d r_jc, r_ic;
        if (!relative(e.j, c, &r_jc) || !relative(e.i, c, &r_ic)) continue;
        const Eigen::Matrix3d loop = e.rotation * r_jc;
        if (loop.cwiseProduct(r_ic).sum() > min_trace) ++consistent;
        if (++tried >= max_triangles) break;
      }
      // Votes first; the edge weight breaks ties (and decides where there are no triangles).
      score[k] = consistent + e.weight / (1.0 + e.weight);
    }
  };
  // Each edge's score depends on that edge only: the split over threads does not change it.
  constexpr size_t kEdgesPerThread = 20000;
  const size_t threads = std::clamp<size_t>(edges.size() / kEdgesPerThread, 1,
                                            std::clamp(std::thread::hardware_concurrency(), 1u, 8u));
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t)
    pool.emplace_back(vote, edges.size() * t / threads, edges.size() * (t + 1) / threads);
  vote(0, edges.size() / threads);
  for (std::thread& t : pool) t.join();
  return compose_tree(num_frames, edges, score);
}

double rotation_cost(const std::vector<RotationEdge>& edges, const std::vector<Eigen::Matrix3d>& rotations) {
  double s = 0.0;
  for (const RotationEdge& e : edges)
    s += e.weight * (rotations[e.j] - rotations[e.i] * e.rotation).squaredNorm();
  return s;
}

std::vector<double> rotation_residuals(const std::vector<RotationEdge>& edges,
                                       const std::vector<Eigen::Matrix3d>& rotations) {
  std::vector<double> r(edges.size());
  for (size_t k = 0; k < edges.size(); ++k)
    r[k] = core::so3::geodesic_distance(rotations[edges[k].j], rotations[edges[k].i] * edges[k].rotation);
  return r;
}


RotationAveragingResult average_rotations(int num_frames, const std::vector<RotationEdge>& edges,
                                          const RotationAveragingOptions& options) {
  options.check();
  check_graph(num_frames, edges);
  RotationAveragingResult result;
  std::vector<Eigen::Matrix3d> rot;
  switch (options.init) {
    case RotationInit::kChordal: rot = chordal_rotations(num_frames, edges); break;
    case RotationInit::kSpanningTree: rot = spanning_tree_rotations(num_frames, edges); break;
    case RotationInit::kConsistentTree:
      rot = consistent_tree_rotations(num_frames, edges, options.triangle_threshold_deg, options.max_triangles);
      break;
  }
  std::vector<RotationEdge> weighted = edges;
  if (options.robust != RobustKernel::kNone) {
    const double c_final = options.robust_scale_deg * core::kRadPerDeg;
    double c = options.robust_start_deg * core::kRadPerDeg;
    ChordalWorkspace ws;  // the chordal solution (the next iteration's start) and storage
    ws.x.resize(3 * (num_frames - 1), 3);
    for (int i = 1; i < num_frames; ++i) ws.x.middleRows(3 * (i - 1), 3) = rot[i].transpose();
    for (int it = 0; it < options.irls_iterations; ++it) {
      const std::vector<double> res = rotation_residuals(edges, rot);
      for (size_t k = 0; k < edges.size(); ++k)
        weighted[k].weight = edges[k].weight * std::max(robust_weight(options.robust, res[k], c), 1e-12);
      const std::vector<Eigen::Matrix3d> next = chordal_solve(num_frames, weighted, &ws);
      double change = 0.0;
      for (int i = 0; i < num_frames; ++i) change = std::max(change, core::so3::geodesic_distance(next[i], rot[i]));
      rot = next;
      result.irls_iterations = it + 1;
      if (c <= c_final && change < 1e-12) break;
      c = std::max(c_final, 0.5 * c);
    }
    const std::vector<double> res = rotation_residuals(edges, rot);
    for (size_t k = 0; k < edges.size(); ++k)
      weighted[k].weight = edges[k].weight * std::max(robust_weight(options.robust, res[k], c_final), 1e-12);
  }
  if (options.shonan) {
    result.shonan = shonan_averaging(num_frames, weighted, rot, options.shonan_options);
    result.shonan_run = true;
    rot = result.shonan.rotations;
  }
  result.rotations = rot;
  result.edge_weights.resize(edges.size());
  for (size_t k = 0; k < edges.size(); ++k) result.edge_weights[k] = weighted[k].weight;
  result.residual_deg = rotation_residuals(edges, rot);
  for (double& r : result.residual_deg) r *= core::kDegPerRad;
  return result;
}

}  // namespace host3r::infer
