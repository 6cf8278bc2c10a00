#pragma once
// Row-major sgemm: C[M,N] = alpha * op(A) op(B) + beta * C, where a matrix is given by pointer,
// row stride (ld) and a transpose flag. Large GEMMs are split into row or column blocks over the
// thread budget (threads.h). Counts FLOPs and time of top-level calls for the benchmark's
// GEMM-rate report.
//
// Backends: host3r's own AVX-512 kernel (sgemm_avx512.h; the default where the CPU has avx512f,
// checked at run time with cpuid) or OpenBLAS (elsewhere, or on request). The reason, measured:
// under the OPENBLAS_CORETYPE=Haswell the environment sets, Debian's OpenBLAS 0.3.21 uses its
// AVX2 kernels on this AVX-512 CPU and runs at about half the machine's rate; numbers in
// nn/autograd/README.md. One-row (M = 1) and narrow (N < 16) products always go to OpenBLAS. An opt-in third backend rounds A and B to bfloat16 and multiplies
// with avx512_bf16 (float32 accumulation); float32 stays the default for tests and training.
// The environment variable HOST3R_GEMM = auto | openblas | avx512 | avx512_bf16 picks the
// backend at first use; set_gemm_backend overrides it.
#include <cstdint>
#include <string>

namespace host3r::nn {

enum class GemmBackend {
  kOpenBlas,    // cblas_sgemm, single-threaded inside the split
  kAvx512,      // host3r's float32 AVX-512F kernel
  kAvx512Bf16,  // A and B rounded to bfloat16 (nearest even), float32 accumulation
};

// True where this CPU (and build) can run the backend; kOpenBlas always.
bool gemm_backend_supported(GemmBackend backend);
// The active backend: the last set_gemm_backend, else HOST3R_GEMM, else kAvx512 where supported,
// else kOpenBlas. Throws core::InputError when HOST3R_GEMM is not one of the names above or
// names a backend this CPU cannot run.
GemmBackend gemm_backend();
// Throws core::InputError when the backend is not supported here. Not thread-safe against
// concurrent gemm calls (set it between steps).
void set_gemm_backend(GemmBackend backend);
// "openblas", "avx512", "avx512_bf16".
const char* gemm_backend_name(GemmBackend backend);
// The backend of a name ("auto" = the default of this CPU, as HOST3R_GEMM reads it); throws
// core::InputError naming `source` (e.g. a config key) when unknown or not runnable here.
GemmBackend parse_gemm_backend(const std::string& name, const std::string& source);

// Sets the backend for its scope (set_gemm_backend) and restores the previous active backend at
// exit, also when a test assertion or an exception leaves the scope. Throws like
// set_gemm_backend; same thread-safety caveat.
class ScopedGemmBackend {
 public:
  explicit ScopedGemmBackend(GemmBackend backend);
  ~ScopedGemmBackend();
  ScopedGemmBackend(const ScopedGemmBackend&) = delete;
  ScopedGemmBackend& operator=(const ScopedGemmBackend&) = delete;

 private:
  GemmBackend previous_;
};

struct MatrixRef {
  const float* data;
  int64_t ld;     // elements between consecutive rows of the stored matrix
  bool trans;     // use the stored matrix transposed
};

void gemm(int64_t m, int64_t n, int64_t k, float alpha, MatrixRef a, MatrixRef b, float beta,
          float* c, int64_t ldc);

struct GemmStats {
  double flops = 0.0;
  double seconds = 0.0;
  int64_t calls = 0;
};
// Statistics are gathered only while enabled (off by default; not inside pool jobs).
void gemm_stats_enable(bool on);
GemmStats gemm_stats();
void gemm_stats_reset();

}  // namespace host3r::nn
