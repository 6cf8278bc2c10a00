#include "datagen/mv_sequence.h"

#include <fmt/format.h>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include <cmath>
#include <numbers>

#include "core/geometry/angles.h"
#include "core/io/config.h"
#include "core/io/exr.h"
#include "core/io/image.h"
#include "core/io/mesh_io.h"
#include "core/util/fs.h"
#include "core/util/timer.h"
#include "core/io/pose_file.h"
#include "render/renderer.h"

namespace host3r::datagen {

namespace fs = std::filesystem;

Eigen::Matrix4d sequence_cam_from_object(const MvSequenceOptions& o, const Eigen::Vector3d& centroid_object, int frame) {
  const double phase = double(frame) / double(o.frames);
  const double theta = 2.0 * std::numbers::pi * o.turns * phase;
  const double tilt = o.tilt_deg * core::kRadPerDeg + o.wobble_deg * core::kRadPerDeg * std::sin(2.0 * std::numbers::pi * phase);
  // Camera up is -y; the axis leans towards the camera (about x) by the tilt.
  const Eigen::Vector3d axis = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()) * Eigen::Vector3d(0, -1, 0);
  const Eigen::Matrix3d r = Eigen::AngleAxisd(theta, axis).toRotationMatrix();
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = r;
  m.topRightCorner<3, 1>() = Eigen::Vector3d(0, 0, o.distance_m) - r * centroid_object;
  return m;
}

MvSequenceReport write_mv_sequence(const MvSceneGenerator& generator, render::Renderer& renderer, const fs::path& dir) {
  core::Timer timer;
  const MvObmanOptions& options = generator.options();
  const MvSequenceOptions& so = options.sequence;
  so.check();
  MvSceneSpec spec;
  for (int attempt = 0; attempt < options.rejection.max_scene_attempts; ++attempt) {
    spec = generator.sample_spec(so.scene, attempt);
    if (spec.grasp.valid || !options.rejection.require_valid_grasp) break;
  }
  spec.has_forearm = false;
  spec.world_from_object = Eigen::Matrix4d::Identity();  // world = object frame
  spec.world_from_hand = spec.grasp.object_from_hand;
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  const core::TriangleMesh ho = hand_object_mesh(spec);
  for (const auto& v : ho.vertices) centroid += v.cast<double>();
  centroid /= double(ho.vertices.size());

  for (const char* sub : {"rgb", "mask", "labels", "depth", "icp_res", "gt_mesh/ho", "gt_mesh/obj_mesh"})
    core::ensure_directory(dir / sub);
  core::PinholeCamera cam = core::PinholeCamera::from_fov_x(so.resolution[0], so.resolution[1], core::deg_to_rad(so.fov_deg));

  MvSceneGenerator::Uploaded up;
  const render::Scene scene = generator.make_render_scene(renderer, spec, up);
  std::vector<render::View> views;
  std::vector<core::FramePose> poses;
  for (int t = 0; t < so.frames; ++t) {
    const Eigen::Matrix4d cam_from_object = sequence_cam_from_object(so, centroid, t);
    views.push_back(render::View{cam, cam_from_object, std::nullopt});
    poses.push_back(core::FramePose{t, cam_from_object.inverse()});
  }
  const int w = cam.width, h = cam.height;
  renderer.render_batch(scene, views, render::Outputs{}, [&](size_t t, render::RenderedView&& r) {
    const std::string id = fmt::format("{:010d}", t);
    core::ImageU8 rgb(w, h, 3);
    rgb.data = std::move(r.rgb);
    core::write_image(dir / "rgb" / (id + ".png"), rgb);
    core::ImageU8 labels(w, h, 1), mask(w, h, 1);
    labels.data = r.mask;
    for (size_t p = 0; p < r.mask.size(); ++p) mask.data[p] = r.mask[p] != 0 ? 255 : 0;
    core::write_image(dir / "labels" / (id + ".png"), labels);
    core::write_image(dir / "mask" / (id + ".png"), mask);
    core::write_depth_exr(dir / "depth" / (id + ".exr"), w, h, r.depth);
    const Eigen::Matrix4d& obj_from_cam = poses[t].world_from_cam;
    std::string text;
    for (int i = 0; i < 4; ++i)
      text += fmt::format("{:.17g} {:.17g} {:.17g} {:.17g}\n", obj_from_cam(i, 0), obj_from_cam(i, 1), obj_from_cam(i, 2),
                          obj_from_cam(i, 3));
    core::ensure_directory(dir / "icp_res" / id);
    core::write_file_atomic(dir / "icp_res" / id / "f_trans.txt", text);
  });
  MvSceneGenerator::release(renderer, up);

  core::write_poses_json(dir / "poses.json", poses);
  const Eigen::Matrix3d k = cam.K();
  nlohmann::json intr = {{"width", w}, {"height", h}, {"fx", cam.fx}, {"fy", cam.fy}, {"cx", cam.cx}, {"cy", cam.cy},
                         {"K", {{k(0, 0), k(0, 1), k(0, 2)}, {k(1, 0), k(1, 1), k(1, 2)}, {k(2, 0), k(2, 1), k(2, 2)}}}};
  core::write_file_atomic(dir / "intrinsics.json", intr.dump(2) + "\n");
  core::save_mesh(dir / "gt_mesh" / "ho" / "homesh.obj", ho);
  core::save_mesh(dir / "gt_mesh" / "ho" / "homesh.ply", ho);
  core::TriangleMesh obj = spec.object;
  core::save_mesh(dir / "gt_mesh" / "obj_mesh" / "objmesh.obj", obj);
  std::vector<double> ofh(16);
  for (int i = 0; i < 16; ++i) ofh[size_t(i)] = spec.grasp.object_from_hand(i / 4, i % 4);
  const nlohmann::json meta = {{"format", "host3r.mv_obman.sequence"},
                               {"seed", options.seed},
                               {"scene", so.scene},
                               {"attempt", spec.attempt},
                               {"category", spec.category},
                               {"object_name", spec.object_name},
                               {"grasp_valid", spec.grasp.valid},
                               {"object_from_hand", ofh},
                               {"options", core::config_to_yaml(options)}};
  core::write_file_atomic(dir / "sequence.json", meta.dump(2) + "\n");
  return MvSequenceReport{so.frames, timer.seconds(), spec.category, spec.object_name};
}

}  // namespace host3r::datagen
