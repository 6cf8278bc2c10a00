#include "eval/synthetic.h"

#include <nlohmann/json.hpp>

#include <algorithm>

#include "core/io/json.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "eval/showme.h"

namespace host3r::eval {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kSequenceFormat = "host3r.mv_obman.sequence";

json read_json(const fs::path& path) {
  core::require_exists(path, "JSON file");
  return core::read_json_file(path);
}

double positive_number(const json& j, const char* key, const fs::path& path) {
  if (!j.contains(key) || !j[key].is_number()) core::throw_input_error("{}: key '{}' missing or not a number", path.string(), key);
  const double v = j[key].get<double>();
  if (!(v > 0)) core::throw_input_error("{}: '{}' is {}, expected > 0", path.string(), key, v);
  return v;
}

}  // namespace

bool is_synthetic_sequence(const fs::path& dir) {
  const fs::path meta = dir / "sequence.json";
  if (!fs::is_regular_file(meta)) return false;
  const json j = read_json(meta);
  return j.is_object() && j.value("format", "") == kSequenceFormat;
}

GtSequence read_synthetic_sequence(const fs::path& dir) {
  core::require_exists(dir, "synthetic sequence folder");
  const fs::path meta = dir / "sequence.json";
  const json m = read_json(meta);
  if (!m.is_object() || m.value("format", "") != kSequenceFormat) {
    core::throw_input_error("{}: 'format' is {}, expected \"{}\"", meta.string(),
                            m.is_object() && m.contains("format") ? m["format"].dump() : "missing", kSequenceFormat);
  }
  GtSequence seq;
  seq.dir = dir;
  seq.name = dir.filename().string();
  if (seq.name.empty()) seq.name = dir.parent_path().filename().string();
  seq.layout = GtLayout::kSynthetic;
  seq.mesh_in_showme_units = false;

  const fs::path intr = dir / "intrinsics.json";
  const json k = read_json(intr);
  if (!k.is_object()) core::throw_input_error("{}: expected a JSON object", intr.string());
  seq.intrinsics.width = static_cast<int>(positive_number(k, "width", intr));
  seq.intrinsics.height = static_cast<int>(positive_number(k, "height", intr));
  seq.intrinsics.fx = positive_number(k, "fx", intr);
  seq.intrinsics.fy = positive_number(k, "fy", intr);
  seq.intrinsics.cx = positive_number(k, "cx", intr);
  seq.intrinsics.cy = positive_number(k, "cy", intr);

  seq.gt_poses = core::read_poses_json(dir / "poses.json");
  if (seq.gt_poses.empty()) core::throw_input_error("{}: no frames", (dir / "poses.json").string());
  std::sort(seq.gt_poses.begin(), seq.gt_poses.end(), [](const core::FramePose& a, const core::FramePose& b) { return a.id < b.id; });

  if (fs::is_directory(dir / "rgb")) {
    for (const auto& e : fs::directory_iterator(dir / "rgb")) {
      const std::string stem = e.path().stem().string();
      if (e.path().extension() != ".png" || stem.size() != 10 ||
          !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; })) {
        continue;
      }
      seq.rgb_frames.push_back(core::parse_frame_id(stem, e.path().string()));
    }
    std::sort(seq.rgb_frames.begin(), seq.rgb_frames.end());
  }
  seq.ho_mesh_path = dir / "gt_mesh" / "ho" / "homesh.obj";
  return seq;
}

GtSequence read_gt_sequence(const fs::path& dir) {
  if (is_synthetic_sequence(dir)) return read_synthetic_sequence(dir);
  ShowmeSequence s = read_showme_sequence(dir);
  GtSequence g;
  g.name = s.id;
  g.dir = s.dir;
  g.layout = GtLayout::kShowme;
  g.intrinsics = {s.intrinsics.width, s.intrinsics.height, s.intrinsics.fx, s.intrinsics.fy, s.intrinsics.cx,
                  s.intrinsics.cy};
  g.rgb_frames = std::move(s.rgb_frames);
  g.gt_poses = std::move(s.gt_poses);
  g.ho_mesh_path = s.ho_mesh_path();
  g.mesh_in_showme_units = true;
  return g;
}

std::vector<std::string> list_gt_sequences(const fs::path& root) {
  std::vector<std::string> out = list_showme_sequences(root);  // synthetic folders have rgb/ too
  for (const auto& e : fs::directory_iterator(root)) {
    const std::string name = e.path().filename().string();
    if (e.is_directory() && is_synthetic_sequence(e.path()) && std::find(out.begin(), out.end(), name) == out.end()) {
      out.push_back(name);
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::optional<fs::path> resolve_estimate_poses(const std::string& arg) {
  if (arg == "-") return std::nullopt;
  const fs::path p(arg);
  core::require_exists(p, "estimated poses");
  if (!fs::is_directory(p)) return p;
  if (!fs::exists(p / "poses.json")) core::throw_input_error("{}: folder without poses.json (expected the 'host3r infer' layout)", arg);
  return p / "poses.json";
}

std::optional<fs::path> resolve_estimate_mesh(const std::string& arg) {
  if (arg == "-") return std::nullopt;
  const fs::path p(arg);
  core::require_exists(p, "estimated mesh");
  if (!fs::is_directory(p)) return p;
  for (const char* f : {"mesh.ply", "mesh.obj", "mesh.glb"}) {
    if (fs::exists(p / f)) return p / f;
  }
  core::throw_input_error("{}: folder without mesh.ply/.obj/.glb (expected the 'host3r recon' layout)", arg);
}

}  // namespace host3r::eval
