#pragma once
// Multi-channel float32 EXR files via the OpenEXR 3 C++ API, for depth ("Z"), pointmaps
// ("X","Y","Z"), confidences ("conf") and any other named per-pixel float planes.
// Planes are row-major H x W, row 0 at the top. Written with ZIP compression, scanline order,
// data window [0,W-1]x[0,H-1]; written atomically (temp + rename).
// Reading validates the header: each requested channel must exist, be 32-bit float and be
// unsubsampled, else core::InputError "<file>: EXR channel 'conf' ...". Truncated or corrupt
// files also throw InputError naming the file.
#include <string>
#include <vector>

#include "core/util/fs.h"

namespace host3r::core {

struct ExrImage {
  int width = 0;
  int height = 0;
  std::vector<std::string> names;          // channel names, one per plane
  std::vector<std::vector<float>> planes;  // each width * height

  ExrImage() = default;
  ExrImage(int w, int h) : width(w), height(h) {}
  // Adds a plane (size checked). Returns its storage.
  std::vector<float>& add(const std::string& name, std::vector<float> plane);
  bool has(const std::string& name) const;
  // HOST3R_CHECKs that the channel is present (use read_exr's `required` for file input).
  const std::vector<float>& channel(const std::string& name) const;
};

struct ExrChannelInfo {
  std::string name;
  std::string type;  // "float", "half" or "uint"
  int x_sampling = 1, y_sampling = 1;
};
struct ExrInfo {
  int width = 0, height = 0;
  std::string compression;
  std::vector<ExrChannelInfo> channels;
};

ExrInfo read_exr_info(const fs::path& path);
// Reads the named channels (in that order); empty `channels` = every channel in the file
// (all must then be float32).
ExrImage read_exr(const fs::path& path, const std::vector<std::string>& channels = {});
void write_exr(const fs::path& path, const ExrImage& image);

// Depth maps (float32 metres, 0 = no surface) stored as channel "Z".
void write_depth_exr(const fs::path& path, int width, int height, const std::vector<float>& depth);
std::vector<float> read_depth_exr(const fs::path& path, int* width, int* height);

}  // namespace host3r::core
