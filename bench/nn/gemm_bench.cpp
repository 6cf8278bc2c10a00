// GFLOP/s of nn::gemm per backend (OpenBLAS, host3r's AVX-512 float32 kernel, its bf16-input
// variant) on the GEMM shapes of the DUSt3R-like transformer benchmark (4 x 196 tokens, width
// 384, MLP 1536, 6 heads of 64). Prints a table and, last, one JSON line; run_gemm_bench.sh runs
// it with OPENBLAS_CORETYPE as set and unset.
//   bench_nn_gemm [--threads N] [--reps R]
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/util/rng.h"
#include "core/util/timer.h"
#include "core/util/stats.h"
#include "nn/autograd/gemm.h"
#include "nn/autograd/threads.h"

namespace nn = host3r::nn;

namespace {

struct Shape {
  const char* name;
  int64_t m, n, k;
  bool ta, tb;
  bool in_pool;  // called inside a pool job (attention): always one thread
};

// Linear layers: y = x W^T (B transposed); their backward dX = dY W, dW = dY^T X.
const Shape kShapes[] = {
    {"qkv fwd", 784, 1152, 384, false, true, false},
    {"proj fwd", 784, 384, 384, false, true, false},
    {"fc1 fwd", 784, 1536, 384, false, true, false},
    {"fc2 fwd", 784, 384, 1536, false, true, false},
    {"qkv dX", 784, 384, 1152, false, false, false},
    {"fc1 dW", 1536, 384, 784, true, false, false},
    {"attn QK^T", 196, 196, 64, false, true, true},
    {"attn PV", 196, 64, 196, false, false, true},
    {"attn P^T dO", 196, 64, 196, true, false, true},
    // Small shapes, to see where a fallback to OpenBLAS would pay.
    {"small 8^3", 8, 8, 8, false, false, true},
    {"small 32^3", 32, 32, 32, false, true, true},
    {"small 64^3", 64, 64, 64, true, false, true},
    {"row 1x384", 1, 384, 384, false, true, true},
    {"col 384x1", 384, 1, 384, false, false, true},
    {"rows 4", 4, 4096, 256, false, false, false},
    {"rows 8", 8, 4096, 256, false, false, false},
    {"cols 4", 4096, 4, 256, false, true, false},
    {"cols 8", 4096, 8, 256, false, true, false},
};

}  // namespace

int main(int argc, char** argv) {
  int threads = nn::num_threads(), reps = 15;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i];
    if (k == "--threads") threads = std::atoi(argv[i + 1]);
    else if (k == "--reps") reps = std::max(3, std::atoi(argv[i + 1]));
    else {
      std::fprintf(stderr, "bench_nn_gemm: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  nn::set_num_threads(threads);
  std::vector<nn::GemmBackend> backends;
  for (nn::GemmBackend b : {nn::GemmBackend::kOpenBlas, nn::GemmBackend::kAvx512, nn::GemmBackend::kAvx512Bf16})
    if (nn::gemm_backend_supported(b)) backends.push_back(b);
  const char* coretype = std::getenv("OPENBLAS_CORETYPE");
  std::printf("OPENBLAS_CORETYPE=%s, threads %d (attention shapes: 1, as inside a pool job); median GFLOP/s of %d\n",
              coretype ? coretype : "unset", threads, reps);
  std::printf("%-12s %5s %5s %5s %3s %3s", "shape", "M", "N", "K", "tA", "tB");
  for (nn::GemmBackend b : backends) std::printf(" %12s", nn::gemm_backend_name(b));
  std::printf("\n");
  host3r::core::Rng rng(3);
  nlohmann::json rows = nlohmann::json::array();
  for (const Shape& s : kShapes) {
    std::vector<float> a(s.m * s.k), b(s.k * s.n), c(s.m * s.n);
    for (float& v : a) v = static_cast<float>(rng.uniform(-1, 1));
    for (float& v : b) v = static_cast<float>(rng.uniform(-1, 1));
    const nn::MatrixRef ra{a.data(), s.ta ? s.m : s.k, s.ta}, rb{b.data(), s.tb ? s.k : s.n, s.tb};
    nn::set_num_threads(s.in_pool ? 1 : threads);
    std::printf("%-12s %5ld %5ld %5ld %3d %3d", s.name, static_cast<long>(s.m), static_cast<long>(s.n),
                static_cast<long>(s.k), s.ta, s.tb);
    nlohmann::json row = {{"shape", s.name}, {"m", s.m}, {"n", s.n}, {"k", s.k}, {"threads", s.in_pool ? 1 : threads}};
    for (nn::GemmBackend be : backends) {
      nn::set_gemm_backend(be);
      // Enough calls per sample for ~5 ms, so timer resolution and the pool wake-up do not dominate.
      const double flops = 2.0 * s.m * s.n * s.k;
      const int calls = std::max(1, static_cast<int>(5e-3 * 50e9 / flops));
      std::vector<double> rates;
      for (int r = 0; r < reps + 1; ++r) {
        host3r::core::Timer t;
        for (int i = 0; i < calls; ++i) nn::gemm(s.m, s.n, s.k, 1.0f, ra, rb, 0.0f, c.data(), s.n);
        if (r > 0) rates.push_back(flops * calls / t.seconds() / 1e9);
      }
      const double g = host3r::core::upper_median(rates);
      row[nn::gemm_backend_name(be)] = g;
      std::printf(" %12.1f", g);
    }
    std::printf("\n");
    rows.push_back(row);
  }
  nlohmann::json j = {{"openblas_coretype", coretype ? coretype : "unset"}, {"threads", threads}, {"rows", rows}};
  std::printf("%s\n", j.dump().c_str());
  return 0;
}
