#include "nn/autograd/kernels.h"

#include <fmt/format.h>

namespace host3r::nn::kernels {

StridedLoop make_loop(const Dims& shape, const Dims* strides[], int operands) {
  StridedLoop loop;
  loop.operands = operands;
  // Drop extent-1 dims, then merge neighbours that are contiguous in every operand.
  for (int d = 0; d < shape.size(); ++d) {
    if (shape[d] == 1) continue;
    const int k = loop.ndim;
    bool merge = k > 0;
    for (int o = 0; o < operands && merge; ++o)
      merge = loop.strides[o][k - 1] == (*strides[o])[d] * shape[d];
    if (merge) {
      loop.shape[k - 1] *= shape[d];
      for (int o = 0; o < operands; ++o) loop.strides[o][k - 1] = (*strides[o])[d];
    } else {
      loop.shape[k] = shape[d];
      for (int o = 0; o < 3; ++o) loop.strides[o][k] = o < operands ? (*strides[o])[d] : 0;
      ++loop.ndim;
    }
  }
  return loop;
}

void copy_to_contiguous(const Tensor& src, float* dst) {
  const Dims dst_strides = contiguous_strides(src.shape());
  const Dims* strides[2] = {&dst_strides, &src.strides()};
  const StridedLoop loop = make_loop(src.shape(), strides, 2);
  const float* s = src.data();
  if (loop.ndim == 0) {
    if (src.numel() == 1) dst[0] = s[0];
    return;
  }
  for_each_row(loop, [&](int64_t od, int64_t os, int64_t, int64_t n, int64_t sd, int64_t ss, int64_t) {
    float* d = dst + od;
    const float* p = s + os;
    if (ss == 1 && sd == 1) {
      std::memcpy(d, p, sizeof(float) * n);
    } else {
      for (int64_t i = 0; i < n; ++i) d[i * sd] = p[i * ss];
    }
  });
}

void copy_from_contiguous(const float* src, const Tensor& dst) {
  const Dims src_strides = contiguous_strides(dst.shape());
  const Dims* strides[2] = {&dst.strides(), &src_strides};
  const StridedLoop loop = make_loop(dst.shape(), strides, 2);
  float* d = dst.data();
  if (loop.ndim == 0) {
    if (dst.numel() == 1) d[0] = src[0];
    return;
  }
  for_each_row(loop, [&](int64_t od, int64_t os, int64_t, int64_t n, int64_t sd, int64_t ss, int64_t) {
    for (int64_t i = 0; i < n; ++i) d[od + i * sd] = src[os + i * ss];
  });
}

Dims broadcast_shapes(const char* op, const Dims& a, const Dims& b) {
  const int n = std::max(a.size(), b.size());
  Dims out = Dims::filled(n, 1);
  for (int i = 0; i < n; ++i) {
    const int ia = a.size() - n + i;
    const int ib = b.size() - n + i;
    const int64_t ea = ia >= 0 ? a[ia] : 1;
    const int64_t eb = ib >= 0 ? b[ib] : 1;
    if (ea != eb && ea != 1 && eb != 1)
      throw ShapeError(fmt::format("{}: shapes {} and {} do not broadcast", op, a.str(), b.str()));
    out[i] = ea == 1 ? eb : ea;
  }
  return out;
}

Dims broadcast_strides(const Tensor& t, const Dims& target) {
  Dims s = Dims::filled(target.size(), 0);
  const int off = target.size() - t.ndim();
  for (int i = 0; i < t.ndim(); ++i) s[off + i] = t.size(i) == 1 ? 0 : t.stride(i);
  return s;
}

int wrap_axis(const char* op, int axis, int ndim) {
  const int a = axis < 0 ? axis + ndim : axis;
  if (a < 0 || a >= ndim)
    throw ShapeError(fmt::format("{}: axis {} out of range for {} dims", op, axis, ndim));
  return a;
}

}  // namespace host3r::nn::kernels
