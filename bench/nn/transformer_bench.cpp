// Benchmark of a stack of DUSt3R-like ViT encoder blocks on host3r::nn: forward without grad,
// and forward + backward + AdamW step. Prints one JSON object (medians in seconds, peak memory,
// GEMM share and rate) for run_transformer_bench.sh, which runs PyTorch beside it.
//   bench_nn_transformer [--depth 4] [--dim 384] [--heads 6] [--tokens 196] [--batch 4]
//                        [--iters 10] [--warmup 2] [--threads N] [--recompute 0|1]
// --recompute 1 checkpoints every block in the training step (nn::checkpoint: its activations
// are recomputed in backward instead of kept).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/util/rng.h"
#include "core/util/timer.h"
#include "core/util/stats.h"
#include "nn/autograd/buffer_pool.h"
#include "nn/autograd/gemm.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/ops.h"
#include "nn/autograd/testing/vit_block.h"
#include "nn/autograd/threads.h"
#include "nn/optim/adamw.h"

namespace nn = host3r::nn;
using nn::Tensor;

namespace {

double median(std::vector<double> v) { return v.empty() ? 0.0 : host3r::core::upper_median(std::move(v)); }

// Best rate of our sgemm path on the block's largest GEMM shape (fc1 forward).
double sgemm_rate(int64_t m, int64_t n, int64_t k) {
  std::vector<float> a(m * k, 0.5f), b(k * n, 0.25f), c(m * n);
  double best = 0;
  for (int rep = 0; rep < 15; ++rep) {
    host3r::core::Timer t;
    nn::gemm(m, n, k, 1.0f, {a.data(), k, false}, {b.data(), k, true}, 0.0f, c.data(), n);
    best = std::max(best, 2.0 * m * n * k / t.seconds());
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  int64_t depth = 4, dim = 384, heads = 6, tokens = 196, batch = 4;
  int iters = 10, warmup = 2, threads = nn::num_threads();
  bool recompute = false;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    const long v = std::atol(argv[i + 1]);
    if (k == "--depth") depth = v;
    else if (k == "--dim") dim = v;
    else if (k == "--heads") heads = v;
    else if (k == "--tokens") tokens = v;
    else if (k == "--batch") batch = v;
    else if (k == "--iters") iters = static_cast<int>(v);
    else if (k == "--warmup") warmup = static_cast<int>(v);
    else if (k == "--threads") threads = static_cast<int>(v);
    else if (k == "--recompute") recompute = v != 0;
    else {
      std::fprintf(stderr, "bench_nn_transformer: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  nn::set_num_threads(threads);
  int64_t side = 1;
  while ((side + 1) * (side + 1) <= tokens) ++side;
  const nn::RopePositions pos = side * side == tokens ? nn::RopePositions::grid(side, side)
                                                      : nn::RopePositions::grid(1, tokens);
  host3r::core::Rng rng(1);
  std::vector<nn::testing::VitBlock> blocks;
  std::vector<Tensor> params;
  for (int64_t i = 0; i < depth; ++i) {
    blocks.push_back(nn::testing::VitBlock::random(dim, heads, 4, rng));
    for (const Tensor& p : blocks.back().parameters()) params.push_back(p);
  }
  const Tensor x = Tensor::randn({batch, tokens, dim}, rng);
  const Tensor target = Tensor::randn({batch, tokens, dim}, rng);
  nn::AdamWOptions opt_options;
  opt_options.lr = 1e-4f;
  opt_options.beta2 = 0.95f;
  opt_options.weight_decay = 0.05f;
  nn::AdamW opt(params, opt_options);
  auto forward = [&] {
    Tensor h = x;
    for (const auto& b : blocks)
      h = recompute && nn::grad_enabled()
              ? nn::checkpoint([&b, &pos](const std::vector<Tensor>& in) { return b.forward(in[0], pos); }, {h},
                               b.parameters())
              : b.forward(h, pos);
    return h;
  };
  const int64_t rss_setup = host3r::core::current_rss_bytes();
  nn::BufferPool& pool = nn::BufferPool::instance();

  std::vector<double> fwd;
  pool.reset_peak();
  for (int it = 0; it < warmup + iters; ++it) {
    nn::NoGradGuard no_grad;
    host3r::core::Timer t;
    const Tensor y = forward();
    if (it >= warmup) fwd.push_back(t.seconds());
  }
  const int64_t pool_peak_fwd = pool.stats().peak_bytes_in_use;
  // With bf16 GEMM inputs: relative L2 difference of the stack's output from the float32 kernel's.
  double bf16_rel_err = 0.0;
  const nn::GemmBackend backend = nn::gemm_backend();
  if (backend == nn::GemmBackend::kAvx512Bf16) {
    nn::NoGradGuard no_grad;
    const std::vector<float> low = forward().to_vector();
    nn::set_gemm_backend(nn::GemmBackend::kAvx512);
    const std::vector<float> ref = forward().to_vector();
    nn::set_gemm_backend(backend);
    double num = 0, den = 0;
    for (size_t i = 0; i < ref.size(); ++i) {
      num += (low[i] - ref[i]) * static_cast<double>(low[i] - ref[i]);
      den += ref[i] * static_cast<double>(ref[i]);
    }
    bf16_rel_err = std::sqrt(num / den);
  }

  std::vector<double> step, gemm_share;
  double gemm_flops = 0, gemm_seconds = 0;
  pool.reset_peak();
  for (int it = 0; it < warmup + iters; ++it) {
    nn::gemm_stats_reset();
    nn::gemm_stats_enable(it >= warmup);
    host3r::core::Timer t;
    opt.zero_grad();
    const Tensor y = forward();
    nn::mean(nn::mul(nn::sub(y, target), nn::sub(y, target))).backward();
    opt.step();
    const double s = t.seconds();
    nn::gemm_stats_enable(false);
    if (it >= warmup) {
      step.push_back(s);
      const nn::GemmStats g = nn::gemm_stats();
      gemm_share.push_back(g.seconds / s);
      gemm_flops += g.flops;
      gemm_seconds += g.seconds;
    }
  }
  const nn::PoolStats ps = pool.stats();
  const double peak_rate = sgemm_rate(batch * tokens, 4 * dim, dim);
  const double achieved = gemm_seconds > 0 ? gemm_flops / gemm_seconds : 0;
  const int64_t rss_peak = host3r::core::peak_rss_bytes();
  // Forward MACs per token and block: 12 dim^2 (qkv 3, proj 1, mlp 8) + 2 N dim (attention).
  const double macs = static_cast<double>(depth) * batch * tokens * (12.0 * dim * dim + 2.0 * tokens * dim);
  const char* coretype = std::getenv("OPENBLAS_CORETYPE");
  nlohmann::json j = {
      {"impl", std::string("host3r::nn ") + nn::gemm_backend_name(nn::gemm_backend())},
      {"gemm_backend", nn::gemm_backend_name(nn::gemm_backend())},
      {"recompute", recompute},
      {"bf16_forward_rel_l2_vs_float32", bf16_rel_err},
      {"threads", threads},
      {"openblas_coretype", coretype ? coretype : "unset"},
      {"config", {{"depth", depth}, {"dim", dim}, {"heads", heads}, {"tokens", tokens}, {"batch", batch}}},
      {"forward_s", median(fwd)},
      {"train_step_s", median(step)},
      {"forward_gflops", 2 * macs / median(fwd) / 1e9},
      {"train_gflops", 6 * macs / median(step) / 1e9},
      {"peak_rss_mb", rss_peak / 1048576.0},
      {"rss_after_setup_mb", rss_setup / 1048576.0},
      {"peak_over_setup_mb", (rss_peak - rss_setup) / 1048576.0},
      {"pool_peak_forward_mb", pool_peak_fwd / 1048576.0},
      {"pool_peak_train_mb", ps.peak_bytes_in_use / 1048576.0},
      {"gemm_share_of_step", median(gemm_share)},
      {"gemm_achieved_gflops", achieved / 1e9},
      {"sgemm_peak_gflops", peak_rate / 1e9},
      {"gemm_fraction_of_peak", peak_rate > 0 ? achieved / peak_rate : 0.0},
  };
  std::printf("%s\n", j.dump().c_str());
  return 0;
}
