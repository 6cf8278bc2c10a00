// Constant padding (negative pads crop), crop of the spatial dims, and pixel shuffle.
#include <fmt/format.h>

#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {

Tensor pad(const Tensor& x, const std::vector<int64_t>& pads, float value) {
  if (!x.defined() || pads.size() % 2 != 0 || static_cast<int>(pads.size() / 2) > x.ndim())
    throw ShapeError(fmt::format("pad: {} pad values for shape {}", pads.size(), shape_str(x)));
  // Crop first (views), then pad with non-negative amounts.
  Tensor src = x;
  Dims shape = x.shape();
  std::vector<int64_t> before(x.ndim(), 0);
  for (size_t i = 0; i < pads.size() / 2; ++i) {
    const int d = x.ndim() - 1 - static_cast<int>(i);
    const int64_t lo = pads[2 * i], hi = pads[2 * i + 1];
    if (shape[d] + lo + hi < 0)
      throw ShapeError(fmt::format("pad: pads ({}, {}) make dim {} of {} negative", lo, hi, d, x.shape().str()));
    const int64_t crop_lo = lo < 0 ? -lo : 0, crop_hi = hi < 0 ? -hi : 0;
    if (crop_lo || crop_hi) src = slice(src, d, crop_lo, src.size(d) - crop_hi);
    before[d] = lo > 0 ? lo : 0;
    shape[d] = src.size(d) + before[d] + (hi > 0 ? hi : 0);
  }
  if (shape == src.shape()) return src;
  Tensor out = Tensor::full(shape, value);
  int64_t off = 0;
  for (int d = 0; d < x.ndim(); ++d) off += before[d] * out.stride(d);
  make_view(out.storage(), src.shape(), out.strides(), off).copy_from_(src.detach());
  record(out, OpKind::kPad, {src}, [before, ss = src.shape()](const Tensor& g, InputGrads& grads) {
    Tensor v = g;
    for (int d = 0; d < ss.size(); ++d)
      if (before[d] || v.size(d) != ss[d]) v = slice(v, d, before[d], before[d] + ss[d]);
    grads.set(0, v);
  });
  return out;
}

Tensor crop(const Tensor& x, int64_t top, int64_t left, int64_t height, int64_t width) {
  if (!x.defined() || x.ndim() < 2 || top < 0 || left < 0 || height < 0 || width < 0 ||
      top + height > x.size(-2) || left + width > x.size(-1))
    throw ShapeError(fmt::format("crop: window rows [{}, {}) cols [{}, {}) outside shape {}", top, top + height,
                                 left, left + width, shape_str(x)));
  return slice(slice(x, -2, top, top + height), -1, left, left + width);
}

Tensor pixel_shuffle(const Tensor& x, int64_t r) {
  if (!x.defined() || x.ndim() != 4 || r < 1 || x.size(1) % (r * r) != 0)
    throw ShapeError(fmt::format("pixel_shuffle: input {} with factor {} (expected [B, C*r*r, H, W])",
                                 shape_str(x), r));
  const int64_t B = x.size(0), C = x.size(1) / (r * r), H = x.size(2), W = x.size(3);
  return reshape(contiguous(permute(reshape(x, {B, C, r, r, H, W}), {0, 1, 4, 2, 5, 3})), {B, C, H * r, W * r});
}

}  // namespace host3r::nn
