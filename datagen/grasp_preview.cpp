#include "datagen/grasp_preview.h"

#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

#include "core/geometry/angles.h"
#include "core/util/check.h"

namespace host3r::datagen {

namespace {

// OpenCV camera (x right, y down, z forward) at `eye` looking at `target`, image up ~ +y.
Eigen::Matrix4d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  if (std::abs(z.dot(up)) > 0.95) up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d y = -(up - z * z.dot(up)).normalized();
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d world_from_cam;
  world_from_cam << x, y, z;
  Eigen::Matrix4d cam_from_world = Eigen::Matrix4d::Identity();
  cam_from_world.topLeftCorner<3, 3>() = world_from_cam.transpose();
  cam_from_world.topRightCorner<3, 1>() = -world_from_cam.transpose() * eye;
  return cam_from_world;
}

}  // namespace

core::ImageU8 grasp_contact_sheet(render::Renderer& renderer, const HandModel& hand,
                                  const std::vector<PreviewItem>& items, const PreviewOptions& o) {
  HOST3R_CHECK(!items.empty() && o.tile > 0);
  const std::array<Eigen::Vector3d, 3> directions = {Eigen::Vector3d(1.0, 0.6, 1.0).normalized(),
                                                     Eigen::Vector3d(-1.0, 0.3, 0.4).normalized(),
                                                     Eigen::Vector3d(0.3, -0.8, -1.0).normalized()};
  const int cols = static_cast<int>(directions.size());
  const int rows = static_cast<int>(items.size());
  core::ImageU8 sheet(cols * o.tile + (cols + 1) * o.border, rows * o.tile + (rows + 1) * o.border, 3, 255);
  const render::Intrinsics k = core::PinholeCamera::from_fov_x(o.tile, o.tile, core::deg_to_rad(o.fov_deg));
  const double half_fov = core::deg_to_rad(0.5 * o.fov_deg);

  core::TriangleMesh hand_template = hand_mesh(hand, hand.forward(HandPose::Zero()), hand.skin_colors({}, 0));
  const render::MeshId hand_id = renderer.add_mesh(hand_template);
  for (int r = 0; r < rows; ++r) {
    const PreviewItem& item = items[r];
    HOST3R_CHECK(item.object != nullptr);
    const render::MeshId object_id = renderer.add_mesh(*item.object);
    const auto verts = grasp_vertices(hand, item.grasp);
    std::vector<Eigen::Vector3f> vf(verts.size());
    for (size_t i = 0; i < verts.size(); ++i) vf[i] = verts[i].cast<float>();
    renderer.update_mesh_vertices(hand_id, vf);

    core::Aabb3f box = core::bounds(*item.object);
    for (const auto& v : vf) {
      box.min = box.min.cwiseMin(v);
      box.max = box.max.cwiseMax(v);
    }
    const Eigen::Vector3d center = box.center().cast<double>();
    const double radius = 0.5 * box.extent().cast<double>().norm();
    const double distance = radius / std::sin(half_fov) * 1.05;

    render::Scene scene;
    render::Instance object;
    object.mesh = object_id;
    object.label = 2;
    render::Instance hand_instance;
    hand_instance.mesh = hand_id;
    hand_instance.label = 1;
    scene.instances = {object, hand_instance};
    scene.background_color = Eigen::Vector3f(0.92f, 0.92f, 0.95f);
    scene.lighting.sh = render::sh_constant(Eigen::Vector3f::Constant(0.55f));
    for (int c = 0; c < cols; ++c) {
      render::View view;
      view.intrinsics = k;
      const Eigen::Vector3d eye = center + distance * directions[c];
      view.cam_from_world = look_at(eye, center);
      scene.lighting.lights = {render::Light{render::Light::Kind::kDirectional,
                                             (directions[c] + Eigen::Vector3d(0, 0.5, 0)).normalized().cast<float>(),
                                             Eigen::Vector3f::Constant(0.6f)}};
      render::Outputs outputs;
      outputs.depth = false;
      outputs.mask = false;
      const render::RenderedView image = renderer.render(scene, view, outputs);
      const int x0 = o.border + c * (o.tile + o.border), y0 = o.border + r * (o.tile + o.border);
      for (int y = 0; y < o.tile; ++y)
        for (int x = 0; x < o.tile; ++x)
          for (int ch = 0; ch < 3; ++ch)
            sheet.at(x0 + x, y0 + y, ch) = image.rgb[(static_cast<size_t>(y) * o.tile + x) * 3 + ch];
    }
    renderer.remove_mesh(object_id);
  }
  renderer.remove_mesh(hand_id);
  return sheet;
}

}  // namespace host3r::datagen
