#include "infer/block_system.h"

#include <gtest/gtest.h>

#include "core/util/rng.h"

namespace host3r::infer {
namespace {

// The same random graph system assembled in both storages, plus a reference built by hand.
struct Assembled {
  BlockSystem dense;
  BlockSystem sparse;
  Eigen::MatrixXd reference;
};

Assembled assemble(int nodes, int block, double edge_probability, uint64_t seed, bool connected = true) {
  core::Rng rng(seed);
  std::vector<std::pair<int, int>> pairs;
  for (int a = 0; a < nodes; ++a)
    for (int b = a + 1; b < nodes; ++b)
      if ((connected && b == a + 1) || rng.uniform(0.0, 1.0) < edge_probability) pairs.emplace_back(a, b);
  const auto n = static_cast<int64_t>(pairs.size());
  Assembled out{BlockSystem(nodes, block, n, BlockStorage::kDense), BlockSystem(nodes, block, n, BlockStorage::kSparse),
                Eigen::MatrixXd::Zero(nodes * block, nodes * block)};
  for (auto [a, b] : pairs) {
    Eigen::MatrixXd m(block, block);
    for (int r = 0; r < block; ++r)
      for (int c = 0; c < block; ++c) m(r, c) = rng.uniform(-1.0, 1.0);
    const double w = rng.uniform(0.5, 2.0);
    // Edge term [w I, B; B^T, w I] with |B|_2 <= 0.5 w + 0.1 w |m|_2 < w: positive semidefinite.
    for (BlockSystem* s : {&out.dense, &out.sparse}) {
      s->add_pair(a, b, -0.1 * w * m);
      s->add_scaled_identity(a, a, w);
      s->add_scaled_identity(b, b, w);
      s->add_scaled_identity(a, b, -0.5 * w);
    }
    out.reference.block(a * block, b * block, block, block) += -0.1 * w * m;
    out.reference.block(b * block, a * block, block, block) += -0.1 * w * m.transpose();
    for (int r = 0; r < block; ++r) {
      out.reference(a * block + r, a * block + r) += w;
      out.reference(b * block + r, b * block + r) += w;
      out.reference(a * block + r, b * block + r) += -0.5 * w;
      out.reference(b * block + r, a * block + r) += -0.5 * w;
    }
  }
  Eigen::MatrixXd d(block, block);
  d.setIdentity();
  for (int a = 0; a < nodes; ++a)
    for (BlockSystem* s : {&out.dense, &out.sparse}) s->add_diagonal(a, 0.1 * d);
  out.reference.diagonal().array() += 0.1;
  out.dense.finalize();
  out.sparse.finalize();
  return out;
}

TEST(BlockSystem, DenseAndSparseAgreeWithTheReference) {
  for (int block : {1, 3}) {
    Assembled s = assemble(40, block, 0.2, 7 + block);
    EXPECT_TRUE(s.dense.is_dense());
    EXPECT_FALSE(s.sparse.is_dense());
    EXPECT_LT((s.dense.to_dense() - s.reference).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_LT((s.sparse.to_dense() - s.reference).cwiseAbs().maxCoeff(), 1e-14);
    core::Rng rng(3);
    Eigen::MatrixXd x(s.reference.rows(), 3);
    for (Eigen::Index k = 0; k < x.size(); ++k) x.data()[k] = rng.normal();
    const Eigen::MatrixXd y = s.reference * x;
    EXPECT_LT((s.dense.multiply(x) - y).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((s.sparse.multiply(x) - y).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((s.dense.right_multiply(x.transpose()) - y.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((s.sparse.right_multiply(x.transpose()) - y.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    Eigen::VectorXd v = x.col(0), out_d(v.size()), out_s(v.size());
    s.dense.multiply(v.data(), out_d.data());
    s.sparse.multiply(v.data(), out_s.data());
    EXPECT_LT((out_d - y.col(0)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((out_s - y.col(0)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(s.dense.max_abs_row_sum(), s.reference.cwiseAbs().rowwise().sum().maxCoeff(), 1e-12);
    EXPECT_NEAR(s.sparse.max_abs_row_sum(), s.reference.cwiseAbs().rowwise().sum().maxCoeff(), 1e-12);
    ASSERT_TRUE(s.dense.factorize());
    ASSERT_TRUE(s.sparse.factorize());
    const Eigen::MatrixXd sol_d = s.dense.solve(y), sol_s = s.sparse.solve(y);
    EXPECT_LT((sol_d - x).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_LT((sol_s - x).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(BlockSystem, SingularSystemsAreReportedInBothStorages) {
  // A graph Laplacian without an anchor is singular (constant null vector).
  for (BlockStorage storage : {BlockStorage::kDense, BlockStorage::kSparse}) {
    BlockSystem l(5, 1, 4, storage);
    for (int a = 0; a + 1 < 5; ++a) {
      l.add_scaled_identity(a, a, 1.0);
      l.add_scaled_identity(a + 1, a + 1, 1.0);
      l.add_scaled_identity(a, a + 1, -1.0);
    }
    l.finalize();
    EXPECT_FALSE(l.factorize());
  }
}

TEST(BlockSystem, AutoStorageFollowsTheFill) {
  // Small systems are dense; a large chain (fill ~ 3 / n) is sparse; a large complete graph dense.
  EXPECT_TRUE(BlockSystem(100, 3, 99).is_dense());
  EXPECT_FALSE(BlockSystem(2000, 3, 1999).is_dense());
  EXPECT_TRUE(BlockSystem(400, 3, 79800).is_dense());
}

}  // namespace
}  // namespace host3r::infer
