// Multi-View ObMan generator: cross-view geometric consistency of the rendered ground truth,
// determinism across shard splits and worker counts, rerun safety, shard reader, sequences.
// Needs EGL (llvmpipe is enough): label "render".
#include <gtest/gtest.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/io/config.h"
#include "core/io/exr.h"
#include "core/io/mesh_io.h"
#include "core/util/fs.h"
#include "core/util/stats.h"
#include "datagen/mesh_sdf.h"
#include "datagen/mv_generate.h"
#include "datagen/mv_obman.h"
#include "datagen/mv_sequence.h"
#include "datagen/mv_shard.h"
#include "core/io/pose_file.h"
#include "render/renderer.h"

namespace host3r::datagen {
namespace {

namespace fs = std::filesystem;

MvObmanOptions small_options() {
  return core::load_config<MvObmanOptions>(std::string(HOST3R_TEST_SOURCE_DIR) + "/configs/datagen/mv_obman_small.yaml");
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("host3r_mv_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

// Bilinear depth at a sub-pixel position when the four neighbours are valid, agree within
// `edge` metres (no silhouette or occlusion edge in between) and carry the same label.
bool bilinear_depth(const MvView& v, const Eigen::Vector2d& uv, uint8_t label, double edge, double* out) {
  const int u0 = int(std::floor(uv.x())), v0 = int(std::floor(uv.y()));
  if (u0 < 0 || v0 < 0 || u0 + 1 >= v.camera.width || v0 + 1 >= v.camera.height) return false;
  double d[4];
  float lo = 1e9f, hi = 0;
  for (int k = 0; k < 4; ++k) {
    const size_t p = size_t(v0 + k / 2) * size_t(v.camera.width) + size_t(u0 + k % 2);
    if (v.mask[p] != label || !(v.depth[p] > 0)) return false;
    d[k] = v.depth[p];
    lo = std::min(lo, v.depth[p]);
    hi = std::max(hi, v.depth[p]);
  }
  if (hi - lo > edge) return false;
  const double a = uv.x() - u0, b = uv.y() - v0;
  *out = (1 - b) * ((1 - a) * d[0] + a * d[1]) + b * ((1 - a) * d[2] + a * d[3]);
  return true;
}

Eigen::Vector3d apply(const Eigen::Matrix4d& m, const Eigen::Vector3d& p) {
  return m.topLeftCorner<3, 3>() * p + m.topRightCorner<3, 1>();
}

TEST(MvObman, CrossViewConsistency) {
  MvObmanOptions o = small_options();
  o.cameras.views_per_scene = 4;
  o.intrinsics.resolutions = {{192, 144}};
  o.rejection.min_object_visibility = 0.3;
  const MvSceneGenerator gen(o);
  render::Renderer renderer;
  // Scene 0 of the small config: four views sharing enough surface (scene 3 did before hand
  // shapes were drawn per scene; now its views barely overlap).
  const MvScene s = gen.generate(renderer, 0);
  ASSERT_EQ(s.views.size(), 4u);
  std::vector<double> pixel_err, depth_err;
  int64_t lifted = 0;
  for (size_t n = 0; n < s.views.size(); ++n) {
    const MvView& vn = s.views[n];
    const Eigen::Matrix4d world_from_n = vn.cam_from_world.inverse();
    for (size_t m = 0; m < s.views.size(); ++m) {
      if (m == n) continue;
      const MvView& vm = s.views[m];
      const Eigen::Matrix4d m_from_n = vm.cam_from_world * world_from_n;
      const Eigen::Matrix4d n_from_m = m_from_n.inverse();
      for (int y = 0; y < vn.camera.height; y += 2)
        for (int x = 0; x < vn.camera.width; x += 2) {
          const size_t p = size_t(y) * size_t(vn.camera.width) + size_t(x);
          const uint8_t label = vn.mask[p];
          if (label != kLabelHand && label != kLabelObject) continue;
          ASSERT_GT(vn.depth[p], 0.f);
          ++lifted;
          // X^{n,m} = P_m P_n^-1 H(X^n): lift with depth and K, move with the poses.
          const Eigen::Vector3d xm = apply(m_from_n, vn.camera.unproject({x, y}, vn.depth[p]));
          if (xm.z() <= 0) continue;
          const Eigen::Vector2d uv = vm.camera.project(xm);
          double d = 0;
          if (!bilinear_depth(vm, uv, label, 0.004, &d)) continue;  // not visible in m (or at an edge)
          if (std::abs(d - xm.z()) > 0.01) continue;                 // occluded in m
          depth_err.push_back(std::abs(d - xm.z()));
          // The surface point that view m sees at uv, brought back into view n: it must land
          // on the pixel it came from.
          const Eigen::Vector2d back = vn.camera.project(apply(n_from_m, vm.camera.unproject(uv, d)));
          pixel_err.push_back((back - Eigen::Vector2d(x, y)).norm());
        }
    }
  }
  ASSERT_GT(lifted, 500);
  ASSERT_GT(pixel_err.size(), size_t(lifted / 10)) << "too few co-visible pixels";
  EXPECT_LT(core::upper_median(pixel_err), 0.5);
  EXPECT_LT(core::upper_median(depth_err), 0.001);

  // A half-pixel error in the principal point of view m (the classic pixel-centre mistake)
  // breaks the check: the test can fail.
  MvView shifted = s.views[1];
  shifted.camera.cx += 0.5;
  shifted.camera.cy += 0.5;
  std::vector<double> shifted_err;
  const MvView& v0 = s.views[0];
  const Eigen::Matrix4d m_from_0 = shifted.cam_from_world * v0.cam_from_world.inverse();
  for (int y = 0; y < v0.camera.height; ++y)
    for (int x = 0; x < v0.camera.width; ++x) {
      const size_t p = size_t(y) * size_t(v0.camera.width) + size_t(x);
      if (v0.mask[p] != kLabelObject && v0.mask[p] != kLabelHand) continue;
      const Eigen::Vector3d xm = apply(m_from_0, v0.camera.unproject({x, y}, v0.depth[p]));
      double d = 0;
      const Eigen::Vector2d uv = shifted.camera.project(xm);
      if (!bilinear_depth(shifted, uv, v0.mask[p], 0.004, &d) || std::abs(d - xm.z()) > 0.01) continue;
      const Eigen::Vector2d back = v0.camera.project(apply(m_from_0.inverse(), shifted.camera.unproject(uv, d)));
      shifted_err.push_back((back - Eigen::Vector2d(x, y)).norm());
    }
  ASSERT_GE(shifted_err.size(), size_t(10)) << "too few co-visible pixels in the shifted view";
  EXPECT_GT(core::upper_median(shifted_err), core::upper_median(pixel_err) + 0.1);

  // Visibility ratios are ratios, consistent with the masks' pixel counts.
  for (const MvView& v : s.views) {
    EXPECT_GE(v.object_visibility, o.rejection.min_object_visibility);
    EXPECT_LE(v.object_visibility, 1.0 + 1e-9);
    EXPECT_EQ(std::count(v.mask.begin(), v.mask.end(), kLabelObject), v.object_pixels);
    EXPECT_EQ(std::count(v.mask.begin(), v.mask.end(), kLabelHand), v.hand_pixels);
  }
}

std::map<std::string, std::string> checksums(const fs::path& dir) {
  const auto j = nlohmann::json::parse(core::read_file_text(dir / "manifest.json"));
  std::map<std::string, std::string> out;
  for (const auto& s : j.at("shards")) out[s.at("file").get<std::string>()] = s.at("checksum").get<std::string>();
  return out;
}

// Regression: sample_spec builds a fresh MeshSdf per call; a second call must give the same
// scene (it did not while the SDF's edge normals were summed into uninitialised vectors).
TEST(MvObman, SampleSpecTwiceGivesTheSameScene) {
  const MvSceneGenerator gen(small_options());
  for (uint64_t i = 0; i < 6; ++i) {
    const MvSceneSpec a = gen.sample_spec(i, 0), b = gen.sample_spec(i, 0);
    EXPECT_EQ(a.object.vertices, b.object.vertices) << "scene " << i;
    EXPECT_EQ(a.grasp.pose, b.grasp.pose) << "scene " << i;
    EXPECT_EQ(a.grasp.object_from_hand, b.grasp.object_from_hand) << "scene " << i;
    EXPECT_EQ(a.hand_pose, b.hand_pose) << "scene " << i;
  }
}

// The SHOWMe-like appearance keys (product textures, skin detail) change how a scene looks,
// never what it is: same object geometry, grasp, hand and world pose as the defaults.
TEST(MvObman, ProductTexturesAndSkinDetailKeepTheScene) {
  const MvObmanOptions plain = small_options();
  MvObmanOptions showme = plain;
  showme.appearance.texture_style = "product";
  showme.appearance.texture_size = 128;
  showme.appearance.skin_detail = 0.25;
  const MvSceneGenerator a(plain), b(showme);
  for (uint64_t i = 0; i < 3; ++i) {
    const MvSceneSpec s = a.sample_spec(i, 0), t = b.sample_spec(i, 0);
    EXPECT_EQ(s.object.vertices, t.object.vertices) << "scene " << i;
    EXPECT_EQ(s.grasp.pose, t.grasp.pose) << "scene " << i;
    EXPECT_EQ(s.world_from_object, t.world_from_object) << "scene " << i;
    EXPECT_EQ(s.hand.vertices, t.hand.vertices) << "scene " << i;
    EXPECT_EQ(t.object.texture.width, 128);
    EXPECT_NE(s.object.texture.rgb, t.object.texture.rgb) << "scene " << i;
    EXPECT_EQ(s.hand_material.procedural, render::Material::Procedural::kNone);
    EXPECT_EQ(t.hand_material.procedural, render::Material::Procedural::kNoise);
    // The skin pattern darkens the skin (never a foreign colour) at a 2-4 mm feature size.
    EXPECT_GE(t.hand_material.procedural_scale, 0.002f);
    EXPECT_LE(t.hand_material.procedural_scale, 0.004f);
    Eigen::Vector3f mean = Eigen::Vector3f::Zero();
    for (const auto& c : t.hand.colors) mean += c;
    mean /= float(t.hand.colors.size());
    for (int k = 0; k < 3; ++k) {
      EXPECT_LT(t.hand_material.albedo2[k], mean[k]);
      EXPECT_GT(t.hand_material.albedo2[k], 0.5f * mean[k]);
    }
  }
}

// product_texture_probability mixes the product style into category-textured data: about that
// share of scenes get it, each scene keeps its geometry and grasp, and a scene that does not
// get it is the default scene bit for bit.
TEST(MvObman, ProductTextureProbabilityMixesStylesPerScene) {
  const MvObmanOptions plain = small_options();
  MvObmanOptions mixed = plain;
  mixed.appearance.product_texture_probability = 0.5;
  const MvSceneGenerator a(plain), b(mixed);
  int product = 0;
  const int n = 16;
  for (uint64_t i = 0; i < uint64_t(n); ++i) {
    const MvSceneSpec s = a.sample_spec(i, 0), t = b.sample_spec(i, 0);
    EXPECT_EQ(s.object.vertices, t.object.vertices) << "scene " << i;
    EXPECT_EQ(s.grasp.pose, t.grasp.pose) << "scene " << i;
    if (s.object.texture.rgb != t.object.texture.rgb) ++product;
  }
  EXPECT_GE(product, 3);
  EXPECT_LE(product, 13);
  MvObmanOptions bad = mixed;
  bad.appearance.texture_style = "noise";
  EXPECT_THROW(bad.check(), core::InputError);
}

// The hand shape is drawn per scene within the configured ranges, the grasp is synthesised
// with it (its contacts and penetration are those of the shaped hand), and the rendered mesh
// is the shaped hand.
TEST(MvObman, HandShapeIsRandomisedPerSceneAndGraspedWith) {
  const MvObmanOptions o = small_options();
  const MvSceneGenerator gen(o);
  const int n = gen.hand().num_shape_params();
  std::vector<Eigen::VectorXd> shapes;
  for (uint64_t i = 0; i < 3; ++i) {
    const MvSceneSpec s = gen.sample_spec(i, 0);
    ASSERT_EQ(s.hand_shape.size(), n);
    EXPECT_EQ(s.grasp.shape, s.hand_shape);
    EXPECT_GE(std::exp(s.hand_shape[0]), o.hand_shape.scale.first);
    EXPECT_LE(std::exp(s.hand_shape[0]), o.hand_shape.scale.second);
    for (int f = 1; f < n; ++f) {
      EXPECT_GE(std::exp(s.hand_shape[f]), o.hand_shape.finger_length.first);
      EXPECT_LE(std::exp(s.hand_shape[f]), o.hand_shape.finger_length.second);
    }
    const HandOutput posed = gen.hand().forward(s.hand_pose, s.hand_shape);
    ASSERT_EQ(posed.vertices.size(), s.hand.vertices.size());
    for (size_t v = 0; v < posed.vertices.size(); v += 97)
      EXPECT_LT((posed.vertices[v].cast<float>() - s.hand.vertices[v]).norm(), 1e-6f);
    // Penetration as stored equals the shaped hand's, measured again here.
    const MeshSdf sdf(s.object);
    double deepest = 0;
    for (const auto& p : grasp_vertices(gen.hand(), s.grasp)) deepest = std::max(deepest, -sdf.query(p).distance);
    EXPECT_NEAR(deepest, s.grasp.max_penetration, 1e-9) << "scene " << i;
    shapes.push_back(s.hand_shape);
  }
  EXPECT_NE(shapes[0], shapes[1]);
  EXPECT_NE(shapes[1], shapes[2]);
  MvObmanOptions neutral = o;
  neutral.hand_shape.scale = {1.0, 1.0};
  neutral.hand_shape.finger_length = {1.0, 1.0};
  EXPECT_EQ(MvSceneGenerator(neutral).sample_spec(0, 0).hand_shape, Eigen::VectorXd::Zero(n));
}

TEST(MvObman, DeterministicAcrossShardsAndWorkersAndRerunsSafe) {
  const MvObmanOptions o = small_options();
  const fs::path a = fresh_dir("a"), b = fresh_dir("b");
  MvRunOptions ra{.out = a, .workers = 1, .progress = false};
  const MvRunReport r1 = generate_mv_obman(o, ra);
  EXPECT_EQ(r1.shards_total, 3);
  EXPECT_EQ(r1.shards_written, 3);
  EXPECT_EQ(r1.scenes_written, o.scenes);
  EXPECT_EQ(r1.views_written, o.scenes * o.cameras.views_per_scene);

  for (int i = 0; i < 2; ++i) {
    MvRunOptions rb{.out = b, .shard_index = i, .shard_count = 2, .workers = 2, .progress = false};
    const MvRunReport r = generate_mv_obman(o, rb);
    EXPECT_EQ(r.shards_assigned, i == 0 ? 2 : 1);
  }
  const auto ca = checksums(a), cb = checksums(b);
  ASSERT_EQ(ca.size(), 3u);
  EXPECT_EQ(ca, cb);
  const auto manifest = nlohmann::json::parse(core::read_file_text(a / "manifest.json"));
  EXPECT_EQ(manifest.at("scenes_complete").get<int64_t>(), o.scenes);
  EXPECT_TRUE(fs::exists(a / "config.yaml"));

  // A complete folder: nothing to do.
  const MvRunReport r2 = generate_mv_obman(o, ra);
  EXPECT_EQ(r2.shards_skipped, 3);
  EXPECT_EQ(r2.shards_written, 0);

  // A truncated shard is detected and regenerated, identically.
  const fs::path victim = a / "shards" / "shard_00001.h5";
  fs::resize_file(victim, fs::file_size(victim) / 2);
  EXPECT_THROW(verify_mv_shard(victim), core::InputError);
  const MvRunReport r3 = generate_mv_obman(o, ra);
  EXPECT_EQ(r3.shards_skipped, 2);
  EXPECT_EQ(r3.shards_written, 1);
  EXPECT_EQ(checksums(a), cb);
  EXPECT_NO_THROW(verify_mv_shard(victim));

  // A sidecar whose checksum does not match (e.g. a shard overwritten by hand) is redone too.
  {
    const fs::path side = a / "shards" / "shard_00002.json";
    auto j = nlohmann::json::parse(core::read_file_text(side));
    j["checksum"] = "0000000000000000";
    core::write_file_atomic(side, j.dump());
  }
  EXPECT_EQ(generate_mv_obman(o, ra).shards_written, 1);

  // Other options in the same folder are refused.
  MvObmanOptions other = o;
  other.seed += 1;
  EXPECT_THROW(generate_mv_obman(other, ra), core::InputError);

  // Reader: shapes, poses and pointmaps from depth + K.
  MvShardReader reader(a / "shards" / "shard_00000.h5");
  ASSERT_EQ(reader.num_scenes(), 2);
  const MvScene s = reader.read_scene(1);
  EXPECT_EQ(s.spec.index, 1u);
  ASSERT_EQ(int(s.views.size()), o.cameras.views_per_scene);
  const MvView& v = s.views[0];
  const size_t px = size_t(v.camera.width) * size_t(v.camera.height);
  EXPECT_EQ(v.rgb.size(), 3 * px);
  EXPECT_EQ(v.depth.size(), px);
  const MvView one = reader.read_view(1, 2);
  EXPECT_EQ(one.depth, s.views[2].depth);
  EXPECT_EQ(one.cam_from_world, s.views[2].cam_from_world);
  const core::Pointmap pw = view_pointmap_world(v);
  const core::Pointmap pc = view_pointmap(v);
  for (size_t p = 0; p < px; ++p) {
    if (!(v.depth[p] > 0)) continue;
    EXPECT_NEAR(pc.xyz[3 * p + 2], v.depth[p], 1e-6);
    const Eigen::Vector3d w(pw.xyz[3 * p], pw.xyz[3 * p + 1], pw.xyz[3 * p + 2]);
    EXPECT_NEAR(apply(v.cam_from_world, w).z(), v.depth[p], 1e-4);
    break;
  }
  // Scene content equals a fresh in-memory generation.
  const MvSceneGenerator gen(o);
  render::Renderer renderer;
  const MvScene fresh = gen.generate(renderer, 1);
  EXPECT_EQ(fresh.views[0].depth, v.depth);
  EXPECT_EQ(fresh.views[0].rgb, v.rgb);
  EXPECT_EQ(fresh.spec.world_from_hand, s.spec.world_from_hand);

  const std::string text = inspect_mv_obman(a, 8, 64, nullptr);
  EXPECT_NE(text.find(std::to_string(o.scenes) + " scenes"), std::string::npos) << text;
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(MvObman, SequenceLayoutAndGroundTruth) {
  const MvObmanOptions o = small_options();
  const MvSceneGenerator gen(o);
  render::Renderer renderer;
  const fs::path d = fresh_dir("seq");
  const MvSequenceReport rep = write_mv_sequence(gen, renderer, d);
  EXPECT_EQ(rep.frames, o.sequence.frames);
  const auto poses = core::read_poses_json(d / "poses.json");
  ASSERT_EQ(int(poses.size()), o.sequence.frames);
  const core::TriangleMesh mesh = core::load_mesh(d / "gt_mesh" / "ho" / "homesh.ply");
  const MeshSdf sdf(mesh);
  const auto intr = nlohmann::json::parse(core::read_file_text(d / "intrinsics.json"));
  core::PinholeCamera cam{intr.at("width").get<int>(), intr.at("height").get<int>(), intr.at("fx").get<double>(),
                          intr.at("fy").get<double>(), intr.at("cx").get<double>(), intr.at("cy").get<double>()};
  // Depth lifted with K and world_from_cam lies on the GT mesh.
  for (int t : {0, o.sequence.frames / 2}) {
    int w = 0, h = 0;
    const auto depth = core::read_depth_exr(d / "depth" / fmt::format("{:010d}.exr", t), &w, &h);
    ASSERT_EQ(w, cam.width);
    std::vector<double> dist;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (depth[size_t(y * w + x)] > 0)
          dist.push_back(std::abs(sdf.signed_distance(apply(poses[size_t(t)].world_from_cam, cam.unproject({x, y}, depth[size_t(y * w + x)])))));
    ASSERT_GT(dist.size(), 50u);
    EXPECT_LT(core::upper_median(dist), 5e-4);
  }
  // Frames move: consecutive poses differ.
  EXPECT_GT((poses[0].world_from_cam - poses[1].world_from_cam).norm(), 1e-3);
  EXPECT_TRUE(fs::exists(d / "icp_res" / "0000000000" / "f_trans.txt"));
  EXPECT_TRUE(fs::exists(d / "mask" / "0000000000.png"));
  fs::remove_all(d);
}

}  // namespace
}  // namespace host3r::datagen
