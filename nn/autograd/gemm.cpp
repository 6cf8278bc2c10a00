#include "nn/autograd/gemm.h"

#include <cblas.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <new>
#include <string>

#include "core/util/check.h"
#include "nn/autograd/sgemm_avx512.h"
#include "nn/autograd/threads.h"

namespace host3r::nn {
namespace {

std::atomic<bool> g_stats_on{false};
std::mutex g_stats_mutex;
GemmStats g_stats;

constexpr int kBackendUnset = -1;
std::atomic<int> g_backend{kBackendUnset};

bool cpu_has(GemmBackend backend) {
#ifdef HOST3R_NN_AVX512_SGEMM
  __builtin_cpu_init();
  switch (backend) {
    case GemmBackend::kOpenBlas: return true;
    case GemmBackend::kAvx512: return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma");
    case GemmBackend::kAvx512Bf16:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("fma") &&
             __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512bf16");
  }
  return false;
#else
  return backend == GemmBackend::kOpenBlas;
#endif
}

GemmBackend backend_named(const std::string& name, const std::string& source) {
  if (name == "auto" || name.empty()) return cpu_has(GemmBackend::kAvx512) ? GemmBackend::kAvx512 : GemmBackend::kOpenBlas;
  for (GemmBackend b : {GemmBackend::kOpenBlas, GemmBackend::kAvx512, GemmBackend::kAvx512Bf16}) {
    if (name != gemm_backend_name(b)) continue;
    if (!cpu_has(b))
      core::throw_input_error("{}={}: this CPU or build cannot run it (needs avx512f{})", source, name,
                              b == GemmBackend::kAvx512Bf16 ? ", avx512bw and avx512_bf16" : "");
    return b;
  }
  core::throw_input_error("{}={}: expected one of auto, openblas, avx512, avx512_bf16", source, name);
}

GemmBackend backend_from_environment() {
  const char* v = std::getenv("HOST3R_GEMM");
  return backend_named(v ? v : "auto", "HOST3R_GEMM");
}

#ifdef HOST3R_NN_AVX512_SGEMM
// Per-thread packing buffers of the AVX-512 kernels (gemm runs on the caller and pool threads).
void* avx512_workspace() {
  struct Free {
    void operator()(void* p) const { ::operator delete(p, std::align_val_t{64}); }
  };
  thread_local std::unique_ptr<void, Free> buffer(::operator new(detail::sgemm_avx512_workspace_bytes(),
                                                                 std::align_val_t{64}));
  return buffer.get();
}
#endif

}  // namespace

bool gemm_backend_supported(GemmBackend backend) { return cpu_has(backend); }

GemmBackend gemm_backend() {
  int b = g_backend.load(std::memory_order_relaxed);
  if (b == kBackendUnset) {
    b = static_cast<int>(backend_from_environment());
    g_backend.store(b, std::memory_order_relaxed);
  }
  return static_cast<GemmBackend>(b);
}

void set_gemm_backend(GemmBackend backend) {
  if (!cpu_has(backend))
    core::throw_input_error("set_gemm_backend({}): this CPU or build cannot run it", gemm_backend_name(backend));
  g_backend.store(static_cast<int>(backend), std::memory_order_relaxed);
}

ScopedGemmBackend::ScopedGemmBackend(GemmBackend backend) : previous_(gemm_backend()) { set_gemm_backend(backend); }

ScopedGemmBackend::~ScopedGemmBackend() { g_backend.store(static_cast<int>(previous_), std::memory_order_relaxed); }

GemmBackend parse_gemm_backend(const std::string& name, const std::string& source) {
  return backend_named(name, source);
}

const char* gemm_backend_name(GemmBackend backend) {
  switch (backend) {
    case GemmBackend::kOpenBlas: return "openblas";
    case GemmBackend::kAvx512: return "avx512";
    case GemmBackend::kAvx512Bf16: return "avx512_bf16";
  }
  return "?";
}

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
  // OpenBLAS's gemv-like paths beat a 32-column register tile on one-row or narrow outputs
  // (bench_nn_gemm: 1 x 384 x 384 at 43 vs 8 GFLOP/s, 4096 x 8 x 256 at 59 vs 27).
  const GemmBackend backend = n < 16 || m < 2 ? GemmBackend::kOpenBlas : gemm_backend();
  auto call = [&](int64_t mm, int64_t nn, const float* pa, const float* pb, float* pc) {
#ifdef HOST3R_NN_AVX512_SGEMM
    if (backend != GemmBackend::kOpenBlas) {
      const detail::SgemmArgs args{mm, nn, k, alpha, pa, lda, a.trans, pb, ldb, b.trans, beta, pc, ldc};
      if (backend == GemmBackend::kAvx512Bf16)
        detail::sgemm_avx512_bf16(args, avx512_workspace());
      else
        detail::sgemm_avx512(args, avx512_workspace());
      return;
    }
#endif
    cblas_sgemm(CblasRowMajor, a.trans ? CblasTrans : CblasNoTrans, b.trans ? CblasTrans : CblasNoTrans,
                static_cast<int>(mm), static_cast<int>(nn), static_cast<int>(k), alpha, pa, static_cast<int>(lda),
                pb, static_cast<int>(ldb), beta, pc, static_cast<int>(ldc));
  };
  const int threads = in_parallel() ? 1 : num_threads();
  if (threads > 1 && m * n * k >= (int64_t{1} << 20) && std::max(m, n) >= 32 * threads) {
    // Split the larger output dim into blocks (multiples of 16, or of the AVX-512 kernel's
    // register tile), one single-threaded sgemm each.
    const bool split_m = m >= n;
    const int64_t extent = split_m ? m : n;
    const int64_t unit = backend == GemmBackend::kOpenBlas ? 16 : split_m ? detail::kSgemmMr : detail::kSgemmNr;
    parallel_parts(threads, [&](int part) {
      const int64_t lo = extent * part / threads / unit * unit;
      const int64_t hi = part + 1 == threads ? extent : extent * (part + 1) / threads / unit * unit;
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
