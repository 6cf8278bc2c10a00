#include "eval/ho3d.h"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <optional>

#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::eval {

namespace fs = std::filesystem;

namespace {

std::optional<int64_t> four_digit_id(const fs::path& p, std::initializer_list<const char*> exts) {
  const std::string ext = p.extension().string();
  if (std::none_of(exts.begin(), exts.end(), [&](const char* e) { return ext == e; })) return std::nullopt;
  const std::string stem = p.stem().string();
  if (stem.empty() || !std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return std::nullopt;
  }
  return parse_frame_id(stem, p.string());
}

void check_split(const std::string& split) {
  if (split != "train" && split != "evaluation") {
    core::throw_input_error("HO3D split '{}': expected 'train' or 'evaluation'", split);
  }
}

}  // namespace

std::vector<Ho3dFrame> list_ho3d_frames(const fs::path& root, const std::string& split, const std::string& sequence) {
  check_split(split);
  const fs::path dir = root / split / sequence;
  core::require_exists(dir, "HO3D sequence folder");
  if (!fs::is_directory(dir / "rgb")) core::throw_input_error("{}: missing rgb/ folder (HO3D layout)", dir.string());
  std::vector<Ho3dFrame> frames;
  for (const auto& e : fs::directory_iterator(dir / "rgb")) {
    const auto id = four_digit_id(e.path(), {".png", ".jpg"});
    if (!id) continue;
    const std::string name = fmt::format("{:04d}", *id);
    frames.push_back({*id, e.path(), dir / "depth" / (name + ".png"), dir / "meta" / (name + ".pkl")});
  }
  std::sort(frames.begin(), frames.end(), [](const Ho3dFrame& a, const Ho3dFrame& b) { return a.id < b.id; });
  for (size_t i = 1; i < frames.size(); ++i) {
    if (frames[i].id == frames[i - 1].id) {
      core::throw_input_error("{}: frame {} exists as both .png and .jpg", (dir / "rgb").string(), frames[i].id);
    }
  }
  return frames;
}

std::vector<std::string> list_ho3d_sequences(const fs::path& root, const std::string& split) {
  check_split(split);
  core::require_exists(root / split, "HO3D split folder");
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(root / split)) {
    if (e.is_directory() && fs::is_directory(e.path() / "rgb")) out.push_back(e.path().filename().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<float> decode_ho3d_depth(std::span<const uint8_t> pixels, int width, int height, int channels) {
  if (channels != 3 && channels != 4) {
    core::throw_input_error("HO3D depth image has {} channels, expected 3 (RGB) or 4 (RGBA)", channels);
  }
  const size_t n = static_cast<size_t>(width) * static_cast<size_t>(height);
  if (width <= 0 || height <= 0 || pixels.size() != n * static_cast<size_t>(channels)) {
    core::throw_input_error("HO3D depth image: {} bytes for {}x{}x{}, expected {}", pixels.size(), width, height,
                            channels, n * static_cast<size_t>(channels));
  }
  std::vector<float> depth(n);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* px = pixels.data() + i * static_cast<size_t>(channels);
    depth[i] = static_cast<float>((static_cast<double>(px[0]) + 256.0 * static_cast<double>(px[1])) * kHo3dDepthScale);
  }
  return depth;
}

Eigen::Matrix4d opengl_to_opencv(const Eigen::Matrix4d& cam_gl_from_x) {
  const Eigen::Matrix4d flip = Eigen::Vector4d(1, -1, -1, 1).asDiagonal();
  return flip * cam_gl_from_x;
}

Eigen::Matrix4d ho3d_cam_from_obj(const Ho3dMeta& meta) {
  Eigen::Matrix4d gl = Eigen::Matrix4d::Identity();
  const double angle = meta.obj_rot.norm();
  gl.topLeftCorner<3, 3>() =
      angle > 0 ? Eigen::AngleAxisd(angle, meta.obj_rot / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  gl.topRightCorner<3, 1>() = meta.obj_trans;
  return opengl_to_opencv(gl);
}

FramePose ho3d_gt_pose(int64_t frame, const Ho3dMeta& meta) {
  const Eigen::Matrix4d c = ho3d_cam_from_obj(meta);
  FramePose p;
  p.id = frame;
  p.world_from_cam.topLeftCorner<3, 3>() = c.topLeftCorner<3, 3>().transpose();
  p.world_from_cam.topRightCorner<3, 1>() = -c.topLeftCorner<3, 3>().transpose() * c.topRightCorner<3, 1>();
  return p;
}

fs::path ho3d_object_mesh_path(const fs::path& models_root, const std::string& obj_name) {
  return models_root / obj_name / "textured_simple.obj";
}

}  // namespace host3r::eval
