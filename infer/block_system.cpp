#include "infer/block_system.h"

#include "core/util/check.h"

#include <Eigen/Cholesky>
#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <limits>

namespace host3r::infer {

struct BlockSystem::Factor {
  Eigen::LLT<Eigen::MatrixXd> dense;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> sparse;
};

BlockSystem::BlockSystem(int nodes, int block, int64_t num_pairs, BlockStorage storage)
    : nodes_(nodes), block_(block) {
  HOST3R_CHECK(nodes >= 0 && (block == 1 || block == 3) && num_pairs >= 0);
  const double n = std::max(nodes, 1);
  const double fill = (2.0 * static_cast<double>(num_pairs) + n) / (n * n);
  switch (storage) {
    case BlockStorage::kDense: dense_ = true; break;
    case BlockStorage::kSparse: dense_ = false; break;
    case BlockStorage::kAuto: dense_ = size() <= kDenseAlways || fill >= kDenseFill; break;
  }
  if (dense_) {
    dense_matrix_ = Eigen::MatrixXd::Zero(size(), size());
  } else {
    triplets_.reserve(static_cast<size_t>((2 * num_pairs + nodes) * block * block));
  }
}

BlockSystem::~BlockSystem() = default;
BlockSystem::BlockSystem(BlockSystem&&) noexcept = default;
BlockSystem& BlockSystem::operator=(BlockSystem&&) noexcept = default;

void BlockSystem::add_pair(int a, int b, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  HOST3R_CHECK(!finalized_ && a != b && a >= 0 && b >= 0 && a < nodes_ && b < nodes_);
  HOST3R_CHECK(m.rows() == block_ && m.cols() == block_);
  const Eigen::Index ra = Eigen::Index{a} * block_, rb = Eigen::Index{b} * block_;
  if (dense_) {
    dense_matrix_.block(ra, rb, block_, block_) += m;
    dense_matrix_.block(rb, ra, block_, block_) += m.transpose();
    return;
  }
  for (int r = 0; r < block_; ++r)
    for (int c = 0; c < block_; ++c) {
      triplets_.emplace_back(ra + r, rb + c, m(r, c));
      triplets_.emplace_back(rb + c, ra + r, m(r, c));
    }
}

void BlockSystem::add_scaled_identity(int a, int b, double w) {
  HOST3R_CHECK(!finalized_ && a >= 0 && b >= 0 && a < nodes_ && b < nodes_);
  const Eigen::Index ra = Eigen::Index{a} * block_, rb = Eigen::Index{b} * block_;
  for (int r = 0; r < block_; ++r) {
    if (dense_) {
      dense_matrix_(ra + r, rb + r) += w;
      if (a != b) dense_matrix_(rb + r, ra + r) += w;
    } else {
      triplets_.emplace_back(ra + r, rb + r, w);
      if (a != b) triplets_.emplace_back(rb + r, ra + r, w);
    }
  }
}

void BlockSystem::add_diagonal(int a, const Eigen::Ref<const Eigen::MatrixXd>& m) {
  HOST3R_CHECK(!finalized_ && a >= 0 && a < nodes_ && m.rows() == block_ && m.cols() == block_);
  const Eigen::Index ra = Eigen::Index{a} * block_;
  if (dense_) {
    dense_matrix_.block(ra, ra, block_, block_) += m;
    return;
  }
  for (int r = 0; r < block_; ++r)
    for (int c = 0; c < block_; ++c) triplets_.emplace_back(ra + r, ra + c, m(r, c));
}

void BlockSystem::finalize() {
  HOST3R_CHECK(!finalized_);
  finalized_ = true;
  if (dense_) return;
  sparse_matrix_.resize(size(), size());
  sparse_matrix_.setFromTriplets(triplets_.begin(), triplets_.end());
  std::vector<Eigen::Triplet<double>>().swap(triplets_);
}

void BlockSystem::reset() {
  finalized_ = false;
  factor_.reset();
  if (dense_) {
    dense_matrix_.setZero();
  } else {
    sparse_matrix_ = Eigen::SparseMatrix<double>();
    triplets_.clear();
  }
}

namespace {
// y = M x for a symmetric dense M and a few columns: row r of M x is column r of M dotted with
// the columns of x, so M streams once through the cache while x stays resident. Eigen's GEMM
// would first copy (pack) all of M for each product.
Eigen::MatrixXd symmetric_times_narrow(const Eigen::MatrixXd& m, const Eigen::MatrixXd& x) {
  const Eigen::Index n = m.rows(), k = x.cols();
  Eigen::MatrixXd y(n, k);
  for (Eigen::Index r = 0; r < n; ++r) {
    const Eigen::Map<const Eigen::VectorXd> col(m.data() + r * n, n);
    for (Eigen::Index c = 0; c < k; ++c) y(r, c) = col.dot(x.col(c));
  }
  return y;
}
constexpr Eigen::Index kNarrow = 16;
}  // namespace

Eigen::MatrixXd BlockSystem::multiply(const Eigen::MatrixXd& x) const {
  HOST3R_CHECK(finalized_ && x.rows() == size());
  if (dense_ && x.cols() <= kNarrow) return symmetric_times_narrow(dense_matrix_, x);
  Eigen::MatrixXd y(size(), x.cols());
  if (dense_)
    y.noalias() = dense_matrix_ * x;
  else
    y.noalias() = sparse_matrix_ * x;
  return y;
}

Eigen::MatrixXd BlockSystem::right_multiply(const Eigen::MatrixXd& x) const {
  HOST3R_CHECK(finalized_ && x.cols() == size());
  if (dense_ && x.rows() <= kNarrow) return symmetric_times_narrow(dense_matrix_, x.transpose()).transpose();
  Eigen::MatrixXd y(x.rows(), size());
  if (dense_)
    y.noalias() = x * dense_matrix_;
  else
    y.noalias() = x * sparse_matrix_;
  return y;
}

void BlockSystem::multiply(const double* x, double* y) const {
  HOST3R_CHECK(finalized_);
  Eigen::Map<const Eigen::VectorXd> xv(x, size());
  Eigen::Map<Eigen::VectorXd> yv(y, size());
  if (dense_)
    yv.noalias() = dense_matrix_ * xv;
  else
    yv.noalias() = sparse_matrix_ * xv;
}

double BlockSystem::max_abs_row_sum() const {
  HOST3R_CHECK(finalized_);
  double best = 0.0;
  if (dense_) {
    // Symmetric: column sums are row sums, and columns are contiguous.
    for (Eigen::Index c = 0; c < size(); ++c) {
      const double* col = dense_matrix_.data() + c * size();
      double s = 0.0;
      for (Eigen::Index r = 0; r < size(); ++r) s += std::abs(col[r]);
      best = std::max(best, s);
    }
    return best;
  }
  for (Eigen::Index c = 0; c < sparse_matrix_.outerSize(); ++c) {
    double s = 0.0;
    for (Eigen::SparseMatrix<double>::InnerIterator it(sparse_matrix_, c); it; ++it) s += std::abs(it.value());
    best = std::max(best, s);
  }
  return best;
}

Eigen::MatrixXd BlockSystem::to_dense() const {
  HOST3R_CHECK(finalized_);
  return dense_ ? dense_matrix_ : Eigen::MatrixXd(sparse_matrix_);
}

bool BlockSystem::factorize(double relative_pivot_tol) {
  HOST3R_CHECK(finalized_);
  factor_ = std::make_unique<Factor>();
  double d_min = std::numeric_limits<double>::infinity(), d_max = 0.0;
  if (dense_) {
    factor_->dense.compute(dense_matrix_);
    if (factor_->dense.info() != Eigen::Success) return false;
    const Eigen::MatrixXd& l = factor_->dense.matrixLLT();
    for (Eigen::Index k = 0; k < size(); ++k) {
      const double pivot = l(k, k) * l(k, k);
      d_min = std::min(d_min, pivot);
      d_max = std::max(d_max, pivot);
    }
  } else {
    factor_->sparse.compute(sparse_matrix_);
    if (factor_->sparse.info() != Eigen::Success) return false;
    const Eigen::VectorXd d = factor_->sparse.vectorD();
    for (Eigen::Index k = 0; k < d.size(); ++k) {
      if (!(d[k] > 0.0)) return false;
      d_min = std::min(d_min, d[k]);
      d_max = std::max(d_max, d[k]);
    }
  }
  if (size() > 0 && !(d_min > relative_pivot_tol * d_max)) {
    factor_.reset();
    return false;
  }
  return true;
}

Eigen::MatrixXd BlockSystem::solve(const Eigen::MatrixXd& b) const {
  HOST3R_CHECK_MSG(factor_ != nullptr, "BlockSystem::solve without a successful factorize()");
  HOST3R_CHECK(b.rows() == size());
  if (dense_) return factor_->dense.solve(b);
  return factor_->sparse.solve(b);
}

int BlockSystem::solve_cg(const Eigen::MatrixXd& b, Eigen::MatrixXd* x, double tol, int max_iterations) const {
  HOST3R_CHECK(finalized_ && b.rows() == size() && x->rows() == size() && x->cols() == b.cols());
  const Eigen::Index cols = b.cols();
  // Inverse diagonal blocks.
  std::vector<Eigen::MatrixXd> inv(nodes_);
  for (int a = 0; a < nodes_; ++a) {
    const Eigen::Index r = Eigen::Index{a} * block_;
    Eigen::MatrixXd d(block_, block_);
    if (dense_) {
      d = dense_matrix_.block(r, r, block_, block_);
    } else {
      for (int i = 0; i < block_; ++i)
        for (int j = 0; j < block_; ++j) d(i, j) = sparse_matrix_.coeff(r + i, r + j);
    }
    const Eigen::LLT<Eigen::MatrixXd> llt(d);
    if (llt.info() != Eigen::Success) return -1;
    inv[a] = llt.solve(Eigen::MatrixXd::Identity(block_, block_));
  }
  const auto precondition = [&](const Eigen::MatrixXd& r) {
    Eigen::MatrixXd z(r.rows(), r.cols());
    for (int a = 0; a < nodes_; ++a) {
      const Eigen::Index o = Eigen::Index{a} * block_;
      z.middleRows(o, block_).noalias() = inv[a] * r.middleRows(o, block_);
    }
    return z;
  };
  Eigen::MatrixXd r = b - multiply(*x);
  Eigen::MatrixXd z = precondition(r);
  Eigen::MatrixXd p = z;
  Eigen::VectorXd rz = (r.cwiseProduct(z)).colwise().sum().transpose();
  const Eigen::VectorXd b_norm = b.colwise().norm().transpose();
  const auto converged = [&]() {
    for (Eigen::Index c = 0; c < cols; ++c)
      if (r.col(c).norm() > tol * b_norm[c]) return false;
    return true;
  };
  for (int it = 0; it < max_iterations; ++it) {
    if (converged()) return it;
    const Eigen::MatrixXd q = multiply(p);
    for (Eigen::Index c = 0; c < cols; ++c) {
      const double pq = p.col(c).dot(q.col(c));
      if (!(pq > 0.0)) continue;  // converged column (p = 0) or not positive definite
      const double alpha = rz[c] / pq;
      x->col(c) += alpha * p.col(c);
      r.col(c) -= alpha * q.col(c);
    }
    z = precondition(r);
    for (Eigen::Index c = 0; c < cols; ++c) {
      const double rz_new = r.col(c).dot(z.col(c));
      const double beta = rz[c] > 0.0 ? rz_new / rz[c] : 0.0;
      p.col(c) = z.col(c) + beta * p.col(c);
      rz[c] = rz_new;
    }
  }
  return converged() ? max_iterations : -1;
}

}  // namespace host3r::infer
