#pragma once
// Differentiable ops on Tensor. Each op checks shapes (ShapeError printing them), computes
// its forward result with the CPU kernels (split over the shared thread pool of threads.h,
// OpenBLAS for GEMMs) and records its backward closure when grad is needed (graph.h).
//
// Broadcasting follows NumPy/PyTorch: shapes align from the last dimension; an extent of 1
// stretches. Gradients of broadcast inputs are summed back to their shape.
// Axis arguments may be negative (counting from the back).
#include <cstdint>
#include <memory>
#include <vector>

#include "nn/autograd/tensor.h"

namespace host3r::nn {

// ---- elementwise, binary (broadcasting) ----
Tensor add(const Tensor& a, const Tensor& b);
Tensor sub(const Tensor& a, const Tensor& b);
Tensor mul(const Tensor& a, const Tensor& b);
Tensor div(const Tensor& a, const Tensor& b);
// With a scalar: a + s, a * s, s - a ... (recorded as the same ops).
Tensor add(const Tensor& a, float s);
Tensor mul(const Tensor& a, float s);
Tensor rsub(float s, const Tensor& a);

// ---- elementwise, unary ----
Tensor neg(const Tensor& x);
Tensor exp(const Tensor& x);
Tensor log(const Tensor& x);
Tensor expm1(const Tensor& x);
Tensor sqrt(const Tensor& x);
Tensor pow(const Tensor& x, float exponent);
Tensor abs(const Tensor& x);
Tensor relu(const Tensor& x);
// Exact GELU: x * Phi(x) = 0.5 x (1 + erf(x / sqrt 2)).
Tensor gelu(const Tensor& x);
Tensor sigmoid(const Tensor& x);
Tensor tanh(const Tensor& x);
// max(x, lo) elementwise; the gradient passes where x > lo.
Tensor clamp_min(const Tensor& x, float lo);

// ---- reductions over axes (empty axes = all) ----
Tensor sum(const Tensor& x, const std::vector<int>& axes = {}, bool keepdim = false);
Tensor mean(const Tensor& x, const std::vector<int>& axes = {}, bool keepdim = false);
// Maximum; ties share the gradient equally (like torch.amax).
Tensor max(const Tensor& x, const std::vector<int>& axes = {}, bool keepdim = false);
// Euclidean norm sqrt(sum x^2); gradient x / norm (0 where the norm is 0).
Tensor norm(const Tensor& x, const std::vector<int>& axes = {}, bool keepdim = false);
// Sums a broadcast gradient back to `shape`.
Tensor sum_to(const Tensor& x, const Dims& shape);

// ---- matrix products ----
// a [..., M, K] @ b [..., K, N] with broadcast batch dims; 1-D operands are not supported.
// Transposed views (strides swapped) go to sgemm as transpose flags, never copied.
Tensor matmul(const Tensor& a, const Tensor& b);
// x [..., in] @ weight[out, in]^T + bias[out] (bias may be undefined).
Tensor linear(const Tensor& x, const Tensor& weight, const Tensor& bias);

// ---- shape ----
// View when the data allows (contiguous), otherwise a copy. One extent may be -1.
Tensor reshape(const Tensor& x, const Dims& shape);
Tensor permute(const Tensor& x, const Dims& order);
Tensor transpose(const Tensor& x, int d0, int d1);
// Elements [start, end) of dimension dim (view). Negative start/end count from the back.
Tensor slice(const Tensor& x, int dim, int64_t start, int64_t end);
// Broadcast view to `shape` (stride 0 on stretched dims).
Tensor expand(const Tensor& x, const Dims& shape);
Tensor unsqueeze(const Tensor& x, int dim);
// Index `index` of dimension dim, which is removed (view).
Tensor select(const Tensor& x, int dim, int64_t index);
Tensor squeeze(const Tensor& x, int dim);
// Copy into row-major layout (identity when already contiguous).
Tensor contiguous(const Tensor& x);
Tensor concat(const std::vector<Tensor>& xs, int dim);
// Constant padding of the trailing dims: pads = {before_last, after_last, before_2nd_last, ...}
// as in torch.nn.functional.pad. Negative pads crop.
Tensor pad(const Tensor& x, const std::vector<int64_t>& pads, float value = 0.0f);
// Crop of the two trailing (spatial) dims: rows [top, top+height), cols [left, left+width).
Tensor crop(const Tensor& x, int64_t top, int64_t left, int64_t height, int64_t width);
// [B, C*r*r, H, W] -> [B, C, H*r, W*r]; input channel c*r*r + dy*r + dx goes to (y*r+dy, x*r+dx).
Tensor pixel_shuffle(const Tensor& x, int64_t r);

// ---- fused ----
// Layer norm over the last dimension: (x - mean) / sqrt(var + eps) * weight + bias.
// weight/bias [C] may be undefined.
Tensor layer_norm(const Tensor& x, const Tensor& weight, const Tensor& bias, float eps = 1e-6f);
// Softmax over the last dimension.
Tensor softmax(const Tensor& x);
// Scaled dot-product attention softmax(q k^T * scale) v per (batch, head).
// q [B, H, Nq, D], k [B, H, Nk, D], v [B, H, Nk, Dv]; any strides with a unit last stride are
// read in place (e.g. heads split out of a fused qkv projection). scale <= 0 means 1/sqrt(D).
// The result has shape [B, H, Nq, Dv] laid out in memory as [B, Nq, H, Dv], so that
// transpose(1, 2).reshape({B, Nq, H*Dv}) is a free view. Works on query blocks with per-thread
// score buffers; keeps only q, k, v, the output and one log-sum-exp per query row for the
// backward pass, which recomputes the probabilities (FlashAttention-style).
Tensor attention(const Tensor& q, const Tensor& k, const Tensor& v, float scale = 0.0f);

// Integer 2D token positions (y, x), one pair per token, shared by every batch item and head.
struct RopePositions {
  std::vector<int32_t> y;
  std::vector<int32_t> x;
  // Row-major grid of h x w tokens: token y*w + x has position (y, x).
  static RopePositions grid(int64_t h, int64_t w);
  int64_t size() const { return static_cast<int64_t>(y.size()); }
};
// 2D rotary embedding (CroCo/DUSt3R RoPE2D) on x [B, H, N, D], D divisible by 4: dims [0, D/2)
// rotate with y, [D/2, D) with x; in each half of size h = D/2, dim j pairs with j + h/2
// (rotate-half layout) at angle p * base^(-2j/h), j < h/2:
//   t'[j] = t[j] cos a - t[j+h/2] sin a;  t'[j+h/2] = t[j+h/2] cos a + t[j] sin a.
Tensor rope2d(const Tensor& x, const RopePositions& positions, float base = 100.0f);

// ---- convolution and resampling, NCHW ----
// x [B, Cin, H, W], weight [Cout, Cin, kh, kw], bias [Cout] or undefined. im2col + GEMM.
Tensor conv2d(const Tensor& x, const Tensor& weight, const Tensor& bias, int64_t stride = 1,
              int64_t padding = 0);
// x [B, Cin, H, W], weight [Cin, Cout, kh, kw] (PyTorch layout), bias [Cout] or undefined.
// Output extent (H - 1) * stride - 2 * padding + kh.
Tensor conv_transpose2d(const Tensor& x, const Tensor& weight, const Tensor& bias,
                        int64_t stride = 1, int64_t padding = 0);
// Bilinear resize of x [B, C, H, W] to [B, C, out_h, out_w] (torch interpolate semantics for
// both align_corners settings, no antialiasing).
Tensor upsample_bilinear(const Tensor& x, int64_t out_h, int64_t out_w, bool align_corners);

// ---- small linear algebra ----
// The rotation nearest to each 3x3 matrix m [..., 3, 3] in the Frobenius norm (the rotation factor
// of its polar decomposition, reflection corrected: the Kabsch / Umeyama solution when m is the
// cross-covariance sum_i y_i x_i^T of centred point sets, i.e. R maximises tr(R^T m)). Computed in
// double through a 3x3 SVD; differentiable where the nearest rotation is unique (the backward
// clamps the singular-value gaps that vanish where it is not).
Tensor polar_rotation(const Tensor& m);

// ---- selection ----
// cond != 0 ? a : b, broadcasting all three; no gradient flows to cond.
Tensor where(const Tensor& cond, const Tensor& a, const Tensor& b);
// 1-D tensor of the x elements where mask != 0 (mask broadcast to x), in row-major order.
Tensor masked_select(const Tensor& x, const Tensor& mask);
// Rows of x [N, ...] in the given order (indices in [0, N), repeats allowed): [rows.size(), ...].
// The backward adds each row's gradient back at its index (repeats accumulate).
Tensor index_rows(const Tensor& x, const std::vector<int64_t>& rows);

}  // namespace host3r::nn
