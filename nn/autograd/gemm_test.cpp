#include "nn/autograd/gemm.h"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <new>
#include <vector>

#include "core/util/check.h"
#include "core/util/rng.h"
#include "nn/autograd/sgemm_avx512.h"
#include "nn/autograd/threads.h"

namespace host3r::nn {
namespace {

// Restores the backend and thread count a test changed.
class GemmTest : public ::testing::Test {
 protected:
  void SetUp() override {
    saved_backend_ = gemm_backend();
    saved_threads_ = num_threads();
  }
  void TearDown() override {
    set_gemm_backend(saved_backend_);
    set_num_threads(saved_threads_);
  }
  GemmBackend saved_backend_{};
  int saved_threads_ = 1;
};

// A stored matrix (rows x cols, row stride ld >= cols) holding op(X) or its transpose.
struct Stored {
  std::vector<float> data;
  int64_t ld = 0;
  bool trans = false;
  float at(int64_t r, int64_t c) const { return trans ? data[c * ld + r] : data[r * ld + c]; }  // op(X)[r][c]
  MatrixRef ref() const { return {data.data(), ld, trans}; }
};

Stored random_stored(int64_t rows, int64_t cols, bool trans, int64_t pad, core::Rng& rng) {
  Stored s;
  s.trans = trans;
  const int64_t sr = trans ? cols : rows, sc = trans ? rows : cols;
  s.ld = sc + pad;
  s.data.resize(sr * s.ld);
  for (float& v : s.data) v = static_cast<float>(rng.uniform(-1.0, 1.0));
  return s;
}

struct Case {
  int64_t m, n, k;
  bool ta, tb;
  int64_t pad;  // ld - cols for A, B and C
  float alpha, beta;
};

struct Result {
  std::vector<float> c0;  // C before the call
  std::vector<float> c;
  std::vector<double> ref;    // exact in double
  std::vector<double> bound;  // sum_k |alpha a b| + |beta c0|
  int64_t ldc = 0;
};

float round_bf16(float x) {
  uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  u += 0x7FFFu + ((u >> 16) & 1u);
  u &= 0xFFFF0000u;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

enum class Call { kGemm, kAvx512Direct, kAvx512Bf16Direct };

// Runs gemm (or the AVX-512 kernel itself, bypassing the dispatch) on random inputs; ref uses
// the inputs rounded to bfloat16 when round_inputs.
Result run_case(const Case& t, uint64_t seed, bool round_inputs = false, Call call = Call::kGemm) {
  core::Rng rng(seed);
  const Stored a = random_stored(t.m, t.k, t.ta, t.pad, rng);
  const Stored b = random_stored(t.k, t.n, t.tb, t.pad, rng);
  Result r;
  r.ldc = t.n + t.pad;
  r.c.resize(t.m * r.ldc);
  for (float& v : r.c) v = static_cast<float>(rng.uniform(-1.0, 1.0));
  r.c0 = r.c;
  const std::vector<float>& c0 = r.c0;
  r.ref.assign(r.c.size(), 0.0);
  r.bound.assign(r.c.size(), 0.0);
  auto in = [&](float v) { return static_cast<double>(round_inputs ? round_bf16(v) : v); };
  for (int64_t i = 0; i < t.m; ++i)
    for (int64_t j = 0; j < t.n; ++j) {
      double s = 0.0, sa = 0.0;
      for (int64_t p = 0; p < t.k; ++p) {
        const double x = in(a.at(i, p)) * in(b.at(p, j));
        s += x;
        sa += std::abs(x);
      }
      const double cv = c0[i * r.ldc + j];
      r.ref[i * r.ldc + j] = t.alpha * s + (t.beta == 0.0f ? 0.0 : t.beta * cv);
      r.bound[i * r.ldc + j] = std::abs(t.alpha) * sa + std::abs(t.beta * cv);
    }
  if (call == Call::kGemm) {
    gemm(t.m, t.n, t.k, t.alpha, a.ref(), b.ref(), t.beta, r.c.data(), r.ldc);
  } else {
#ifdef HOST3R_NN_AVX512_SGEMM
    const detail::SgemmArgs args{t.m, t.n, t.k, t.alpha, a.data.data(), a.ld, t.ta, b.data.data(), b.ld, t.tb,
                                 t.beta, r.c.data(), r.ldc};
    void* ws = ::operator new(detail::sgemm_avx512_workspace_bytes(), std::align_val_t{64});
    if (call == Call::kAvx512Direct)
      detail::sgemm_avx512(args, ws);
    else
      detail::sgemm_avx512_bf16(args, ws);
    ::operator delete(ws, std::align_val_t{64});
#else
    ADD_FAILURE() << "built without the AVX-512 kernel";
#endif
  }
  return r;
}

// |c - ref| <= rel * bound + 1e-30 on every computed element; the padding past n is untouched.
void expect_close(const Case& t, const Result& r, double rel) {
  int64_t bad = 0;
  for (int64_t i = 0; i < t.m; ++i) {
    for (int64_t j = 0; j < t.n; ++j) {
      const int64_t x = i * r.ldc + j;
      if (!(std::abs(r.c[x] - r.ref[x]) <= rel * r.bound[x] + 1e-30) && bad++ < 3)
        ADD_FAILURE() << "m " << t.m << " n " << t.n << " k " << t.k << " ta " << t.ta << " tb " << t.tb << " pad "
                      << t.pad << " alpha " << t.alpha << " beta " << t.beta << ": C[" << i << "][" << j
                      << "] = " << r.c[x] << ", expected " << r.ref[x] << " (bound " << rel * r.bound[x] << ")";
    }
    for (int64_t j = t.n; j < r.ldc; ++j)
      if (r.c[i * r.ldc + j] != r.c0[i * r.ldc + j] && bad++ < 3) ADD_FAILURE() << "padding written";
  }
}

// Float32 rounding of a k-term dot product plus the alpha / beta update (Higham, Accuracy and
// Stability of Numerical Algorithms, 2nd ed., eq. 3.5: |error| <= gamma_k sum |a b|).
double f32_rel(int64_t k) { return (k + 3) * std::ldexp(1.0, -24); }

std::vector<Case> sweep_cases() {
  std::vector<Case> cases;
  const int64_t dims[] = {1, 2, 15, 17, 33};
  const int64_t n_dims[] = {1, 2, 15, 17, 33, 47};  // 47: a 15-lane tail
  const float ab[][2] = {{1.0f, 0.0f}, {-0.5f, 0.75f}, {2.0f, 1.0f}};
  int v = 0;
  for (int64_t m : dims)
    for (int64_t n : n_dims)
      for (int64_t k : dims)
        for (int tr = 0; tr < 4; ++tr, ++v)
          cases.push_back({m, n, k, (tr & 1) != 0, (tr & 2) != 0, v % 3 == 0 ? 0 : 3, ab[v % 3][0], ab[v % 3][1]});
  // Crossing the kernel's block sizes (k 256, rows 392, columns 1536) and odd tails.
  const int64_t big[][3] = {{257, 65, 300}, {400, 45, 20}, {15, 1600, 9}, {33, 257, 513}, {70, 200, 16}};
  for (const auto& d : big)
    for (int tr = 0; tr < 4; ++tr, ++v)
      cases.push_back({d[0], d[1], d[2], (tr & 1) != 0, (tr & 2) != 0, v % 2 ? 5 : 0, ab[v % 3][0], ab[v % 3][1]});
  return cases;
}

void sweep(GemmBackend backend) {
  set_gemm_backend(backend);
  uint64_t seed = 1;
  for (const Case& t : sweep_cases()) expect_close(t, run_case(t, ++seed), f32_rel(t.k));
}

// gemm sends one-row and narrow products to OpenBLAS; the kernel itself must handle them too
// (thread splits and direct callers).
TEST_F(GemmTest, Avx512KernelHandlesNarrowShapes) {
  if (!gemm_backend_supported(GemmBackend::kAvx512)) GTEST_SKIP() << "CPU without avx512f";
  const bool bf16 = gemm_backend_supported(GemmBackend::kAvx512Bf16);
  const double u = std::ldexp(1.0, -8);
  uint64_t seed = 500;
  const int64_t dims[] = {1, 2, 3, 15, 16};
  for (int64_t m : dims)
    for (int64_t n : dims)
      for (int64_t k : dims)
        for (int tr = 0; tr < 4; ++tr) {
          const Case t{m, n, k, (tr & 1) != 0, (tr & 2) != 0, tr, 1.5f, tr == 2 ? 0.0f : -1.0f};
          expect_close(t, run_case(t, ++seed, false, Call::kAvx512Direct), f32_rel(k));
          if (bf16)
            expect_close(t, run_case(t, seed, false, Call::kAvx512Bf16Direct),
                         2 * u + u * u + f32_rel(k) * (1 + 2 * u + u * u));
        }
}

TEST_F(GemmTest, OpenBlasMatchesDoubleReference) { sweep(GemmBackend::kOpenBlas); }

TEST_F(GemmTest, Avx512MatchesDoubleReference) {
  if (!gemm_backend_supported(GemmBackend::kAvx512)) GTEST_SKIP() << "CPU without avx512f";
  set_num_threads(1);
  sweep(GemmBackend::kAvx512);
  set_num_threads(2);
  sweep(GemmBackend::kAvx512);
}

// Every test restores the backend, so SetUp sees the process default.
TEST_F(GemmTest, DefaultIsAvx512WhereSupported) {
  if (std::getenv("HOST3R_GEMM")) GTEST_SKIP() << "HOST3R_GEMM is set";
  EXPECT_EQ(saved_backend_,
            gemm_backend_supported(GemmBackend::kAvx512) ? GemmBackend::kAvx512 : GemmBackend::kOpenBlas);
  EXPECT_TRUE(gemm_backend_supported(GemmBackend::kOpenBlas));
  EXPECT_STREQ(gemm_backend_name(GemmBackend::kAvx512Bf16), "avx512_bf16");
}

TEST_F(GemmTest, Avx512ResultDoesNotDependOnThreadSplit) {
  if (!gemm_backend_supported(GemmBackend::kAvx512)) GTEST_SKIP() << "CPU without avx512f";
  set_gemm_backend(GemmBackend::kAvx512);
  for (const Case& t : {Case{300, 200, 100, false, true, 0, 1.0f, 0.0f}, Case{90, 500, 70, true, false, 1, 1.0f, 0.5f}}) {
    set_num_threads(1);
    const Result one = run_case(t, 7);
    set_num_threads(2);
    const Result two = run_case(t, 7);
    EXPECT_EQ(one.c, two.c) << t.m << "x" << t.n << "x" << t.k;
  }
}

// `count` floats ending exactly where an inaccessible page begins: a load or store past the end
// faults even where it would stay inside a heap block (the kernel's vector loads are invisible
// to AddressSanitizer).
class GuardedFloats {
 public:
  explicit GuardedFloats(size_t count) : count_(count) {
    const size_t page = static_cast<size_t>(sysconf(_SC_PAGESIZE));
    data_bytes_ = (count * sizeof(float) + page - 1) / page * page;
    map_bytes_ = data_bytes_ + page;
    base_ = static_cast<char*>(mmap(nullptr, map_bytes_, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0));
    HOST3R_CHECK(base_ != MAP_FAILED);
    HOST3R_CHECK(mprotect(base_ + data_bytes_, page, PROT_NONE) == 0);
  }
  ~GuardedFloats() { munmap(base_, map_bytes_); }
  GuardedFloats(const GuardedFloats&) = delete;
  GuardedFloats& operator=(const GuardedFloats&) = delete;
  float* data() { return reinterpret_cast<float*>(base_ + data_bytes_) - count_; }

 private:
  size_t count_, data_bytes_ = 0, map_bytes_ = 0;
  char* base_ = nullptr;
};

TEST_F(GemmTest, KernelsStayInsideTheMatrices) {
  std::vector<GemmBackend> backends;
  for (GemmBackend b : {GemmBackend::kAvx512, GemmBackend::kAvx512Bf16})
    if (gemm_backend_supported(b)) backends.push_back(b);
  if (backends.empty()) GTEST_SKIP() << "CPU without avx512f";
  set_num_threads(1);
  const int64_t shapes[][3] = {{17, 33, 19}, {3, 16, 1}, {29, 47, 33}, {14, 32, 16}, {15, 20, 3}};
  core::Rng rng(9);
  for (GemmBackend backend : backends) {
    set_gemm_backend(backend);
    for (const auto& d : shapes)
      for (int tr = 0; tr < 4; ++tr) {
        const int64_t m = d[0], n = d[1], k = d[2];
        const bool ta = tr & 1, tb = tr & 2;
        // Exact extents: the last stored row ends at the guard page.
        GuardedFloats a(m * k), b(k * n), c(m * n);
        std::vector<double> ref(m * n, 0.0);
        for (int64_t i = 0; i < m * k; ++i) a.data()[i] = static_cast<float>(rng.uniform(-1, 1));
        for (int64_t i = 0; i < k * n; ++i) b.data()[i] = static_cast<float>(rng.uniform(-1, 1));
        for (int64_t i = 0; i < m * n; ++i) c.data()[i] = 1.0f;
        gemm(m, n, k, 1.0f, {a.data(), ta ? m : k, ta}, {b.data(), tb ? k : n, tb}, 0.5f, c.data(), n);
        for (int64_t i = 0; i < m; ++i)
          for (int64_t j = 0; j < n; ++j) {
            double s = 0.5;
            for (int64_t p = 0; p < k; ++p)
              s += static_cast<double>(ta ? a.data()[p * m + i] : a.data()[i * k + p]) *
                   (tb ? b.data()[j * k + p] : b.data()[p * n + j]);
            ASSERT_NEAR(c.data()[i * n + j], s, 0.02 * k + 1e-5) << gemm_backend_name(backend);
          }
      }
  }
}

TEST_F(GemmTest, BetaZeroDoesNotReadC) {
  for (GemmBackend backend : {GemmBackend::kOpenBlas, GemmBackend::kAvx512, GemmBackend::kAvx512Bf16}) {
    if (!gemm_backend_supported(backend)) continue;
    set_gemm_backend(backend);
    const std::vector<float> a(3 * 5, 1.0f), b(5 * 19, 2.0f);
    std::vector<float> c(3 * 19, std::numeric_limits<float>::quiet_NaN());
    gemm(3, 19, 5, 0.5f, {a.data(), 5, false}, {b.data(), 19, false}, 0.0f, c.data(), 19);
    for (float v : c) EXPECT_EQ(v, 5.0f) << gemm_backend_name(backend);
  }
}

// bfloat16 keeps 8 significant bits (unit roundoff u = 2^-8), so each product a b carries a
// relative error <= 2u + u^2 before float32 accumulation; against the inputs rounded the same
// way the result must match to float32 accuracy.
TEST_F(GemmTest, Bf16WithinBf16RoundingOfFloat32) {
  if (!gemm_backend_supported(GemmBackend::kAvx512Bf16)) GTEST_SKIP() << "CPU without avx512_bf16";
  const double u = std::ldexp(1.0, -8);
  uint64_t seed = 100;
  double worst_ratio = 0.0;
  for (const Case& t : sweep_cases()) {
    ++seed;
    const Result exact = run_case(t, seed, false, Call::kAvx512Bf16Direct);
    const Result rounded = run_case(t, seed, true, Call::kAvx512Bf16Direct);
    ASSERT_EQ(exact.c, rounded.c);  // same inputs, same kernel: only the references differ
    expect_close(t, exact, 2 * u + u * u + f32_rel(t.k) * (1 + 2 * u + u * u));
    expect_close(t, rounded, f32_rel(t.k));
    for (size_t x = 0; x < exact.c.size(); ++x)
      if (exact.bound[x] > 0) worst_ratio = std::max(worst_ratio, std::abs(exact.c[x] - exact.ref[x]) / exact.bound[x]);
  }
  // The inputs really were rounded: the error against the float32 reference is well above float32's.
  EXPECT_GT(worst_ratio, 1e-4);
}

}  // namespace
}  // namespace host3r::nn
