#include "render/preview.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "core/geometry/angles.h"
#include "core/io/exr.h"
#include "core/io/image.h"
#include "core/util/check.h"
#include "core/util/timer.h"
#include "render/renderer.h"

namespace host3r::render {
namespace {

Eigen::Vector3d axis(char up) {
  return up == 'x' ? Eigen::Vector3d::UnitX() : (up == 'y' ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitZ());
}

// OpenCV cam_from_world looking from eye at target with world `up` pointing up in the image.
Eigen::Matrix4d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d y = -up + up.dot(z) * z;
  if (y.norm() < 1e-9) y = z.unitOrthogonal();
  y.normalize();
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = y.cross(z).transpose();
  m.block<1, 3>(1, 0) = y.transpose();
  m.block<1, 3>(2, 0) = z.transpose();
  m.block<3, 1>(0, 3) = -(m.topLeftCorner<3, 3>() * eye);
  return m;
}

nlohmann::json row_major(const Eigen::Matrix4d& m) {
  nlohmann::json a = nlohmann::json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(m(r, c));
  return a;
}

}  // namespace

void PreviewOptions::check() const {
  if (width <= 0 || height <= 0) core::throw_input_error("render: image size {}x{}, expected positive", width, height);
  if (views < 1) core::throw_input_error("render: --views {}, expected >= 1", views);
  if (!fx_fy_cx_cy && !(fov_x_deg > 0 && fov_x_deg < 180)) {
    core::throw_input_error("render: --fov {}, expected in (0, 180) degrees", fov_x_deg);
  }
  if (up != 'x' && up != 'y' && up != 'z') core::throw_input_error("render: --up '{}', expected x, y or z", up);
  if (distance < 0) core::throw_input_error("render: --distance {}, expected >= 0 (0 = fit)", distance);
  if (msaa < 1) core::throw_input_error("render: --msaa {}, expected >= 1", msaa);
  if (!((background.array() >= 0).all() && (background.array() <= 1).all())) {
    core::throw_input_error("render: --background components must lie in [0, 1]");
  }
}

PreviewResult render_previews(const std::vector<core::TriangleMesh>& meshes, const std::vector<std::string>& names,
                              const PreviewOptions& options, const core::fs::path& out_dir) {
  options.check();
  HOST3R_CHECK(meshes.size() == names.size());
  if (meshes.empty()) core::throw_input_error("render: no mesh given");
  if (meshes.size() > 255) core::throw_input_error("render: {} meshes, at most 255 (8-bit mask)", meshes.size());
  core::Timer timer;
  core::ensure_directory(out_dir);

  RendererOptions ro;
  ro.context = options.context;
  ro.msaa_samples = options.msaa;
  Renderer renderer(ro);
  Scene scene;
  core::Aabb3f box;
  for (size_t i = 0; i < meshes.size(); ++i) {
    const MeshId id = renderer.add_mesh(meshes[i]);
    Instance inst;
    inst.mesh = id;
    inst.label = static_cast<uint16_t>(i + 1);
    inst.material.specular = 0.15f;
    inst.material.base_color = Eigen::Vector3f::Constant(0.8f);
    scene.instances.push_back(inst);
    const core::Aabb3f b = core::bounds(meshes[i]);
    box.min = box.min.cwiseMin(b.min);
    box.max = box.max.cwiseMax(b.max);
  }
  scene.background_color = options.background;
  const Eigen::Vector3d up = axis(options.up);
  // Sky-like environment (brighter from above) plus one key light.
  scene.lighting.sh = sh_constant(Eigen::Vector3f::Constant(0.35f));
  scene.lighting.sh[1 + (options.up == 'y' ? 0 : options.up == 'z' ? 1 : 2)] = Eigen::Vector3f::Constant(0.2f);
  const Eigen::Vector3d key = (up + Eigen::Vector3d(up.unitOrthogonal()) * 0.7).normalized();
  scene.lighting.lights = {Light{Light::Kind::kDirectional, key.cast<float>(), Eigen::Vector3f::Constant(0.5f)}};

  core::PinholeCamera camera;
  camera.width = options.width;
  camera.height = options.height;
  if (options.fx_fy_cx_cy) {
    camera.fx = (*options.fx_fy_cx_cy)[0];
    camera.fy = (*options.fx_fy_cx_cy)[1];
    camera.cx = (*options.fx_fy_cx_cy)[2];
    camera.cy = (*options.fx_fy_cx_cy)[3];
  } else {
    camera = core::PinholeCamera::from_fov_x(options.width, options.height, core::deg_to_rad(options.fov_x_deg));
  }
  camera.check("render camera");

  const Eigen::Vector3d center = box.center().cast<double>();
  const double radius = std::max(0.5 * double(box.extent().norm()), 1e-6);
  const double half_fov = 0.5 * std::min(camera.fov_x(), camera.fov_y());
  const double distance = options.distance > 0 ? options.distance : 1.1 * radius / std::sin(half_fov);
  const Eigen::Vector3d side = up.unitOrthogonal();
  const Eigen::Vector3d side2 = up.cross(side);
  const double elevation = core::deg_to_rad(options.elevation_deg);
  std::vector<View> views;
  for (int k = 0; k < options.views; ++k) {
    const double az = 2 * std::numbers::pi * k / options.views;
    const Eigen::Vector3d dir = std::cos(elevation) * (std::cos(az) * side + std::sin(az) * side2) + std::sin(elevation) * up;
    views.push_back(View{camera, look_at(center + distance * dir, center, up), std::nullopt});
  }

  Outputs outputs;
  outputs.normals = options.normals;
  outputs.points = options.points;
  PreviewResult result;
  result.renderer = renderer.context().describe();
  nlohmann::json cameras = nlohmann::json::array();
  const int w = camera.width, h = camera.height;
  const size_t pixels = size_t(w) * size_t(h);
  renderer.render_batch(scene, views, outputs, [&](size_t k, RenderedView&& img) {
    const std::string stem = fmt::format("view_{:03d}", k);
    auto path = [&](const std::string& suffix) {
      result.files.push_back(out_dir / (stem + suffix));
      return result.files.back();
    };
    core::ImageU8 rgb(w, h, 3);
    rgb.data = img.rgb;
    core::write_image(path("_rgb.png"), rgb);
    core::ImageU8 mask(w, h, 1);
    mask.data = img.mask;
    core::write_image(path("_mask.png"), mask);
    core::write_depth_exr(path("_depth.exr"), w, h, img.depth);
    float z_min = std::numeric_limits<float>::max(), z_max = 0;
    for (float z : img.depth) {
      if (z > 0) {
        z_min = std::min(z_min, z);
        z_max = std::max(z_max, z);
      }
    }
    core::ImageU8 depth_preview(w, h, 1);
    for (size_t i = 0; i < pixels; ++i) {
      const float z = img.depth[i];
      if (z > 0) depth_preview.data[i] = uint8_t(std::lround(255.0f - 200.0f * (z - z_min) / std::max(z_max - z_min, 1e-9f)));
    }
    core::write_image(path("_depth.png"), depth_preview);
    if (options.normals) {
      core::ImageU8 normals(w, h, 3);
      for (size_t i = 0; i < pixels * 3; ++i) {
        normals.data[i] = img.depth[i / 3] > 0 ? uint8_t(std::lround(127.5f * (img.normals[i] + 1.0f))) : 0;
      }
      core::write_image(path("_normals.png"), normals);
    }
    if (options.points) {
      core::ExrImage xyz(w, h);
      for (int c = 0; c < 3; ++c) {
        std::vector<float> plane(pixels);
        for (size_t i = 0; i < pixels; ++i) plane[i] = img.points[3 * i + size_t(c)];
        xyz.add(std::string(1, "XYZ"[c]), std::move(plane));
      }
      core::write_exr(path("_points.exr"), xyz);
    }
    cameras.push_back({{"view", k}, {"width", w}, {"height", h}, {"fx", camera.fx}, {"fy", camera.fy},
                       {"cx", camera.cx}, {"cy", camera.cy}, {"cam_from_world", row_major(views[k].cam_from_world)},
                       {"near", img.near}, {"far", img.far}});
  });
  core::write_file_atomic(out_dir / "cameras.json", cameras.dump(2) + "\n");
  result.files.push_back(out_dir / "cameras.json");
  nlohmann::json config = {{"meshes", names},
                           {"width", options.width},
                           {"height", options.height},
                           {"fx_fy_cx_cy", {camera.fx, camera.fy, camera.cx, camera.cy}},
                           {"views", options.views},
                           {"elevation_deg", options.elevation_deg},
                           {"up", std::string(1, options.up)},
                           {"distance", distance},
                           {"msaa", options.msaa},
                           {"background", {options.background.x(), options.background.y(), options.background.z()}},
                           {"normals", options.normals},
                           {"points", options.points},
                           {"renderer", result.renderer}};
  core::write_file_atomic(out_dir / "render_options.json", config.dump(2) + "\n");
  result.files.push_back(out_dir / "render_options.json");
  result.views = options.views;
  result.seconds = timer.seconds();
  return result;
}

}  // namespace host3r::render
