#include "nn/autograd/ops/im2col.h"

#include <algorithm>
#include <cstring>

#include "nn/autograd/kernels.h"

namespace host3r::nn::kernels {

void im2col(const float* image, const ConvGeometry& g, float* col) {
  parallel_for(g.rows(), g.cols(), [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const int64_t j = r % g.kw, i = (r / g.kw) % g.kh, c = r / (g.kw * g.kh);
      const float* plane = image + c * g.height * g.width;
      float* out = col + r * g.cols();
      for (int64_t oy = 0; oy < g.out_h; ++oy) {
        const int64_t y = oy * g.stride - g.pad + i;
        float* o = out + oy * g.out_w;
        if (y < 0 || y >= g.height) {
          std::memset(o, 0, sizeof(float) * g.out_w);
          continue;
        }
        const float* row = plane + y * g.width;
        if (g.stride == 1) {
          const int64_t x0 = j - g.pad;
          for (int64_t ox = 0; ox < g.out_w; ++ox) {
            const int64_t x = x0 + ox;
            o[ox] = (x >= 0 && x < g.width) ? row[x] : 0.0f;
          }
        } else {
          for (int64_t ox = 0; ox < g.out_w; ++ox) {
            const int64_t x = ox * g.stride - g.pad + j;
            o[ox] = (x >= 0 && x < g.width) ? row[x] : 0.0f;
          }
        }
      }
    }
  });
}

void im2col_rows(const float* image, const ConvGeometry& g, int64_t oy0, int64_t oy1, float* col) {
  const int64_t n = (oy1 - oy0) * g.out_w;
  for (int64_t r = 0; r < g.rows(); ++r) {
    const int64_t j = r % g.kw, i = (r / g.kw) % g.kh, c = r / (g.kw * g.kh);
    const float* plane = image + c * g.height * g.width;
    float* out = col + r * n;
    // Output columns whose input x lies inside the image: [ox_lo, ox_hi).
    const int64_t x0 = j - g.pad;
    const int64_t ox_lo = std::min(g.out_w, x0 >= 0 ? int64_t{0} : (-x0 + g.stride - 1) / g.stride);
    const int64_t ox_hi = std::max(ox_lo, std::min(g.out_w, (g.width - x0 + g.stride - 1) / g.stride));
    for (int64_t oy = oy0; oy < oy1; ++oy) {
      const int64_t y = oy * g.stride - g.pad + i;
      float* o = out + (oy - oy0) * g.out_w;
      if (y < 0 || y >= g.height) {
        std::memset(o, 0, sizeof(float) * g.out_w);
        continue;
      }
      const float* row = plane + y * g.width;
      for (int64_t ox = 0; ox < ox_lo; ++ox) o[ox] = 0.0f;
      if (g.stride == 1) {
        if (ox_hi > ox_lo) std::memcpy(o + ox_lo, row + x0 + ox_lo, sizeof(float) * (ox_hi - ox_lo));
      } else {
        for (int64_t ox = ox_lo; ox < ox_hi; ++ox) o[ox] = row[x0 + ox * g.stride];
      }
      for (int64_t ox = ox_hi; ox < g.out_w; ++ox) o[ox] = 0.0f;
    }
  }
}

void col2im_add(const float* col, const ConvGeometry& g, float* image) {
  // One thread per channel plane: no two threads write the same pixel.
  parallel_for(g.channels, g.kh * g.kw * g.cols(), [&](int64_t begin, int64_t end) {
    for (int64_t c = begin; c < end; ++c) {
      float* plane = image + c * g.height * g.width;
      for (int64_t i = 0; i < g.kh; ++i)
        for (int64_t j = 0; j < g.kw; ++j) {
          const float* in = col + ((c * g.kh + i) * g.kw + j) * g.cols();
          for (int64_t oy = 0; oy < g.out_h; ++oy) {
            const int64_t y = oy * g.stride - g.pad + i;
            if (y < 0 || y >= g.height) continue;
            float* row = plane + y * g.width;
            const float* src = in + oy * g.out_w;
            for (int64_t ox = 0; ox < g.out_w; ++ox) {
              const int64_t x = ox * g.stride - g.pad + j;
              if (x >= 0 && x < g.width) row[x] += src[ox];
            }
          }
        }
    }
  });
}

Tensor channel_sums(const Tensor& g) {
  const int64_t B = g.size(0), C = g.size(1), hw = g.size(2) * g.size(3);
  Tensor out = Tensor::zeros({C});
  const float* pg = g.data();
  float* po = out.data();
  kernels::parallel_for(C, B * hw, [&](int64_t begin, int64_t end) {
    for (int64_t c = begin; c < end; ++c) {
      float acc = 0.0f;
      for (int64_t b = 0; b < B; ++b) {
        const float* p = pg + (b * C + c) * hw;
#pragma omp simd reduction(+ : acc)
        for (int64_t i = 0; i < hw; ++i) acc += p[i];
      }
      po[c] = acc;
    }
  });
  return out;
}

}  // namespace host3r::nn::kernels
