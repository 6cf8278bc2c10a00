#include "recon/recon_input.h"

#include <fmt/format.h>

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>

#include "core/io/json.h"
#include "core/io/exr.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/io/pose_file.h"

namespace host3r::recon {
namespace {

using nlohmann::json;

double number_at(const json& obj, const std::string& key, const std::string& where) {
  if (!obj.contains(key) || !obj[key].is_number())
    core::throw_input_error("{}: key '{}' must be a number (got {})", where, key,
                            obj.contains(key) ? obj[key].dump() : std::string("nothing"));
  return obj[key].get<double>();
}

json read_json(const std::filesystem::path& path) {
  core::require_exists(path, "reconstruction input");
  return core::read_json_file(path);
}

struct Intrinsics {
  core::PinholeCamera shared;
  std::map<int64_t, core::PinholeCamera> per_frame;
};

Intrinsics read_intrinsics(const std::filesystem::path& path) {
  const json root = read_json(path);
  const std::string where = path.string();
  if (!root.is_object()) core::throw_input_error("{}: expected a JSON object", where);
  Intrinsics in;
  auto& c = in.shared;
  c.width = static_cast<int>(number_at(root, "width", where));
  c.height = static_cast<int>(number_at(root, "height", where));
  c.fx = number_at(root, "fx", where);
  c.fy = number_at(root, "fy", where);
  c.cx = number_at(root, "cx", where);
  c.cy = number_at(root, "cy", where);
  c.check(where);
  if (root.contains("frames")) {
    if (!root["frames"].is_object()) core::throw_input_error("{}: 'frames' must be an object id -> intrinsics", where);
    for (const auto& [key, value] : root["frames"].items()) {
      const std::string fw = fmt::format("{}: frames.{}", where, key);
      const int64_t id = core::parse_frame_id(key, fw);
      core::PinholeCamera f = c;
      f.fx = number_at(value, "fx", fw);
      f.fy = number_at(value, "fy", fw);
      f.cx = number_at(value, "cx", fw);
      f.cy = number_at(value, "cy", fw);
      f.check(fw);
      in.per_frame[id] = f;
    }
  }
  return in;
}

void check_size(const std::filesystem::path& path, int w, int h, const core::PinholeCamera& cam) {
  if (w != cam.width || h != cam.height)
    core::throw_input_error("{}: image is {}x{}, intrinsics.json says {}x{}", path.string(), w, h, cam.width,
                            cam.height);
}

}  // namespace

std::string frame_file_name(int64_t id, const std::string& ext) { return fmt::format("{:010d}.{}", id, ext); }

ReconInput read_recon_input(const std::filesystem::path& dir, const ReadInputOptions& options) {
  if (!std::filesystem::is_directory(dir))
    core::throw_input_error("{}: reconstruction input folder does not exist", dir.string());
  ReconInput input;
  input.dir = dir;
  const auto poses_path = dir / "poses.json";
  core::require_exists(poses_path, "poses of the reconstruction input");
  const auto poses = core::read_poses_json(poses_path);
  if (poses.empty()) core::throw_input_error("{}: no frames", poses_path.string());
  {
    const json root = read_json(poses_path);
    if (root.contains("failed")) {
      if (!root["failed"].is_array()) core::throw_input_error("{}: 'failed' must be an array of ids", poses_path.string());
      for (const auto& f : root["failed"])
        input.failed.push_back(f.is_number_integer() ? f.get<int64_t>()
                                                     : core::parse_frame_id(f.dump(), poses_path.string() + ": failed"));
    }
  }
  const Intrinsics intr = read_intrinsics(dir / "intrinsics.json");
  const auto rgb_dir = dir / "rgb", mask_dir = dir / "mask", depth_dir = dir / "depth";
  if (!std::filesystem::is_directory(rgb_dir)) core::throw_input_error("{}: folder rgb/ is missing", dir.string());
  const bool masks = std::filesystem::is_directory(mask_dir);
  const bool depth = options.read_depth && std::filesystem::is_directory(depth_dir);

  std::vector<core::FramePose> chosen = poses;
  std::sort(chosen.begin(), chosen.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  if (options.max_frames > 0 && static_cast<int>(chosen.size()) > options.max_frames) {
    std::vector<core::FramePose> sub;
    const double step = static_cast<double>(chosen.size()) / options.max_frames;
    for (int k = 0; k < options.max_frames; ++k) sub.push_back(chosen[static_cast<size_t>(k * step)]);
    chosen = std::move(sub);
  }

  for (const auto& p : chosen) {
    ReconFrame f;
    f.id = p.id;
    const auto it = intr.per_frame.find(p.id);
    f.camera = it != intr.per_frame.end() ? it->second : intr.shared;
    f.world_from_cam = core::Rigid3d(p.world_from_cam.topLeftCorner<3, 3>(), p.world_from_cam.topRightCorner<3, 1>());
    const auto rgb_path = rgb_dir / frame_file_name(p.id, "png");
    core::require_exists(rgb_path, fmt::format("frame {} of poses.json", p.id));
    f.rgb = core::read_image_u8(rgb_path, 3);
    check_size(rgb_path, f.rgb.width, f.rgb.height, f.camera);
    if (masks) {
      const auto mask_path = mask_dir / frame_file_name(p.id, "png");
      core::require_exists(mask_path, fmt::format("mask of frame {}", p.id));
      const core::ImageU8 m = core::read_image_u8(mask_path, 1);
      check_size(mask_path, m.width, m.height, f.camera);
      f.mask.resize(m.data.size());
      for (size_t i = 0; i < m.data.size(); ++i) f.mask[i] = m.data[i] >= 128 ? 1 : 0;
    }
    if (depth) {
      const auto depth_path = depth_dir / frame_file_name(p.id, "exr");
      core::require_exists(depth_path, fmt::format("depth of frame {}", p.id));
      const core::ExrInfo info = core::read_exr_info(depth_path);
      const bool has_conf = std::any_of(info.channels.begin(), info.channels.end(),
                                        [](const auto& c) { return c.name == "confidence"; });
      std::vector<std::string> want = {"Z"};
      if (has_conf) want.push_back("confidence");
      core::ExrImage img = core::read_exr(depth_path, want);
      check_size(depth_path, img.width, img.height, f.camera);
      f.depth = std::move(img.planes[0]);
      for (float& d : f.depth)
        if (!std::isfinite(d) || d < 0) d = 0;
      if (has_conf) f.confidence = std::move(img.planes[1]);
    }
    input.frames.push_back(std::move(f));
  }
  return input;
}

}  // namespace host3r::recon
