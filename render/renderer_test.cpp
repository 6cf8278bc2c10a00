#include "render/renderer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <numbers>

#include "core/util/check.h"
#include "core/util/rng.h"
#include "render/shapes.h"
#include "render/testing/reference_raycaster.h"

namespace host3r::render {
namespace {

using testing::PosedMesh;
using testing::ReferenceImage;

// Non-square pixels and off-centre principal points, at two resolutions (one odd-sized).
const Intrinsics kCameraA{320, 240, 300.0, 260.0, 171.3, 109.6};
const Intrinsics kCameraB{257, 193, 410.0, 350.0, 100.2, 140.7};

// OpenCV-convention cam_from_world looking from eye at target, world `up` pointing up in the image.
Eigen::Matrix4d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& up) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d y = (-up + up.dot(z) * z).normalized();
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<1, 3>(0, 0) = x.transpose();
  m.block<1, 3>(1, 0) = y.transpose();
  m.block<1, 3>(2, 0) = z.transpose();
  m.block<3, 1>(0, 3) = -(m.topLeftCorner<3, 3>() * eye);
  return m;
}

Eigen::Matrix4d pose(const Eigen::Matrix3d& r, const Eigen::Vector3d& t) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = r;
  m.block<3, 1>(0, 3) = t;
  return m;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / std::numbers::pi;
}

Eigen::Vector3d pixel3(const std::vector<float>& image, int width, int u, int v) {
  const size_t i = (static_cast<size_t>(v) * static_cast<size_t>(width) + static_cast<size_t>(u)) * 3;
  return {image[i], image[i + 1], image[i + 2]};
}

// Sphere (label 1) in front of a rotated box (label 2) above a floor plane (label 3).
struct AnalyticScene {
  core::TriangleMesh sphere = make_icosphere(0.08f, 5);
  core::TriangleMesh box = make_box({0.05f, 0.04f, 0.06f});
  core::TriangleMesh floor = make_plane(0.3f, 0.3f, 8);
  Eigen::Vector3d sphere_center{0.0, 0.0, 0.0};
  double sphere_radius = 0.08;
  MeshId sphere_id = -1, box_id = -1, floor_id = -1;
  Scene scene;
  std::vector<PosedMesh> posed;

  void upload(Renderer& r) {
    sphere_id = r.add_mesh(sphere);
    box_id = r.add_mesh(box);
    floor_id = r.add_mesh(floor);
    const Eigen::Matrix4d box_pose =
        pose(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()).toRotationMatrix(), {0.07, 0.12, -0.03});
    const Eigen::Matrix4d floor_pose =
        pose(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()).toRotationMatrix(), {0.0, 0.0, -0.12});
    scene.instances = {Instance{sphere_id, pose(Eigen::Matrix3d::Identity(), sphere_center), 1, {}, true},
                       Instance{box_id, box_pose, 2, {}, true}, Instance{floor_id, floor_pose, 3, {}, true}};
    posed = {PosedMesh{&sphere, scene.instances[0].world_from_mesh, 1}, PosedMesh{&box, box_pose, 2},
             PosedMesh{&floor, floor_pose, 3}};
  }
};

struct Fixture {
  std::unique_ptr<Renderer> renderer = std::make_unique<Renderer>();
  AnalyticScene analytic;
  Fixture() { analytic.upload(*renderer); }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

struct ViewCase {
  Intrinsics intrinsics;
  Eigen::Matrix4d cam_from_world;
};

std::vector<ViewCase> analytic_views() {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  return {ViewCase{kCameraA, look_at({0.05, -0.42, 0.2}, {0.0, 0.02, -0.02}, up)},
          ViewCase{kCameraB, look_at({0.45, -0.2, 0.15}, {0.02, 0.0, 0.0}, up)},
          ViewCase{kCameraA, look_at({0.25, 0.3, 0.35}, {0.0, 0.0, -0.03}, up)}};
}

Outputs all_outputs() {
  Outputs o;
  o.normals = true;
  o.points = true;
  return o;
}

TEST(Renderer, DepthLabelsNormalsPointsMatchRayCastOnAnalyticScene) {
  auto& f = fixture();
  for (const auto& vc : analytic_views()) {
    const View view{vc.intrinsics, vc.cam_from_world, std::nullopt};
    const RenderedView img = f.renderer->render(f.analytic.scene, view, all_outputs());
    const ReferenceImage ref = testing::raycast(f.analytic.posed, vc.intrinsics, vc.cam_from_world);
    ASSERT_EQ(img.width, vc.intrinsics.width);
    ASSERT_EQ(img.depth.size(), size_t(img.width) * size_t(img.height));
    const Eigen::Vector3d center_cam = (vc.cam_from_world * f.analytic.sphere_center.homogeneous()).head<3>();
    int compared = 0, ambiguous = 0, counts[4] = {0, 0, 0, 0};
    double worst_depth = 0, worst_sphere_normal = 0, worst_flat_normal = 0;
    for (int v = 0; v < img.height; ++v) {
      for (int u = 0; u < img.width; ++u) {
        const auto& rp = ref.at(u, v);
        const size_t i = size_t(v) * size_t(img.width) + size_t(u);
        if (rp.ambiguous) {
          ++ambiguous;
          continue;
        }
        ASSERT_EQ(img.mask[i], rp.label) << "pixel (" << u << ", " << v << ")";
        if (rp.instance < 0) {
          ASSERT_EQ(img.depth[i], 0.0f);
          ASSERT_EQ(pixel3(img.normals, img.width, u, v), Eigen::Vector3d::Zero());
          continue;
        }
        ++compared;
        ++counts[rp.label];
        const double rel = std::abs(img.depth[i] - rp.depth) / rp.depth;
        worst_depth = std::max(worst_depth, rel);
        ASSERT_LT(rel, 1e-4) << "pixel (" << u << ", " << v << ") depth " << img.depth[i] << " vs " << rp.depth;
        const Eigen::Vector3d n = pixel3(img.normals, img.width, u, v);
        ASSERT_NEAR(n.norm(), 1.0, 2e-3);
        if (rp.label == 1) {
          const Eigen::Vector3d hit = vc.intrinsics.unproject(Eigen::Vector2d(u, v), rp.depth);
          const double a = angle_deg(n, (hit - center_cam).normalized());
          worst_sphere_normal = std::max(worst_sphere_normal, a);
          ASSERT_LT(a, 1.0) << "pixel (" << u << ", " << v << ")";
        } else {
          const double a = angle_deg(n, rp.face_normal_cam);
          worst_flat_normal = std::max(worst_flat_normal, a);
          ASSERT_LT(a, 1.0) << "pixel (" << u << ", " << v << ")";
        }
        // Pointmap straight from the shader = unprojected depth.
        const Eigen::Vector3d x = pixel3(img.points, img.width, u, v);
        ASSERT_LT((x - vc.intrinsics.unproject(Eigen::Vector2d(u, v), rp.depth)).norm(), 1e-4 * rp.depth);
      }
    }
    // All three surfaces are in view and most pixels are unambiguous.
    EXPECT_GT(counts[1], 3000);
    EXPECT_GT(counts[2], 300);
    EXPECT_GT(counts[3], 2000);
    EXPECT_LT(ambiguous, compared / 20);
    RecordProperty("worst_depth_rel", std::to_string(worst_depth));
    std::printf("view %dx%d: %d pixels compared, %d ambiguous; worst depth rel %.2e, normal sphere %.3f deg, flat %.3f deg\n",
                img.width, img.height, compared, ambiguous, worst_depth, worst_sphere_normal, worst_flat_normal);
  }
}

TEST(Renderer, SphereCoverageMatchesAnalyticSilhouette) {
  auto& f = fixture();
  Scene only_sphere = f.analytic.scene;
  only_sphere.instances.resize(1);
  for (const auto& vc : analytic_views()) {
    const View view{vc.intrinsics, vc.cam_from_world, std::nullopt};
    Outputs mask_only{false, false, true, false, false};
    const RenderedView img = f.renderer->render(only_sphere, view, mask_only);
    const Eigen::Vector3d c = (vc.cam_from_world * f.analytic.sphere_center.homogeneous()).head<3>();
    const double r2 = f.analytic.sphere_radius * f.analytic.sphere_radius;
    int64_t analytic = 0, rendered = 0;
    for (int v = 0; v < img.height; ++v) {
      for (int u = 0; u < img.width; ++u) {
        const Eigen::Vector3d d = vc.intrinsics.unproject(Eigen::Vector2d(u, v), 1.0).normalized();
        if (c.squaredNorm() - std::pow(c.dot(d), 2) <= r2) ++analytic;
        rendered += img.mask[size_t(v) * size_t(img.width) + size_t(u)] == 1 ? 1 : 0;
      }
    }
    ASSERT_GT(analytic, 5000);
    EXPECT_LT(std::abs(double(rendered - analytic)) / double(analytic), 1e-3) << rendered << " vs " << analytic;
    std::printf("sphere coverage: rendered %ld analytic %ld (%.4f%%)\n", long(rendered), long(analytic),
                100.0 * double(rendered - analytic) / double(analytic));
  }
}

TEST(Renderer, ProjectedPointsLandOnTheirPixels) {
  auto& f = fixture();
  core::Rng rng(11, 0);
  for (const auto& vc : analytic_views()) {
    const View view{vc.intrinsics, vc.cam_from_world, std::nullopt};
    const RenderedView img = f.renderer->render(f.analytic.scene, view, Outputs{false, true, true, false, false});
    const ReferenceImage ref = testing::raycast(f.analytic.posed, vc.intrinsics, vc.cam_from_world);
    int checked = 0;
    for (size_t m = 0; m < f.analytic.posed.size(); ++m) {
      const auto& pm = f.analytic.posed[m];
      const Eigen::Matrix4d cam_from_mesh = vc.cam_from_world * pm.world_from_mesh;
      for (int s = 0; s < 1000; ++s) {
        // A random point on a random face of the mesh.
        const auto& tri = pm.mesh->faces[size_t(rng.uniform_int(0, int64_t(pm.mesh->faces.size()) - 1))];
        double a = rng.uniform(), b = rng.uniform();
        if (a + b > 1) {
          a = 1 - a;
          b = 1 - b;
        }
        const Eigen::Vector3d p = ((1 - a - b) * pm.mesh->vertices[size_t(tri[0])].cast<double>() +
                                   a * pm.mesh->vertices[size_t(tri[1])].cast<double>() +
                                   b * pm.mesh->vertices[size_t(tri[2])].cast<double>());
        const Eigen::Vector3d x = (cam_from_mesh * p.homogeneous()).head<3>();
        Eigen::Vector3d face_normal = (cam_from_mesh.topLeftCorner<3, 3>() *
                                       (pm.mesh->vertices[size_t(tri[1])] - pm.mesh->vertices[size_t(tri[0])])
                                           .cross(pm.mesh->vertices[size_t(tri[2])] - pm.mesh->vertices[size_t(tri[0])])
                                           .cast<double>())
                                          .normalized();
        if (face_normal.dot(x) > 0) face_normal = -face_normal;
        const Eigen::Vector2d uv = vc.intrinsics.project(x);
        const int u0 = int(std::floor(uv.x())), v0 = int(std::floor(uv.y()));
        if (u0 < 0 || v0 < 0 || u0 + 1 >= img.width || v0 + 1 >= img.height) continue;
        // Only points visible at all four surrounding pixel centres, on the same face's plane.
        bool visible = true;
        for (int k = 0; k < 4 && visible; ++k) {
          const auto& rp = ref.at(u0 + (k & 1), v0 + (k >> 1));
          visible = rp.instance == int(m) && !rp.ambiguous &&
                    std::abs(rp.depth - x.z()) < 0.02 * x.z() && rp.face_normal_cam.dot(x) < 0;
          // The four pixel centres must lie on the point's own face plane.
          visible = visible && rp.face_normal_cam.dot(face_normal) > 0.99999;
        }
        if (!visible) continue;
        const int ui = int(std::lround(uv.x())), vi = int(std::lround(uv.y()));
        EXPECT_EQ(img.label_at(ui, vi), pm.label);
        // Inverse depth is affine in (u, v) over a plane: bilinear interpolation of the four
        // surrounding pixel centres reproduces 1/Z at (u, v) only if pixel centres sit at integers.
        const double fu = uv.x() - u0, fv = uv.y() - v0;
        auto inv = [&](int du, int dv) { return 1.0 / img.depth[size_t(v0 + dv) * size_t(img.width) + size_t(u0 + du)]; };
        const double interp = (1 - fu) * (1 - fv) * inv(0, 0) + fu * (1 - fv) * inv(1, 0) + (1 - fu) * fv * inv(0, 1) +
                              fu * fv * inv(1, 1);
        EXPECT_NEAR(interp * x.z(), 1.0, 2e-5) << "mesh " << m << " at (" << uv.x() << ", " << uv.y() << ")";
        ++checked;
      }
    }
    EXPECT_GT(checked, 300) << "too few unambiguous sample points";
  }
}

TEST(Renderer, HalfPixelShiftWouldBeDetected) {
  // Guards the test above: with the principal point moved by half a pixel, inverse depth at the
  // projected sub-pixel positions no longer interpolates within the plane tolerance.
  auto& f = fixture();
  const auto vc = analytic_views()[0];
  Intrinsics shifted = vc.intrinsics;
  shifted.cy += 0.5;
  const RenderedView img = f.renderer->render(f.analytic.scene, View{shifted, vc.cam_from_world, std::nullopt},
                                              Outputs{false, true, true, false, false});
  const ReferenceImage ref = testing::raycast(f.analytic.posed, vc.intrinsics, vc.cam_from_world);
  int mismatched = 0, total = 0;
  for (int v = 0; v < img.height; ++v) {
    for (int u = 0; u < img.width; ++u) {
      const auto& rp = ref.at(u, v);
      if (rp.ambiguous || rp.label != 3) continue;
      const float d = img.depth[size_t(v) * size_t(img.width) + size_t(u)];
      ++total;
      mismatched += d == 0.0f || std::abs(d - rp.depth) / rp.depth > 1e-4 ? 1 : 0;
    }
  }
  EXPECT_GT(mismatched, total / 2);
}

// A 0.8 m square facing the camera at Z = 1, mesh +y up in the image.
struct FacingPlane {
  core::TriangleMesh mesh = make_plane(0.4f, 0.4f, 2);
  Eigen::Matrix4d world_from_mesh = pose(Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()).toRotationMatrix(), {0, 0, 1});
};

Eigen::Vector3i rgb_at(const RenderedView& img, int u, int v) {
  const size_t i = (size_t(v) * size_t(img.width) + size_t(u)) * 3;
  return {img.rgb[i], img.rgb[i + 1], img.rgb[i + 2]};
}

Eigen::Vector3i to_bytes(const Eigen::Vector3f& linear) {
  Eigen::Vector3i out;
  for (int c = 0; c < 3; ++c) out[c] = int(std::lround(255.0f * linear_to_srgb(linear[c])));
  return out;
}

void expect_rgb_near(const Eigen::Vector3i& got, const Eigen::Vector3i& want, int tol, const std::string& what) {
  EXPECT_LE((got - want).cwiseAbs().maxCoeff(), tol) << what << ": got " << got.transpose() << " want " << want.transpose();
}

TEST(Renderer, DiffuseSpecularAndEnvironmentShading) {
  auto& f = fixture();
  FacingPlane plane;
  const MeshId id = f.renderer->add_mesh(plane.mesh);
  const View view{kCameraA, Eigen::Matrix4d::Identity(), std::nullopt};
  Scene scene;
  Material mat;
  mat.base_color = {0.8f, 0.4f, 0.2f};
  scene.instances = {Instance{id, plane.world_from_mesh, 1, mat, true}};

  scene.lighting.sh = sh_constant({0.5f, 0.5f, 0.5f});
  RenderedView img = f.renderer->render(scene, view);
  expect_rgb_near(rgb_at(img, 150, 100), to_bytes(mat.base_color * 0.5f), 1, "ambient");

  // Environment that varies with the normal: E(n) = 0.3 + 0.4 * n_z(world)... facing -z.
  scene.lighting.sh = sh_constant({0.3f, 0.3f, 0.3f});
  scene.lighting.sh[2] = Eigen::Vector3f::Constant(0.4f / 0.488603f);
  img = f.renderer->render(scene, view);
  expect_rgb_near(rgb_at(img, 150, 100), to_bytes(mat.base_color * (0.3f - 0.4f)) , 1, "sh band 1");
  scene.lighting.sh[2] = Eigen::Vector3f::Constant(-0.4f / 0.488603f);
  img = f.renderer->render(scene, view);
  expect_rgb_near(rgb_at(img, 150, 100), to_bytes(mat.base_color * 0.7f), 1, "sh band 1 negated");

  // Directional light only.
  scene.lighting.sh = sh_constant(Eigen::Vector3f::Zero());
  const Eigen::Vector3f l = Eigen::Vector3f(0.3f, -0.2f, -1.0f).normalized();
  scene.lighting.lights = {Light{Light::Kind::kDirectional, l, {0.9f, 0.9f, 0.9f}}};
  img = f.renderer->render(scene, view);
  expect_rgb_near(rgb_at(img, 100, 150), to_bytes(mat.base_color * 0.9f * (-l.z())), 1, "directional");

  // Point light at the camera centre with specular: h = l = view direction.
  mat.specular = 0.3f;
  mat.shininess = 16.0f;
  scene.instances[0].material = mat;
  scene.lighting.lights = {Light{Light::Kind::kPoint, Eigen::Vector3f::Zero(), {0.6f, 0.6f, 0.6f}}};
  img = f.renderer->render(scene, view);
  for (const auto& [u, v] : {std::pair{171, 110}, std::pair{60, 30}, std::pair{280, 200}}) {
    const Eigen::Vector3d p = kCameraA.unproject(Eigen::Vector2d(u, v), 1.0);
    const float d2 = float(p.squaredNorm()), ndl = float(1.0 / p.norm());
    const Eigen::Vector3f want = mat.base_color * (0.6f / d2 * ndl) + Eigen::Vector3f::Constant(0.3f * 0.6f / d2 * std::pow(ndl, 16.0f));
    expect_rgb_near(rgb_at(img, u, v), to_bytes(want), 1, "point + specular");
  }
  f.renderer->remove_mesh(id);
}

TEST(Renderer, TextureVertexColourProceduralAndBackground) {
  auto& f = fixture();
  FacingPlane plane;
  plane.mesh.texture = make_checker_texture(64, 4, {230, 30, 30}, {20, 20, 200});
  const MeshId textured = f.renderer->add_mesh(plane.mesh);
  const View view{kCameraA, Eigen::Matrix4d::Identity(), std::nullopt};
  Scene scene;
  scene.lighting.sh = sh_constant(Eigen::Vector3f::Ones());
  scene.instances = {Instance{textured, plane.world_from_mesh, 1, {}, true}};
  RenderedView img = f.renderer->render(scene, view);
  for (double x : {-0.3, -0.1, 0.1, 0.3}) {
    for (double y : {-0.3, -0.1, 0.1, 0.3}) {
      const Eigen::Vector3d cam = (plane.world_from_mesh * Eigen::Vector4d(x, y, 0, 1)).head<3>();
      const Eigen::Vector2d uv = kCameraA.project(cam);
      // uv (0,0) at mesh (-0.4, -0.4); texture row 0 is v = 1 (top).
      const int col = int((x / 0.4 + 1) / 2 * 64), row = int((1 - (y / 0.4 + 1) / 2) * 64);
      const size_t t = (size_t(row) * 64 + size_t(col)) * 3;
      const Eigen::Vector3i want(plane.mesh.texture.rgb[t], plane.mesh.texture.rgb[t + 1], plane.mesh.texture.rgb[t + 2]);
      expect_rgb_near(rgb_at(img, int(std::lround(uv.x())), int(std::lround(uv.y()))), want, 2, "texture");
    }
  }
  // Mesh +y is up in the image: the top-left cell (x < 0, y > 0) is texture cell (row 0, col 0).
  EXPECT_EQ(rgb_at(img, int(std::lround(kCameraA.project({-0.3, -0.3, 1}).x())),
                   int(std::lround(kCameraA.project({-0.3, -0.3, 1}).y()))),
            Eigen::Vector3i(230, 30, 30));

  // Vertex colours (no texture).
  core::TriangleMesh coloured = make_plane(0.4f, 0.4f, 2);
  coloured.colors.assign(coloured.num_vertices(), Eigen::Vector3f(0.1f, 0.7f, 0.3f));
  const MeshId coloured_id = f.renderer->add_mesh(coloured);
  scene.instances = {Instance{coloured_id, plane.world_from_mesh, 1, {}, true}};
  img = f.renderer->render(scene, view);
  expect_rgb_near(rgb_at(img, 160, 120), to_bytes({0.1f, 0.7f, 0.3f}), 1, "vertex colour");

  // Procedural checker in mesh space: cell parity of (floor(x / s) + floor(y / s)).
  Material checker;
  checker.use_vertex_colors = false;
  checker.base_color = {0.9f, 0.9f, 0.1f};
  checker.albedo2 = {0.1f, 0.2f, 0.9f};
  checker.procedural = Material::Procedural::kChecker;
  checker.procedural_scale = 0.1f;
  scene.instances[0].material = checker;
  img = f.renderer->render(scene, view);
  for (double x : {-0.25, -0.15, 0.05, 0.15}) {
    for (double y : {-0.25, 0.05, 0.25}) {
      const Eigen::Vector2d uv = kCameraA.project((plane.world_from_mesh * Eigen::Vector4d(x, y, 0, 1)).head<3>());
      const bool odd = (int(std::floor(x / 0.1)) + int(std::floor(y / 0.1))) % 2 != 0;
      expect_rgb_near(rgb_at(img, int(std::lround(uv.x())), int(std::lround(uv.y()))),
                      to_bytes(odd ? checker.albedo2 : checker.base_color), 1, "procedural checker");
    }
  }

  // Background colour and image where nothing is drawn; surfaces still on top.
  scene.instances[0].material = Material{};
  scene.background_color = {0.2f, 0.4f, 0.6f};
  img = f.renderer->render(scene, view);
  EXPECT_EQ(rgb_at(img, 2, 2), Eigen::Vector3i(51, 102, 153));
  core::TextureImage background;
  background.width = kCameraA.width;
  background.height = kCameraA.height;
  background.rgb.resize(size_t(background.width) * size_t(background.height) * 3);
  for (size_t i = 0; i < background.rgb.size(); ++i) background.rgb[i] = uint8_t((i * 7) % 251);
  scene.background_image = &background;
  img = f.renderer->render(scene, view, all_outputs());
  for (const auto& [u, v] : {std::pair{0, 0}, std::pair{3, 200}, std::pair{319, 239}, std::pair{300, 5}}) {
    const size_t i = (size_t(v) * size_t(kCameraA.width) + size_t(u)) * 3;
    EXPECT_EQ(rgb_at(img, u, v), Eigen::Vector3i(background.rgb[i], background.rgb[i + 1], background.rgb[i + 2]))
        << u << "," << v;
    EXPECT_EQ(img.mask[size_t(v) * size_t(kCameraA.width) + size_t(u)], 0);
    EXPECT_EQ(img.depth[size_t(v) * size_t(kCameraA.width) + size_t(u)], 0.0f);
  }
  expect_rgb_near(rgb_at(img, 160, 120), to_bytes({0.1f, 0.7f, 0.3f}), 1, "surface over background");
  f.renderer->remove_mesh(textured);
  f.renderer->remove_mesh(coloured_id);
}

TEST(Renderer, NormalsFaceTheCameraFromBothSidesAndUnderMirroring) {
  auto& f = fixture();
  FacingPlane plane;
  const MeshId id = f.renderer->add_mesh(plane.mesh);
  const View view{kCameraB, Eigen::Matrix4d::Identity(), std::nullopt};
  Outputs normals_only{false, false, true, true, false};
  Scene scene;
  for (int variant = 0; variant < 3; ++variant) {
    Eigen::Matrix4d m = plane.world_from_mesh;
    if (variant == 1) m = pose(Eigen::Matrix3d::Identity(), {0, 0, 1});  // seen from behind
    if (variant == 2) m.col(0) *= -1.0;                                  // mirrored pose
    scene.instances = {Instance{id, m, 1, {}, true}};
    const RenderedView img = f.renderer->render(scene, view, normals_only);
    const Eigen::Vector3d n = pixel3(img.normals, img.width, 100, 140);
    EXPECT_LT(angle_deg(n, {0, 0, -1}), 0.1) << "variant " << variant << " n=" << n.transpose();
  }
  f.renderer->remove_mesh(id);
}

TEST(Renderer, BackFaceCullingKeepsClosedMeshesAndDropsHiddenSides) {
  auto& f = fixture();
  Scene culled = f.analytic.scene;
  culled.instances.resize(2);  // sphere and box: closed, outward wound
  Scene both_sides = culled;
  for (auto& inst : culled.instances) inst.double_sided = false;
  for (const auto& vc : analytic_views()) {
    const View view{vc.intrinsics, vc.cam_from_world, std::nullopt};
    const RenderedView a = f.renderer->render(culled, view, all_outputs());
    const RenderedView b = f.renderer->render(both_sides, view, all_outputs());
    EXPECT_EQ(a.mask, b.mask);
    // Away from silhouettes (where sub-pixel snapping may pick the adjacent back face) the
    // culled render is identical.
    const ReferenceImage ref = testing::raycast(std::vector<PosedMesh>(f.analytic.posed.begin(), f.analytic.posed.begin() + 2),
                                                vc.intrinsics, vc.cam_from_world);
    int differ = 0;
    for (size_t i = 0; i < a.depth.size(); ++i) {
      if (ref.pixels[i].ambiguous) continue;
      differ += a.depth[i] != b.depth[i] || a.normals[3 * i] != b.normals[3 * i] ? 1 : 0;
    }
    EXPECT_EQ(differ, 0);
  }
  // A single-sided plane seen from behind disappears; under a mirroring pose it stays visible.
  FacingPlane plane;
  const MeshId id = f.renderer->add_mesh(plane.mesh);
  const View view{kCameraA, Eigen::Matrix4d::Identity(), std::nullopt};
  Scene scene;
  scene.instances = {Instance{id, plane.world_from_mesh, 1, {}, true, false}};
  EXPECT_EQ(f.renderer->render(scene, view).label_at(160, 120), 1);
  scene.instances[0].world_from_mesh.col(0) *= -1.0;
  EXPECT_EQ(f.renderer->render(scene, view).label_at(160, 120), 1);
  scene.instances[0].world_from_mesh = pose(Eigen::Matrix3d::Identity(), {0, 0, 1});
  EXPECT_EQ(f.renderer->render(scene, view).label_at(160, 120), 0);
  f.renderer->remove_mesh(id);
}

TEST(Renderer, BatchEqualsSingleRendersInOrder) {
  auto& f = fixture();
  std::vector<View> views;
  for (const auto& vc : analytic_views()) views.push_back(View{vc.intrinsics, vc.cam_from_world, std::nullopt});
  views.push_back(views[0]);
  views.push_back(views[1]);
  const Outputs outputs = all_outputs();
  std::vector<size_t> order;
  std::vector<RenderedView> batch(views.size());
  f.renderer->render_batch(f.analytic.scene, views, outputs, [&](size_t i, RenderedView&& r) {
    order.push_back(i);
    batch[i] = std::move(r);
  });
  ASSERT_EQ(order, (std::vector<size_t>{0, 1, 2, 3, 4}));
  for (size_t i = 0; i < views.size(); ++i) {
    const RenderedView single = f.renderer->render(f.analytic.scene, views[i], outputs);
    EXPECT_EQ(batch[i].width, single.width);
    EXPECT_EQ(batch[i].rgb, single.rgb) << i;
    EXPECT_EQ(batch[i].depth, single.depth) << i;
    EXPECT_EQ(batch[i].mask, single.mask) << i;
    EXPECT_EQ(batch[i].normals, single.normals) << i;
    EXPECT_EQ(batch[i].points, single.points) << i;
  }
  EXPECT_EQ(batch[0].depth, batch[3].depth);
}

TEST(Renderer, VisibilityCountsAndOcclusion) {
  auto& f = fixture();
  Scene scene = f.analytic.scene;
  scene.instances.resize(2);  // sphere in front of the box
  const auto vc = analytic_views()[0];
  const View view{vc.intrinsics, vc.cam_from_world, std::nullopt};
  const auto vis = f.renderer->visibility(scene, view);
  ASSERT_EQ(vis.size(), 2u);
  EXPECT_EQ(vis[0].label, 1);
  EXPECT_EQ(vis[1].label, 2);
  const std::vector<PosedMesh> posed(f.analytic.posed.begin(), f.analytic.posed.begin() + 2);
  const ReferenceImage both = testing::raycast(posed, vc.intrinsics, vc.cam_from_world);
  const ReferenceImage box_alone = testing::raycast({posed[1]}, vc.intrinsics, vc.cam_from_world);
  int64_t ref_visible[3] = {0, 0, 0}, ref_box_alone = 0, slack = 0;
  for (const auto& p : both.pixels) {
    ref_visible[p.label] += 1;
    slack += p.ambiguous ? 1 : 0;
  }
  for (const auto& p : box_alone.pixels) {
    ref_box_alone += p.label == 2 ? 1 : 0;
    slack += p.ambiguous ? 1 : 0;
  }
  EXPECT_NEAR(double(vis[0].visible_pixels), double(ref_visible[1]), double(slack));
  EXPECT_NEAR(double(vis[1].visible_pixels), double(ref_visible[2]), double(slack));
  EXPECT_NEAR(double(vis[1].alone_pixels), double(ref_box_alone), double(slack));
  EXPECT_EQ(vis[0].visible_pixels, vis[0].alone_pixels);  // nothing in front of the sphere
  EXPECT_EQ(vis[0].occlusion(), 0.0);
  EXPECT_GT(vis[1].occlusion(), 0.05);
  EXPECT_LT(vis[1].occlusion(), 0.95);
}

// The coverage output (one pass for all labels) must equal, pixel for pixel, each label
// rendered alone; label_visibility() must equal the multi-pass counts.
TEST(Renderer, CoverageEqualsEachLabelRenderedAlone) {
  auto& f = fixture();
  Scene scene = f.analytic.scene;
  // A second instance with label 1 (behind the floor's edge), a back-face-culled sphere.
  Instance extra = scene.instances[0];
  extra.world_from_mesh(0, 3) = -0.1;
  extra.world_from_mesh(2, 3) = -0.05;
  extra.double_sided = false;
  scene.instances.push_back(extra);
  for (const auto& vc : analytic_views()) {
    const View view{vc.intrinsics, vc.cam_from_world, std::nullopt};
    Outputs outputs;
    outputs.rgb = false;
    outputs.depth = true;
    outputs.coverage = true;
    const RenderedView all = f.renderer->render(scene, view, outputs);
    const size_t pixels = size_t(all.width) * size_t(all.height);
    ASSERT_EQ(all.coverage.size(), pixels);
    ASSERT_EQ(all.mask.size(), pixels);
    std::vector<uint16_t> labels = {1, 2, 3};
    const auto vis = label_visibility(all, labels);
    ASSERT_EQ(vis.size(), 3u);
    for (uint16_t label : labels) {
      Scene alone = scene;
      for (auto& inst : alone.instances) inst.visible = inst.label == label;
      // Same clip planes as the full scene (near/far follow the visible instances' bounds).
      const View fixed{view.intrinsics, view.cam_from_world, f.renderer->near_far(scene, view)};
      const RenderedView a = f.renderer->render(alone, fixed, Outputs{false, false, true, false, false});
      const RenderedView b = f.renderer->render(scene, fixed, outputs);
      int64_t alone_pixels = 0, visible_pixels = 0, differ = 0;
      for (size_t p = 0; p < pixels; ++p) {
        const bool in_alone = a.mask[p] == label;
        const bool in_coverage = (b.coverage[p] >> label) & 1u;
        differ += in_alone != in_coverage ? 1 : 0;
        alone_pixels += in_alone ? 1 : 0;
        visible_pixels += all.mask[p] == label ? 1 : 0;
      }
      EXPECT_EQ(differ, 0) << "label " << label;
      EXPECT_GT(alone_pixels, 0) << "label " << label;
      EXPECT_EQ(vis[label - 1u].alone_pixels, alone_pixels) << "label " << label;
      EXPECT_EQ(vis[label - 1u].visible_pixels, visible_pixels) << "label " << label;
    }
    EXPECT_EQ(vis, f.renderer->visibility(scene, view));
  }
  Scene big = scene;
  big.instances[0].label = 32;
  EXPECT_THROW(f.renderer->render(big, {analytic_views()[0].intrinsics, analytic_views()[0].cam_from_world, std::nullopt},
                                  Outputs{false, false, true, false, false, true}),
               core::InputError);
}

TEST(Renderer, UpdatedVerticesMoveTheSurface) {
  Renderer renderer;
  core::TriangleMesh sphere = make_icosphere(0.1f, 3);
  const MeshId id = renderer.add_mesh(sphere);
  Scene scene;
  scene.instances = {Instance{id, pose(Eigen::Matrix3d::Identity(), {0, 0, 0.5}), 1, {}, true}};
  const View view{kCameraA, Eigen::Matrix4d::Identity(), std::nullopt};
  const Outputs depth_only{false, true, false, false, false};
  const int u = int(kCameraA.cx + 0.5), v = int(kCameraA.cy + 0.5);
  const float before = renderer.render(scene, view, depth_only).depth[size_t(v) * 320 + size_t(u)];
  for (auto& p : sphere.vertices) p.z() += 0.05f;
  renderer.update_mesh_vertices(id, sphere.vertices);
  const RenderedView after = renderer.render(scene, view, depth_only);
  EXPECT_NEAR(after.depth[size_t(v) * 320 + size_t(u)] - before, 0.05, 1e-5);
  const ReferenceImage ref = testing::raycast({PosedMesh{&sphere, scene.instances[0].world_from_mesh, 1}}, kCameraA, view.cam_from_world);
  EXPECT_NEAR(after.depth[size_t(v) * 320 + size_t(u)], ref.at(u, v).depth, 1e-4 * ref.at(u, v).depth);
}

TEST(Renderer, MultisampledColourKeepsGeometryExact) {
  auto& f = fixture();
  RendererOptions options;
  options.msaa_samples = 4;
  Renderer msaa(options);
  AnalyticScene scene;
  scene.upload(msaa);
  for (const auto& vc : analytic_views()) {
    const View view{vc.intrinsics, vc.cam_from_world, std::nullopt};
    const RenderedView a = msaa.render(scene.scene, view, all_outputs());
    const RenderedView b = f.renderer->render(f.analytic.scene, view, all_outputs());
    EXPECT_EQ(a.depth, b.depth);
    EXPECT_EQ(a.mask, b.mask);
    EXPECT_EQ(a.normals, b.normals);
    EXPECT_EQ(a.points, b.points);
    // Anti-aliased colour differs from the aliased one only along edges.
    int differ = 0;
    for (size_t i = 0; i < a.rgb.size(); ++i) differ += std::abs(int(a.rgb[i]) - int(b.rgb[i])) > 2 ? 1 : 0;
    EXPECT_GT(differ, 50);
    EXPECT_LT(differ, int(a.rgb.size() / 10));
  }
}

TEST(Renderer, SixteenBitLabels) {
  RendererOptions options;
  options.label_format = LabelFormat::kU16;
  Renderer renderer(options);
  const MeshId id = renderer.add_mesh(make_icosphere(0.1f, 2));
  Scene scene;
  scene.instances = {Instance{id, pose(Eigen::Matrix3d::Identity(), {0, 0, 0.5}), 1000, {}, true}};
  const RenderedView img = renderer.render(scene, View{kCameraB, Eigen::Matrix4d::Identity(), std::nullopt});
  ASSERT_EQ(img.mask16.size(), size_t(kCameraB.width) * size_t(kCameraB.height));
  EXPECT_TRUE(img.mask.empty());
  EXPECT_EQ(img.label_at(int(kCameraB.cx), int(kCameraB.cy)), 1000);
  EXPECT_EQ(img.label_at(0, 0), 0);
}

TEST(Renderer, DevicePlatformRendersTheSameDepth) {
  RendererOptions options;
  options.context.platforms = {EglPlatform::kDevice};
  Renderer device(options);
  EXPECT_EQ(device.context().platform(), EglPlatform::kDevice);
  const MeshId id = device.add_mesh(make_icosphere(0.1f, 3));
  Renderer surfaceless;  // default order: surfaceless first
  EXPECT_EQ(surfaceless.context().platform(), EglPlatform::kSurfaceless);
  const MeshId id2 = surfaceless.add_mesh(make_icosphere(0.1f, 3));
  Scene s1, s2;
  s1.instances = {Instance{id, pose(Eigen::Matrix3d::Identity(), {0, 0, 0.5}), 1, {}, true}};
  s2.instances = {Instance{id2, pose(Eigen::Matrix3d::Identity(), {0, 0, 0.5}), 1, {}, true}};
  const View view{kCameraA, Eigen::Matrix4d::Identity(), std::nullopt};
  EXPECT_EQ(device.render(s1, view).depth, surfaceless.render(s2, view).depth);
}

TEST(Renderer, BadInputsThrowNamingTheProblem) {
  auto& f = fixture();
  core::TriangleMesh bad = make_box({0.1f, 0.1f, 0.1f});
  bad.name = "broken.obj";
  bad.faces[3][1] = 99;
  try {
    f.renderer->add_mesh(bad);
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("broken.obj"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("99"), std::string::npos) << e.what();
  }
  core::TriangleMesh no_uv = make_box({0.1f, 0.1f, 0.1f});
  no_uv.uvs.clear();
  no_uv.texture = make_checker_texture(4, 2, {0, 0, 0}, {1, 1, 1});
  EXPECT_THROW(f.renderer->add_mesh(no_uv), core::InputError);
  Scene scene = f.analytic.scene;
  scene.instances[0].label = 300;
  const View view{kCameraA, Eigen::Matrix4d::Identity(), std::nullopt};
  EXPECT_THROW(f.renderer->render(scene, view), core::InputError);
  scene.instances[0].label = 1;
  scene.instances[0].mesh = 1234;
  EXPECT_THROW(f.renderer->render(scene, view), core::InputError);
  EXPECT_THROW(f.renderer->render(f.analytic.scene, View{Intrinsics{10, 10, 0, 1, 0, 0}, Eigen::Matrix4d::Identity(), std::nullopt}),
               core::InputError);
  EXPECT_THROW(f.renderer->render(f.analytic.scene, view, Outputs{false, false, false, false, false}), core::InputError);
}

TEST(EglContext, InvalidPlatformChoiceFailsWithClearError) {
  ContextOptions options;
  options.platforms = {EglPlatform::kDevice};
  options.device_index = 999;
  try {
    EglContext context(options);
    FAIL() << "expected an error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("no EGL platform"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("device: index 999"), std::string::npos) << e.what();
  }
  options.platforms.clear();
  EXPECT_THROW(EglContext{options}, core::InputError);
  EXPECT_THROW(parse_egl_platforms("wayland"), core::InputError);
  EXPECT_EQ(parse_egl_platforms("device,surfaceless"), (std::vector<EglPlatform>{EglPlatform::kDevice, EglPlatform::kSurfaceless}));
  EXPECT_EQ(parse_egl_platforms("auto").size(), 2u);
}

}  // namespace
}  // namespace host3r::render
