#include "eval/showme.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <sstream>

#include "core/io/json.h"
#include "core/geometry/rigid3.h"
#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::eval {

namespace fs = std::filesystem;

Eigen::Matrix3d ShowmeIntrinsics::k() const {
  Eigen::Matrix3d m;
  m << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return m;
}

namespace {

std::string frame_name(int64_t frame) { return fmt::format("{:010d}", frame); }

// Numeric stem of "<digits><suffix>", or nullopt.
std::optional<int64_t> numbered(const std::string& name, const std::string& suffix) {
  if (name.size() <= suffix.size() || !name.ends_with(suffix)) return std::nullopt;
  const std::string stem = name.substr(0, name.size() - suffix.size());
  if (!std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; })) return std::nullopt;
  return core::parse_frame_id(stem, name);
}

}  // namespace

fs::path ShowmeSequence::rgb_path(int64_t frame) const { return dir / "rgb" / (frame_name(frame) + ".png"); }
fs::path ShowmeSequence::depth_path(int64_t frame) const { return dir / "depth" / (frame_name(frame) + ".xyz.npz"); }
fs::path ShowmeSequence::pose_path(int64_t frame) const { return dir / "icp_res" / frame_name(frame) / "f_trans.txt"; }

Eigen::Matrix4d read_matrix4_text(const fs::path& path) {
  std::istringstream in(core::read_file_text(path));
  Eigen::Matrix4d m;
  for (int k = 0; k < 16; ++k) {
    if (!(in >> m(k / 4, k % 4))) {
      core::throw_input_error("{}: expected 16 numbers (a 4x4 matrix), could read only {}", path.string(), k);
    }
  }
  std::string extra;
  if (in >> extra) core::throw_input_error("{}: more than 16 numbers (expected a 4x4 matrix)", path.string());
  return core::rigid3_nearest_from_matrix(m, path.string()).matrix();
}

std::vector<std::string> list_showme_sequences(const fs::path& root) {
  core::require_exists(root, "SHOWMe root");
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(root)) {
    if (e.is_directory() && (fs::is_directory(e.path() / "icp_res") || fs::is_directory(e.path() / "rgb"))) {
      out.push_back(e.path().filename().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

ShowmeSequence read_showme_sequence(const fs::path& dir) {
  core::require_exists(dir, "SHOWMe sequence folder");
  ShowmeSequence seq;
  seq.dir = dir;
  seq.id = dir.filename().string();
  if (seq.id.empty()) seq.id = dir.parent_path().filename().string();
  const fs::path rgb = dir / "rgb", icp = dir / "icp_res";
  if (!fs::is_directory(rgb) && !fs::is_directory(icp)) {
    core::throw_input_error("{}: not a SHOWMe sequence (expected rgb/ or icp_res/ inside)", dir.string());
  }
  if (fs::is_directory(rgb)) {
    for (const auto& e : fs::directory_iterator(rgb)) {
      if (const auto id = numbered(e.path().filename().string(), ".png")) seq.rgb_frames.push_back(*id);
    }
    std::sort(seq.rgb_frames.begin(), seq.rgb_frames.end());
  }
  if (fs::is_directory(icp)) {
    for (const auto& e : fs::directory_iterator(icp)) {
      if (!e.is_directory()) continue;
      const auto id = numbered(e.path().filename().string(), "");
      if (!id || !fs::exists(e.path() / "f_trans.txt")) continue;
      seq.gt_poses.push_back({*id, read_matrix4_text(e.path() / "f_trans.txt")});
    }
    std::sort(seq.gt_poses.begin(), seq.gt_poses.end(), [](const core::FramePose& a, const core::FramePose& b) { return a.id < b.id; });
  }
  const fs::path reg = dir / "registration.json";
  if (fs::exists(reg)) {
    const nlohmann::json j = core::read_json_file(reg);
    if (!j.is_object() || !j.contains("object_pose")) core::throw_input_error("{}: missing key 'object_pose'", reg.string());
    const auto& p = j["object_pose"];
    Eigen::Matrix4d m;
    const bool nested = p.is_array() && p.size() == 4;
    const bool flat = p.is_array() && p.size() == 16;
    if (!nested && !flat) core::throw_input_error("{}: 'object_pose' must be a 4x4 matrix", reg.string());
    for (int k = 0; k < 16; ++k) {
      const auto& v = nested ? p[k / 4].at(k % 4) : p[k];
      if (!v.is_number()) core::throw_input_error("{}: 'object_pose' entry {} is not a number", reg.string(), k);
      m(k / 4, k % 4) = v.get<double>();
    }
    if (!m.allFinite()) core::throw_input_error("{}: 'object_pose' has non-finite entries", reg.string());
    seq.object_pose = m;  // kept as stored: the format does not promise a rigid transform
  }
  return seq;
}

double showme_mesh_scale(const core::TriangleMesh& mesh) {
  const auto box = core::bounds(mesh);
  if (!box.valid()) return 1.0;
  return box.extent().maxCoeff() > 1.0f ? 1e-3 : 1.0;
}

double showme_rescale_mesh(core::TriangleMesh& mesh) {
  const double s = showme_mesh_scale(mesh);
  if (s != 1.0) {
    for (auto& v : mesh.vertices) v *= static_cast<float>(s);
  }
  return s;
}

}  // namespace host3r::eval
