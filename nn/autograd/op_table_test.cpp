// The op table (ggml tests/test-backend-ops.cpp design): one or more cases for every OpKind, each
// run under every GEMM backend this CPU offers. A case builds its inputs (odd extents, an empty
// dimension where the op allows one), runs the op forward in float32 and compares it with a
// float64 reference written below in plain loops, checks that the result was recorded as the
// case's OpKind, then checks the backward against central differences (gradcheck.h).
// EveryOpKindHasACase fails when an OpKind value (op_kind.h) has no case in the table.
//
// Value check, every element: |y - ref| <= tol * (1 + m), where m is the reference's magnitude:
// |ref| for elementwise ops, the sum of |terms| for sums and dot products. A K-term float32 sum
// errs by at most gamma_K * sum |terms|, gamma_K ~ K 2^-24 (Higham, Accuracy and Stability of
// Numerical Algorithms, 2nd ed., eq. 3.5), so GEMM and reduction tolerances are (K + c) 2^-24.
// Under avx512_bf16 the GEMM operands are rounded to bfloat16 (unit roundoff u = 2^-8), so each
// product a b errs by (2u + u^2) |a b| before the float32 sum: tol_bf16 = 2u + u^2 + tol (1 + 2u).
// Ops that run no GEMM have no tol_bf16: the backend does not touch them, so tol applies.
//
// Gradient check (gradcheck.h): |analytic - numeric| <= grad_tol * (1 + |numeric|). The numeric
// side differences a float32 forward: its error is the truncation eps^2 |f'''| / 6 plus the
// forward's rounding error divided by eps. With eps 1e-3 and the fast exp/erf kernels (relative
// error 4u = 2.4e-7) the latter is <= 2.4e-4 per moved output; ops linear in the perturbed input
// have no truncation error and use eps 1e-2. Default grad_tol 1e-3.
// Under avx512_bf16 the analytic gradient (every backward GEMM in bfloat16) is compared with
// central differences of the float32 forward (avx512): finite differences of a bfloat16 forward
// would measure the input rounding (a step of 2 eps moves by up to 2u |x| after rounding), not
// the backward. grad_tol_bf16 is then the bf16 GEMM error of the backward's dot products.
#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numeric>
#include <string>
#include <vector>

#include "core/util/rng.h"
#include "nn/autograd/gemm.h"
#include "nn/autograd/gradcheck.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/op_kind.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

constexpr double kU32 = 0x1p-24;   // float32 unit roundoff
constexpr double kUBf16 = 0x1p-8;  // bfloat16 unit roundoff (8 significant bits)

// K-term float32 dot product or sum, plus c further roundings.
constexpr double f32_sum(int64_t k, int64_t c = 3) { return static_cast<double>(k + c) * kU32; }
// The same with the products' operands rounded to bfloat16.
constexpr double bf16_dot(int64_t k, int64_t c = 3) {
  return 2 * kUBf16 + kUBf16 * kUBf16 + f32_sum(k, c) * (1 + 2 * kUBf16 + kUBf16 * kUBf16);
}

// Gradient under avx512_bf16: the backward's longest GEMM dot product has k terms |t| <= 1 (factors
// in [-1, 1]), each rounded with a relative error up to 2u. Independent roundings add like a random
// walk: standard deviation 2u sqrt(k E[t^2] / 3) = 0.385 u sqrt(k) for uniform factors, so
// 2u sqrt(k) is 5 standard deviations (before gradcheck divides by 1 + |numeric|). The worst case
// 2u k is reached only when every rounding has the same sign.
float bf16_grad(int64_t k) { return static_cast<float>(2 * kUBf16 * std::sqrt(static_cast<double>(k))); }

// ---- inputs ----

enum class Gen {
  kUniform,   // uniform in [lo, hi)
  kAway,      // uniform in [lo, hi), then moved `margin` away from `kink` (kinks of relu, abs, ...)
  kDistinct,  // a shuffled grid lo + i * (hi - lo) / n: no ties (max)
  kMask,      // 0 or 1, each with probability 1/2
};

struct Input {
  Dims shape;
  Gen gen = Gen::kUniform;
  float lo = -1.0f, hi = 1.0f;
  float kink = 0.0f, margin = 0.05f;
};

Input uniform(Dims shape, float lo = -1.0f, float hi = 1.0f) { return {shape, Gen::kUniform, lo, hi}; }
Input away(Dims shape, float kink, float margin = 0.05f) { return {shape, Gen::kAway, -1.0f, 1.0f, kink, margin}; }
Input distinct(Dims shape) { return {shape, Gen::kDistinct, -1.0f, 1.0f}; }
Input mask(Dims shape) { return {shape, Gen::kMask}; }
Input zeros(Dims shape) { return {shape, Gen::kUniform, 0.0f, 0.0f}; }

Tensor make_input(const Input& in, core::Rng& rng) {
  const int64_t n = in.shape.numel();
  std::vector<float> v(n);
  switch (in.gen) {
    case Gen::kUniform:
      for (float& x : v) x = static_cast<float>(rng.uniform(in.lo, in.hi));
      break;
    case Gen::kAway:
      for (float& x : v) {
        x = static_cast<float>(rng.uniform(in.lo, in.hi));
        x = x >= in.kink ? x + in.margin : x - in.margin;
      }
      break;
    case Gen::kDistinct: {
      std::vector<int64_t> perm(n);
      std::iota(perm.begin(), perm.end(), 0);
      for (int64_t i = n - 1; i > 0; --i) std::swap(perm[i], perm[rng.uniform_int(0, i)]);
      for (int64_t i = 0; i < n; ++i)
        v[i] = in.lo + static_cast<float>(perm[i]) * (in.hi - in.lo) / static_cast<float>(n);
      break;
    }
    case Gen::kMask:
      for (float& x : v) x = rng.bernoulli(0.5) ? 1.0f : 0.0f;
      break;
  }
  return Tensor::from_vector(in.shape, v);
}

// ---- float64 reference helpers ----

struct Host {
  Dims shape;
  std::vector<double> v;
  double at(const std::vector<int64_t>& idx) const;
};

struct Ref {
  Dims shape;
  std::vector<double> value;
  std::vector<double> mag;  // per element; empty: |value|
};

std::vector<int64_t> strides_of(const Dims& s) {
  std::vector<int64_t> st(s.size(), 1);
  for (int d = s.size() - 2; d >= 0; --d) st[d] = st[d + 1] * s[d + 1];
  return st;
}

double Host::at(const std::vector<int64_t>& idx) const {
  const std::vector<int64_t> st = strides_of(shape);
  int64_t o = 0;
  for (int d = 0; d < shape.size(); ++d) o += idx[d] * st[d];
  return v[o];
}

// Calls f(index, flat) for every element of `shape` in row-major order.
template <typename F>
void for_each_index(const Dims& shape, F&& f) {
  const int64_t n = shape.numel();
  std::vector<int64_t> idx(shape.size(), 0);
  for (int64_t flat = 0; flat < n; ++flat) {
    f(idx, flat);
    for (int d = shape.size() - 1; d >= 0; --d) {
      if (++idx[d] < shape[d]) break;
      idx[d] = 0;
    }
  }
}

Dims broadcast(const Dims& a, const Dims& b) {
  const int n = std::max(a.size(), b.size());
  Dims out = Dims::filled(n, 1);
  for (int i = 0; i < n; ++i) {
    const int64_t x = i < n - a.size() ? 1 : a[i - (n - a.size())];
    const int64_t y = i < n - b.size() ? 1 : b[i - (n - b.size())];
    out[i] = x == 1 ? y : x;
  }
  return out;
}

// The element of t that broadcasting maps to index idx of a larger shape (aligned at the back).
double bcast_at(const Host& t, const std::vector<int64_t>& idx) {
  const int lead = static_cast<int>(idx.size()) - t.shape.size();
  std::vector<int64_t> j(t.shape.size());
  for (int d = 0; d < t.shape.size(); ++d) j[d] = t.shape[d] == 1 ? 0 : idx[lead + d];
  return t.at(j);
}

Ref map_ref(const Host& x, const std::function<double(double)>& f) {
  Ref r{x.shape, {}, {}};
  for (double v : x.v) r.value.push_back(f(v));
  return r;
}

Ref binary_ref(const Host& a, const Host& b, const std::function<double(double, double)>& f) {
  Ref r{broadcast(a.shape, b.shape), {}, {}};
  for_each_index(r.shape, [&](const std::vector<int64_t>& idx, int64_t) {
    r.value.push_back(f(bcast_at(a, idx), bcast_at(b, idx)));
  });
  return r;
}

enum class Red { kSum, kMean, kMax, kNorm };

Ref reduce_ref(const Host& x, std::vector<int> axes, bool keepdim, Red kind) {
  std::vector<bool> red(x.shape.size(), axes.empty());
  for (int a : axes) red[a < 0 ? a + x.shape.size() : a] = true;
  Dims keep, out;
  for (int d = 0; d < x.shape.size(); ++d) {
    keep.push_back(red[d] ? 1 : x.shape[d]);
    if (!red[d] || keepdim) out.push_back(red[d] ? 1 : x.shape[d]);
  }
  const int64_t n = keep.numel();
  const int64_t count = n ? x.shape.numel() / n : 0;
  std::vector<double> acc(n, kind == Red::kMax ? -std::numeric_limits<double>::infinity() : 0.0), mag(n, 0.0);
  const std::vector<int64_t> ks = strides_of(keep);
  for_each_index(x.shape, [&](const std::vector<int64_t>& idx, int64_t flat) {
    int64_t o = 0;
    for (int d = 0; d < x.shape.size(); ++d) o += (red[d] ? 0 : idx[d]) * ks[d];
    const double v = x.v[flat];
    if (kind == Red::kMax) {
      acc[o] = std::max(acc[o], v);
    } else if (kind == Red::kNorm) {
      acc[o] += v * v;
    } else {
      acc[o] += v;
      mag[o] += std::fabs(v);
    }
  });
  Ref r{out, {}, {}};
  for (int64_t i = 0; i < n; ++i) {
    if (kind == Red::kMean) {
      acc[i] /= static_cast<double>(count);
      mag[i] /= static_cast<double>(count);
    }
    if (kind == Red::kNorm) acc[i] = std::sqrt(acc[i]);
    r.value.push_back(acc[i]);
  }
  if (kind == Red::kSum || kind == Red::kMean) r.mag = mag;
  return r;
}

// a [..., M, K] @ b [..., K, N] with broadcast batch dims; mag = sum_k |a b|.
Ref matmul_ref(const Host& a, const Host& b) {
  const int na = a.shape.size(), nb = b.shape.size();
  const int64_t M = a.shape[na - 2], K = a.shape[na - 1], N = b.shape[nb - 1];
  Dims ba, bb;
  for (int i = 0; i + 2 < na; ++i) ba.push_back(a.shape[i]);
  for (int i = 0; i + 2 < nb; ++i) bb.push_back(b.shape[i]);
  Dims shape = broadcast(ba, bb);
  shape.push_back(M);
  shape.push_back(N);
  Ref r{shape, {}, {}};
  for_each_index(shape, [&](const std::vector<int64_t>& idx, int64_t) {
    const int nd = shape.size();
    double s = 0.0, m = 0.0;
    for (int64_t k = 0; k < K; ++k) {
      std::vector<int64_t> ia(idx.begin(), idx.end() - 2), ib = ia;
      ia.push_back(idx[nd - 2]);
      ia.push_back(k);
      ib.push_back(k);
      ib.push_back(idx[nd - 1]);
      const double p = bcast_at(a, ia) * bcast_at(b, ib);
      s += p;
      m += std::fabs(p);
    }
    r.value.push_back(s);
    r.mag.push_back(m);
  });
  return r;
}

// x [..., in] W[out, in]^T + bias[out]; mag = sum |x w| + |bias|.
Ref linear_ref(const Host& x, const Host& w, const Host* bias) {
  const int64_t in = w.shape[1], out = w.shape[0], rows = in ? x.shape.numel() / in : 0;
  Dims shape = x.shape;
  shape[shape.size() - 1] = out;
  Ref r{shape, {}, {}};
  for (int64_t i = 0; i < rows; ++i)
    for (int64_t o = 0; o < out; ++o) {
      double s = bias ? bias->v[o] : 0.0, m = std::fabs(s);
      for (int64_t k = 0; k < in; ++k) {
        const double p = x.v[i * in + k] * w.v[o * in + k];
        s += p;
        m += std::fabs(p);
      }
      r.value.push_back(s);
      r.mag.push_back(m);
    }
  return r;
}

Ref permute_ref(const Host& x, const std::vector<int>& order) {
  Dims shape;
  for (int d : order) shape.push_back(x.shape[d]);
  Ref r{shape, {}, {}};
  for_each_index(shape, [&](const std::vector<int64_t>& idx, int64_t) {
    std::vector<int64_t> src(x.shape.size());
    for (size_t i = 0; i < order.size(); ++i) src[order[i]] = idx[i];
    r.value.push_back(x.at(src));
  });
  return r;
}

// torch.nn.functional.pad semantics; negative pads crop.
Ref pad_ref(const Host& x, const std::vector<int64_t>& pads, double value) {
  const int nd = x.shape.size();
  std::vector<int64_t> lo(nd, 0);
  Dims shape = x.shape;
  for (size_t i = 0; i < pads.size() / 2; ++i) {
    const int d = nd - 1 - static_cast<int>(i);
    lo[d] = pads[2 * i];
    shape[d] = x.shape[d] + pads[2 * i] + pads[2 * i + 1];
  }
  Ref r{shape, {}, {}};
  for_each_index(shape, [&](const std::vector<int64_t>& idx, int64_t) {
    std::vector<int64_t> src(nd);
    bool inside = true;
    for (int d = 0; d < nd; ++d) {
      src[d] = idx[d] - lo[d];
      inside = inside && src[d] >= 0 && src[d] < x.shape[d];
    }
    r.value.push_back(inside ? x.at(src) : value);
  });
  return r;
}

Ref layer_norm_ref(const Host& x, const Host& w, const Host& b, double eps) {
  const int64_t C = x.shape[x.shape.size() - 1], rows = C ? x.shape.numel() / C : 0;
  Ref r{x.shape, {}, {}};
  for (int64_t i = 0; i < rows; ++i) {
    const double* row = x.v.data() + i * C;
    double mu = 0.0, var = 0.0;
    for (int64_t c = 0; c < C; ++c) mu += row[c];
    mu /= static_cast<double>(C);
    for (int64_t c = 0; c < C; ++c) var += (row[c] - mu) * (row[c] - mu);
    const double rstd = 1.0 / std::sqrt(var / static_cast<double>(C) + eps);
    for (int64_t c = 0; c < C; ++c) {
      const double xh = (row[c] - mu) * rstd;
      r.value.push_back(xh * w.v[c] + b.v[c]);
      r.mag.push_back(std::fabs(xh * w.v[c]) + std::fabs(b.v[c]));
    }
  }
  return r;
}

Ref softmax_ref(const Host& x) {
  const int64_t C = x.shape[x.shape.size() - 1], rows = C ? x.shape.numel() / C : 0;
  Ref r{x.shape, {}, {}};
  for (int64_t i = 0; i < rows; ++i) {
    const double* row = x.v.data() + i * C;
    const double m = *std::max_element(row, row + C);
    double s = 0.0;
    for (int64_t c = 0; c < C; ++c) s += std::exp(row[c] - m);
    for (int64_t c = 0; c < C; ++c) r.value.push_back(std::exp(row[c] - m) / s);
  }
  return r;
}

// softmax(q k^T * scale) v per (batch, head); mag = sum_j p_j |v_j|.
Ref attention_ref(const Host& q, const Host& k, const Host& v) {
  const int64_t B = q.shape[0], H = q.shape[1], Nq = q.shape[2], D = q.shape[3], Nk = k.shape[2], Dv = v.shape[3];
  const double scale = 1.0 / std::sqrt(static_cast<double>(D));
  Ref r{{B, H, Nq, Dv}, {}, {}};
  std::vector<double> p(Nk);
  for (int64_t b = 0; b < B; ++b)
    for (int64_t h = 0; h < H; ++h)
      for (int64_t i = 0; i < Nq; ++i) {
        double mx = -std::numeric_limits<double>::infinity();
        for (int64_t j = 0; j < Nk; ++j) {
          double s = 0.0;
          for (int64_t d = 0; d < D; ++d) s += q.at({b, h, i, d}) * k.at({b, h, j, d});
          p[j] = s * scale;
          mx = std::max(mx, p[j]);
        }
        double sum = 0.0;
        for (double& x : p) sum += x = std::exp(x - mx);
        for (double& x : p) x /= sum;
        for (int64_t c = 0; c < Dv; ++c) {
          double o = 0.0, m = 0.0;
          for (int64_t j = 0; j < Nk; ++j) {
            o += p[j] * v.at({b, h, j, c});
            m += p[j] * std::fabs(v.at({b, h, j, c}));
          }
          r.value.push_back(o);
          r.mag.push_back(m);
        }
      }
  return r;
}

// CroCo/DUSt3R RoPE2D as documented in ops.h.
Ref rope2d_ref(const Host& x, const RopePositions& pos, double base) {
  const int64_t D = x.shape[3], half = D / 2, q = half / 2;
  Ref r{x.shape, {}, {}};
  r.value.assign(x.v.size(), 0.0);
  for_each_index(x.shape, [&](const std::vector<int64_t>& idx, int64_t flat) {
    const int64_t n = idx[2], d = idx[3], part = d / half, j = d % half;
    const double p = part == 0 ? pos.y[n] : pos.x[n];
    const int64_t jj = j % q;
    const double a = p * std::pow(base, -2.0 * static_cast<double>(jj) / static_cast<double>(half));
    const int64_t first = part * half + jj, second = first + q;
    const double t1 = x.v[flat - d + first], t2 = x.v[flat - d + second];
    r.value[flat] = j < q ? t1 * std::cos(a) - t2 * std::sin(a) : t2 * std::cos(a) + t1 * std::sin(a);
  });
  r.mag.resize(r.value.size());
  for_each_index(x.shape, [&](const std::vector<int64_t>& idx, int64_t flat) {
    const int64_t d = idx[3], part = d / half, jj = (d % half) % q, first = part * half + jj;
    r.mag[flat] = std::fabs(x.v[flat - d + first]) + std::fabs(x.v[flat - d + first + q]);
  });
  return r;
}

// x [B, Cin, H, W], w [Cout, Cin, kh, kw]; mag = sum |w x| + |bias|.
Ref conv2d_ref(const Host& x, const Host& w, const Host& bias, int64_t s, int64_t p) {
  const int64_t B = x.shape[0], Cin = x.shape[1], H = x.shape[2], W = x.shape[3];
  const int64_t Cout = w.shape[0], kh = w.shape[2], kw = w.shape[3];
  const int64_t Ho = (H + 2 * p - kh) / s + 1, Wo = (W + 2 * p - kw) / s + 1;
  Ref r{{B, Cout, Ho, Wo}, {}, {}};
  for_each_index(r.shape, [&](const std::vector<int64_t>& o, int64_t) {
    double acc = bias.v[o[1]], m = std::fabs(acc);
    for (int64_t ci = 0; ci < Cin; ++ci)
      for (int64_t i = 0; i < kh; ++i)
        for (int64_t j = 0; j < kw; ++j) {
          const int64_t y = o[2] * s - p + i, xx = o[3] * s - p + j;
          if (y < 0 || y >= H || xx < 0 || xx >= W) continue;
          const double t = w.at({o[1], ci, i, j}) * x.at({o[0], ci, y, xx});
          acc += t;
          m += std::fabs(t);
        }
    r.value.push_back(acc);
    r.mag.push_back(m);
  });
  return r;
}

// x [B, Cin, H, W], w [Cin, Cout, kh, kw]: every input pixel scatters w * x into the output.
Ref conv_transpose2d_ref(const Host& x, const Host& w, const Host& bias, int64_t s, int64_t p) {
  const int64_t B = x.shape[0], Cin = x.shape[1], H = x.shape[2], W = x.shape[3];
  const int64_t Cout = w.shape[1], kh = w.shape[2], kw = w.shape[3];
  const int64_t Ho = (H - 1) * s - 2 * p + kh, Wo = (W - 1) * s - 2 * p + kw;
  Ref r{{B, Cout, Ho, Wo}, {}, {}};
  r.value.assign(r.shape.numel(), 0.0);
  r.mag.assign(r.shape.numel(), 0.0);
  for (int64_t b = 0; b < B; ++b)
    for (int64_t co = 0; co < Cout; ++co) {
      for (int64_t i = 0; i < Ho * Wo; ++i) {
        r.value[(b * Cout + co) * Ho * Wo + i] = bias.v[co];
        r.mag[(b * Cout + co) * Ho * Wo + i] = std::fabs(bias.v[co]);
      }
      for (int64_t ci = 0; ci < Cin; ++ci)
        for (int64_t iy = 0; iy < H; ++iy)
          for (int64_t ix = 0; ix < W; ++ix)
            for (int64_t i = 0; i < kh; ++i)
              for (int64_t j = 0; j < kw; ++j) {
                const int64_t y = iy * s - p + i, xx = ix * s - p + j;
                if (y < 0 || y >= Ho || xx < 0 || xx >= Wo) continue;
                const double t = x.at({b, ci, iy, ix}) * w.at({ci, co, i, j});
                r.value[((b * Cout + co) * Ho + y) * Wo + xx] += t;
                r.mag[((b * Cout + co) * Ho + y) * Wo + xx] += std::fabs(t);
              }
    }
  return r;
}

// torch.nn.functional.interpolate(mode="bilinear", antialias=False) source taps.
struct Taps {
  int64_t i0, i1;
  double w1;
};
Taps taps(int64_t d, int64_t in, int64_t out, bool align) {
  double src = align ? (out > 1 ? static_cast<double>(d) * (in - 1) / (out - 1) : 0.0)
                     : std::max(0.0, (d + 0.5) * in / out - 0.5);
  const int64_t i0 = std::min<int64_t>(static_cast<int64_t>(std::floor(src)), in - 1);
  return {i0, std::min(i0 + 1, in - 1), src - static_cast<double>(i0)};
}

Ref upsample_ref(const Host& x, int64_t oh, int64_t ow, bool align) {
  const int64_t H = x.shape[2], W = x.shape[3];
  Ref r{{x.shape[0], x.shape[1], oh, ow}, {}, {}};
  for_each_index(r.shape, [&](const std::vector<int64_t>& o, int64_t) {
    const Taps ty = taps(o[2], H, oh, align), tx = taps(o[3], W, ow, align);
    auto px = [&](int64_t y, int64_t xx) { return x.at({o[0], o[1], y, xx}); };
    const double top = px(ty.i0, tx.i0) * (1 - tx.w1) + px(ty.i0, tx.i1) * tx.w1;
    const double bot = px(ty.i1, tx.i0) * (1 - tx.w1) + px(ty.i1, tx.i1) * tx.w1;
    r.value.push_back(top * (1 - ty.w1) + bot * ty.w1);
    r.mag.push_back(std::max({std::fabs(px(ty.i0, tx.i0)), std::fabs(px(ty.i0, tx.i1)), std::fabs(px(ty.i1, tx.i0)),
                              std::fabs(px(ty.i1, tx.i1))}));
  });
  return r;
}

double gelu_ref(double x) { return 0.5 * x * (1.0 + std::erf(x / std::sqrt(2.0))); }

// ---- the table ----

using RefFn = std::function<Ref(const std::vector<Host>&)>;

// Nearest rotation of each 3x3 block of (x + c) by Horn's closed form (unit quaternion = top
// eigenvector of the symmetric 4x4 matrix built from the block), a different algorithm from the
// op's SVD. For M = sum y x^T, S = M^T is Horn's sum x y^T and R maximises tr(R^T M).
Ref polar_ref(const Host& x, const Eigen::Matrix3d& c) {
  Ref r{x.shape, {}, {}};
  for (size_t b = 0; b + 9 <= x.v.size(); b += 9) {
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m(i, j) = x.v[b + 3 * i + j] + c(i, j);
    const Eigen::Matrix3d s = m.transpose();
    Eigen::Matrix4d n;
    n << s(0, 0) + s(1, 1) + s(2, 2), s(1, 2) - s(2, 1), s(2, 0) - s(0, 2), s(0, 1) - s(1, 0),
        s(1, 2) - s(2, 1), s(0, 0) - s(1, 1) - s(2, 2), s(0, 1) + s(1, 0), s(2, 0) + s(0, 2),
        s(2, 0) - s(0, 2), s(0, 1) + s(1, 0), -s(0, 0) + s(1, 1) - s(2, 2), s(1, 2) + s(2, 1),
        s(0, 1) - s(1, 0), s(2, 0) + s(0, 2), s(1, 2) + s(2, 1), -s(0, 0) - s(1, 1) + s(2, 2);
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> es(n);
    const Eigen::Vector4d q = es.eigenvectors().col(3);
    const Eigen::Matrix3d rot = Eigen::Quaterniond(q(0), q(1), q(2), q(3)).normalized().toRotationMatrix();
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) r.value.push_back(rot(i, j));
  }
  return r;
}

struct OpCase {
  OpKind kind;
  std::string name;  // unique; the test's name
  std::vector<Input> inputs;
  TensorFn op;
  RefFn ref;
  double tol;              // value tolerance (float32 GEMMs)
  double tol_bf16 = -1.0;  // under avx512_bf16; < 0 where the op runs no GEMM (then tol)
  float eps = 1e-3f;       // central-difference step
  float grad_tol = 1e-3f;
  float grad_tol_bf16 = -1.0f;  // < 0: grad_tol
  std::vector<int> wrt = {};    // inputs to differentiate (empty: all)
};

OpCase unary(OpKind kind, std::string name, Input in, std::function<Tensor(const Tensor&)> op,
             std::function<double(double)> f, double tol, float eps = 1e-3f, float grad_tol = 1e-3f) {
  return OpCase{kind, std::move(name), {std::move(in)},
                [op](const std::vector<Tensor>& x) { return op(x[0]); },
                [f](const std::vector<Host>& x) { return map_ref(x[0], f); }, tol, -1.0, eps, grad_tol};
}

OpCase binary(OpKind kind, std::string name, Input a, Input b, std::function<Tensor(const Tensor&, const Tensor&)> op,
              std::function<double(double, double)> f, double tol, float eps = 1e-2f) {
  return OpCase{kind, std::move(name), {std::move(a), std::move(b)},
                [op](const std::vector<Tensor>& x) { return op(x[0], x[1]); },
                [f](const std::vector<Host>& x) { return binary_ref(x[0], x[1], f); }, tol, -1.0, eps};
}

OpCase reduce(OpKind kind, std::string name, Input in, std::vector<int> axes, bool keepdim, Red r, double tol) {
  return OpCase{kind,
                std::move(name),
                {std::move(in)},
                [=](const std::vector<Tensor>& x) {
                  switch (r) {
                    case Red::kSum: return sum(x[0], axes, keepdim);
                    case Red::kMean: return mean(x[0], axes, keepdim);
                    case Red::kMax: return max(x[0], axes, keepdim);
                    case Red::kNorm: return norm(x[0], axes, keepdim);
                  }
                  return Tensor();
                },
                [=](const std::vector<Host>& x) { return reduce_ref(x[0], axes, keepdim, r); },
                tol,
                -1.0,
                r == Red::kSum || r == Red::kMean ? 1e-2f : 1e-3f};
}

// Correctly rounded float32 results (+, -, *, /, sqrt): |error| <= 2^-24 |ref|.
constexpr double kRounded = 2 * kU32;
// std::log, std::expm1, std::pow on float: within 1-2 ulp.
constexpr double kLibm = 4 * kU32;

std::vector<OpCase> op_table() {
  using V = const std::vector<Tensor>&;
  using Hs = const std::vector<Host>&;
  std::vector<OpCase> t;
  // Leaf: the input itself; its gradient is the seed.
  t.push_back({OpKind::kLeaf, "leaf", {uniform({7, 13})}, [](V x) { return x[0]; },
               [](Hs x) { return map_ref(x[0], [](double v) { return v; }); }, 0.0});

  // ---- binary, broadcasting; float32 results correctly rounded ----
  t.push_back(binary(OpKind::kAdd, "add_broadcast", uniform({7, 1, 13}), uniform({3, 13}),
                     [](const Tensor& a, const Tensor& b) { return add(a, b); },
                     [](double a, double b) { return a + b; }, kRounded));
  t.push_back(binary(OpKind::kAdd, "add_empty", uniform({0, 13}), uniform({13}),
                     [](const Tensor& a, const Tensor& b) { return add(a, b); },
                     [](double a, double b) { return a + b; }, kRounded));
  t.push_back(unary(OpKind::kAdd, "add_scalar", uniform({33}), [](const Tensor& x) { return add(x, 0.75f); },
                    [](double x) { return x + 0.75; }, kRounded, 1e-2f));
  t.push_back(binary(OpKind::kSub, "sub_broadcast", uniform({7, 13}), uniform({7, 1}),
                     [](const Tensor& a, const Tensor& b) { return sub(a, b); },
                     [](double a, double b) { return a - b; }, kRounded));
  t.push_back(unary(OpKind::kSub, "rsub_scalar", uniform({13, 3}), [](const Tensor& x) { return rsub(0.5f, x); },
                    [](double x) { return 0.5 - x; }, kRounded, 1e-2f));
  t.push_back(binary(OpKind::kMul, "mul_broadcast", uniform({2, 7, 13}), uniform({13}),
                     [](const Tensor& a, const Tensor& b) { return mul(a, b); },
                     [](double a, double b) { return a * b; }, kRounded));
  t.push_back(unary(OpKind::kMul, "mul_scalar", uniform({7, 5}), [](const Tensor& x) { return mul(x, -1.5f); },
                    [](double x) { return -1.5 * x; }, kRounded, 1e-2f));
  // Divisors in [0.5, 2]: d^3/db^3 (a / b) = -6 a / b^4 stays below 96, truncation < 2e-5.
  t.push_back(binary(OpKind::kDiv, "div", uniform({7, 13}), uniform({7, 13}, 0.5f, 2.0f),
                     [](const Tensor& a, const Tensor& b) { return div(a, b); },
                     [](double a, double b) { return a / b; }, kRounded, 1e-3f));

  // ---- unary ----
  t.push_back(unary(OpKind::kNeg, "neg", uniform({33}), [](const Tensor& x) { return neg(x); },
                    [](double x) { return -x; }, 0.0, 1e-2f));
  t.push_back(unary(OpKind::kNeg, "neg_empty", uniform({0, 7}), [](const Tensor& x) { return neg(x); },
                    [](double x) { return -x; }, 0.0, 1e-2f));
  // fast_exp: relative error ~2e-7 (kernels.h) = 3.4 u; tol 8 u covers it and the final product.
  t.push_back(unary(OpKind::kExp, "exp", uniform({7, 13}, -3.0f, 3.0f), [](const Tensor& x) { return exp(x); },
                    [](double x) { return std::exp(x); }, 8 * kU32));
  t.push_back(unary(OpKind::kLog, "log", uniform({7, 13}, 0.2f, 3.0f), [](const Tensor& x) { return log(x); },
                    [](double x) { return std::log(x); }, kLibm));
  t.push_back(unary(OpKind::kExpm1, "expm1", uniform({13, 7}, -2.0f, 2.0f), [](const Tensor& x) { return expm1(x); },
                    [](double x) { return std::expm1(x); }, kLibm));
  t.push_back(unary(OpKind::kSqrt, "sqrt", uniform({7, 13}, 0.2f, 4.0f), [](const Tensor& x) { return sqrt(x); },
                    [](double x) { return std::sqrt(x); }, kRounded));
  t.push_back(unary(OpKind::kPow, "pow_2", uniform({7, 13}), [](const Tensor& x) { return pow(x, 2.0f); },
                    [](double x) { return x * x; }, kRounded, 1e-2f));
  t.push_back(unary(OpKind::kPow, "pow_1_5", uniform({7, 13}, 0.2f, 2.0f), [](const Tensor& x) { return pow(x, 1.5f); },
                    [](double x) { return std::pow(x, 1.5); }, kLibm));
  t.push_back(unary(OpKind::kAbs, "abs", away({7, 13}, 0.0f), [](const Tensor& x) { return abs(x); },
                    [](double x) { return std::fabs(x); }, 0.0, 1e-2f));
  t.push_back(unary(OpKind::kRelu, "relu", away({7, 13}, 0.0f), [](const Tensor& x) { return relu(x); },
                    [](double x) { return std::max(x, 0.0); }, 0.0, 1e-2f));
  t.push_back(unary(OpKind::kRelu, "relu_empty", uniform({3, 0, 5}), [](const Tensor& x) { return relu(x); },
                    [](double x) { return std::max(x, 0.0); }, 0.0, 1e-2f));
  // fast_erf: absolute error < 2e-7 (kernels.h); 0.5 x (1 + erf) with |x| <= 4 errs < 4e-7 + rounding.
  t.push_back(unary(OpKind::kGelu, "gelu", uniform({7, 13}, -4.0f, 4.0f), [](const Tensor& x) { return gelu(x); },
                    gelu_ref, 1e-6));
  // 1 / (1 + fast_exp(-x)): relative error of exp (2e-7) scaled by e/(1+e) < 1, plus two roundings.
  t.push_back(unary(OpKind::kSigmoid, "sigmoid", uniform({7, 13}, -6.0f, 6.0f),
                    [](const Tensor& x) { return sigmoid(x); }, [](double x) { return 1.0 / (1.0 + std::exp(-x)); },
                    8 * kU32));
  // (1 - e) / (1 + e), e = fast_exp(-2|x|): absolute error ~ 2 |de| + roundings.
  t.push_back(unary(OpKind::kTanh, "tanh", uniform({7, 13}, -3.0f, 3.0f), [](const Tensor& x) { return tanh(x); },
                    [](double x) { return std::tanh(x); }, 8 * kU32));
  t.push_back(unary(OpKind::kClampMin, "clamp_min", away({7, 13}, 0.25f),
                    [](const Tensor& x) { return clamp_min(x, 0.25f); }, [](double x) { return std::max(x, 0.25); },
                    0.0, 1e-2f));

  // ---- reductions: K-term float32 sums ----
  t.push_back(reduce(OpKind::kSum, "sum_axis", uniform({7, 13, 5}), {1}, false, Red::kSum, f32_sum(13)));
  t.push_back(reduce(OpKind::kSum, "sum_all", uniform({7, 13, 5}), {}, false, Red::kSum, f32_sum(7 * 13 * 5)));
  t.push_back(reduce(OpKind::kSum, "sum_empty_axis", uniform({7, 0}), {1}, false, Red::kSum, 0.0));
  t.push_back(reduce(OpKind::kMean, "mean_keepdim", uniform({7, 13, 5}), {0, 2}, true, Red::kMean, f32_sum(35, 4)));
  t.push_back(reduce(OpKind::kMax, "max_distinct", distinct({7, 13}), {-1}, false, Red::kMax, 0.0));
  t.push_back(reduce(OpKind::kMax, "max_empty_kept", uniform({0, 13}), {1}, false, Red::kMax, 0.0));
  // sqrt halves the relative error of the K-term sum of squares.
  t.push_back(reduce(OpKind::kNorm, "norm", uniform({7, 13}), {1}, true, Red::kNorm, f32_sum(13, 4)));

  // ---- matrix products (the GEMM backends; N >= 16 and M >= 2, or nn::gemm uses OpenBLAS) ----
  const auto mm = [](V x) { return matmul(x[0], x[1]); };
  const auto mm_ref = [](Hs x) { return matmul_ref(x[0], x[1]); };
  // Linear in each input: no truncation error, so eps 1e-2. bf16_grad(k): k is the longest
  // backward dot product that nn::gemm sends to the bf16 kernel (dA = dY B^T has N terms, dB =
  // A^T dY has M, summed over broadcast batches).
  t.push_back({OpKind::kMatmul, "matmul", {uniform({7, 13}), uniform({13, 33})}, mm, mm_ref, f32_sum(13),
               bf16_dot(13), 1e-2f, 1e-3f, bf16_grad(33)});
  t.push_back({OpKind::kMatmul, "matmul_batched_broadcast", {uniform({2, 3, 7, 13}), uniform({3, 13, 33})}, mm, mm_ref,
               f32_sum(13), bf16_dot(13), 1e-2f, 1e-3f, bf16_grad(33)});
  t.push_back({OpKind::kMatmul, "matmul_folded_batch", {uniform({2, 7, 13}), uniform({13, 17})}, mm, mm_ref,
               f32_sum(13), bf16_dot(13), 1e-2f, 1e-3f, bf16_grad(17)});
  t.push_back({OpKind::kMatmul, "matmul_transposed_views", {uniform({13, 7}), uniform({33, 13})},
               [](V x) { return matmul(transpose(x[0], 0, 1), transpose(x[1], 0, 1)); },
               [](Hs x) {
                 const Ref at = permute_ref(x[0], {1, 0}), bt = permute_ref(x[1], {1, 0});
                 return matmul_ref(Host{at.shape, at.value}, Host{bt.shape, bt.value});
               },
               f32_sum(13), bf16_dot(13), 1e-2f, 1e-3f, bf16_grad(33)});
  t.push_back({OpKind::kMatmul, "matmul_empty_k", {uniform({7, 0}), uniform({0, 33})}, mm, mm_ref, 0.0, 0.0});
  t.push_back({OpKind::kMatmul, "matmul_empty_m", {uniform({0, 13}), uniform({13, 33})}, mm, mm_ref, 0.0, 0.0});
  // Bias preloaded into C (beta = 1): a (K + 1)-term sum; the bias is not rounded to bf16.
  t.push_back({OpKind::kLinear, "linear_bias", {uniform({2, 7, 13}), uniform({33, 13}), uniform({33})},
               [](V x) { return linear(x[0], x[1], x[2]); },
               [](Hs x) { return linear_ref(x[0], x[1], &x[2]); }, f32_sum(14), bf16_dot(14), 1e-2f, 1e-3f, bf16_grad(33)});
  t.push_back({OpKind::kLinear, "linear_no_bias", {uniform({5, 13}), uniform({17, 13})},
               [](V x) { return linear(x[0], x[1], Tensor()); },
               [](Hs x) { return linear_ref(x[0], x[1], nullptr); }, f32_sum(13), bf16_dot(13), 1e-2f, 1e-3f, bf16_grad(17)});
  t.push_back({OpKind::kLinear, "linear_empty_rows", {uniform({0, 13}), uniform({33, 13}), uniform({33})},
               [](V x) { return linear(x[0], x[1], x[2]); },
               [](Hs x) { return linear_ref(x[0], x[1], &x[2]); }, 0.0, 0.0});

  // ---- shape ops: exact copies or views ----
  t.push_back({OpKind::kReshape, "reshape", {uniform({7, 13})}, [](V x) { return reshape(x[0], {13, 1, 7}); },
               [](Hs x) { return Ref{{13, 1, 7}, x[0].v, {}}; }, 0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kReshape, "reshape_empty", {uniform({0, 7})}, [](V x) { return reshape(x[0], {7, 0}); },
               [](Hs x) { return Ref{{7, 0}, x[0].v, {}}; }, 0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kReshape, "unsqueeze", {uniform({7, 13})}, [](V x) { return unsqueeze(x[0], 1); },
               [](Hs x) { return Ref{{7, 1, 13}, x[0].v, {}}; }, 0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kPermute, "permute", {uniform({3, 7, 13})}, [](V x) { return permute(x[0], {2, 0, 1}); },
               [](Hs x) { return permute_ref(x[0], {2, 0, 1}); }, 0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kPermute, "transpose_empty", {uniform({7, 0, 5})}, [](V x) { return transpose(x[0], 0, 2); },
               [](Hs x) { return permute_ref(x[0], {2, 1, 0}); }, 0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kSlice, "slice", {uniform({7, 13})}, [](V x) { return slice(x[0], 1, 2, 9); },
               [](Hs x) {
                 Ref r{{7, 7}, {}, {}};
                 for (int64_t i = 0; i < 7; ++i)
                   for (int64_t j = 2; j < 9; ++j) r.value.push_back(x[0].v[i * 13 + j]);
                 return r;
               },
               0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kSlice, "slice_negative_start", {uniform({7, 13})}, [](V x) { return slice(x[0], 0, -3, 7); },
               [](Hs x) { return Ref{{3, 13}, std::vector<double>(x[0].v.begin() + 4 * 13, x[0].v.end()), {}}; },
               0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kSlice, "slice_empty", {uniform({7, 13})}, [](V x) { return slice(x[0], 1, 4, 4); },
               [](Hs) { return Ref{{7, 0}, {}, {}}; }, 0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kExpand, "expand", {uniform({7, 1, 13})}, [](V x) { return expand(x[0], {2, 7, 5, 13}); },
               [](Hs x) {
                 Ref r{{2, 7, 5, 13}, {}, {}};
                 for_each_index(r.shape, [&](const std::vector<int64_t>& idx, int64_t) {
                   r.value.push_back(bcast_at(x[0], idx));
                 });
                 return r;
               },
               0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kContiguous, "contiguous_of_transpose", {uniform({7, 13})},
               [](V x) { return contiguous(transpose(x[0], 0, 1)); }, [](Hs x) { return permute_ref(x[0], {1, 0}); },
               0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kConcat, "concat_with_empty", {uniform({7, 3}), uniform({7, 0}), uniform({7, 5})},
               [](V x) { return concat({x[0], x[1], x[2]}, 1); },
               [](Hs x) {
                 Ref r{{7, 8}, {}, {}};
                 for (int64_t i = 0; i < 7; ++i) {
                   for (int64_t j = 0; j < 3; ++j) r.value.push_back(x[0].v[i * 3 + j]);
                   for (int64_t j = 0; j < 5; ++j) r.value.push_back(x[2].v[i * 5 + j]);
                 }
                 return r;
               },
               0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kConcat, "concat_dim0", {uniform({3, 13}), uniform({7, 13})},
               [](V x) { return concat({x[0], x[1]}, 0); },
               [](Hs x) {
                 std::vector<double> v = x[0].v;
                 v.insert(v.end(), x[1].v.begin(), x[1].v.end());
                 return Ref{{10, 13}, v, {}};
               },
               0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kPad, "pad", {uniform({2, 7, 13})}, [](V x) { return pad(x[0], {1, 2, 3, 0}, 0.5f); },
               [](Hs x) { return pad_ref(x[0], {1, 2, 3, 0}, 0.5); }, 0.0, -1.0, 1e-2f});
  t.push_back({OpKind::kPad, "pad_crop_and_pad", {uniform({7, 13})}, [](V x) { return pad(x[0], {-2, 3, 1, -4}); },
               [](Hs x) { return pad_ref(x[0], {-2, 3, 1, -4}, 0.0); }, 0.0, -1.0, 1e-2f});

  // ---- fused ----
  // Row mean and variance are C-term float32 sums (error ~ C u each, relative); xhat inherits both.
  t.push_back({OpKind::kLayerNorm, "layer_norm", {uniform({7, 33}), uniform({33}, 0.5f, 1.5f), uniform({33})},
               [](V x) { return layer_norm(x[0], x[1], x[2], 1e-6f); },
               [](Hs x) { return layer_norm_ref(x[0], x[1], x[2], 1e-6); }, f32_sum(2 * 33, 8), -1.0, 5e-3f});
  t.push_back({OpKind::kLayerNorm, "layer_norm_empty_rows", {uniform({0, 33}), uniform({33}), uniform({33})},
               [](V x) { return layer_norm(x[0], x[1], x[2], 1e-6f); },
               [](Hs x) { return layer_norm_ref(x[0], x[1], x[2], 1e-6); }, 0.0, -1.0, 5e-3f});
  // exp (3.4 u), a C-term sum and a division, relative to p.
  t.push_back({OpKind::kSoftmax, "softmax", {uniform({7, 13}, -3.0f, 3.0f)}, [](V x) { return softmax(x[0]); },
               [](Hs x) { return softmax_ref(x[0]); }, f32_sum(13, 8)});
  t.push_back({OpKind::kSoftmax, "softmax_empty_rows", {uniform({0, 13})}, [](V x) { return softmax(x[0]); },
               [](Hs x) { return softmax_ref(x[0]); }, 0.0});
  // Relative to mag = sum_j p_j |v_j|: float32 S = s q.k (D terms) moves p by up to 2 |dS|,
  // exp and the Nk-term normaliser, then the Nk-term P V product. bf16 (q, k in [-0.5, 0.5]):
  // |dS| <= 2u s sum|q k| <= 2u * 8 * 0.25 / sqrt(8) = 0.71 * 2u, p moves by 2 |dS|, and P and V
  // are rounded (2u): tol_bf16 = 2u (1 + 2 * 0.71) + f32.
  {
    const int64_t D = 8, Nk = 17;
    const double f32 = 2 * f32_sum(D) + f32_sum(Nk, 8);
    t.push_back({OpKind::kAttention, "attention",
                 {uniform({2, 3, 7, D}, -0.5f, 0.5f), uniform({2, 3, Nk, D}, -0.5f, 0.5f), uniform({2, 3, Nk, 16})},
                 [](V x) { return attention(x[0], x[1], x[2]); },
                 [](Hs x) { return attention_ref(x[0], x[1], x[2]); }, f32, 2 * kUBf16 * (1 + 2 * 0.71) + f32, 1e-2f,
                 1e-3f, bf16_grad(17)});
    t.push_back({OpKind::kAttention, "attention_empty_queries",
                 {uniform({1, 2, 0, D}), uniform({1, 2, Nk, D}), uniform({1, 2, Nk, 16})},
                 [](V x) { return attention(x[0], x[1], x[2]); },
                 [](Hs x) { return attention_ref(x[0], x[1], x[2]); }, 0.0, 0.0, 1e-2f});
  }
  // cos/sin rounded to float32 (u each) and two products and a sum, relative to |t1| + |t2|.
  {
    const RopePositions pos = RopePositions::grid(3, 5);
    t.push_back({OpKind::kRope2d, "rope2d", {uniform({2, 3, 15, 12})},
                 [pos](V x) { return rope2d(x[0], pos, 100.0f); },
                 [pos](Hs x) { return rope2d_ref(x[0], pos, 100.0); }, 6 * kU32, -1.0, 1e-2f});
  }

  // ---- convolution and resampling ----
  // Extents give every forward GEMM block N >= 16 columns (narrower ones go to OpenBLAS).
  // 3x3 stride 1: each output is a Cin*9-term dot product plus the bias added after the GEMM.
  t.push_back({OpKind::kConv2d, "conv2d_3x3_s1_p1", {uniform({2, 3, 8, 9}), uniform({5, 3, 3, 3}), uniform({5})},
               [](V x) { return conv2d(x[0], x[1], x[2], 1, 1); },
               [](Hs x) { return conv2d_ref(x[0], x[1], x[2], 1, 1); }, f32_sum(27, 4), bf16_dot(27, 4), 1e-2f, 1e-3f,
               bf16_grad(144)});
  t.push_back({OpKind::kConv2d, "conv2d_3x2_s2_p1", {uniform({1, 2, 13, 33}), uniform({4, 2, 3, 2}), uniform({4})},
               [](V x) { return conv2d(x[0], x[1], x[2], 2, 1); },
               [](Hs x) { return conv2d_ref(x[0], x[1], x[2], 2, 1); }, f32_sum(12, 4), bf16_dot(12, 4), 1e-2f, 1e-3f,
               bf16_grad(119)});
  t.push_back({OpKind::kConv2d, "conv2d_1x1", {uniform({2, 5, 4, 9}), uniform({6, 5, 1, 1}), uniform({6})},
               [](V x) { return conv2d(x[0], x[1], x[2], 1, 0); },
               [](Hs x) { return conv2d_ref(x[0], x[1], x[2], 1, 0); }, f32_sum(5, 4), bf16_dot(5, 4), 1e-2f, 1e-3f,
               bf16_grad(72)});
  // Each output sums Cin products per overlapping tap (<= 4 taps of a 3x3 kernel at stride 2).
  t.push_back({OpKind::kConvTranspose2d, "conv_transpose2d_s2_p1",
               {uniform({2, 4, 5, 6}), uniform({4, 3, 3, 3}), uniform({3})},
               [](V x) { return conv_transpose2d(x[0], x[1], x[2], 2, 1); },
               [](Hs x) { return conv_transpose2d_ref(x[0], x[1], x[2], 2, 1); }, f32_sum(4 * 4 + 1),
               bf16_dot(4 * 4 + 1), 1e-2f, 1e-3f, bf16_grad(60)});
  // Source positions are computed in float32 (error ~ in u), the blend is 3 lerps, relative to
  // the largest tap.
  t.push_back({OpKind::kUpsampleBilinear, "upsample_bilinear_up", {uniform({2, 3, 5, 7})},
               [](V x) { return upsample_bilinear(x[0], 9, 13, false); },
               [](Hs x) { return upsample_ref(x[0], 9, 13, false); }, 64 * kU32, -1.0, 1e-2f});
  t.push_back({OpKind::kUpsampleBilinear, "upsample_bilinear_align_corners", {uniform({2, 3, 5, 7})},
               [](V x) { return upsample_bilinear(x[0], 9, 13, true); },
               [](Hs x) { return upsample_ref(x[0], 9, 13, true); }, 64 * kU32, -1.0, 1e-2f});
  t.push_back({OpKind::kUpsampleBilinear, "upsample_bilinear_down", {uniform({1, 2, 13, 11})},
               [](V x) { return upsample_bilinear(x[0], 7, 5, false); },
               [](Hs x) { return upsample_ref(x[0], 7, 5, false); }, 64 * kU32, -1.0, 1e-2f});

  // ---- selection (the mask gets no gradient) ----
  t.push_back({OpKind::kWhere, "where_broadcast", {mask({7, 1}), uniform({7, 13}), uniform({13})},
               [](V x) { return where(x[0], x[1], x[2]); },
               [](Hs x) {
                 Ref r{{7, 13}, {}, {}};
                 for_each_index(r.shape, [&](const std::vector<int64_t>& idx, int64_t) {
                   r.value.push_back(bcast_at(x[0], idx) != 0.0 ? bcast_at(x[1], idx) : bcast_at(x[2], idx));
                 });
                 return r;
               },
               0.0, -1.0, 1e-2f, 1e-3f, -1.0f, {1, 2}});
  const auto masked_ref = [](Hs x) {
    Ref r{{}, {}, {}};
    for_each_index(x[0].shape, [&](const std::vector<int64_t>& idx, int64_t flat) {
      if (bcast_at(x[1], idx) != 0.0) r.value.push_back(x[0].v[flat]);
    });
    r.shape = Dims{static_cast<int64_t>(r.value.size())};
    return r;
  };
  t.push_back({OpKind::kMaskedSelect, "masked_select_broadcast", {uniform({7, 13}), mask({13})},
               [](V x) { return masked_select(x[0], x[1]); }, masked_ref, 0.0, -1.0, 1e-2f, 1e-3f, -1.0f, {0}});
  t.push_back({OpKind::kMaskedSelect, "masked_select_none", {uniform({7, 13}), zeros({7, 13})},
               [](V x) { return masked_select(x[0], x[1]); }, masked_ref, 0.0, -1.0, 1e-2f, 1e-3f, -1.0f, {0}});

  const auto rows_ref = [](const std::vector<int64_t>& rows) {
    return [rows](Hs x) {
      const int64_t row = x[0].shape.numel() / x[0].shape[0];
      std::vector<int64_t> shape = x[0].shape.to_vector();
      shape[0] = static_cast<int64_t>(rows.size());
      Ref r{Dims(shape), {}, {}};
      for (const int64_t i : rows)
        for (int64_t k = 0; k < row; ++k) r.value.push_back(x[0].v[size_t(i * row + k)]);
      return r;
    };
  };
  const std::vector<int64_t> rows_repeat = {4, 0, 6, 0, 0, 3};
  t.push_back({OpKind::kIndexRows, "index_rows_repeats", {uniform({7, 5})},
               [rows_repeat](V x) { return index_rows(x[0], rows_repeat); }, rows_ref(rows_repeat), 0.0});
  t.push_back({OpKind::kIndexRows, "index_rows_3d", {uniform({4, 3, 2})},
               [](V x) { return index_rows(x[0], {3, 1}); }, rows_ref({3, 1}), 0.0});
  t.push_back({OpKind::kIndexRows, "index_rows_none", {uniform({4, 3})},
               [](V x) { return index_rows(x[0], {}); }, rows_ref({}), 0.0});


  // ---- small linear algebra ----
  // polar_rotation of x + c: c keeps the blocks away from the matrices whose nearest rotation is
  // not unique (there the gradient is unbounded); the second case's c has a negative determinant
  // (the reflection-corrected branch). x + c is rounded to float32 (u |x + c| <= 4u per entry),
  // which moves R by at most that over the smallest gap s_i + s_j (>= 1 here), and R is rounded
  // once more from double: 16u relative to 1 + |R_ij|.
  {
    const Eigen::Matrix3d c1 = Eigen::Vector3d(3.0, 2.0, 1.5).asDiagonal();
    const Eigen::Matrix3d c2 = Eigen::Vector3d(3.0, 2.0, -1.0).asDiagonal();
    auto shifted = [](const Tensor& x, const Eigen::Matrix3d& c) {
      std::vector<float> cv(9);
      for (int i = 0; i < 9; ++i) cv[size_t(i)] = float(c(i / 3, i % 3));
      return add(x, Tensor::from_vector({3, 3}, cv));
    };
    t.push_back({OpKind::kPolarRotation, "polar_rotation", {uniform({2, 3, 3, 3})},
                 [c1, shifted](V x) { return polar_rotation(shifted(x[0], c1)); },
                 [c1](Hs x) { return polar_ref(x[0], c1); }, 16 * kU32, -1.0, 1e-3f, 1e-3f});
    t.push_back({OpKind::kPolarRotation, "polar_rotation_reflection", {uniform({5, 3, 3}, -0.3f, 0.3f)},
                 [c2, shifted](V x) { return polar_rotation(shifted(x[0], c2)); },
                 [c2](Hs x) { return polar_ref(x[0], c2); }, 16 * kU32, -1.0, 1e-3f, 1e-3f});
    t.push_back({OpKind::kPolarRotation, "polar_rotation_empty", {uniform({0, 3, 3})},
                 [](V x) { return polar_rotation(x[0]); }, [](Hs x) { return polar_ref(x[0], Eigen::Matrix3d::Zero()); },
                 0.0});
  }

  // ---- activation recomputation ----
  t.push_back({OpKind::kCheckpoint, "checkpoint", {uniform({7, 13}, -2.0f, 2.0f), uniform({7, 13})},
               [](V x) {
                 return checkpoint([](const std::vector<Tensor>& in) { return mul(gelu(in[0]), in[1]); }, x, {});
               },
               [](Hs x) { return binary_ref(x[0], x[1], [](double a, double b) { return gelu_ref(a) * b; }); },
               1e-6});
  return t;
}

const std::vector<OpCase>& table() {
  static const std::vector<OpCase> t = op_table();
  return t;
}

// FNV-1a of the case name: inputs do not change when cases are added or reordered.
uint64_t seed_of(const std::string& s) {
  uint64_t h = 1469598103934665603ull;
  for (char c : s) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

// Failures of the value check (empty when every element passes); *max_err gets
// max |y - ref| / (1 + m).
std::string compare(const std::vector<float>& y, const Ref& r, double tol, double* max_err) {
  std::string msg;
  int reported = 0;
  *max_err = 0.0;
  if (y.size() != r.value.size()) return "size " + std::to_string(y.size()) + " vs " + std::to_string(r.value.size());
  for (size_t i = 0; i < y.size(); ++i) {
    const double m = r.mag.empty() ? std::fabs(r.value[i]) : r.mag[i];
    const double err = std::fabs(static_cast<double>(y[i]) - r.value[i]) / (1.0 + m);
    *max_err = std::max(*max_err, std::isnan(err) ? std::numeric_limits<double>::infinity() : err);
    if (!(err <= tol) && reported++ < 5)
      msg += "element " + std::to_string(i) + ": got " + std::to_string(y[i]) + ", expected " +
             std::to_string(r.value[i]) + " (magnitude " + std::to_string(m) + ")\n";
  }
  return msg;
}

constexpr GemmBackend kBackends[] = {GemmBackend::kOpenBlas, GemmBackend::kAvx512, GemmBackend::kAvx512Bf16};

class OpTable : public ::testing::TestWithParam<std::tuple<size_t, GemmBackend>> {};

TEST_P(OpTable, ForwardMatchesFloat64AndBackwardMatchesFiniteDifferences) {
  const OpCase& c = table()[std::get<0>(GetParam())];
  const GemmBackend backend = std::get<1>(GetParam());
  if (!gemm_backend_supported(backend))
    GTEST_SKIP() << "GEMM backend " << gemm_backend_name(backend) << " is not supported by this CPU or build";
  const ScopedGemmBackend scoped(backend);
  const bool bf16 = backend == GemmBackend::kAvx512Bf16;
  const bool gemm_op = c.tol_bf16 >= 0.0;
  const double tol = bf16 && gemm_op ? c.tol_bf16 : c.tol;
  const float grad_tol = bf16 && c.grad_tol_bf16 >= 0.0f ? c.grad_tol_bf16 : c.grad_tol;

  core::Rng rng(seed_of(c.name));
  std::vector<Tensor> inputs;
  std::vector<Host> hosts;
  for (const Input& in : c.inputs) {
    inputs.push_back(make_input(in, rng));
    const std::vector<float> v = inputs.back().to_vector();
    hosts.push_back(Host{in.shape, std::vector<double>(v.begin(), v.end())});
  }

  // Forward against float64.
  Tensor y;
  {
    NoGradGuard no_grad;
    y = c.op(inputs);
  }
  const Ref r = c.ref(hosts);
  ASSERT_EQ(y.shape(), r.shape) << c.name << ": shape " << y.shape().str() << ", expected " << r.shape.str();
  double value_err = 0.0;
  const std::string msg = compare(y.to_vector(), r, tol, &value_err);
  EXPECT_TRUE(msg.empty()) << c.name << " (" << gemm_backend_name(backend) << "): max error " << value_err
                           << " > tol " << tol << "\n" << msg;

  // The op records itself as the case's kind.
  {
    std::vector<Tensor> xs;
    for (size_t i = 0; i < inputs.size(); ++i) {
      Tensor x = Tensor::empty(inputs[i].shape());
      x.copy_from_(inputs[i]);
      if (c.wrt.empty() || std::find(c.wrt.begin(), c.wrt.end(), static_cast<int>(i)) != c.wrt.end())
        x.set_requires_grad(true);
      xs.push_back(x);
    }
    const Tensor out = c.op(xs);
    EXPECT_EQ(out.op(), c.kind) << c.name << " recorded " << op_name(out.op()) << ", expected " << op_name(c.kind);
  }

  // Backward against central differences; under bf16 those difference the float32 forward.
  const TensorFn f = [&c, bf16](const std::vector<Tensor>& xs) {
    if (bf16 && !grad_enabled()) {
      const ScopedGemmBackend f32(GemmBackend::kAvx512);
      return c.op(xs);
    }
    return c.op(xs);
  };
  const GradcheckResult g = gradcheck(f, inputs, c.eps, grad_tol, c.wrt);
  EXPECT_TRUE(g.ok) << c.name << " (" << gemm_backend_name(backend) << "): gradient max error " << g.max_error
                    << " > tol " << grad_tol << "\n" << g.message;
  std::printf("[op_table] %-34s %-12s value err %.3g (tol %.3g)  grad err %.3g (tol %.3g)\n", c.name.c_str(),
              gemm_backend_name(backend), value_err, tol, g.max_error, static_cast<double>(grad_tol));
}

std::vector<size_t> case_indices() {
  std::vector<size_t> v(table().size());
  std::iota(v.begin(), v.end(), size_t{0});
  return v;
}

INSTANTIATE_TEST_SUITE_P(All, OpTable, ::testing::Combine(::testing::ValuesIn(case_indices()), ::testing::ValuesIn(kBackends)),
                         [](const ::testing::TestParamInfo<OpTable::ParamType>& info) {
                           return table()[std::get<0>(info.param)].name + "_" +
                                  gemm_backend_name(std::get<1>(info.param));
                         });

// A new OpKind must come with a case here (op_kind.h keeps kCount last).
TEST(OpTableCoverage, EveryOpKindHasACase) {
  for (int k = 0; k < static_cast<int>(OpKind::kCount); ++k) {
    const OpKind kind = static_cast<OpKind>(k);
    const bool found = std::any_of(table().begin(), table().end(), [&](const OpCase& c) { return c.kind == kind; });
    EXPECT_TRUE(found) << "OpKind " << op_name(kind) << " (" << k << ") has no case in the op table";
  }
}

TEST(OpTableCoverage, CaseNamesAreUnique) {
  std::vector<std::string> names;
  for (const OpCase& c : table()) names.push_back(c.name);
  std::sort(names.begin(), names.end());
  EXPECT_EQ(std::adjacent_find(names.begin(), names.end()), names.end());
}

// The value check is not vacuous: one ulp-scale error above tol fails, and NaN always fails.
TEST(OpTableCoverage, ComparisonRejectsErrorsAboveTolerance) {
  const Ref r{{3}, {1.0, -2.0, 0.5}, {}};
  double err = 0.0;
  EXPECT_TRUE(compare({1.0f, -2.0f, 0.5f}, r, 0.0, &err).empty());
  EXPECT_FALSE(compare({1.0f, -2.0f, 0.5f + 1e-3f}, r, 1e-4, &err).empty());
  EXPECT_NEAR(err, 1e-3 / 1.5, 1e-6);
  EXPECT_FALSE(compare({1.0f, std::numeric_limits<float>::quiet_NaN(), 0.5f}, r, 1.0, &err).empty());
  EXPECT_FALSE(compare({1.0f, -2.0f}, r, 1.0, &err).empty());
}

}  // namespace
}  // namespace host3r::nn
