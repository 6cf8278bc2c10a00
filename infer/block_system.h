#pragma once
// Symmetric systems of the averaging problems, assembled from per-edge b x b blocks over n
// nodes (b = 1 or 3): the connection Laplacian of rotation averaging and the normal
// equations of chordal rotation and translation averaging.
// Storage follows the graph. A complete graph of N frames has N (N - 1) / 2 edges: its sparse
// pattern is full, the simplicial sparse LDL^T of it runs an order of magnitude slower than a
// blocked dense Cholesky, and its triplet list alone is several times the dense matrix
// (bench/infer/README.md has the numbers at N = 1000). kAuto stores dense when the block
// pattern is at least `kDenseFill` full or the system is small, sparse otherwise.
#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <cstdint>
#include <memory>
#include <vector>

namespace host3r::infer {

enum class BlockStorage { kAuto, kDense, kSparse };

class BlockSystem {
 public:
  static constexpr double kDenseFill = 0.05;  // (2 E + n) / n^2 from which kAuto stores dense
  static constexpr int kDenseAlways = 600;    // scalar size up to which kAuto stores dense

  // nodes x nodes blocks of block x block; num_pairs = the number of off-diagonal (a, b)
  // block pairs that will be added (decides kAuto; may over-count).
  BlockSystem(int nodes, int block, int64_t num_pairs, BlockStorage storage = BlockStorage::kAuto);
  ~BlockSystem();
  BlockSystem(BlockSystem&&) noexcept;
  BlockSystem& operator=(BlockSystem&&) noexcept;

  int nodes() const { return nodes_; }
  int block() const { return block_; }
  Eigen::Index size() const { return static_cast<Eigen::Index>(nodes_) * block_; }
  bool is_dense() const { return dense_; }

  // Adds m (block x block) at block (a, b) and m^T at (b, a); a != b.
  void add_pair(int a, int b, const Eigen::Ref<const Eigen::MatrixXd>& m);
  // Adds w * I at block (a, b) and (b, a) (a != b), or at (a, a) when a == b.
  void add_scaled_identity(int a, int b, double w);
  // Adds m at block (a, a).
  void add_diagonal(int a, const Eigen::Ref<const Eigen::MatrixXd>& m);
  // Ends assembly (builds the sparse matrix); the products and solves need it.
  void finalize();
  // All entries to zero, assembly open again; keeps the dense allocation (re-assembly in a
  // loop then costs no page faults).
  void reset();

  // M X for X of size() rows, and X M for X of size() columns (M is symmetric).
  Eigen::MatrixXd multiply(const Eigen::MatrixXd& x) const;
  Eigen::MatrixXd right_multiply(const Eigen::MatrixXd& x) const;
  void multiply(const double* x, double* y) const;  // one vector of size()
  // max over rows of sum |m_rc|: a bound on the spectral radius.
  double max_abs_row_sum() const;
  Eigen::MatrixXd to_dense() const;

  // Cholesky-type factorisation; false when the matrix is not (numerically) positive
  // definite: a failed factorisation or a pivot below relative_pivot_tol x the largest.
  bool factorize(double relative_pivot_tol = 1e-12);
  // Solves M X = B after a successful factorize().
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const;
  // Conjugate gradients with a block-Jacobi preconditioner on M X = B from the start *x (all
  // columns advance together, one product per iteration): O(nnz) per iteration instead of a
  // factorisation, for re-solves whose previous solution is a good start (IRLS). Stops when
  // every column has |B - M X| <= tol |B|; returns the iterations, or -1 when max_iterations
  // pass first or a diagonal block is not positive definite (*x then holds the last iterate).
  int solve_cg(const Eigen::MatrixXd& b, Eigen::MatrixXd* x, double tol = 1e-12, int max_iterations = 300) const;

 private:
  struct Factor;
  int nodes_ = 0;
  int block_ = 1;
  bool dense_ = true;
  bool finalized_ = false;
  Eigen::MatrixXd dense_matrix_;
  std::vector<Eigen::Triplet<double>> triplets_;
  Eigen::SparseMatrix<double> sparse_matrix_;
  std::unique_ptr<Factor> factor_;
};

}  // namespace host3r::infer
