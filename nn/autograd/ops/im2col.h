#pragma once
// im2col / col2im for one NCHW image (internal to the convolution ops).
// col has shape [C * kh * kw, Ho * Wo]; row (c * kh + i) * kw + j holds input pixel
// (oy * stride - pad + i, ox * stride - pad + j) of channel c for output pixel (oy, ox).
#include <cstdint>

#include "nn/autograd/tensor.h"

namespace host3r::nn::kernels {

struct ConvGeometry {
  int64_t channels, height, width;  // the image side (input of a conv, output of a transposed conv)
  int64_t kh, kw, stride, pad;
  int64_t out_h, out_w;             // the column side
  int64_t rows() const { return channels * kh * kw; }
  int64_t cols() const { return out_h * out_w; }
};

void im2col(const float* image, const ConvGeometry& g, float* col);
// The columns of output rows [oy0, oy1) only, serially: col is [C * kh * kw, (oy1 - oy0) * Wo].
void im2col_rows(const float* image, const ConvGeometry& g, int64_t oy0, int64_t oy1, float* col);
// Adds the columns back into the image (image must be initialised).
void col2im_add(const float* col, const ConvGeometry& g, float* image);
// Per-channel sums of a contiguous [B, C, H, W] tensor: the bias gradient, shape [C].
Tensor channel_sums(const Tensor& g);

}  // namespace host3r::nn::kernels
