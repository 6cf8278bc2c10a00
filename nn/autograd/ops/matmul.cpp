// Batched matrix product on sgemm. Operands are read in place whenever each matrix has a unit
// stride along one of its two dims (row-major or transposed view); batch dims broadcast.
#include <fmt/format.h>

#include <optional>

#include "nn/autograd/gemm.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"
#include "nn/autograd/threads.h"

namespace host3r::nn {
namespace {

std::optional<MatrixRef> matrix_ref(const float* p, int64_t rows, int64_t cols, int64_t s_row, int64_t s_col) {
  if ((cols == 1 || s_col == 1) && (rows == 1 || s_row >= cols)) return MatrixRef{p, rows == 1 ? cols : s_row, false};
  if ((rows == 1 || s_row == 1) && (cols == 1 || s_col >= rows)) return MatrixRef{p, cols == 1 ? rows : s_col, true};
  return std::nullopt;
}

// True when dims [0, nd-1) of x fold into one row dim with stride x.stride(-2).
bool rows_fold(const Tensor& x) {
  int64_t expected = x.stride(-2);
  for (int d = x.ndim() - 2; d >= 0; --d) {
    if (x.size(d) == 1) continue;
    if (x.stride(d) != expected) return false;
    expected *= x.size(d);
  }
  return x.stride(-1) == 1;
}

void matmul_kernel(const Tensor& a_in, const Tensor& b_in, const Tensor& out) {
  const int64_t M = a_in.size(-2), K = a_in.size(-1), N = b_in.size(-1);
  const Dims& os = out.shape();
  const int nb = os.size() - 2;
  Dims batch;
  for (int i = 0; i < nb; ++i) batch.push_back(os[i]);
  const int64_t batch_n = batch.numel();
  float* po = out.data();
  int64_t b_batch = 1;
  for (int i = 0; i + 2 < b_in.ndim(); ++i) b_batch *= b_in.size(i);
  auto ref_of = [](const Tensor& t, const float* p) {
    return matrix_ref(p, t.size(-2), t.size(-1), t.stride(-2), t.stride(-1));
  };
  Tensor a = a_in, b = b_in;
  if (!ref_of(a, a.data())) a = a.detach().contiguous();
  if (!ref_of(b, b.data())) b = b.detach().contiguous();
  if (b_batch == 1 && a.ndim() >= 2 && rows_fold(a)) {
    // One GEMM with all batch rows stacked: [batch*M, K] @ [K, N].
    gemm(batch_n * M, N, K, 1.0f, MatrixRef{a.data(), a.stride(-2), false}, *ref_of(b, b.data()), 0.0f, po, N);
    return;
  }
  Dims batch_a_shape, batch_b_shape;
  for (int i = 0; i + 2 < a.ndim(); ++i) batch_a_shape.push_back(a.size(i));
  for (int i = 0; i + 2 < b.ndim(); ++i) batch_b_shape.push_back(b.size(i));
  const Tensor a_batch = make_view(a.storage(), batch_a_shape, [&] {
    Dims s; for (int i = 0; i + 2 < a.ndim(); ++i) s.push_back(a.stride(i)); return s; }(), 0);
  const Tensor b_batch_view = make_view(b.storage(), batch_b_shape, [&] {
    Dims s; for (int i = 0; i + 2 < b.ndim(); ++i) s.push_back(b.stride(i)); return s; }(), 0);
  const Dims sa = kernels::broadcast_strides(a_batch, batch);
  const Dims sb = kernels::broadcast_strides(b_batch_view, batch);
  auto run = [&](int64_t i) {
    int64_t oa = 0, ob = 0, rem = i;
    for (int d = nb - 1; d >= 0; --d) {
      const int64_t idx = rem % batch[d];
      rem /= batch[d];
      oa += idx * sa[d];
      ob += idx * sb[d];
    }
    const float* pa = a.data() + oa;
    const float* pb = b.data() + ob;
    gemm(M, N, K, 1.0f, *ref_of(a, pa), *ref_of(b, pb), 0.0f, po + i * M * N, N);
  };
  const int threads = num_threads();
  if (threads > 1 && batch_n >= threads && M * N * K < (int64_t{1} << 22)) {
    // Many small products: one thread per product beats splitting each small GEMM.
    kernels::parallel_for(batch_n, 1 << 20, [&](int64_t begin, int64_t end) {
      for (int64_t i = begin; i < end; ++i) run(i);
    });
  } else {
    for (int64_t i = 0; i < batch_n; ++i) run(i);
  }
}

}  // namespace

Tensor matmul(const Tensor& a, const Tensor& b) {
  if (!a.defined() || !b.defined() || a.ndim() < 2 || b.ndim() < 2)
    throw ShapeError(fmt::format("matmul: operands need >= 2 dims, got a {}, b {}", shape_str(a), shape_str(b)));
  if (a.size(-1) != b.size(-2))
    throw ShapeError(fmt::format("matmul: inner dimensions differ: a {}, b {}", a.shape().str(), b.shape().str()));
  Dims ba, bb;
  for (int i = 0; i + 2 < a.ndim(); ++i) ba.push_back(a.size(i));
  for (int i = 0; i + 2 < b.ndim(); ++i) bb.push_back(b.size(i));
  Dims shape;
  try {
    shape = kernels::broadcast_shapes("matmul", ba, bb);
  } catch (const ShapeError&) {
    throw ShapeError(fmt::format("matmul: batch dims do not broadcast: a {}, b {}", a.shape().str(), b.shape().str()));
  }
  shape.push_back(a.size(-2));
  shape.push_back(b.size(-1));
  Tensor out = Tensor::empty(shape);
  matmul_kernel(a, b, out);
  if (needs_graph({&a, &b})) {
    const Tensor saved_a = b.requires_grad() ? a.detach() : Tensor();
    const Tensor saved_b = a.requires_grad() ? b.detach() : Tensor();
    record(out, OpKind::kMatmul, {a, b},
           [saved_a, saved_b, as = a.shape(), bs = b.shape()](const Tensor& g, InputGrads& grads) {
             if (grads.needed(0)) grads.set(0, sum_to(matmul(g, transpose(saved_b, -1, -2)), as));
             if (grads.needed(1)) {
               if (bs.size() == 2 && as.size() > 2) {
                 const Tensor a2 = reshape(saved_a, {-1, as[as.size() - 1]});
                 const Tensor g2 = reshape(g, {-1, g.size(-1)});
                 grads.set(1, matmul(transpose(a2, 0, 1), g2));
               } else {
                 grads.set(1, sum_to(matmul(transpose(saved_a, -1, -2), g), bs));
               }
             }
           });
  }
  return out;
}

}  // namespace host3r::nn
