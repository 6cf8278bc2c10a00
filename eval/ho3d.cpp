#include "eval/ho3d.h"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <optional>

#include "core/geometry/rigid3.h"
#include "core/io/image.h"
#include "core/io/pickle.h"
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
  return core::parse_frame_id(stem, p.string());
}

using PickleKind = core::PickleNode::Kind;

// The numbers of a pickled value: a numpy array (any numeric dtype), a list/tuple of numbers
// (nested lists flattened), or a single number. `shape` receives the array shape ({n} for lists).
std::vector<double> pickle_numbers(const core::PickleNode& node, const std::string& where, std::vector<int64_t>& shape) {
  if (auto arr = core::ndarray_from_pickle(node, where)) {
    shape = arr->shape;
    return arr->to_f64();
  }
  if (node.is(PickleKind::kFloat) || node.is(PickleKind::kInt)) {
    shape = {};
    return {node.is(PickleKind::kFloat) ? node.real : static_cast<double>(node.integer)};
  }
  if (node.is(PickleKind::kList) || node.is(PickleKind::kTuple)) {
    std::vector<double> out;
    for (const auto& item : node.items) {
      std::vector<int64_t> inner;
      const auto v = pickle_numbers(*item, where, inner);
      out.insert(out.end(), v.begin(), v.end());
    }
    shape = {static_cast<int64_t>(out.size())};
    return out;
  }
  core::throw_input_error("{}: a {}, expected a numpy array or numbers", where, node.kind_name());
}

std::string shape_text(const std::vector<int64_t>& shape) {
  return fmt::format("[{}]", fmt::join(shape, ","));
}

// The value of `key` as exactly `count` numbers (any shape with that many elements); nullopt
// when the key is absent or None.
std::optional<std::vector<double>> meta_numbers(const core::PickleNode& root, const char* key, size_t count,
                                                const std::string& source) {
  const core::PickleNode* v = root.get(key);
  if (!v || v->is(PickleKind::kNone)) return std::nullopt;
  std::vector<int64_t> shape;
  auto out = pickle_numbers(*v, fmt::format("{}: key '{}'", source, key), shape);
  if (count > 0 && out.size() != count) {
    core::throw_input_error("{}: key '{}' has {} numbers (shape {}), expected {}", source, key, out.size(),
                            shape_text(shape), count);
  }
  return out;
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

core::FramePose ho3d_gt_pose(int64_t frame, const Ho3dMeta& meta) {
  const Eigen::Matrix4d c = ho3d_cam_from_obj(meta);
  core::FramePose p;
  p.id = frame;
  p.world_from_cam = core::Rigid3d::from_matrix(c).inverse().matrix();
  return p;
}

Ho3dDepth read_ho3d_depth(const fs::path& png) {
  const core::ImageU8 img = core::read_image_u8(png);
  if (img.channels != 3 && img.channels != 4) {
    core::throw_input_error("{}: HO3D depth image has {} channels, expected 3 (RGB) or 4 (RGBA)", png.string(),
                            img.channels);
  }
  return {img.width, img.height, decode_ho3d_depth(img.data, img.width, img.height, img.channels)};
}

Ho3dMeta parse_ho3d_meta(std::span<const uint8_t> bytes, const std::string& source) {
  const core::PickleRef root = core::unpickle(bytes, source);
  if (!root->is(PickleKind::kDict)) core::throw_input_error("{}: the pickle is a {}, expected a dict", source, root->kind_name());
  Ho3dMeta m;
  const auto cam = meta_numbers(*root, "camMat", 9, source);
  if (!cam) core::throw_input_error("{}: key 'camMat' missing or None", source);
  for (int i = 0; i < 9; ++i) m.cam_mat(i / 3, i % 3) = (*cam)[static_cast<size_t>(i)];
  const auto rot = meta_numbers(*root, "objRot", 3, source);
  const auto trans = meta_numbers(*root, "objTrans", 3, source);
  if (rot && trans) {
    m.obj_rot = Eigen::Vector3d((*rot)[0], (*rot)[1], (*rot)[2]);
    m.obj_trans = Eigen::Vector3d((*trans)[0], (*trans)[1], (*trans)[2]);
    m.has_object_pose = true;
  }
  if (const core::PickleNode* name = root->get("objName"); name && !name->is(PickleKind::kNone)) {
    if (!name->is(PickleKind::kString) && !name->is(PickleKind::kBytes)) {
      core::throw_input_error("{}: key 'objName' is a {}, expected a string", source, name->kind_name());
    }
    m.obj_name = name->text;
  }
  if (auto v = meta_numbers(*root, "handPose", 48, source)) m.hand_pose = std::move(*v);
  if (auto v = meta_numbers(*root, "handBeta", 10, source)) m.hand_beta = std::move(*v);
  if (auto v = meta_numbers(*root, "handTrans", 3, source)) m.hand_trans = Eigen::Vector3d((*v)[0], (*v)[1], (*v)[2]);
  if (auto v = meta_numbers(*root, "handJoints3D", 0, source)) {
    if (v->size() % 3 != 0) {
      core::throw_input_error("{}: key 'handJoints3D' has {} numbers, expected K x 3", source, v->size());
    }
    for (size_t i = 0; i < v->size(); i += 3) m.hand_joints3d.emplace_back((*v)[i], (*v)[i + 1], (*v)[i + 2]);
  }
  return m;
}

Ho3dMeta read_ho3d_meta(const fs::path& pkl) {
  const auto bytes = core::read_file_bytes(pkl);
  return parse_ho3d_meta(bytes, pkl.string());
}

bool is_ho3d_sequence(const fs::path& dir) {
  if (!fs::is_directory(dir / "meta")) return false;
  for (const auto& e : fs::directory_iterator(dir / "meta")) {
    if (four_digit_id(e.path(), {".pkl"})) return true;
  }
  return false;
}

std::vector<core::FramePose> read_ho3d_gt_poses(const fs::path& dir) {
  core::require_exists(dir / "meta", "HO3D meta folder");
  std::vector<std::pair<int64_t, fs::path>> files;
  for (const auto& e : fs::directory_iterator(dir / "meta")) {
    if (const auto id = four_digit_id(e.path(), {".pkl"})) files.emplace_back(*id, e.path());
  }
  std::sort(files.begin(), files.end());
  std::vector<core::FramePose> poses;
  for (const auto& [id, path] : files) {
    const Ho3dMeta meta = read_ho3d_meta(path);
    if (meta.has_object_pose) poses.push_back(ho3d_gt_pose(id, meta));
  }
  if (poses.empty()) core::throw_input_error("{}: no meta/%04d.pkl with objRot and objTrans", dir.string());
  return poses;
}

fs::path ho3d_object_mesh_path(const fs::path& models_root, const std::string& obj_name) {
  return models_root / obj_name / "textured_simple.obj";
}

}  // namespace host3r::eval
