#include "nn/autograd/tensor.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <atomic>
#include <set>

#include "core/util/rng.h"
#include "nn/autograd/buffer_pool.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/ops.h"
#include "nn/autograd/threads.h"

namespace host3r::nn {
namespace {

using ::testing::HasSubstr;

TEST(Dims, BasicsAndStrides) {
  Dims d{2, 3, 4};
  EXPECT_EQ(d.numel(), 24);
  EXPECT_EQ(d.str(), "[2, 3, 4]");
  EXPECT_EQ(contiguous_strides(d), (Dims{12, 4, 1}));
  d.insert(1, 5);
  EXPECT_EQ(d, (Dims{2, 5, 3, 4}));
  d.erase(0);
  EXPECT_EQ(d, (Dims{5, 3, 4}));
}

TEST(OpKind, EveryOpHasADistinctName) {
  std::set<std::string> names;
  for (int i = 0; i < static_cast<int>(OpKind::kCount); ++i) names.insert(op_name(static_cast<OpKind>(i)));
  EXPECT_EQ(names.size(), static_cast<size_t>(OpKind::kCount));
  EXPECT_STREQ(op_name(OpKind::kLayerNorm), "layer_norm");
  EXPECT_STREQ(op_name(OpKind::kAttention), "attention");
}

TEST(Tensor, ViewsShareTheBufferWithoutCopies) {
  const Tensor x = Tensor::arange({2, 3, 4});
  const Tensor t = x.transpose(0, 2);
  EXPECT_EQ(t.shape(), (Dims{4, 3, 2}));
  EXPECT_EQ(t.storage(), x.storage());
  EXPECT_FALSE(t.is_contiguous());
  EXPECT_EQ(t.at({3, 1, 1}), x.at({1, 1, 3}));
  const Tensor s = x.slice(2, 1, 3);
  EXPECT_EQ(s.storage(), x.storage());
  EXPECT_EQ(s.shape(), (Dims{2, 3, 2}));
  EXPECT_EQ(s.at({1, 2, 0}), 1 * 12 + 2 * 4 + 1);
  const Tensor r = x.reshape({6, 4});
  EXPECT_EQ(r.storage(), x.storage());
  const Tensor e = expand(Tensor::arange({3, 1}), {2, 3, 5});
  EXPECT_EQ(e.stride(0), 0);
  EXPECT_EQ(e.stride(2), 0);
  EXPECT_EQ(e.at({1, 2, 4}), 2.0f);
  // contiguous() copies a strided view into row-major order.
  const Tensor c = t.contiguous();
  EXPECT_TRUE(c.is_contiguous());
  EXPECT_NE(c.storage(), x.storage());
  EXPECT_EQ(c.at({3, 1, 1}), t.at({3, 1, 1}));
  EXPECT_EQ(x.reshape({-1, 2}).shape(), (Dims{12, 2}));
  EXPECT_EQ(unsqueeze(x, 1).shape(), (Dims{2, 1, 3, 4}));
  EXPECT_EQ(squeeze(unsqueeze(t, 3), 3).shape(), t.shape());
}

TEST(Tensor, ShapeErrorsPrintTheShapes) {
  const Tensor a = Tensor::zeros({2, 3}), b = Tensor::zeros({4, 5});
  try {
    matmul(a, b);
    FAIL() << "no exception";
  } catch (const ShapeError& e) {
    EXPECT_THAT(e.what(), HasSubstr("[2, 3]"));
    EXPECT_THAT(e.what(), HasSubstr("[4, 5]"));
  }
  try {
    add(Tensor::zeros({2, 3}), Tensor::zeros({4}));
    FAIL() << "no exception";
  } catch (const ShapeError& e) {
    EXPECT_THAT(e.what(), HasSubstr("[2, 3] and [4]"));
  }
  EXPECT_THROW(reshape(a, {4, 2}), ShapeError);
  EXPECT_THROW(layer_norm(a, Tensor::ones({4}), Tensor(), 1e-6f), ShapeError);
  EXPECT_THROW(attention(Tensor::zeros({1, 2, 3, 4}), Tensor::zeros({1, 2, 3, 5}), Tensor::zeros({1, 2, 3, 4})),
               ShapeError);
  EXPECT_THROW(conv2d(Tensor::zeros({1, 3, 8, 8}), Tensor::zeros({4, 2, 3, 3}), Tensor()), ShapeError);
  EXPECT_THROW(linear(Tensor::zeros({2, 3}), Tensor::zeros({4, 5}), Tensor()), ShapeError);
  EXPECT_THROW(concat({Tensor::zeros({2, 3}), Tensor::zeros({3, 3})}, 1), ShapeError);
}

TEST(Autograd, ChainRuleAndAccumulationAcrossBackwardCalls) {
  Tensor x = Tensor::from_vector({3}, {1.0f, 2.0f, 3.0f}).set_requires_grad();
  // y = sum(x * x + 3x) -> dy/dx = 2x + 3
  for (int pass = 0; pass < 2; ++pass) sum(add(mul(x, x), mul(x, 3.0f))).backward();
  EXPECT_EQ(x.grad().to_vector(), (std::vector<float>{10.0f, 14.0f, 18.0f}));
  x.zero_grad();
  EXPECT_FALSE(x.grad().defined());
  // A tensor used twice receives the sum of both paths.
  const Tensor y = mul(x, x);
  sum(add(y, y)).backward();
  EXPECT_EQ(x.grad().to_vector(), (std::vector<float>{4.0f, 8.0f, 12.0f}));
}

TEST(Autograd, NoGradModeKeepsNoGraph) {
  Tensor w = Tensor::ones({4, 4}).set_requires_grad();
  const Tensor x = Tensor::ones({2, 4});
  {
    NoGradGuard guard;
    EXPECT_FALSE(grad_enabled());
    const Tensor y = linear(x, w, Tensor());
    EXPECT_FALSE(y.requires_grad());
    EXPECT_TRUE(y.is_leaf());
  }
  EXPECT_TRUE(grad_enabled());
  const Tensor y = linear(x, w, Tensor());
  EXPECT_TRUE(y.requires_grad());
  EXPECT_EQ(y.op(), OpKind::kLinear);
  EXPECT_THROW(sum(x).backward(), std::logic_error);
}

TEST(Autograd, BackwardFreesActivationsItDoesNotNeed) {
  BufferPool& pool = BufferPool::instance();
  Tensor w = Tensor::ones({64, 64}).set_requires_grad();
  core::Rng rng(3);
  const Tensor x = Tensor::randn({128, 64}, rng);
  const int64_t before = pool.stats().bytes_in_use;
  {
    Tensor h = x;
    for (int i = 0; i < 4; ++i) h = gelu(linear(h, w, Tensor()));
    sum(h).backward();
  }
  // Only the weight gradient survives the pass.
  EXPECT_LE(pool.stats().bytes_in_use - before, BufferPool::size_class(64 * 64 * sizeof(float)));
}

TEST(BufferPool, ReusesBuffersAndTracksThePeak) {
  BufferPool& pool = BufferPool::instance();
  {
    Tensor a = Tensor::empty({1000, 1000});
    Tensor b = Tensor::empty({1000, 1000});
  }
  pool.reset_peak();
  const PoolStats s0 = pool.stats();
  {
    Tensor a = Tensor::empty({1000, 1000});
    Tensor b = Tensor::empty({1000, 1000});
  }
  const PoolStats s1 = pool.stats();
  EXPECT_EQ(s1.bytes_in_use, s0.bytes_in_use);
  EXPECT_GE(s1.peak_bytes_in_use - s0.bytes_in_use, 2 * 4000000);
  EXPECT_EQ(s1.system_allocations, s0.system_allocations);  // both served from the free lists
  EXPECT_EQ(s1.allocations - s0.allocations, 2);
  EXPECT_EQ(BufferPool::size_class(1000), 1024u);
  EXPECT_EQ(BufferPool::size_class(4097), 4608u);
}

TEST(Threads, PoolRunsEveryPartOfManyShortJobs) {
  set_num_threads(2);
  std::atomic<int64_t> total{0};
  for (int job = 0; job < 2000; ++job) {
    parallel_parts(2, [&](int part) { total += part + 1; });
  }
  EXPECT_EQ(total.load(), 2000 * 3);
}

TEST(Threads, ResultsAreDeterministicForAFixedThreadCount) {
  core::Rng rng(9);
  const Tensor x = Tensor::randn({4, 2, 50, 16}, rng);
  const Tensor w = Tensor::randn({32, 16}, rng);
  auto run = [&] {
    Tensor q = x.detach();
    q.set_requires_grad();
    Tensor y = attention(q, q, q);
    sum(layer_norm(linear(y, w, Tensor()), Tensor(), Tensor(), 1e-6f)).backward();
    return std::make_pair(y.to_vector(), q.grad().to_vector());
  };
  const int threads = num_threads();
  const auto a = run();
  const auto b = run();
  EXPECT_EQ(a.first, b.first);
  EXPECT_EQ(a.second, b.second);
  set_num_threads(threads);
}

}  // namespace
}  // namespace host3r::nn
