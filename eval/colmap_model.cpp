#include "eval/colmap_model.h"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <set>
#include <sstream>

#include "core/geometry/rigid3.h"
#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::eval {

namespace fs = std::filesystem;

namespace {

struct Line {
  size_t number = 0;  // 1-based, for messages
  std::string text;
};

// Non-comment lines; empty lines are kept because images.txt has an empty POINTS2D line for an
// image without observations.
std::vector<Line> model_lines(const fs::path& path) {
  core::require_exists(path, "COLMAP text model file");
  std::istringstream in(core::read_file_text(path));
  std::vector<Line> out;
  std::string s;
  for (size_t n = 1; std::getline(in, s); ++n) {
    if (!s.empty() && s.back() == '\r') s.pop_back();
    if (!s.empty() && s[0] == '#') continue;
    out.push_back({n, s});
  }
  return out;
}

bool blank(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c == ' ' || c == '\t'; });
}

}  // namespace

namespace {

// Index of cx in the parameters: 1 for the single-focal models, 2 for the two-focal ones.
size_t principal_index(const ColmapCamera& c) {
  static const std::set<std::string> one = {"SIMPLE_PINHOLE", "SIMPLE_RADIAL", "RADIAL", "SIMPLE_RADIAL_FISHEYE",
                                            "RADIAL_FISHEYE"};
  static const std::set<std::string> two = {"PINHOLE", "OPENCV", "FULL_OPENCV", "OPENCV_FISHEYE", "FOV",
                                            "THIN_PRISM_FISHEYE"};
  const size_t i = one.count(c.model) ? 1 : two.count(c.model) ? 2 : 0;
  if (i == 0 || c.params.size() < i + 2) {
    core::throw_input_error("COLMAP camera {}: model {} with {} parameters has no known focal/principal point layout",
                            c.id, c.model, c.params.size());
  }
  return i;
}

}  // namespace

double ColmapCamera::fx() const {
  principal_index(*this);  // validates the layout
  return params[0];
}
double ColmapCamera::fy() const { return params[principal_index(*this) - 1]; }
double ColmapCamera::cx() const { return params[principal_index(*this)]; }
double ColmapCamera::cy() const { return params[principal_index(*this) + 1]; }

Eigen::Matrix4d ColmapImage::cam_from_world() const {
  const Eigen::Quaterniond q(qvec[0], qvec[1], qvec[2], qvec[3]);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = q.normalized().toRotationMatrix();
  m.topRightCorner<3, 1>() = tvec;
  return m;
}

ColmapModel read_colmap_text_model(const fs::path& dir) {
  ColmapModel model;
  const fs::path cam_path = dir / "cameras.txt";
  for (const auto& l : model_lines(cam_path)) {
    if (blank(l.text)) continue;
    std::istringstream s(l.text);
    ColmapCamera c;
    if (!(s >> c.id >> c.model >> c.width >> c.height)) {
      core::throw_input_error("{}:{}: expected 'CAMERA_ID MODEL WIDTH HEIGHT PARAMS...', got '{}'", cam_path.string(),
                              l.number, l.text);
    }
    for (double v; s >> v;) c.params.push_back(v);
    if (!s.eof() || c.params.empty()) {
      core::throw_input_error("{}:{}: camera parameters are not numbers: '{}'", cam_path.string(), l.number, l.text);
    }
    if (!model.cameras.emplace(c.id, c).second) {
      core::throw_input_error("{}:{}: camera id {} appears twice", cam_path.string(), l.number, c.id);
    }
  }
  const fs::path img_path = dir / "images.txt";
  const auto lines = model_lines(img_path);
  for (size_t k = 0; k < lines.size(); ++k) {
    const Line& l = lines[k];
    if (blank(l.text)) continue;  // a trailing empty line
    std::istringstream s(l.text);
    ColmapImage im;
    if (!(s >> im.id >> im.qvec[0] >> im.qvec[1] >> im.qvec[2] >> im.qvec[3] >> im.tvec[0] >> im.tvec[1] >> im.tvec[2] >>
          im.camera_id >> im.name)) {
      core::throw_input_error("{}:{}: expected 'IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME', got '{}'", img_path.string(),
                              l.number, l.text);
    }
    if (!(im.qvec.norm() > 0.5 && im.qvec.norm() < 1.5)) {
      core::throw_input_error("{}:{}: quaternion norm {} is not ~1", img_path.string(), l.number, im.qvec.norm());
    }
    if (!model.cameras.count(im.camera_id)) {
      core::throw_input_error("{}:{}: image {} uses camera {}, which cameras.txt does not list", img_path.string(), l.number,
                              im.name, im.camera_id);
    }
    model.images.push_back(im);
    ++k;  // the POINTS2D line
  }
  const fs::path pts_path = dir / "points3D.txt";
  for (const auto& l : model_lines(pts_path)) {
    if (blank(l.text)) continue;
    std::istringstream s(l.text);
    int64_t id = 0;
    int r = 0, g = 0, b = 0;
    ColmapPoint p;
    if (!(s >> id >> p.xyz[0] >> p.xyz[1] >> p.xyz[2] >> r >> g >> b >> p.error) || r < 0 || r > 255 || g < 0 || g > 255 ||
        b < 0 || b > 255) {
      core::throw_input_error("{}:{}: expected 'POINT3D_ID X Y Z R G B ERROR TRACK...', got '{}'", pts_path.string(),
                              l.number, l.text);
    }
    p.rgb = {uint8_t(r), uint8_t(g), uint8_t(b)};
    model.points.push_back(p);
  }
  return model;
}

ColmapPoses colmap_frame_poses(const ColmapModel& model) {
  ColmapPoses out;
  for (const auto& im : model.images) {
    const std::string stem = fs::path(im.name).stem().string();
    const auto first = std::find_if(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; });
    const auto last = std::find_if(first, stem.end(), [](char c) { return c < '0' || c > '9'; });
    if (first == stem.end()) core::throw_input_error("COLMAP image '{}': no frame number in its name", im.name);
    const int64_t id = core::parse_frame_id(std::string(first, last), "COLMAP image " + im.name);
    if (out.camera_of.count(id)) core::throw_input_error("COLMAP model: two images with frame number {} ('{}')", id, im.name);
    out.camera_of[id] = im.camera_id;
    const Eigen::Matrix4d c = im.cam_from_world();
    core::FramePose p;
    p.id = id;
    p.world_from_cam = core::Rigid3d::from_matrix(c).inverse().matrix();
    out.poses.push_back(p);
  }
  std::sort(out.poses.begin(), out.poses.end(), [](const core::FramePose& a, const core::FramePose& b) { return a.id < b.id; });
  return out;
}

void write_points_ply(const fs::path& path, const std::vector<ColmapPoint>& points) {
  std::string text = fmt::format(
      "ply\nformat ascii 1.0\ncomment COLMAP sparse points (host3r eval colmap)\nelement vertex {}\n"
      "property float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nend_header\n",
      points.size());
  for (const auto& p : points) {
    text += fmt::format("{:.7g} {:.7g} {:.7g} {} {} {}\n", p.xyz[0], p.xyz[1], p.xyz[2], p.rgb[0], p.rgb[1], p.rgb[2]);
  }
  core::write_file_atomic(path, text);
}

}  // namespace host3r::eval
