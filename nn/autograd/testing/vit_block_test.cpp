#include "nn/autograd/testing/vit_block.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/util/rng.h"
#include "nn/autograd/buffer_pool.h"
#include "nn/autograd/graph.h"

namespace host3r::nn::testing {
namespace {

struct Step {
  float loss = 0.0f;
  std::vector<std::vector<float>> grads;  // parameters of every block, then the input
  int64_t peak_bytes = 0;                 // pool bytes held at most, over those before the step
};

// One forward + backward through a stack of blocks, each block checkpointed when recompute.
Step step(const std::vector<VitBlock>& blocks, const Tensor& x, const RopePositions& pos, bool recompute) {
  std::vector<Tensor> leaves;
  for (const VitBlock& b : blocks)
    for (const Tensor& p : b.parameters()) leaves.push_back(p);
  leaves.push_back(x);
  for (Tensor t : leaves) t.zero_grad();
  BufferPool& pool = BufferPool::instance();
  pool.reset_peak();
  const int64_t before = pool.stats().bytes_in_use;
  Tensor h = x;
  for (const VitBlock& b : blocks)
    h = recompute ? checkpoint([&b, &pos](const std::vector<Tensor>& in) { return b.forward(in[0], pos); }, {h},
                               b.parameters())
                  : b.forward(h, pos);
  const Tensor loss = mean(mul(h, h));
  loss.backward();
  Step s;
  s.loss = loss.item();
  s.peak_bytes = pool.stats().peak_bytes_in_use - before;
  for (const Tensor& t : leaves) s.grads.push_back(t.grad().to_vector());
  return s;
}

TEST(VitBlock, RecomputationGivesTheSameGradientsInLessMemory) {
  core::Rng rng(5);
  std::vector<VitBlock> blocks;
  for (int i = 0; i < 3; ++i) blocks.push_back(VitBlock::random(64, 4, 4, rng));
  Tensor x = Tensor::randn({2, 64, 64}, rng);
  x.set_requires_grad(true);
  const RopePositions pos = RopePositions::grid(8, 8);
  const Step plain = step(blocks, x, pos, false);
  const Step again = step(blocks, x, pos, true);
  EXPECT_EQ(again.loss, plain.loss);
  ASSERT_EQ(again.grads.size(), plain.grads.size());
  for (size_t i = 0; i < plain.grads.size(); ++i) {
    ASSERT_EQ(again.grads[i].size(), plain.grads[i].size());
    for (size_t k = 0; k < plain.grads[i].size(); ++k)
      ASSERT_NEAR(again.grads[i][k], plain.grads[i][k], 1e-6f * (1.0f + std::fabs(plain.grads[i][k])))
          << "leaf " << i << " element " << k;
  }
  // Three blocks keep one input each instead of all their activations.
  EXPECT_LT(again.peak_bytes, plain.peak_bytes * 3 / 4) << plain.peak_bytes << " vs " << again.peak_bytes;
}

}  // namespace
}  // namespace host3r::nn::testing
