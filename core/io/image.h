#pragma once
// Image files via OpenImageIO: PNG, JPEG, EXR, TIFF and every other format OIIO reads.
// Buffers are plain row-major H x W x C arrays, row 0 at the top (file order).
//  - read_image_u8 converts any stored type to 8 bit (floats are clamped to [0,1] and scaled
//    by 255, as OIIO does); read_image_f32 converts to float (8-bit data maps to [0,1]).
//  - want_channels (0 = as stored): 1 -> first channel (grey), 3 -> RGB (grey replicated,
//    alpha dropped), 4 -> RGBA (alpha 1 added). Other counts are an InputError.
//  - Writes pick the format from the extension of `path`, write to a temp file beside it and
//    rename it into place (core::write_atomic_via). JPEG quality is 95.
// Errors (missing file, unreadable, unknown format) throw core::InputError naming the file.
//  - A header declaring more than kMaxImagePixels pixels is refused before any pixel memory is
//    allocated (a few-byte PNG or EXR header can claim 30000 x 30000: gigabytes).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "core/util/fs.h"

namespace host3r::core {

// 10^8 pixels: 3x an 8K frame; larger images are refused by the readers (image.h, exr.h).
inline constexpr int64_t kMaxImagePixels = 100'000'000;

template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<T> data;  // height * width * channels, row-major HxWxC

  Image() = default;
  Image(int w, int h, int c, T fill = T{}) : width(w), height(h), channels(c), data(size_t(w) * h * c, fill) {}
  bool empty() const { return width == 0 || height == 0 || channels == 0; }
  size_t index(int x, int y, int c = 0) const { return (size_t(y) * width + x) * channels + c; }
  T& at(int x, int y, int c = 0) { return data[index(x, y, c)]; }
  const T& at(int x, int y, int c = 0) const { return data[index(x, y, c)]; }
};
using ImageU8 = Image<uint8_t>;
using ImageF32 = Image<float>;

struct ImageInfo {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<std::string> channel_names;  // e.g. "R","G","B","A" or "Z"
  std::string format;                      // OIIO format name, e.g. "png", "openexr"
  std::string pixel_type;                  // stored type, e.g. "uint8", "half", "float"
};

ImageInfo read_image_info(const fs::path& path);
ImageU8 read_image_u8(const fs::path& path, int want_channels = 0);
ImageF32 read_image_f32(const fs::path& path, int want_channels = 0);

// EXR files are written as float (32-bit) channels; 8-bit formats get values clamped to [0,1]
// and scaled by 255 when given an ImageF32.
void write_image(const fs::path& path, const ImageU8& image);
void write_image(const fs::path& path, const ImageF32& image);

// Channel conversion as described above (for buffers already in memory).
template <typename T>
Image<T> convert_channels(const Image<T>& image, int want_channels, T opaque_alpha);

// The width x height sub-image at (left, top), every channel; the rectangle must lie inside.
template <typename T>
Image<T> crop_image(const Image<T>& image, int left, int top, int width, int height);

// How far the pixels where inside(x, y) holds reach from the continuous point (cx, cy): pixel
// (x, y) covers [x, x + 1) x [y, y + 1), so x = max |x + 0.5 - cx| + 0.5 over those pixels (the
// far edge of the farthest one) and y alike; any = false (and 0, 0) when none holds.
struct PixelExtent {
  double x = 0;
  double y = 0;
  bool any = false;
};
template <typename Inside>
PixelExtent pixel_extent_about(int width, int height, double cx, double cy, Inside inside) {
  PixelExtent e;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (inside(x, y)) {
        e.any = true;
        e.x = std::max(e.x, std::abs(x + 0.5 - cx) + 0.5);
        e.y = std::max(e.y, std::abs(y + 0.5 - cy) + 0.5);
      }
  return e;
}

}  // namespace host3r::core
