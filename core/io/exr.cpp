#include "core/io/exr.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfCompression.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <exception>
#include <fstream>
#include <vector>

#include "core/io/image.h"
#include "core/util/check.h"

namespace host3r::core {
namespace {

std::string pixel_type_name(Imf::PixelType t) {
  switch (t) {
    case Imf::FLOAT: return "float";
    case Imf::HALF: return "half";
    case Imf::UINT: return "uint";
    default: return "unknown";
  }
}

std::string compression_name(Imf::Compression c) {
  switch (c) {
    case Imf::NO_COMPRESSION: return "none";
    case Imf::RLE_COMPRESSION: return "rle";
    case Imf::ZIPS_COMPRESSION: return "zips";
    case Imf::ZIP_COMPRESSION: return "zip";
    case Imf::PIZ_COMPRESSION: return "piz";
    case Imf::PXR24_COMPRESSION: return "pxr24";
    case Imf::B44_COMPRESSION: return "b44";
    case Imf::B44A_COMPRESSION: return "b44a";
    case Imf::DWAA_COMPRESSION: return "dwaa";
    case Imf::DWAB_COMPRESSION: return "dwab";
    default: return "other";
  }
}

void require_file(const fs::path& path) {
  if (!fs::exists(path)) throw_input_error("{}: EXR file does not exist", path.string());
}

// The little-endian 32-bit value at p (EXR stores every integer so).
uint32_t le32(const unsigned char* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

// OpenEXR sizes each header attribute's buffer by the size the file states before it reads the
// value (a 456-byte file stating a 1.9 GB string attribute had it allocate 1.9 GB), so every
// attribute of every part's header is checked against the bytes the file has after it first.
// Files that are not EXR (wrong magic) are left to OpenEXR's own error.
void check_exr_header_sizes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_input_error("{}: cannot open EXR file", path.string());
  std::error_code ec;
  const uint64_t file_size = fs::file_size(path, ec);
  if (ec) throw_input_error("{}: cannot read EXR file size ({})", path.string(), ec.message());
  std::array<unsigned char, 8> start{};
  if (!in.read(reinterpret_cast<char*>(start.data()), 8)) return;
  if (start[0] != 0x76 || start[1] != 0x2f || start[2] != 0x31 || start[3] != 0x01) return;
  const uint32_t flags = le32(start.data() + 4);
  const bool long_names = flags & 0x400, multipart = flags & 0x1000;
  const size_t max_name = long_names ? 255 : 31;
  uint64_t offset = 8;
  // A null-terminated name or type of at most max_name characters; false at the end of a header.
  auto read_token = [&](std::string& token, const char* what) {
    token.clear();
    for (;;) {
      const int c = in.get();
      if (c == std::char_traits<char>::eof()) {
        throw_input_error("{}: EXR header ends inside an attribute {} (byte {})", path.string(), what, offset);
      }
      ++offset;
      if (c == 0) return !token.empty();
      if (token.size() == max_name) {
        throw_input_error("{}: EXR header attribute {} at byte {} longer than {} characters", path.string(), what,
                          offset - token.size() - 1, max_name);
      }
      token.push_back(static_cast<char>(c));
    }
  };
  std::string name, type;
  for (int part = 0;; ++part) {
    int attributes = 0;
    while (read_token(name, "name")) {
      if (!read_token(type, "type")) {
        throw_input_error("{}: EXR header attribute '{}' has an empty type", path.string(), name);
      }
      std::array<unsigned char, 4> b{};
      if (!in.read(reinterpret_cast<char*>(b.data()), 4)) {
        throw_input_error("{}: EXR header ends inside attribute '{}'", path.string(), name);
      }
      offset += 4;
      const int32_t size = int32_t(le32(b.data()));
      if (size < 0 || uint64_t(size) > file_size - offset) {
        throw_input_error("{}: EXR header attribute '{}' ({}) states {} bytes, but the file has {} after it",
                          path.string(), name, type, size, file_size - offset);
      }
      if (type == "preview" || type == "stringvector") {
        // Counts inside the value that OpenEXR allocates by: the preview's pixels, each
        // string's length.
        std::vector<unsigned char> v(static_cast<size_t>(size));
        if (!in.read(reinterpret_cast<char*>(v.data()), size)) {
          throw_input_error("{}: EXR header ends inside attribute '{}'", path.string(), name);
        }
        auto u32 = [&](size_t i) { return le32(v.data() + i); };
        if (type == "preview") {
          const uint64_t pixels = size >= 8 ? uint64_t(u32(0)) * u32(4) : 0;
          // Compared as a count (4 bytes per pixel): 4 * pixels could wrap around 64 bits.
          if (size < 8 || (size - 8) % 4 != 0 || pixels != uint64_t(size - 8) / 4) {
            throw_input_error("{}: EXR preview attribute '{}' states {} pixels in {} bytes", path.string(), name,
                              pixels, size);
          }
        } else {
          for (size_t i = 0; i < v.size();) {
            if (v.size() - i < 4 || int32_t(u32(i)) < 0 || u32(i) > v.size() - i - 4) {
              throw_input_error("{}: EXR string vector attribute '{}' states a string longer than its {} bytes",
                                path.string(), name, size);
            }
            i += 4 + u32(i);
          }
        }
      } else {
        in.seekg(static_cast<std::streamoff>(size), std::ios::cur);
      }
      offset += uint64_t(size);
      ++attributes;
    }
    if (attributes == 0 && part == 0) throw_input_error("{}: EXR header has no attributes", path.string());
    if (!multipart || attributes == 0) return;  // a multi-part file's headers end with an empty one
  }
}

}  // namespace

std::vector<float>& ExrImage::add(const std::string& name, std::vector<float> plane) {
  HOST3R_CHECK_MSG(plane.size() == size_t(width) * height, "EXR plane '{}' has {} values for {}x{}", name,
                   plane.size(), width, height);
  HOST3R_CHECK_MSG(!has(name), "EXR channel '{}' added twice", name);
  names.push_back(name);
  planes.push_back(std::move(plane));
  return planes.back();
}

bool ExrImage::has(const std::string& name) const { return std::find(names.begin(), names.end(), name) != names.end(); }

const std::vector<float>& ExrImage::channel(const std::string& name) const {
  const auto it = std::find(names.begin(), names.end(), name);
  HOST3R_CHECK_MSG(it != names.end(), "EXR image has no channel '{}'", name);
  return planes[size_t(it - names.begin())];
}

ExrInfo read_exr_info(const fs::path& path) {
  require_file(path);
  check_exr_header_sizes(path);
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& h = file.header();
    const Imath::Box2i dw = h.dataWindow();
    ExrInfo info;
    info.width = dw.max.x - dw.min.x + 1;
    info.height = dw.max.y - dw.min.y + 1;
    info.compression = compression_name(h.compression());
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
      info.channels.push_back({it.name(), pixel_type_name(it.channel().type), it.channel().xSampling, it.channel().ySampling});
    }
    return info;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw_input_error("{}: cannot read EXR header ({})", path.string(), e.what());
  }
}

ExrImage read_exr(const fs::path& path, const std::vector<std::string>& channels) {
  require_file(path);
  check_exr_header_sizes(path);
  const std::string file_name = path.string();
  try {
    Imf::InputFile file(path.c_str());
    const Imf::Header& h = file.header();
    const Imath::Box2i dw = h.dataWindow();
    const int64_t w = int64_t(dw.max.x) - dw.min.x + 1;
    const int64_t ht = int64_t(dw.max.y) - dw.min.y + 1;
    if (w <= 0 || ht <= 0 || w * ht > kMaxImagePixels) {
      throw_input_error("{}: EXR data window {}x{} is empty or larger than this reader accepts ({} pixels)", file_name,
                        w, ht, kMaxImagePixels);
    }
    std::vector<std::string> names = channels;
    if (names.empty()) {
      for (auto it = h.channels().begin(); it != h.channels().end(); ++it) names.push_back(it.name());
    }
    if (names.empty()) throw_input_error("{}: EXR file has no channels", file_name);
    std::vector<std::string> present;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) present.push_back(it.name());
    ExrImage image{static_cast<int>(w), static_cast<int>(ht)};
    Imf::FrameBuffer fb;
    for (const auto& name : names) {
      const Imf::Channel* ch = h.channels().findChannel(name);
      if (ch == nullptr) {
        throw_input_error("{}: EXR channel '{}' is missing (the file has: {})", file_name, name, fmt::join(present, ", "));
      }
      if (ch->type != Imf::FLOAT) {
        throw_input_error("{}: EXR channel '{}' has type {}, expected float (32-bit)", file_name, name, pixel_type_name(ch->type));
      }
      if (ch->xSampling != 1 || ch->ySampling != 1) {
        throw_input_error("{}: EXR channel '{}' is subsampled ({}x{}), expected full resolution", file_name, name,
                          ch->xSampling, ch->ySampling);
      }
      auto& plane = image.add(name, std::vector<float>(size_t(w * ht)));
      fb.insert(name, Imf::Slice::Make(Imf::FLOAT, plane.data(), dw, sizeof(float), sizeof(float) * size_t(w)));
    }
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    return image;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw_input_error("{}: cannot read EXR ({})", file_name, e.what());
  }
}

void write_exr(const fs::path& path, const ExrImage& image) {
  HOST3R_CHECK(image.width > 0 && image.height > 0 && !image.names.empty());
  HOST3R_CHECK(image.names.size() == image.planes.size());
  write_atomic_via(path, [&](const fs::path& tmp) {
    try {
      Imf::Header header(image.width, image.height);
      header.compression() = Imf::ZIP_COMPRESSION;
      Imf::FrameBuffer fb;
      for (size_t i = 0; i < image.names.size(); ++i) {
        HOST3R_CHECK(image.planes[i].size() == size_t(image.width) * image.height);
        header.channels().insert(image.names[i], Imf::Channel(Imf::FLOAT));
        fb.insert(image.names[i], Imf::Slice(Imf::FLOAT, const_cast<char*>(reinterpret_cast<const char*>(image.planes[i].data())),
                                             sizeof(float), sizeof(float) * size_t(image.width)));
      }
      Imf::OutputFile file(tmp.c_str(), header);
      file.setFrameBuffer(fb);
      file.writePixels(image.height);
    } catch (const InputError&) {
      throw;
    } catch (const std::exception& e) {
      throw_input_error("{}: cannot write EXR ({})", path.string(), e.what());
    }
  });
}

void write_depth_exr(const fs::path& path, int width, int height, const std::vector<float>& depth) {
  ExrImage image(width, height);
  image.add("Z", depth);
  write_exr(path, image);
}

std::vector<float> read_depth_exr(const fs::path& path, int* width, int* height) {
  ExrImage image = read_exr(path, {"Z"});
  if (width) *width = image.width;
  if (height) *height = image.height;
  return std::move(image.planes[0]);
}

}  // namespace host3r::core
