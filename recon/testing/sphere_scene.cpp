#include "recon/testing/sphere_scene.h"

#include <fmt/format.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "core/geometry/angles.h"
#include "core/geometry/so3.h"
#include "core/util/rng.h"
#include "core/io/exr.h"
#include "core/util/fs.h"
#include "core/io/pose_file.h"
#include "recon/frame_ops.h"
#include "render/shapes.h"

namespace host3r::recon::testing {

core::Rigid3d sphere_scene_pose(const SphereScene& s, int k) {
  const double az = 2 * M_PI * k / s.frames, el = core::deg_to_rad((k % 2 ? 1 : -1) * s.elevation_deg);
  const Eigen::Vector3d c = s.centre + s.distance * Eigen::Vector3d(std::cos(el) * std::cos(az), std::sin(el),
                                                                    std::cos(el) * std::sin(az));
  const Eigen::Vector3d z = (s.centre - c).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitY()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r << x, y, z;
  return core::Rigid3d(r, c);
}

namespace {

// Frame k of the ring: camera, pose, black rgb, empty mask and depth.
ReconFrame ring_frame(const SphereScene& s, int k) {
  ReconFrame f;
  f.id = k;
  f.camera = {s.width, s.height, s.focal, s.focal, (s.width - 1) / 2.0, (s.height - 1) / 2.0};
  f.world_from_cam = sphere_scene_pose(s, k);
  f.rgb = core::ImageU8(s.width, s.height, 3, 0);
  f.mask.assign(size_t(s.width) * s.height, 0);
  f.depth.assign(size_t(s.width) * s.height, 0.0f);
  return f;
}

}  // namespace

ReconInput make_sphere_input(const SphereScene& s) {
  ReconInput input;
  input.dir = "sphere-scene";
  for (int k = 0; k < s.frames; ++k) {
    ReconFrame f = ring_frame(s, k);
    const core::Rigid3d cam_from_world = f.world_from_cam.inverse();
    const Eigen::Vector3d oc = cam_from_world * s.centre;
    for (int y = 0; y < s.height; ++y)
      for (int x = 0; x < s.width; ++x) {
        const Eigen::Vector3d d = f.camera.ray({double(x), double(y)}).normalized();
        const double b = d.dot(oc), disc = b * b - (oc.squaredNorm() - s.radius * s.radius);
        if (disc < 0) continue;
        const double t = b - std::sqrt(disc);
        const Eigen::Vector3d p = t * d;
        const size_t pix = size_t(y) * s.width + x;
        f.mask[pix] = 1;
        f.depth[pix] = float(p.z());
        const Eigen::Vector3d n = f.world_from_cam.rotation * (p - oc).normalized();
        for (int c = 0; c < 3; ++c) f.rgb.at(x, y, c) = uint8_t(std::lround(255 * (0.5 + 0.5 * n[c])));
      }
    input.frames.push_back(std::move(f));
  }
  return input;
}

core::TriangleMesh sphere_mesh(const SphereScene& s) {
  core::TriangleMesh mesh = render::make_icosphere(float(s.radius), 4);
  for (auto& v : mesh.vertices) v += s.centre.cast<float>();
  return mesh;
}

core::TriangleMesh lumpy_mesh(const SphereScene& s) {
  core::TriangleMesh mesh = sphere_mesh(s);
  auto append = [&](core::TriangleMesh part, const Eigen::Matrix3f& r, const Eigen::Vector3f& t) {
    const int base = int(mesh.vertices.size());
    for (const auto& v : part.vertices) mesh.vertices.push_back(r * v + t);
    for (const auto& f : part.faces) mesh.faces.push_back(f + Eigen::Vector3i::Constant(base));
  };
  const Eigen::Vector3f c = s.centre.cast<float>();
  const float r = float(s.radius);
  // Unit direction at azimuth / elevation (degrees) around the sphere.
  auto dir = [](float az, float el) {
    const float a = az * float(M_PI) / 180, e = el * float(M_PI) / 180;
    return Eigen::Vector3f(std::cos(e) * std::cos(a), std::sin(e), std::cos(e) * std::sin(a));
  };
  // A finger: a capsule lying on the sphere at (az, el), its axis along the meridian.
  auto finger = [&](float az, float el, float length, float radius) {
    const Eigen::Vector3f u = dir(az, el), axis = (dir(az, el + 1) - u).normalized();
    Eigen::Matrix3f rot;
    const Eigen::Vector3f x = u.cross(axis).normalized();
    rot << x, axis.cross(x), axis;  // capsule z -> axis
    append(render::make_capsule(radius * r, length * r, 20, 6), rot, c + (1 + radius) * r * u);
  };
  for (int k = 0; k < 4; ++k) finger(-40.0f + 25.0f * k, 15.0f - 8.0f * k, 1.1f - 0.1f * k, 0.2f);
  finger(150.0f, -20.0f, 0.9f, 0.24f);  // thumb
  const Eigen::Matrix3f yaw = Eigen::AngleAxisf(0.4f, Eigen::Vector3f::UnitY()).toRotationMatrix();
  append(render::make_box(Eigen::Vector3f(0.5f * r, 0.25f * r, 0.7f * r)), yaw, c + Eigen::Vector3f(-0.6f * r, -0.95f * r, 0.4f * r));
  mesh.normals.clear();
  mesh.uvs.clear();
  mesh.name = "lumpy-scene";
  return mesh;
}

ReconInput make_mesh_input(const core::TriangleMesh& mesh, const SphereScene& s) {
  ReconInput input;
  input.dir = "mesh-scene";
  for (int k = 0; k < s.frames; ++k) {
    ReconFrame f = ring_frame(s, k);
    const std::vector<float> z = render_depth(mesh, f.camera, f.world_from_cam.inverse());
    for (size_t i = 0; i < z.size(); ++i)
      if (std::isfinite(z[i])) {
        f.mask[i] = 1;
        f.depth[i] = z[i];
      }
    auto at = [&](int x, int y) { return f.camera.unproject({double(x), double(y)}, f.depth[size_t(y) * s.width + x]); };
    for (int y = 1; y + 1 < s.height; ++y)
      for (int x = 1; x + 1 < s.width; ++x) {
        if (!f.mask[size_t(y) * s.width + x]) continue;
        Eigen::Vector3d n = (at(x + 1, y) - at(x - 1, y)).cross(at(x, y + 1) - at(x, y - 1));
        if (!(n.norm() > 0)) continue;
        n = f.world_from_cam.rotation * n.normalized();
        for (int c = 0; c < 3; ++c) f.rgb.at(x, y, c) = uint8_t(std::lround(255 * std::clamp(0.5 - 0.5 * n[c], 0.0, 1.0)));
      }
    input.frames.push_back(std::move(f));
  }
  return input;
}

void perturb_poses(ReconInput& input, const Eigen::Vector3d& centre, double deg, double trans, uint64_t seed,
                   bool object_centred) {
  core::Rng rng(seed);
  auto axis = [&] { return Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal()).normalized(); };
  for (auto& f : input.frames) {
    const Eigen::Matrix3d r = core::so3::exp(core::deg_to_rad(deg) * axis());
    const Eigen::Vector3d t = trans * axis();
    if (object_centred) f.world_from_cam = core::Rigid3d(r, centre - r * centre + t) * f.world_from_cam;
    else f.world_from_cam = f.world_from_cam * core::Rigid3d(r, t);
  }
}

double mean_pair_rotation_error_deg(const std::vector<core::Rigid3d>& est, const ReconInput& gt) {
  double sum = 0;
  int count = 0;
  for (size_t i = 0; i < est.size(); ++i)
    for (size_t j = i + 1; j < est.size(); ++j, ++count) {
      const Eigen::Matrix3d e = est[i].rotation.transpose() * est[j].rotation;
      const Eigen::Matrix3d g = gt.frames[i].world_from_cam.rotation.transpose() * gt.frames[j].world_from_cam.rotation;
      sum += core::rad_to_deg(core::so3::geodesic_distance(e, g));
    }
  return sum / count;
}

std::vector<core::Rigid3d> poses_of(const ReconInput& input) {
  std::vector<core::Rigid3d> p;
  for (const auto& f : input.frames) p.push_back(f.world_from_cam);
  return p;
}

void write_input_folder(const ReconInput& input, const std::filesystem::path& dir) {
  core::ensure_directory(dir / "rgb");
  core::ensure_directory(dir / "mask");
  core::ensure_directory(dir / "depth");
  std::vector<core::FramePose> poses;
  for (const auto& f : input.frames) {
    core::write_image(dir / "rgb" / frame_file_name(f.id, "png"), f.rgb);
    if (f.has_mask()) {
      core::ImageU8 m(f.camera.width, f.camera.height, 1);
      for (size_t i = 0; i < f.mask.size(); ++i) m.data[i] = f.mask[i] ? 255 : 0;
      core::write_image(dir / "mask" / frame_file_name(f.id, "png"), m);
    }
    if (f.has_depth()) {
      core::ExrImage e(f.camera.width, f.camera.height);
      e.add("Z", f.depth);
      if (!f.confidence.empty()) e.add("confidence", f.confidence);
      core::write_exr(dir / "depth" / frame_file_name(f.id, "exr"), e);
    }
    poses.push_back({f.id, f.world_from_cam.matrix()});
  }
  core::write_poses_json(dir / "poses.json", poses);
  const auto& c = input.frames.at(0).camera;
  nlohmann::json intr = {{"width", c.width}, {"height", c.height}, {"fx", c.fx}, {"fy", c.fy}, {"cx", c.cx}, {"cy", c.cy}};
  core::write_file_atomic(dir / "intrinsics.json", intr.dump(1));
}

}  // namespace host3r::recon::testing
