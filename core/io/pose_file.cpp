#include "core/io/json.h"
#include "core/io/pose_file.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <set>

#include "core/geometry/rigid3.h"
#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::core {

using nlohmann::json;

int64_t parse_frame_id(const std::string& text, const std::string& what) {
  int64_t value = -1;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end || value < 0) {
    core::throw_input_error("{}: frame id '{}' is not a non-negative decimal integer", what, text);
  }
  return value;
}

namespace {

Eigen::Matrix4d parse_matrix(const json& j, const std::string& what) {
  Eigen::Matrix4d m;
  if (j.is_array() && j.size() == 4 && j[0].is_array()) {
    for (int r = 0; r < 4; ++r) {
      if (!j[r].is_array() || j[r].size() != 4) {
        core::throw_input_error("{}: row {} must be an array of 4 numbers, got {}", what, r, j[r].dump());
      }
      for (int c = 0; c < 4; ++c) {
        if (!j[r][c].is_number()) core::throw_input_error("{}: entry ({}, {}) is not a number", what, r, c);
        m(r, c) = j[r][c].get<double>();
      }
    }
  } else if (j.is_array() && j.size() == 16) {
    for (int k = 0; k < 16; ++k) {
      if (!j[k].is_number()) core::throw_input_error("{}: entry {} is not a number", what, k);
      m(k / 4, k % 4) = j[k].get<double>();
    }
  } else {
    core::throw_input_error("{}: expected a 4x4 matrix (4 rows of 4 numbers, or 16 numbers), got {}", what,
                            j.dump().substr(0, 80));
  }
  return rigid3_nearest_from_matrix(m, what).matrix();
}

}  // namespace

std::vector<FramePose> parse_poses_json(const std::string& text, const std::string& source) {
  const json root = parse_json(text, source);
  if (!root.is_object()) core::throw_input_error("{}: expected a JSON object with key 'frames'", source);
  if (root.contains("format") && root["format"] != "host3r.poses") {
    core::throw_input_error("{}: 'format' is {}, expected \"host3r.poses\"", source, root["format"].dump());
  }
  if (root.contains("convention") && root["convention"] != "opencv") {
    core::throw_input_error("{}: 'convention' is {}, expected \"opencv\"", source, root["convention"].dump());
  }
  if (!root.contains("frames") || !root["frames"].is_array()) {
    core::throw_input_error("{}: missing array 'frames'", source);
  }
  std::vector<FramePose> poses;
  std::set<int64_t> seen;
  const json& frames = root["frames"];
  for (size_t k = 0; k < frames.size(); ++k) {
    const json& f = frames[k];
    const std::string where = fmt::format("{}: frames[{}]", source, k);
    if (!f.is_object() || !f.contains("id")) core::throw_input_error("{}: missing 'id'", where);
    FramePose p;
    if (f["id"].is_number_integer()) {
      p.id = f["id"].get<int64_t>();
      if (p.id < 0) core::throw_input_error("{}: 'id' is {}, expected >= 0", where, p.id);
    } else if (f["id"].is_string()) {
      p.id = parse_frame_id(f["id"].get<std::string>(), where);
    } else {
      core::throw_input_error("{}: 'id' must be an integer or a string of digits, got {}", where, f["id"].dump());
    }
    const bool has_w = f.contains("world_from_cam");
    const bool has_c = f.contains("cam_from_obj");
    if (has_w == has_c) {
      core::throw_input_error("{}: expected exactly one of 'world_from_cam' and 'cam_from_obj'", where);
    }
    if (has_w) {
      p.world_from_cam = parse_matrix(f["world_from_cam"], where + ".world_from_cam");
    } else {
      const Eigen::Matrix4d c = parse_matrix(f["cam_from_obj"], where + ".cam_from_obj");
      p.world_from_cam = Eigen::Matrix4d::Identity();
      p.world_from_cam = core::Rigid3d::from_matrix(c).inverse().matrix();
    }
    if (!seen.insert(p.id).second) core::throw_input_error("{}: duplicate frame id {}", where, p.id);
    poses.push_back(p);
  }
  return poses;
}

std::vector<FramePose> read_poses_json(const std::filesystem::path& path) {
  return parse_poses_json(core::read_file_text(path), path.string());
}

void write_poses_json(const std::filesystem::path& path, const std::vector<FramePose>& poses) {
  json frames = json::array();
  for (const auto& p : poses) {
    json m = json::array();
    for (int r = 0; r < 4; ++r) m.push_back({p.world_from_cam(r, 0), p.world_from_cam(r, 1), p.world_from_cam(r, 2),
                                             p.world_from_cam(r, 3)});
    frames.push_back({{"id", p.id}, {"world_from_cam", m}});
  }
  const json root = {{"format", "host3r.poses"}, {"convention", "opencv"}, {"frames", frames}};
  core::write_file_atomic(path, root.dump(1) + "\n");
}

}  // namespace host3r::core
