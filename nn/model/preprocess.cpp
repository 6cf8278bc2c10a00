#include "nn/model/preprocess.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/util/check.h"

namespace host3r::nn {

CropMode parse_crop_mode(std::string_view text, std::string_view what) {
  if (text == "full" || text == "image") return CropMode::kFull;
  if (text == "hand-object" || text == "hand_object") return CropMode::kHandObject;
  core::throw_input_error("{}: expected 'full' or 'hand-object', got '{}'", what, text);
}

const char* crop_mode_name(CropMode mode) { return mode == CropMode::kFull ? "full" : "hand-object"; }
namespace {

double sinc(double x) {
  if (x == 0.0) return 1.0;
  x *= std::numbers::pi;
  return std::sin(x) / x;
}

double lanczos3(double x) { return (x > -3.0 && x < 3.0) ? sinc(x) * sinc(x / 3.0) : 0.0; }

double bicubic(double x) {
  constexpr double a = -0.5;
  x = std::abs(x);
  if (x < 1.0) return ((a + 2.0) * x - (a + 3.0)) * x * x + 1.0;
  if (x < 2.0) return (((x - 5.0) * x + 8.0) * x - 4.0) * a;
  return 0.0;
}

struct Taps {
  std::vector<int> start;
  std::vector<std::vector<double>> weights;
};

Taps make_taps(int in_size, int out_size, ResampleFilter filter) {
  const double support0 = filter == ResampleFilter::kLanczos3 ? 3.0 : 2.0;
  const double scale = static_cast<double>(in_size) / out_size;
  const double filterscale = std::max(scale, 1.0);
  const double support = support0 * filterscale;
  Taps taps;
  taps.start.resize(out_size);
  taps.weights.resize(out_size);
  for (int o = 0; o < out_size; ++o) {
    const double center = (o + 0.5) * scale;
    const int lo = std::max(static_cast<int>(center - support + 0.5), 0);
    const int hi = std::min(static_cast<int>(center + support + 0.5), in_size);
    std::vector<double> w(std::max(hi - lo, 0));
    double total = 0.0;
    for (int i = lo; i < hi; ++i) {
      const double t = (i - center + 0.5) / filterscale;
      w[i - lo] = filter == ResampleFilter::kLanczos3 ? lanczos3(t) : bicubic(t);
      total += w[i - lo];
    }
    if (total != 0.0) {
      for (double& v : w) v /= total;
    }
    taps.start[o] = lo;
    taps.weights[o] = std::move(w);
  }
  return taps;
}

uint8_t to_u8(double v) { return static_cast<uint8_t>(std::clamp(std::lround(v), 0L, 255L)); }

}  // namespace

core::ImageU8 resize_image(const core::ImageU8& image, int width, int height, ResampleFilter filter) {
  if (image.empty() || width <= 0 || height <= 0) {
    core::throw_input_error("resize_image: cannot resize a {}x{}x{} image to {}x{}", image.width, image.height,
                            image.channels, width, height);
  }
  const int C = image.channels;
  core::ImageU8 mid = image;
  if (width != image.width) {
    const Taps t = make_taps(image.width, width, filter);
    mid = core::ImageU8(width, image.height, C);
    for (int y = 0; y < image.height; ++y) {
      for (int x = 0; x < width; ++x) {
        for (int c = 0; c < C; ++c) {
          double acc = 0.0;
          for (size_t k = 0; k < t.weights[x].size(); ++k) acc += t.weights[x][k] * image.at(t.start[x] + int(k), y, c);
          mid.at(x, y, c) = to_u8(acc);
        }
      }
    }
  }
  if (height == mid.height) return mid;
  const Taps t = make_taps(mid.height, height, filter);
  core::ImageU8 out(width, height, C);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      for (int c = 0; c < C; ++c) {
        double acc = 0.0;
        for (size_t k = 0; k < t.weights[y].size(); ++k) acc += t.weights[y][k] * mid.at(x, t.start[y] + int(k), c);
        out.at(x, y, c) = to_u8(acc);
      }
    }
  }
  return out;
}

PrepareGeometry prepare_geometry(int width, int height, const PointmapNetConfig& config) {
  if (width <= 0 || height <= 0) core::throw_input_error("prepare_image: cannot prepare a {}x{} image", width, height);
  const int size = config.image_size;
  const int p = static_cast<int>(config.patch_size);
  int long_edge = size;
  if (config.resize == ResizeMode::kShortSide) {
    const double ratio = std::max(double(width) / height, double(height) / width);
    long_edge = static_cast<int>(std::lround(size * ratio));
  }
  const int S = std::max(width, height);
  PrepareGeometry g;
  g.resized_width = static_cast<int>(std::lround(static_cast<double>(width) * long_edge / S));
  g.resized_height = static_cast<int>(std::lround(static_cast<double>(height) * long_edge / S));
  const int cx = g.resized_width / 2, cy = g.resized_height / 2;
  int halfw = 0, halfh = 0;
  if (config.resize == ResizeMode::kShortSide) {
    halfw = halfh = std::min(cx, cy);
  } else {
    halfw = ((2 * cx) / p) * p / 2;
    halfh = ((2 * cy) / p) * p / 2;
    if (g.resized_width == g.resized_height) halfh = 3 * halfw / 4;
  }
  if (halfw <= 0 || halfh <= 0)
    core::throw_input_error("prepare_image: a {}x{} image is too small for patch size {}", width, height, p);
  g.left = cx - halfw;
  g.top = cy - halfh;
  g.width = 2 * halfw;
  g.height = 2 * halfh;
  return g;
}

// PIL's _resize_pil_image(img, long_edge_size) followed by the centre crop.
core::ImageU8 prepare_image(const core::ImageU8& image, const PointmapNetConfig& config) {
  const core::ImageU8 rgb = image.channels == 3 ? image : core::convert_channels(image, 3, uint8_t{255});
  const PrepareGeometry g = prepare_geometry(rgb.width, rgb.height, config);
  const int S = std::max(rgb.width, rgb.height), long_edge = std::max(g.resized_width, g.resized_height);
  const core::ImageU8 r = resize_image(rgb, g.resized_width, g.resized_height,
                                       S > long_edge ? ResampleFilter::kLanczos3 : ResampleFilter::kBicubic);
  return core::crop_image(r, g.left, g.top, g.width, g.height);
}

Tensor image_to_tensor(const core::ImageU8& rgb) {
  HOST3R_CHECK_MSG(rgb.channels == 3, "image_to_tensor needs RGB");
  Tensor t = Tensor::empty({1, 3, rgb.height, rgb.width});
  float* d = t.data();
  const size_t plane = size_t(rgb.width) * rgb.height;
  for (size_t i = 0; i < plane; ++i) {
    for (int c = 0; c < 3; ++c) d[c * plane + i] = rgb.data[i * 3 + c] / 255.0f * 2.0f - 1.0f;
  }
  return t;
}

}  // namespace host3r::nn
