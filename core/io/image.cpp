#include "core/io/image.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>

#include "core/util/check.h"

namespace host3r::core {
namespace {

// OIIO error texts end with newlines; messages here are one line.
std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (auto& c : s) c = c == '\n' ? ' ' : c;
  return s;
}

std::unique_ptr<OIIO::ImageInput> open_input(const fs::path& path) {
  if (!fs::exists(path)) throw_input_error("{}: image file does not exist", path.string());
  // Keep alpha as stored: by default OIIO premultiplies it on read, which is lossy for 8 bits.
  OIIO::ImageSpec config;
  config.attribute("oiio:UnassociatedAlpha", 1);
  auto in = OIIO::ImageInput::open(path.string(), &config);
  if (!in) throw_input_error("{}: cannot read image ({})", path.string(), trimmed(OIIO::geterror()));
  return in;
}

template <typename T>
Image<T> read_as(const fs::path& path, OIIO::TypeDesc type, int want_channels, T opaque) {
  if (want_channels < 0 || want_channels == 2 || want_channels > 4) {
    throw_input_error("{}: cannot convert an image to {} channels (expected 0, 1, 3 or 4)", path.string(),
                      want_channels);
  }
  auto in = open_input(path);
  const OIIO::ImageSpec& spec = in->spec();
  if (spec.depth > 1) throw_input_error("{}: volume images are not supported (depth {})", path.string(), spec.depth);
  if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
    throw_input_error("{}: image has size {}x{}x{}", path.string(), spec.width, spec.height, spec.nchannels);
  }
  if (int64_t(spec.width) * spec.height > kMaxImagePixels || spec.nchannels > 64)
    throw_input_error("{}: header declares {}x{} pixels x {} channels, more than this reader accepts ({} pixels, 64 "
                      "channels)", path.string(), spec.width, spec.height, spec.nchannels, kMaxImagePixels);
  Image<T> image(spec.width, spec.height, spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, type, image.data.data())) {
    throw_input_error("{}: cannot decode image ({})", path.string(), trimmed(in->geterror()));
  }
  in->close();
  if (want_channels == 0 || want_channels == image.channels) return image;
  return convert_channels(image, want_channels, opaque);
}

template <typename T>
void write_as(const fs::path& path, const Image<T>& image, OIIO::TypeDesc mem_type) {
  HOST3R_CHECK_MSG(image.data.size() == size_t(image.width) * image.height * image.channels,
                   "image buffer has {} values for {}x{}x{}", image.data.size(), image.width, image.height,
                   image.channels);
  if (image.empty()) throw_input_error("{}: refusing to write an empty image", path.string());
  write_atomic_via(path, [&](const fs::path& tmp) {
    // The format comes from the final name; the temp name's extension is meaningless to OIIO.
    auto out = OIIO::ImageOutput::create(path.string());
    if (!out) throw_input_error("{}: no image writer for this extension ({})", path.string(), trimmed(OIIO::geterror()));
    const std::string format = out->format_name();
    OIIO::TypeDesc file_type = mem_type;
    if (format == "openexr") file_type = OIIO::TypeDesc::FLOAT;
    else if (format == "png" || format == "jpeg" || format == "bmp" || format == "targa") file_type = OIIO::TypeDesc::UINT8;
    OIIO::ImageSpec spec(image.width, image.height, image.channels, file_type);
    if (format == "jpeg") spec.attribute("CompressionQuality", 95);
    spec.attribute("oiio:UnassociatedAlpha", 1);
    if (format == "openexr") spec.attribute("compression", "zip");
    if (!out->open(tmp.string(), spec)) throw_input_error("{}: cannot open for writing ({})", path.string(), trimmed(out->geterror()));
    if (!out->write_image(mem_type, image.data.data())) {
      throw_input_error("{}: cannot write image ({})", path.string(), trimmed(out->geterror()));
    }
    if (!out->close()) throw_input_error("{}: cannot finish image ({})", path.string(), trimmed(out->geterror()));
  });
}

}  // namespace

template <typename T>
Image<T> convert_channels(const Image<T>& image, int want_channels, T opaque_alpha) {
  HOST3R_CHECK(want_channels == 1 || want_channels == 3 || want_channels == 4);
  Image<T> out(image.width, image.height, want_channels);
  const int have = image.channels;
  for (int y = 0; y < image.height; ++y) {
    for (int x = 0; x < image.width; ++x) {
      const T* src = &image.data[image.index(x, y)];
      T* dst = &out.data[out.index(x, y)];
      for (int c = 0; c < want_channels; ++c) {
        if (c == 3) dst[c] = have >= 4 ? src[3] : opaque_alpha;
        else if (have >= 3) dst[c] = src[c];
        else dst[c] = src[0];  // grey (and grey+alpha) replicate the first channel
      }
    }
  }
  return out;
}
template ImageU8 convert_channels(const ImageU8&, int, uint8_t);
template ImageF32 convert_channels(const ImageF32&, int, float);

template <typename T>
Image<T> crop_image(const Image<T>& image, int left, int top, int width, int height) {
  HOST3R_CHECK_MSG(left >= 0 && top >= 0 && width >= 0 && height >= 0 && left + width <= image.width &&
                       top + height <= image.height,
                   "crop rectangle outside the image");
  Image<T> out(width, height, image.channels);
  for (int y = 0; y < height; ++y) {
    const T* src = &image.data[image.index(left, top + y)];
    std::copy(src, src + size_t(width) * size_t(image.channels), &out.data[out.index(0, y)]);
  }
  return out;
}
template ImageU8 crop_image(const ImageU8&, int, int, int, int);
template ImageF32 crop_image(const ImageF32&, int, int, int, int);

ImageInfo read_image_info(const fs::path& path) {
  auto in = open_input(path);
  const OIIO::ImageSpec& spec = in->spec();
  ImageInfo info;
  info.width = spec.width;
  info.height = spec.height;
  info.channels = spec.nchannels;
  info.channel_names = spec.channelnames;
  info.format = in->format_name();
  info.pixel_type = spec.format.c_str();
  return info;
}

ImageU8 read_image_u8(const fs::path& path, int want_channels) {
  return read_as<uint8_t>(path, OIIO::TypeDesc::UINT8, want_channels, 255);
}

ImageF32 read_image_f32(const fs::path& path, int want_channels) {
  return read_as<float>(path, OIIO::TypeDesc::FLOAT, want_channels, 1.0f);
}

void write_image(const fs::path& path, const ImageU8& image) { write_as(path, image, OIIO::TypeDesc::UINT8); }
void write_image(const fs::path& path, const ImageF32& image) { write_as(path, image, OIIO::TypeDesc::FLOAT); }

}  // namespace host3r::core
