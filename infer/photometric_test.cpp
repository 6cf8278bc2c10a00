#include "infer/photometric.h"

#include "core/geometry/angles.h"
#include "core/geometry/so3.h"
#include "core/util/check.h"
#include "core/util/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>

namespace host3r::infer {
namespace {

// A textured sphere seen by camera a (the identity) and camera b = cam_b_from_cam_a, rendered
// by ray casting: every pixel's intensity is the texture at its surface point, the texture fixed
// to the sphere (camera a's frame), so the two images are exact views of one object.
struct SphereScene {
  int width = 160, height = 120;
  core::PinholeCamera camera{160, 120, 200.0, 200.0, 80.0, 60.0};
  Eigen::Vector3d centre{0.01, -0.005, 0.4};
  double radius = 0.07;

  static double texture(const Eigen::Vector3d& x) {
    return 0.5 + 0.18 * std::sin(150.0 * x.x() + 1.0) * std::cos(140.0 * x.y()) +
           0.12 * std::sin(110.0 * (x.y() + x.z())) + 0.08 * std::cos(170.0 * x.x() - 90.0 * x.z());
  }
  // The surface point of pixel (u, v) in camera b's frame, if the ray hits the sphere.
  std::optional<Eigen::Vector3d> hit(const core::Rigid3d& b_from_a, int u, int v) const {
    const Eigen::Vector3d c = b_from_a.rotation * centre + b_from_a.translation;
    const Eigen::Vector3d d = Eigen::Vector3d((u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, 1.0).normalized();
    const double bq = d.dot(c), disc = bq * bq - (c.squaredNorm() - radius * radius);
    if (disc <= 0.0) return std::nullopt;
    return Eigen::Vector3d((bq - std::sqrt(disc)) * d);
  }
  struct View {
    std::vector<uint8_t> rgb, mask;
    core::Pointmap pts;  // in this view's camera
  };
  View render(const core::Rigid3d& b_from_a) const {
    View view;
    view.rgb.assign(size_t(width) * height * 3, 0);
    view.mask.assign(size_t(width) * height, 0);
    view.pts = core::Pointmap(width, height);
    const core::Rigid3d a_from_b = b_from_a.inverse();
    for (int v = 0; v < height; ++v)
      for (int u = 0; u < width; ++u) {
        const auto y = hit(b_from_a, u, v);
        const size_t i = size_t(v) * width + u;
        if (!y) {
          view.pts.at(u, v).setConstant(std::nanf(""));
          continue;
        }
        const double t = std::clamp(texture(a_from_b * *y), 0.0, 1.0);
        for (int c = 0; c < 3; ++c) view.rgb[3 * i + c] = uint8_t(std::lround(255.0 * t));
        view.mask[i] = 1;
        view.pts.at(u, v) = y->cast<float>();
      }
    return view;
  }
  // A turn of `deg` about `axis` through the sphere's centre (a turntable-like motion).
  core::Rigid3d turn(double deg, const Eigen::Vector3d& axis) const {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(core::deg_to_rad(deg), axis.normalized()).toRotationMatrix();
    return {r, centre - r * centre};
  }
};

// The sphere seen from the identity (view a) and after a turn (view b), with both pyramids.
struct TwoViews {
  SphereScene scene;
  core::Rigid3d truth;  // cam_b_from_cam_a
  SphereScene::View a, b;
  GreyPyramid pa, pb;
};
TwoViews two_views(double deg, const Eigen::Vector3d& axis) {
  TwoViews t;
  t.truth = t.scene.turn(deg, axis);
  t.a = t.scene.render(core::Rigid3d{});
  t.b = t.scene.render(t.truth);
  t.pa = build_grey_pyramid(t.a.rgb.data(), t.scene.width, t.scene.height, 3, t.a.mask, 4);
  t.pb = build_grey_pyramid(t.b.rgb.data(), t.scene.width, t.scene.height, 3, t.b.mask, 4);
  return t;
}

double rotation_error_deg(const core::Rigid3d& a, const core::Rigid3d& b) {
  return core::rad_to_deg(core::so3::geodesic_distance(a.rotation, b.rotation));
}

core::Rigid3d perturb(const core::Rigid3d& pose, double deg, const Eigen::Vector3d& axis, const Eigen::Vector3d& dt) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(core::deg_to_rad(deg), axis.normalized()).toRotationMatrix();
  return {r * pose.rotation, pose.translation + dt};
}

TEST(GreyPyramid, LevelsHalveAndGradientsOfARampAreExact) {
  const int w = 64, h = 48;
  std::vector<uint8_t> px(size_t(w) * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) px[size_t(y) * w + x] = uint8_t(2 * x + 3 * y);
  const GreyPyramid p = build_grey_pyramid(px.data(), w, h, 1, {}, 3);
  ASSERT_EQ(p.levels.size(), 3u);
  EXPECT_EQ(p.levels[1].width, 32);
  EXPECT_EQ(p.levels[2].height, 12);
  // Interior gradients: 2/255 and 3/255 per pixel at level 0, twice that per level.
  for (int l = 0; l < 3; ++l) {
    const auto& lv = p.levels[size_t(l)];
    const size_t i = size_t(lv.height / 2) * lv.width + lv.width / 2;
    EXPECT_NEAR(lv.gx[i], (2.0 / 255.0) * (1 << l), 1e-5) << "level " << l;
    EXPECT_NEAR(lv.gy[i], (3.0 / 255.0) * (1 << l), 1e-5) << "level " << l;
    EXPECT_FLOAT_EQ(lv.mask[i], 1.0f);
  }
  // A mask's pyramid is the share of in-mask pixels.
  std::vector<uint8_t> mask(size_t(w) * h, 0);
  for (int y = 0; y < h; ++y) mask[size_t(y) * w] = 1;  // column 0 only
  const GreyPyramid q = build_grey_pyramid(px.data(), w, h, 1, mask, 2);
  EXPECT_FLOAT_EQ(q.levels[1].mask[0], 0.5f);
  EXPECT_FLOAT_EQ(q.levels[1].mask[1], 0.0f);
}

TEST(Photometric, RecoversTheTrueTurnFromAPerturbedStart) {
  const TwoViews t = two_views(6.0, {0.2, 1.0, 0.1});
  const SphereScene& scene = t.scene;
  const core::Rigid3d& truth = t.truth;
  const SphereScene::View& a = t.a;
  const GreyPyramid &pa = t.pa, &pb = t.pb;
  const core::Rigid3d start = perturb(truth, 3.0, {1.0, -0.4, 0.3}, {0.004, -0.003, 0.002});
  ASSERT_GT(rotation_error_deg(start, truth), 2.9);
  const PhotometricResult r = refine_photometric(pa, pb, a.pts, a.mask, scene.camera, scene.camera, start);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LT(rotation_error_deg(r.cam_b_from_cam_a, truth), 0.1);
  EXPECT_LT((r.cam_b_from_cam_a.translation - truth.translation).norm(), 1e-3);
  EXPECT_LT(r.cost_after, 0.1 * r.cost_before);
  EXPECT_GT(r.pixels, 2000);  // of the ~3,800 on the sphere
  EXPECT_NEAR(r.change_deg, rotation_error_deg(start, r.cam_b_from_cam_a), 1e-9);
}

TEST(Photometric, NoisyDepthStillBeatsTheStart) {
  const TwoViews t = two_views(8.0, {-0.3, 1.0, 0.2});
  const SphereScene& scene = t.scene;
  const core::Rigid3d& truth = t.truth;
  const SphereScene::View& a = t.a;
  const GreyPyramid &pa = t.pa, &pb = t.pb;
  core::Pointmap noisy = a.pts;
  core::Rng rng(7);
  for (size_t p = 0; p < noisy.num_pixels(); ++p)  // 1 % depth noise along each ray
    for (int c = 0; c < 3; ++c) noisy.xyz[3 * p + c] *= float(1.0 + 0.01 * (rng.uniform(0.0, 1.0) - 0.5) * 2.0);
  const core::Rigid3d start = perturb(truth, 4.0, {0.5, 0.5, -1.0}, {-0.003, 0.002, 0.004});
  const PhotometricResult r = refine_photometric(pa, pb, noisy, a.mask, scene.camera, scene.camera, start);
  ASSERT_TRUE(r.ok) << r.failure;
  EXPECT_LT(rotation_error_deg(r.cam_b_from_cam_a, truth), 0.6);
}

TEST(Photometric, OnlyMaskedPixelsOfViewBCount) {
  // View b's mask cut to its left half: the residuals come from there only, and the pose is
  // still found (the sphere's left half is textured too).
  const TwoViews t = two_views(5.0, {0.0, 1.0, 0.0});
  const SphereScene& scene = t.scene;
  const core::Rigid3d& truth = t.truth;
  const SphereScene::View &a = t.a, &b = t.b;
  std::vector<uint8_t> left = b.mask;
  for (int v = 0; v < scene.height; ++v)
    for (int u = scene.width / 2; u < scene.width; ++u) left[size_t(v) * scene.width + u] = 0;
  const GreyPyramid &pa = t.pa, &full = t.pb;
  const GreyPyramid half = build_grey_pyramid(b.rgb.data(), scene.width, scene.height, 3, left, 4);
  const core::Rigid3d start = perturb(truth, 2.0, {1.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  const PhotometricResult rf = refine_photometric(pa, full, a.pts, a.mask, scene.camera, scene.camera, start);
  const PhotometricResult rh = refine_photometric(pa, half, a.pts, a.mask, scene.camera, scene.camera, start);
  ASSERT_TRUE(rf.ok) << rf.failure;
  ASSERT_TRUE(rh.ok) << rh.failure;
  EXPECT_LT(rh.pixels, 0.7 * rf.pixels);
  EXPECT_LT(rotation_error_deg(rh.cam_b_from_cam_a, truth), 0.2);
}

TEST(Photometric, FailuresKeepTheStart) {
  const TwoViews t = two_views(5.0, {0.0, 1.0, 0.0});
  const SphereScene& scene = t.scene;
  const SphereScene::View& a = t.a;
  const GreyPyramid &pa = t.pa, &pb = t.pb;
  const core::Rigid3d start = perturb(t.truth, 2.0, {1.0, 0.0, 0.0}, {0.0, 0.0, 0.0});
  // No pixel in view a's mask.
  const std::vector<uint8_t> none(a.mask.size(), 0);
  PhotometricResult r = refine_photometric(pa, pb, a.pts, none, scene.camera, scene.camera, start);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("too few points"), std::string::npos) << r.failure;
  EXPECT_TRUE(r.cam_b_from_cam_a.rotation.isApprox(start.rotation));
  // A start that puts the sphere outside view b: no residuals.
  const core::Rigid3d away{start.rotation, start.translation + Eigen::Vector3d(1.0, 0.0, 0.0)};
  r = refine_photometric(pa, pb, a.pts, a.mask, scene.camera, scene.camera, away);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("too few residuals"), std::string::npos) << r.failure;
  // A refinement that would turn the pose by more than allowed is rejected.
  PhotometricOptions tight;
  tight.max_change_deg = 0.5;
  r = refine_photometric(pa, pb, a.pts, a.mask, scene.camera, scene.camera, start, tight);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.failure.find("max_change_deg"), std::string::npos) << r.failure;
  EXPECT_GT(r.change_deg, 1.5);
  EXPECT_TRUE(r.cam_b_from_cam_a.rotation.isApprox(start.rotation));
  // Bad options are input errors.
  PhotometricOptions bad;
  bad.levels = 0;
  EXPECT_THROW(refine_photometric(pa, pb, a.pts, a.mask, scene.camera, scene.camera, start, bad), core::InputError);
}

}  // namespace
}  // namespace host3r::infer
