// Fused scaled-dot-product attention. Work unit: one (batch, head); inside it query blocks of
// Bq rows with a per-thread score buffer [Bq, Nk]. The forward keeps only one log-sum-exp per
// query row; the backward recomputes P = exp(S - lse) block by block (FlashAttention-2
// recurrences: dV += P^T dO, dS = P * (dO V^T - rowsum(dO * O)), dQ = s dS K, dK += s dS^T Q).
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <vector>

#include "nn/autograd/gemm.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"
#include "nn/autograd/threads.h"

namespace host3r::nn {
namespace {

struct Geometry {
  int64_t B, H, Nq, Nk, D, Dv;
};

// Row pointer helper for a [B, H, N, D] view with unit last stride.
struct Rows {
  const float* base;
  int64_t sb, sh, sn;
  const float* at(int64_t b, int64_t h, int64_t n = 0) const { return base + b * sb + h * sh + n * sn; }
};

Rows rows_of(const Tensor& t) { return Rows{t.data(), t.stride(0), t.stride(1), t.stride(2)}; }

int64_t query_block(int64_t nq, int64_t nk) {
  return std::max<int64_t>(16, std::min<int64_t>({nq, 256, 65536 / std::max<int64_t>(nk, 1)}));
}

// Runs f(task, part) for task in [0, n), statically split over the pool threads; part
// indexes the per-thread scratch buffers.
template <typename F>
void parallel_tasks(int64_t n, F&& f) {
  const int parts = static_cast<int>(std::min<int64_t>(num_threads(), n));
  if (parts <= 1) {
    for (int64_t t = 0; t < n; ++t) f(t, 0);
    return;
  }
  parallel_parts(parts, [&](int part) {
    for (int64_t t = n * part / parts; t < n * (part + 1) / parts; ++t) f(t, part);
  });
}

Tensor unit_last_stride(const Tensor& t) { return t.stride(-1) == 1 ? t.detach() : t.detach().contiguous(); }

}  // namespace

Tensor attention(const Tensor& q_in, const Tensor& k_in, const Tensor& v_in, float scale) {
  if (!q_in.defined() || !k_in.defined() || !v_in.defined() || q_in.ndim() != 4 || k_in.ndim() != 4 ||
      v_in.ndim() != 4 || q_in.size(0) != k_in.size(0) || q_in.size(1) != k_in.size(1) ||
      q_in.size(3) != k_in.size(3) || v_in.size(0) != k_in.size(0) || v_in.size(1) != k_in.size(1) ||
      v_in.size(2) != k_in.size(2))
    throw ShapeError(fmt::format("attention: expected q [B, H, Nq, D], k [B, H, Nk, D], v [B, H, Nk, Dv]; got q {}, k {}, v {}",
                                 shape_str(q_in), shape_str(k_in), shape_str(v_in)));
  const Geometry g{q_in.size(0), q_in.size(1), q_in.size(2), k_in.size(2), q_in.size(3), v_in.size(3)};
  if (scale <= 0.0f) scale = 1.0f / std::sqrt(static_cast<float>(g.D));
  const Tensor q = unit_last_stride(q_in), k = unit_last_stride(k_in), v = unit_last_stride(v_in);
  // Output memory [B, Nq, H, Dv], exposed as [B, H, Nq, Dv].
  auto storage = std::make_shared<Storage>(g.B * g.Nq * g.H * g.Dv);
  Tensor out = make_view(storage, {g.B, g.H, g.Nq, g.Dv}, {g.Nq * g.H * g.Dv, g.Dv, g.H * g.Dv, 1}, 0);
  const bool train = needs_graph({&q_in, &k_in, &v_in});
  Tensor lse = train ? Tensor::empty({g.B, g.H, g.Nq}) : Tensor();
  const int64_t bq = query_block(g.Nq, g.Nk);
  const int threads = num_threads();
  std::vector<std::vector<float>> scratch(threads, std::vector<float>(bq * g.Nk));
  const Rows rq = rows_of(q), rk = rows_of(k), rv = rows_of(v);
  float* po = out.data();
  float* plse = train ? lse.data() : nullptr;
  parallel_tasks(g.B * g.H, [&](int64_t task, int part) {
    const int64_t b = task / g.H, h = task % g.H;
    float* s = scratch[part].data();
    for (int64_t q0 = 0; q0 < g.Nq; q0 += bq) {
      const int64_t m = std::min(bq, g.Nq - q0);
      gemm(m, g.Nk, g.D, scale, MatrixRef{rq.at(b, h, q0), rq.sn, false}, MatrixRef{rk.at(b, h), rk.sn, true},
           0.0f, s, g.Nk);
      for (int64_t i = 0; i < m; ++i) {
        float* row = s + i * g.Nk;
        float mx = -std::numeric_limits<float>::infinity();
        for (int64_t j = 0; j < g.Nk; ++j) mx = std::max(mx, row[j]);
        float sum = 0.0f;
#pragma omp simd reduction(+ : sum)
        for (int64_t j = 0; j < g.Nk; ++j) {
          row[j] = kernels::fast_exp(row[j] - mx);
          sum += row[j];
        }
        const float inv = 1.0f / sum;
#pragma omp simd
        for (int64_t j = 0; j < g.Nk; ++j) row[j] *= inv;
        if (plse) plse[(b * g.H + h) * g.Nq + q0 + i] = mx + std::log(sum);
      }
      float* o = po + b * g.Nq * g.H * g.Dv + q0 * g.H * g.Dv + h * g.Dv;
      gemm(m, g.Dv, g.Nk, 1.0f, MatrixRef{s, g.Nk, false}, MatrixRef{rv.at(b, h), rv.sn, false}, 0.0f, o,
           g.H * g.Dv);
    }
  });
  if (train) {
    record(out, OpKind::kAttention, {q_in, k_in, v_in},
           [q, k, v, o = out.detach(), lse, g, scale, bq](const Tensor& grad, InputGrads& grads) {
             const Tensor dout = unit_last_stride(grad);
             Tensor dq = Tensor::empty({g.B, g.H, g.Nq, g.D});
             Tensor dk = Tensor::zeros({g.B, g.H, g.Nk, g.D});
             Tensor dv = Tensor::zeros({g.B, g.H, g.Nk, g.Dv});
             const int threads = num_threads();
             std::vector<std::vector<float>> scratch(threads, std::vector<float>(2 * bq * g.Nk + bq));
             const Rows rq = rows_of(q), rk = rows_of(k), rv = rows_of(v), ro = rows_of(o), rdo = rows_of(dout);
             const float* plse = lse.data();
             parallel_tasks(g.B * g.H, [&](int64_t task, int part) {
               const int64_t b = task / g.H, h = task % g.H;
               float* p = scratch[part].data();
               float* dp = p + bq * g.Nk;
               float* dsum = dp + bq * g.Nk;
               float* pdq = dq.data() + task * g.Nq * g.D;
               float* pdk = dk.data() + task * g.Nk * g.D;
               float* pdv = dv.data() + task * g.Nk * g.Dv;
               for (int64_t q0 = 0; q0 < g.Nq; q0 += bq) {
                 const int64_t m = std::min(bq, g.Nq - q0);
                 gemm(m, g.Nk, g.D, scale, MatrixRef{rq.at(b, h, q0), rq.sn, false},
                      MatrixRef{rk.at(b, h), rk.sn, true}, 0.0f, p, g.Nk);
                 for (int64_t i = 0; i < m; ++i) {
                   float* row = p + i * g.Nk;
                   const float l = plse[task * g.Nq + q0 + i];
#pragma omp simd
                   for (int64_t j = 0; j < g.Nk; ++j) row[j] = kernels::fast_exp(row[j] - l);
                   const float* dor = rdo.at(b, h, q0 + i);
                   const float* orow = ro.at(b, h, q0 + i);
                   float d = 0.0f;
#pragma omp simd reduction(+ : d)
                   for (int64_t c = 0; c < g.Dv; ++c) d += dor[c] * orow[c];
                   dsum[i] = d;
                 }
                 // dV += P^T dO
                 gemm(g.Nk, g.Dv, m, 1.0f, MatrixRef{p, g.Nk, true}, MatrixRef{rdo.at(b, h, q0), rdo.sn, false},
                      1.0f, pdv, g.Dv);
                 // dP = dO V^T
                 gemm(m, g.Nk, g.Dv, 1.0f, MatrixRef{rdo.at(b, h, q0), rdo.sn, false},
                      MatrixRef{rv.at(b, h), rv.sn, true}, 0.0f, dp, g.Nk);
                 for (int64_t i = 0; i < m; ++i) {
                   float* prow = p + i * g.Nk;
                   const float* dprow = dp + i * g.Nk;
                   const float d = dsum[i];
#pragma omp simd
                   for (int64_t j = 0; j < g.Nk; ++j) prow[j] = prow[j] * (dprow[j] - d);
                 }
                 // dQ = s dS K ; dK += s dS^T Q
                 gemm(m, g.D, g.Nk, scale, MatrixRef{p, g.Nk, false}, MatrixRef{rk.at(b, h), rk.sn, false}, 0.0f,
                      pdq + q0 * g.D, g.D);
                 gemm(g.Nk, g.D, m, scale, MatrixRef{p, g.Nk, true}, MatrixRef{rq.at(b, h, q0), rq.sn, false},
                      1.0f, pdk, g.D);
               }
             });
             grads.set(0, std::move(dq));
             grads.set(1, std::move(dk));
             grads.set(2, std::move(dv));
           });
  }
  return out;
}

}  // namespace host3r::nn
