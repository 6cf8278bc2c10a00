#include "nn/autograd/gemm.h"

#include <cblas.h>

#include <atomic>
#include <chrono>
#include <mutex>

#include "core/util/check.h"
#include "nn/autograd/threads.h"

namespace host3r::nn {
namespace {

std::atomic<bool> g_stats_on{false};
std::mutex g_stats_mutex;
GemmStats g_stats;

}  // namespace

void gemm(int64_t m, int64_t n, int64_t k, float alpha, MatrixRef a, MatrixRef b, float beta,
          float* c, int64_t ldc) {
  if (m == 0 || n == 0) return;
  if (k == 0) {
    for (int64_t i = 0; i < m; ++i)
      for (int64_t j = 0; j < n; ++j) c[i * ldc + j] = beta == 0.0f ? 0.0f : beta * c[i * ldc + j];
    return;
  }
  // BLAS requires ld >= the stored row length even when that dimension has extent 1.
  const int64_t a_cols = a.trans ? m : k;
  const int64_t b_cols = b.trans ? k : n;
  const int64_t lda = a.ld < a_cols ? a_cols : a.ld;
  const int64_t ldb = b.ld < b_cols ? b_cols : b.ld;
  HOST3R_CHECK(ldc >= n);
  const bool timed = g_stats_on.load(std::memory_order_relaxed) && !in_parallel();
  std::chrono::steady_clock::time_point t0;
  if (timed) t0 = std::chrono::steady_clock::now();
  auto call = [&](int64_t mm, int64_t nn, const float* pa, const float* pb, float* pc) {
    cblas_sgemm(CblasRowMajor, a.trans ? CblasTrans : CblasNoTrans, b.trans ? CblasTrans : CblasNoTrans,
                static_cast<int>(mm), static_cast<int>(nn), static_cast<int>(k), alpha, pa, static_cast<int>(lda),
                pb, static_cast<int>(ldb), beta, pc, static_cast<int>(ldc));
  };
  const int threads = in_parallel() ? 1 : num_threads();
  if (threads > 1 && m * n * k >= (int64_t{1} << 20) && std::max(m, n) >= 32 * threads) {
    // Split the larger output dim into blocks (multiples of 16), one single-threaded sgemm each.
    const bool split_m = m >= n;
    const int64_t extent = split_m ? m : n;
    parallel_parts(threads, [&](int part) {
      const int64_t lo = extent * part / threads / 16 * 16;
      const int64_t hi = part + 1 == threads ? extent : extent * (part + 1) / threads / 16 * 16;
      if (hi <= lo) return;
      if (split_m) {
        const float* pa = a.trans ? a.data + lo : a.data + lo * lda;
        call(hi - lo, n, pa, b.data, c + lo * ldc);
      } else {
        const float* pb = b.trans ? b.data + lo * ldb : b.data + lo;
        call(m, hi - lo, a.data, pb, c + lo);
      }
    });
  } else {
    call(m, n, a.data, b.data, c);
  }
  if (timed) {
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard lock(g_stats_mutex);
    g_stats.flops += 2.0 * static_cast<double>(m) * n * k;
    g_stats.seconds += s;
    ++g_stats.calls;
  }
}

void gemm_stats_enable(bool on) { g_stats_on = on; }

GemmStats gemm_stats() {
  std::lock_guard lock(g_stats_mutex);
  return g_stats;
}

void gemm_stats_reset() {
  std::lock_guard lock(g_stats_mutex);
  g_stats = GemmStats{};
}

}  // namespace host3r::nn
