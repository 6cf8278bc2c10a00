#include "infer/infer_outputs.h"

#include "core/io/exr.h"
#include "core/util/check.h"

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>

namespace host3r::infer {

namespace fs = core::fs;

using nlohmann::json;

ColoredPoints fuse_points(const InferResult& result, const std::vector<core::ImageU8>& images, double min_confidence,
                          int max_points) {
  std::vector<std::pair<int, int>> candidates;
  const int w = result.width;
  for (size_t f = 0; f < result.frames.size(); ++f) {
    const FrameResult& fr = result.frames[f];
    if (!fr.cam_from_world || fr.depth.empty()) continue;
    for (size_t p = 0; p < fr.depth.size(); ++p)
      if (fr.depth[p] > 0.0f && fr.confidence[p] > min_confidence)
        candidates.emplace_back(static_cast<int>(f), static_cast<int>(p));
  }
  ColoredPoints cloud;
  const size_t keep = max_points > 0 ? std::min(candidates.size(), static_cast<size_t>(max_points)) : candidates.size();
  const double step = keep > 0 ? static_cast<double>(candidates.size()) / keep : 1.0;
  for (size_t k = 0; k < keep; ++k) {
    const auto [f, p] = candidates[static_cast<size_t>(k * step)];
    const FrameResult& fr = result.frames[f];
    const core::PinholeCamera cam = result.camera(f);
    const Eigen::Vector3d x_cam = cam.unproject(Eigen::Vector2d(p % w, p / w), fr.depth[p]);
    const Eigen::Vector3d x = fr.cam_from_world->inverse() * x_cam;
    cloud.points.push_back(x.cast<float>());
    const core::ImageU8& img = images[f];
    const uint8_t* c = &img.data[static_cast<size_t>(p) * 3];
    cloud.colors.push_back({c[0], c[1], c[2]});
    cloud.source.emplace_back(f, p);
  }
  return cloud;
}

void write_point_ply(const fs::path& path, const ColoredPoints& cloud) {
  std::string out = fmt::format(
      "ply\nformat binary_little_endian 1.0\ncomment host3r infer fused point cloud\nelement vertex {}\n"
      "property float x\nproperty float y\nproperty float z\n"
      "property uchar red\nproperty uchar green\nproperty uchar blue\nend_header\n",
      cloud.points.size());
  const size_t header = out.size();
  out.resize(header + cloud.points.size() * 15);
  char* d = out.data() + header;
  for (size_t i = 0; i < cloud.points.size(); ++i, d += 15) {
    std::memcpy(d, cloud.points[i].data(), 12);
    std::memcpy(d + 12, cloud.colors[i].data(), 3);
  }
  core::write_file_atomic(path, std::string_view(out));
}

namespace {
// Appends bytes to the BIN chunk, 4-byte aligned, returning the bufferView index.
struct GlbBuilder {
  std::vector<uint8_t> bin;
  json views = json::array();
  json accessors = json::array();
  int add_view(const void* data, size_t bytes) {
    while (bin.size() % 4) bin.push_back(0);
    const size_t offset = bin.size();
    bin.resize(offset + bytes);
    std::memcpy(bin.data() + offset, data, bytes);
    views.push_back({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", bytes}});
    return static_cast<int>(views.size()) - 1;
  }
  int add_positions(const std::vector<Eigen::Vector3f>& p) {
    Eigen::Vector3f lo = p.front(), hi = p.front();
    for (const auto& x : p) {
      lo = lo.cwiseMin(x);
      hi = hi.cwiseMax(x);
    }
    const int view = add_view(p.data(), p.size() * sizeof(Eigen::Vector3f));
    accessors.push_back({{"bufferView", view}, {"componentType", 5126}, {"count", p.size()}, {"type", "VEC3"},
                         {"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}});
    return static_cast<int>(accessors.size()) - 1;
  }
  int add_colors(const std::vector<std::array<uint8_t, 4>>& c) {
    const int view = add_view(c.data(), c.size() * 4);
    accessors.push_back({{"bufferView", view}, {"componentType", 5121}, {"normalized", true}, {"count", c.size()},
                         {"type", "VEC4"}});
    return static_cast<int>(accessors.size()) - 1;
  }
};

void append_u32(std::vector<uint8_t>& out, uint32_t v) {
  for (int k = 0; k < 4; ++k) out.push_back(static_cast<uint8_t>(v >> (8 * k)));
}
}  // namespace

void write_scene_glb(const fs::path& path, const ColoredPoints& cloud, const std::vector<GlbCamera>& cameras,
                     double frustum_depth) {
  GlbBuilder b;
  json nodes = json::array(), meshes = json::array(), gl_cameras = json::array(), scene_nodes = json::array();
  if (!cloud.points.empty()) {
    std::vector<std::array<uint8_t, 4>> rgba;
    for (const auto& c : cloud.colors) rgba.push_back({c[0], c[1], c[2], 255});
    const int pos = b.add_positions(cloud.points);
    const int col = b.add_colors(rgba);
    meshes.push_back({{"name", "points"},
                      {"primitives", json::array({{{"attributes", {{"POSITION", pos}, {"COLOR_0", col}}}, {"mode", 0}}})}});
    nodes.push_back({{"name", "points"}, {"mesh", 0}});
  }
  if (!cameras.empty()) {
    std::vector<Eigen::Vector3f> lines;
    std::vector<std::array<uint8_t, 4>> colors;
    for (size_t k = 0; k < cameras.size(); ++k) {
      const core::PinholeCamera& c = cameras[k].camera;
      const Eigen::Vector2d corners_px[4] = {{-0.5, -0.5}, {c.width - 0.5, -0.5}, {c.width - 0.5, c.height - 0.5},
                                             {-0.5, c.height - 0.5}};
      Eigen::Vector3f corner[4];
      for (int q = 0; q < 4; ++q) corner[q] = (cameras[k].world_from_cam * c.unproject(corners_px[q], frustum_depth)).cast<float>();
      const Eigen::Vector3f apex = cameras[k].world_from_cam.translation.cast<float>();
      for (int q = 0; q < 4; ++q) {
        lines.insert(lines.end(), {apex, corner[q], corner[q], corner[(q + 1) % 4]});
      }
      const std::array<uint8_t, 4> col = k == 0 ? std::array<uint8_t, 4>{230, 40, 40, 255}
                                                : std::array<uint8_t, 4>{40, 90, 230, 255};
      colors.insert(colors.end(), 16, col);
    }
    const int pos = b.add_positions(lines);
    const int col = b.add_colors(colors);
    meshes.push_back({{"name", "camera_frusta"},
                      {"primitives", json::array({{{"attributes", {{"POSITION", pos}, {"COLOR_0", col}}}, {"mode", 1}}})}});
    nodes.push_back({{"name", "camera_frusta"}, {"mesh", static_cast<int>(meshes.size()) - 1}});
    for (size_t k = 0; k < cameras.size(); ++k) {
      const core::PinholeCamera& c = cameras[k].camera;
      gl_cameras.push_back({{"type", "perspective"},
                            {"perspective",
                             {{"yfov", 2.0 * std::atan(0.5 * c.height / c.fy)},
                              {"aspectRatio", static_cast<double>(c.width) / c.height},
                              {"znear", std::max(1e-6, 0.01 * frustum_depth)}}}});
      Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
      m.topLeftCorner<3, 3>() = cameras[k].world_from_cam.rotation;
      m.topRightCorner<3, 1>() = cameras[k].world_from_cam.translation;
      m = m * Eigen::Vector4d(1, -1, -1, 1).asDiagonal();
      json mat = json::array();
      for (int col = 0; col < 4; ++col)
        for (int row = 0; row < 4; ++row) mat.push_back(m(row, col));
      nodes.push_back({{"name", fmt::format("camera_{}", k)}, {"camera", k}, {"matrix", mat}});
    }
  }
  for (size_t k = 0; k < nodes.size(); ++k) scene_nodes.push_back(k);
  json doc = {{"asset", {{"version", "2.0"}, {"generator", "host3r infer"}}},
              {"scene", 0},
              {"scenes", json::array({{{"nodes", scene_nodes}}})},
              {"nodes", nodes}};
  if (!meshes.empty()) doc["meshes"] = meshes;
  if (!gl_cameras.empty()) doc["cameras"] = gl_cameras;
  while (b.bin.size() % 4) b.bin.push_back(0);
  if (!b.bin.empty()) {
    doc["buffers"] = json::array({{{"byteLength", b.bin.size()}}});
    doc["bufferViews"] = b.views;
    doc["accessors"] = b.accessors;
  }
  std::string text = doc.dump();
  while (text.size() % 4) text.push_back(' ');
  std::vector<uint8_t> out;
  const size_t total = 12 + 8 + text.size() + (b.bin.empty() ? 0 : 8 + b.bin.size());
  append_u32(out, 0x46546C67u);
  append_u32(out, 2);
  append_u32(out, static_cast<uint32_t>(total));
  append_u32(out, static_cast<uint32_t>(text.size()));
  append_u32(out, 0x4E4F534Au);
  out.insert(out.end(), text.begin(), text.end());
  if (!b.bin.empty()) {
    append_u32(out, static_cast<uint32_t>(b.bin.size()));
    append_u32(out, 0x004E4942u);
    out.insert(out.end(), b.bin.begin(), b.bin.end());
  }
  core::write_file_atomic(path, std::span<const uint8_t>(out));
}

namespace {
json matrix_rows(const Eigen::Matrix4d& m) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2), m(r, 3)});
  return rows;
}
Eigen::Matrix4d to_matrix(const core::Rigid3d& t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = t.rotation;
  m.topRightCorner<3, 1>() = t.translation;
  return m;
}
json pose_json(const core::Rigid3d& t) {
  const Eigen::Quaterniond q(t.rotation);
  return {{"qw", q.w()}, {"qx", q.x()}, {"qy", q.y()}, {"qz", q.z()},
          {"t", {t.translation.x(), t.translation.y(), t.translation.z()}}};
}
json directed_json(const DirectedPnp& d) {
  json j = {{"ok", d.ok}, {"correspondences", d.num_correspondences}, {"inliers", d.num_inliers},
            {"mean_confidence", d.mean_confidence}};
  if (d.ok) j["cam_b_from_cam_a"] = pose_json(d.cam_b_from_cam_a);
  if (d.ok) j["pose_from"] = relative_pose_name(d.pose_from);
  if (!d.procrustes_failure.empty()) j["procrustes_failure"] = d.procrustes_failure;
  if (const auto& r = d.photometric) {
    json p = {{"ok", r->ok}, {"change_deg", r->change_deg}, {"pixels", r->pixels}, {"cost_before", r->cost_before},
              {"cost_after", r->cost_after}};
    if (!r->ok) p["failure"] = r->failure;
    j["photometric"] = p;
  }
  if (!d.ok) j["failure"] = d.failure;
  return j;
}
std::string frame_name(int64_t id) { return fmt::format("{:010d}", id); }
}  // namespace

void write_infer_outputs(const fs::path& out, const std::vector<int64_t>& ids, const std::vector<core::ImageU8>& images,
                         const std::vector<core::ImageU8>& masks, const InferResult& result,
                         const InferOutputOptions& options) {
  const int n = static_cast<int>(ids.size());
  HOST3R_CHECK(static_cast<int>(result.frames.size()) == n && static_cast<int>(images.size()) == n);
  const int w = result.width, h = result.height;
  for (const char* sub : {"rgb", "mask", "depth", "colmap"}) core::ensure_directory(out / sub);
  for (int f = 0; f < n; ++f) {
    core::write_image(out / "rgb" / (frame_name(ids[f]) + ".png"), images[f]);
    core::ImageU8 m = masks.empty() || masks[f].empty() ? core::ImageU8(w, h, 1, 255) : masks[f];
    core::write_image(out / "mask" / (frame_name(ids[f]) + ".png"), m);
    const FrameResult& fr = result.frames[f];
    if (fr.cam_from_world && !fr.depth.empty()) {
      core::ExrImage exr(w, h);
      exr.add("Z", fr.depth);
      exr.add("confidence", fr.confidence);
      core::write_exr(out / "depth" / (frame_name(ids[f]) + ".exr"), exr);
    }
  }

  // poses.json + intrinsics.json
  json frames = json::array(), failed = json::array(), per_frame = json::object();
  std::vector<double> focals;
  for (int f = 0; f < n; ++f) {
    const FrameResult& fr = result.frames[f];
    if (!fr.cam_from_world) {
      failed.push_back(ids[f]);
      continue;
    }
    frames.push_back({{"id", ids[f]},
                      {"world_from_cam", matrix_rows(to_matrix(fr.cam_from_world->inverse()))},
                      {"focal", fr.focal},
                      {"depth", !fr.depth.empty()}});
    focals.push_back(fr.focal);
    per_frame[std::to_string(ids[f])] = {{"fx", fr.focal}, {"fy", fr.focal}, {"cx", result.principal_point.x()},
                                         {"cy", result.principal_point.y()}};
  }
  const bool per_edge = result.translation_scale == TranslationScale::kPerEdge && !result.global.translation_fallback;
  const std::string world = fmt::format(
      "camera frame of the first posed frame; scale arbitrary ({})",
      per_edge ? "translation averaging with a free scale per edge"
               : "the pairs' translations at their measured scale, in the network's units");
  json poses = {{"format", "host3r.poses"}, {"convention", "opencv"}, {"world", world},
                {"frames", frames}, {"failed", failed}};
  core::write_file_atomic(out / "poses.json", std::string_view(poses.dump(2)));
  std::sort(focals.begin(), focals.end());
  const double fmed = focals.empty() ? 0.0 : focals[focals.size() / 2];
  const double cx = result.principal_point.x(), cy = result.principal_point.y();
  json intr = {{"width", w}, {"height", h}, {"fx", fmed}, {"fy", fmed}, {"cx", cx}, {"cy", cy},
               {"K", {{fmed, 0.0, cx}, {0.0, fmed, cy}, {0.0, 0.0, 1.0}}},
               {"principal_point_convention", "pixel centres at integer coordinates (core/geometry/camera.h)"},
               {"frames", per_frame}};
  core::write_file_atomic(out / "intrinsics.json", std::string_view(intr.dump(2)));

  // edges.json
  json edges = json::array();
  for (const EdgeRecord& r : result.edges) {
    const char* used = r.used_mean ? "mean" : r.backward_preferred ? "backward" : "forward";
    json e = {{"i", ids[r.i]}, {"j", ids[r.j]}, {"kept", r.kept}, {"forward", directed_json(r.forward)},
              {"backward", directed_json(r.backward)}, {"direction_used", used},
              {"inliers", r.edge.num_inliers}, {"inlier_ratio", r.edge.inlier_ratio},
              {"mean_confidence", r.edge.mean_confidence}, {"weight", r.edge.weight}};
    if (r.drop_reason.empty() || r.kept) e["cam_i_from_cam_j"] = pose_json(r.edge.cam_i_from_cam_j);
    if (!r.kept) e["drop_reason"] = r.drop_reason;
    e["chosen_by"] = r.chosen_by;
    if (r.kept) {
      e["scale"] = r.scale;
      e["rotation_residual_deg"] = r.rotation_residual_deg;
      e["translation_residual"] = r.translation_residual;
    }
    edges.push_back(std::move(e));
  }
  core::write_file_atomic(out / "edges.json",
                          std::string_view(json({{"format", "host3r.edges"}, {"edges", edges}}).dump(1)));

  // Point cloud, GLB, COLMAP.
  const ColoredPoints cloud = fuse_points(result, images, options.min_confidence, options.max_points);
  write_point_ply(out / "points.ply", cloud);
  std::vector<GlbCamera> cams;
  double spread = 0.0;
  Eigen::Vector3d first_centre = Eigen::Vector3d::Zero();
  for (int f = 0; f < n; ++f) {
    if (!result.frames[f].cam_from_world) continue;
    cams.push_back({result.frames[f].cam_from_world->inverse(), result.camera(f)});
    if (cams.size() == 1) first_centre = cams.back().world_from_cam.translation;
    spread = std::max(spread, (cams.back().world_from_cam.translation - first_centre).norm());
  }
  write_scene_glb(out / "scene.glb", cloud, cams, spread > 0.0 ? 0.1 * spread : 0.05);

  bool shared = true;
  for (double f : focals) shared = shared && f == focals.front();
  std::string cameras = "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  std::string images_txt = "# Image list with two lines of data per image:\n"
                           "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n";
  std::string points = "# 3D point list with one line of data per point:\n"
                       "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n";
  std::vector<std::vector<std::pair<int, int>>> obs(n);  // per frame: (pixel, point3D id)
  const size_t ncol = std::min(cloud.points.size(), static_cast<size_t>(std::max(0, options.max_colmap_points)));
  const double step = ncol > 0 ? static_cast<double>(cloud.points.size()) / ncol : 1.0;
  std::vector<std::pair<size_t, int>> point_obs;  // cloud index, 2-D index
  for (size_t k = 0; k < ncol; ++k) {
    const size_t c = static_cast<size_t>(k * step);
    const auto [f, p] = cloud.source[c];
    obs[f].emplace_back(p, static_cast<int>(k) + 1);
    point_obs.emplace_back(c, static_cast<int>(obs[f].size()) - 1);
  }
  int camera_id = 0;
  for (int f = 0; f < n; ++f) {
    const FrameResult& fr = result.frames[f];
    if (!fr.cam_from_world) continue;
    if (!shared || camera_id == 0) {
      ++camera_id;
      cameras += fmt::format("{} PINHOLE {} {} {:.9g} {:.9g} {:.9g} {:.9g}\n", camera_id, w, h, fr.focal, fr.focal,
                             cx + 0.5, cy + 0.5);
    }
    const Eigen::Quaterniond q(fr.cam_from_world->rotation);
    const Eigen::Vector3d& t = fr.cam_from_world->translation;
    images_txt += fmt::format("{} {:.12g} {:.12g} {:.12g} {:.12g} {:.12g} {:.12g} {:.12g} {} rgb/{}.png\n", f + 1, q.w(),
                              q.x(), q.y(), q.z(), t.x(), t.y(), t.z(), camera_id, frame_name(ids[f]));
    std::string line;
    for (const auto& [p, pid] : obs[f])
      line += fmt::format("{}{:.2f} {:.2f} {}", line.empty() ? "" : " ", p % w + 0.5, p / w + 0.5, pid);
    images_txt += line + "\n";
  }
  for (size_t k = 0; k < point_obs.size(); ++k) {
    const auto [c, idx] = point_obs[k];
    const Eigen::Vector3f& x = cloud.points[c];
    const auto& col = cloud.colors[c];
    points += fmt::format("{} {:.7g} {:.7g} {:.7g} {} {} {} 0 {} {}\n", k + 1, x.x(), x.y(), x.z(), col[0], col[1],
                          col[2], cloud.source[c].first + 1, idx);
  }
  core::write_file_atomic(out / "colmap" / "cameras.txt", std::string_view(cameras));
  core::write_file_atomic(out / "colmap" / "images.txt", std::string_view(images_txt));
  core::write_file_atomic(out / "colmap" / "points3D.txt", std::string_view(points));
}

}  // namespace host3r::infer
