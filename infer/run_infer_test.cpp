#include "infer/run_infer.h"

#include "core/io/config.h"
#include "core/io/exr.h"
#include "core/io/image.h"
#include "core/io/io_test_util.h"
#include "core/io/safetensors.h"
#include "core/geometry/so3.h"
#include "core/util/rng.h"
#include "core/io/pose_file.h"
#include "eval/pose_metrics.h"
#include "infer/focal.h"
#include "infer/frame_source.h"
#include "infer/pipeline.h"
#include "infer/pointmap_source.h"
#include "nn/autograd/gemm.h"
#include "nn/model/preprocess.h"
#include "infer/testing/synthetic_scene.h"
#include "nn/model/weight_io.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cstring>
#include <fstream>

namespace host3r::infer {
namespace {

namespace fs = core::fs;
using nlohmann::json;


std::string name(int id) { return fmt::format("{:010d}", id); }

// A sequence folder as datagen writes it: an object (two overlapping spheres) seen by cameras
// orbiting it; rgb, mask, depth, poses.json (world_from_cam), intrinsics.json. The rgb is a
// pattern of the pixel index, or with object_texture a smooth texture of the world point (the
// same surface point has the same colour in every view, as photometric alignment needs).
// turntable_step_deg > 0: a video-like path instead of random cameras, the camera circling the
// object at 0.6 m and 20 deg elevation by this many degrees per frame.
std::vector<core::Rigid3d> write_sequence(const fs::path& dir, int frames, int width, int height, double fov_deg,
                                          bool object_texture = false, double turntable_step_deg = 0.0) {
  core::Rng rng(11);
  OrbitSceneOptions orbit;
  orbit.num_frames = frames;
  std::vector<core::Rigid3d> cam_from_world = make_orbit_cameras(orbit, rng);
  if (turntable_step_deg > 0.0)
    for (int f = 0; f < frames; ++f) {
      const double az = f * turntable_step_deg * M_PI / 180.0, el = 20.0 * M_PI / 180.0;
      const Eigen::Vector3d centre = 0.6 * Eigen::Vector3d(std::cos(el) * std::cos(az), std::sin(el), std::cos(el) * std::sin(az));
      const Eigen::Vector3d z = (-centre).normalized();
      const Eigen::Vector3d x = Eigen::Vector3d(0.0, 1.0, 0.0).cross(z).normalized();
      Eigen::Matrix3d world_from_cam_r;
      world_from_cam_r << x, z.cross(x), z;
      cam_from_world[size_t(f)] = core::Rigid3d(world_from_cam_r, centre).inverse();
    }
  core::PinholeCamera cam = core::PinholeCamera::from_fov_x(width, height, fov_deg * M_PI / 180.0);
  for (const char* sub : {"rgb", "mask", "depth"}) fs::create_directories(dir / sub);
  json poses = {{"format", "host3r.poses"}, {"frames", json::array()}};
  for (int f = 0; f < frames; ++f) {
    const core::Pointmap a = sphere_pointmap(cam, cam_from_world[f], Eigen::Vector3d(0, 0, 0), 0.12);
    const core::Pointmap b = sphere_pointmap(cam, cam_from_world[f], Eigen::Vector3d(0.08, 0.05, 0.02), 0.07);
    std::vector<float> depth(static_cast<size_t>(width) * height, 0.0f);
    core::ImageU8 rgb(width, height, 3, 30), mask(width, height, 1, 0);
    for (size_t p = 0; p < depth.size(); ++p) {
      const float za = a.xyz[3 * p + 2], zb = b.xyz[3 * p + 2];
      float z = za > 0 ? za : 0.0f;
      if (zb > 0 && (z == 0.0f || zb < z)) z = zb;
      depth[p] = z;
      if (z > 0) {
        mask.data[p] = 255;
        const Eigen::Vector3d xw =
            cam_from_world[f].inverse() * cam.unproject(Eigen::Vector2d(double(p % width), double(p / width)), z);
        const double t = 0.5 + 0.25 * std::sin(60.0 * xw.x()) * std::cos(50.0 * xw.y()) + 0.2 * std::sin(45.0 * (xw.y() + xw.z()));
        for (int c = 0; c < 3; ++c)
          rgb.data[3 * p + c] = object_texture ? static_cast<uint8_t>(std::lround(40.0 + 180.0 * std::clamp(t, 0.0, 1.0)))
                                               : static_cast<uint8_t>((p * (7 + 13 * c)) % 200 + 40);
      }
    }
    core::write_depth_exr(dir / "depth" / (name(f) + ".exr"), width, height, depth);
    core::write_image(dir / "rgb" / (name(f) + ".png"), rgb);
    core::write_image(dir / "mask" / (name(f) + ".png"), mask);
    const core::Rigid3d wc = cam_from_world[f].inverse();
    json m = json::array();
    for (int r = 0; r < 3; ++r) m.push_back({wc.rotation(r, 0), wc.rotation(r, 1), wc.rotation(r, 2), wc.translation(r)});
    m.push_back({0, 0, 0, 1});
    poses["frames"].push_back({{"id", f}, {"world_from_cam", m}});
  }
  std::ofstream(dir / "poses.json") << poses.dump();
  std::ofstream(dir / "intrinsics.json") << json({{"width", width}, {"height", height}, {"fx", cam.fx}, {"fy", cam.fy},
                                                  {"cx", cam.cx}, {"cy", cam.cy}})
                                                .dump();
  return cam_from_world;
}

// infer on a write_sequence folder with its GT depth as the pointmaps, without progress bars.
InferCommand gt_depth_command(const fs::path& seq, const fs::path& out) {
  InferCommand c;
  c.frames = seq / "rgb";
  c.masks = seq / "mask";
  c.depth_dir = seq;
  c.out = out;
  c.options.progress = false;
  return c;
}

TEST(InferCommand, GroundTruthPointmapsRecoverPoses) {
  core::testing::TempDir tmp("infer");
  const int frames = 8, width = 96, height = 72;
  write_sequence(tmp / "seq", frames, width, height, 60.0);
  InferCommand c = gt_depth_command(tmp / "seq", tmp / "out");
  const InferResult r = run_infer_command(c);
  EXPECT_TRUE(r.failed.empty());
  EXPECT_TRUE(r.global.rotation.shonan.certified);
  // Focal recovered from the pointmaps (Weiszfeld) within a fraction of a pixel.
  const double fx = core::PinholeCamera::from_fov_x(width, height, M_PI / 3).fx;
  for (const FrameResult& f : r.frames) EXPECT_NEAR(f.focal, fx, 0.05 * 1.0) << "focal";
  // The known focal, given, is used as is (ground-truth frames keep their size: scale 1).
  {
    InferCommand k = c;
    k.focal_px = fx;
    k.out = tmp / "out_known_focal";
    const InferResult rk = run_infer_command(k);
    EXPECT_TRUE(rk.failed.empty());
    for (const FrameResult& f : rk.frames) EXPECT_DOUBLE_EQ(f.focal, fx);
  }

  const auto gt = core::read_poses_json(tmp / "seq" / "poses.json");
  const auto est = core::read_poses_json(tmp / "out" / "poses.json");
  ASSERT_EQ(est.size(), static_cast<size_t>(frames));
  const eval::SequencePoseResult m = eval::evaluate_poses(gt, est);
  EXPECT_LT(m.rre_mean_deg, 0.05);
  EXPECT_LT(m.abs_trans_mean_m, 1e-4);  // scene ~0.6 m: < 0.02% after similarity alignment
  EXPECT_DOUBLE_EQ(m.detection_rate_percent, 100.0);

  // Depth in the poses' scale: after the similarity alignment it is the GT depth.
  const double s = m.est_to_gt.scale;
  int w = 0, h = 0;
  const std::vector<float> gt_depth = core::read_depth_exr(tmp / "seq" / "depth" / (name(3) + ".exr"), &w, &h);
  const core::ExrImage est_depth = core::read_exr(tmp / "out" / "depth" / (name(3) + ".exr"), {"Z", "confidence"});
  double worst = 0.0;
  for (size_t p = 0; p < gt_depth.size(); ++p) {
    if (gt_depth[p] > 0) {
      worst = std::max(worst, std::abs(s * est_depth.channel("Z")[p] - gt_depth[p]));
      EXPECT_GE(est_depth.channel("confidence")[p], 1.0f);
    } else {
      EXPECT_EQ(est_depth.channel("Z")[p], 0.0f);
    }
  }
  EXPECT_LT(worst, 1e-4);

  // The other outputs exist and parse.
  const json info = json::parse(core::read_file_text(tmp / "out" / "infer.json"));
  EXPECT_EQ(info["posed_frames"], frames);
  EXPECT_TRUE(info["timings_s"].contains("averaging"));
  EXPECT_GT(info["peak_rss_bytes"].get<int64_t>(), 0);
  const json edges = json::parse(core::read_file_text(tmp / "out" / "edges.json"));
  EXPECT_EQ(edges["edges"].size(), static_cast<size_t>(frames * (frames - 1) / 2));
  const json intr = json::parse(core::read_file_text(tmp / "out" / "intrinsics.json"));
  EXPECT_EQ(intr["frames"].size(), static_cast<size_t>(frames));
  const std::string images = core::read_file_text(tmp / "out" / "colmap" / "images.txt");
  EXPECT_NE(images.find("rgb/0000000007.png"), std::string::npos);
  const std::string ply = core::read_file_text(tmp / "out" / "points.ply");
  EXPECT_EQ(ply.rfind("ply\nformat binary_little_endian 1.0", 0), 0u);
  const std::string glb = core::read_file_text(tmp / "out" / "scene.glb");
  ASSERT_GT(glb.size(), 20u);
  EXPECT_EQ(glb.substr(0, 4), "glTF");
  uint32_t total = 0, json_len = 0;
  std::memcpy(&total, glb.data() + 8, 4);
  std::memcpy(&json_len, glb.data() + 12, 4);
  EXPECT_EQ(total, glb.size());
  const json gltf = json::parse(glb.substr(20, json_len));
  EXPECT_EQ(gltf["cameras"].size(), static_cast<size_t>(frames));
  EXPECT_TRUE(fs::exists(tmp / "out" / "rgb" / (name(0) + ".png")));
  EXPECT_TRUE(fs::exists(tmp / "out" / "mask" / (name(0) + ".png")));
}

// A randomly initialised network of configs/model/NAME and `frames` random 64 x 48 images.
struct RandomNetwork {
  nn::PointmapNet net;
  std::vector<core::ImageU8> frames;
};
RandomNetwork random_network(const std::string& name, int frames, uint64_t seed) {
  RandomNetwork r{nn::PointmapNet(core::load_config<nn::PointmapNetConfig>(fs::path(HOST3R_SOURCE_DIR) / "configs" /
                                                                          "model" / name)),
                  {}};
  core::Rng rng(seed);
  r.net.init_vit(rng);
  for (int f = 0; f < frames; ++f) {
    core::ImageU8 img(64, 48, 3);
    for (auto& px : img.data) px = static_cast<uint8_t>(rng.uniform_int(0, 255));
    r.frames.push_back(std::move(img));
  }
  return r;
}

// Encoder reuse: every frame encoded once, then pairs decoded from the cached encoder outputs,
// give the same bits as the per-pair forward of the same pair batches (with and without a
// matching head). (Different pair batchings may differ in the last bit: GEMMs with fewer than
// 16 output columns go to OpenBLAS, whose row blocking depends on the row count.)
TEST(NetworkPointmaps, EncoderReuseIsBitIdenticalToThePerPairForward) {
  for (const char* model : {"tiny.yaml", "tiny_match.yaml"}) {
    const RandomNetwork r = random_network(model, 4, 9);
    NetworkPointmaps reuse(r.net, r.frames, true), plain(r.net, r.frames, false);
    const std::vector<std::pair<int, int>> pairs = {{0, 1}, {1, 0}, {2, 3}, {3, 1}, {0, 2}};
    // Reuse: first one pair (encodes 0, 1), then the rest in one batch (encodes 2, 3 only).
    std::vector<PairPointmaps> got = reuse.predict({pairs[0]});
    for (PairPointmaps& pm : reuse.predict({pairs.begin() + 1, pairs.end()})) got.push_back(std::move(pm));
    std::vector<PairPointmaps> ref = plain.predict({pairs[0]});
    for (PairPointmaps& pm : plain.predict({pairs.begin() + 1, pairs.end()})) ref.push_back(std::move(pm));
    for (size_t k = 0; k < pairs.size(); ++k) {
      const PairPointmaps& want = ref[k];
      EXPECT_EQ(got[k].pts_a.xyz, want.pts_a.xyz) << model << " pair " << k;
      EXPECT_EQ(got[k].pts_b_in_a.xyz, want.pts_b_in_a.xyz) << model << " pair " << k;
      EXPECT_EQ(got[k].conf_a, want.conf_a) << model << " pair " << k;
      EXPECT_EQ(got[k].conf_b, want.conf_b) << model << " pair " << k;
      EXPECT_EQ(got[k].desc_b.desc, want.desc_b.desc) << model << " pair " << k;
      EXPECT_EQ(got[k].desc_a.conf, want.desc_a.conf) << model << " pair " << k;
    }
  }
}

// One frame has no pair: an error naming the folder, nothing written as if it had been posed.
TEST(InferCommand, OneFrameIsAnError) {
  core::testing::TempDir tmp("infer");
  write_sequence(tmp / "seq", 1, 96, 72, 60.0);
  InferCommand c = gt_depth_command(tmp / "seq", tmp / "out");
  try {
    run_infer_command(c);
    ADD_FAILURE() << "one frame accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("at least 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find((tmp / "seq" / "rgb").string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(tmp / "out" / "poses.json"));
}

TEST(InferCommand, NetworkPlumbingTinyRandomModel) {
  core::testing::TempDir tmp("infer");
  write_sequence(tmp / "seq", 4, 96, 72, 60.0);
  const fs::path cfg_path = fs::path(HOST3R_SOURCE_DIR) / "configs" / "model" / "tiny.yaml";
  const nn::PointmapNetConfig config = core::load_config<nn::PointmapNetConfig>(cfg_path);
  nn::PointmapNet net(config);
  core::Rng rng(5);
  net.init_vit(rng);
  // A random network's pointmaps may be mirrored (negative Weiszfeld focal: every frame would
  // fail before PnP). Negating the x and y output channels of both heads flips the focal's
  // sign, so the plumbing below reaches PnP and the averaging whatever the seed.
  {
    std::vector<core::ImageU8> imgs;
    for (int f : {0, 1})
      imgs.push_back(nn::prepare_image(core::read_image_u8(tmp / "seq" / "rgb" / (name(f) + ".png"), 3), config));
    NetworkPointmaps src(net, imgs);
    const PairPointmaps pm = src.predict({{0, 1}}).front();
    if (estimate_focal_weiszfeld(pm.pts_a).focal < 0.0) {
      for (const char* h : {"downstream_head1", "downstream_head2"}) {
        for (const char* part : {".dpt.head.4.weight", ".dpt.head.4.bias"}) {
          const nn::Tensor& t = net.param(std::string(h) + part);
          const int64_t per = t.numel() / 4;  // output channel first: x, y, z, conf
          for (int64_t k = 0; k < 2 * per; ++k) t.data()[k] = -t.data()[k];
        }
      }
    }
  }
  // A checkpoint carrying its config as metadata, as the trainer writes it.
  core::SafetensorsWriter writer;
  for (const nn::WeightSpec& s : net.table()) {
    const std::vector<float> v = net.param(s.name).to_vector();
    writer.add(s.name, std::vector<int64_t>(s.shape.begin(), s.shape.end()), std::span<const float>(v));
  }
  writer.set_metadata("host3r.model_config", core::config_to_yaml(config));
  writer.write(tmp / "tiny.safetensors");
  const auto meta = nn::read_model_config_metadata(tmp / "tiny.safetensors");
  ASSERT_TRUE(meta.has_value());
  EXPECT_EQ(core::config_to_yaml(*meta), core::config_to_yaml(config));

  InferCommand c;
  c.frames = tmp / "seq" / "rgb";
  c.masks = tmp / "seq" / "mask";
  c.weights = tmp / "tiny.safetensors";
  c.out = tmp / "out";
  c.num_frames = 3;
  c.pairs = "window:2";
  c.options.progress = false;
  c.options.filter.min_inliers = 0;
  c.options.filter.min_inlier_ratio = 0.0;
  const InferResult r = run_infer_command(c);
  EXPECT_EQ(r.width, 128);
  EXPECT_EQ(r.height, 96);
  EXPECT_EQ(r.edges.size(), 3u);
  const core::ImageU8 rgb = core::read_image_u8(tmp / "out" / "rgb" / (name(0) + ".png"));
  EXPECT_EQ(rgb.width, 128);
  const core::ImageU8 mask = core::read_image_u8(tmp / "out" / "mask" / (name(3) + ".png"), 1);
  EXPECT_EQ(mask.height, 96);
  for (uint8_t v : mask.data) ASSERT_TRUE(v == 0 || v == 255);
  const json info = json::parse(core::read_file_text(tmp / "out" / "infer.json"));
  EXPECT_EQ(info["frames"], 3);  // ids 0, 2, 3 (evenly spaced from 4)
  EXPECT_EQ(info["source"]["kind"], "network");
  // Masks given: the frames were cropped to one centred rectangle around their union.
  ASSERT_TRUE(info["crop"].is_object());
  EXPECT_LT(info["crop"]["width"].get<int>(), 96);
  EXPECT_EQ(2 * info["crop"]["x"].get<int>() + info["crop"]["width"].get<int>(), 96);
  EXPECT_EQ(2 * info["crop"]["y"].get<int>() + info["crop"]["height"].get<int>(), 72);
  // poses.json is readable whatever the random network made of the frames.
  const auto est = core::read_poses_json(tmp / "out" / "poses.json");
  const json poses = json::parse(core::read_file_text(tmp / "out" / "poses.json"));
  EXPECT_EQ(est.size() + poses["failed"].size(), 3u);
  // Without metadata the config must be given.
  nn::save_safetensors(net, tmp / "plain.safetensors");
  c.weights = tmp / "plain.safetensors";
  EXPECT_THROW(run_infer_command(c), core::InputError);
  c.model_config = cfg_path;
  c.crop = "full";
  EXPECT_NO_THROW(run_infer_command(c));
  EXPECT_TRUE(json::parse(core::read_file_text(tmp / "out" / "infer.json"))["crop"].is_null());
  // A known focal of the 96 x 72 frames reaches the 128 x 96 network input scaled by 128 / 96,
  // for every frame, with the hand-object crop too (crop width w: scaled by 128 / w).
  c.focal_px = 90.0;
  const InferResult full = run_infer_command(c);
  for (const FrameResult& f : full.frames) EXPECT_NEAR(f.focal, 90.0 * 128.0 / 96.0, 1e-9);
  EXPECT_NEAR(json::parse(core::read_file_text(tmp / "out" / "infer.json"))["options"]["known_focal_network_px"]
                  .get<double>(),
              120.0, 1e-9);
  c.crop = "hand-object";
  const InferResult k = run_infer_command(c);
  const int crop_w = json::parse(core::read_file_text(tmp / "out" / "infer.json"))["crop"]["width"].get<int>();
  for (const FrameResult& f : k.frames) EXPECT_NEAR(f.focal, 90.0 * 128.0 / crop_w, 1e-9);
  c.focal_px = -1.0;
  EXPECT_THROW(run_infer_command(c), core::InputError);
  c.focal_px = 0.0;
  c.crop = "box";
  EXPECT_THROW(run_infer_command(c), core::InputError);
  c.crop = "hand-object";
  // --gemm: the backend of the whole command, recorded in infer.json and restored afterwards.
  const nn::GemmBackend before = nn::gemm_backend();
  EXPECT_EQ(json::parse(core::read_file_text(tmp / "out" / "infer.json"))["options"]["gemm"],
            nn::gemm_backend_name(before));
  c.gemm = "openblas";
  run_infer_command(c);
  EXPECT_EQ(json::parse(core::read_file_text(tmp / "out" / "infer.json"))["options"]["gemm"], "openblas");
  EXPECT_EQ(nn::gemm_backend(), before);
  if (nn::gemm_backend_supported(nn::GemmBackend::kAvx512Bf16)) {
    c.gemm = "avx512_bf16";
    run_infer_command(c);
    EXPECT_EQ(json::parse(core::read_file_text(tmp / "out" / "infer.json"))["options"]["gemm"], "avx512_bf16");
    EXPECT_EQ(nn::gemm_backend(), before);
  }
  c.gemm = "fp16";
  try {
    run_infer_command(c);
    ADD_FAILURE() << "--gemm fp16 accepted";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--gemm"), std::string::npos) << e.what();
  }
}

// Ground-truth pointmaps, except that every forward direction (a < b) has view b's points
// rotated by `error` about camera a: its PnP pose is off by exactly that rotation.
class RotatedForward final : public PointmapSource {
 public:
  RotatedForward(DepthPointmaps& gt, const Eigen::Matrix3d& error) : gt_(gt), error_(error.cast<float>()) {}
  int width() const override { return gt_.width(); }
  int height() const override { return gt_.height(); }
  Eigen::Vector2d principal_point() const override { return gt_.principal_point(); }
  std::vector<uint8_t> focal_mask(int frame) const override { return gt_.focal_mask(frame); }
  const char* name() const override { return "rotated forward"; }
  std::vector<PairPointmaps> predict(const std::vector<std::pair<int, int>>& pairs) override {
    std::vector<PairPointmaps> out = gt_.predict(pairs);
    for (size_t k = 0; k < pairs.size(); ++k) {
      if (pairs[k].first >= pairs[k].second) continue;
      core::Pointmap& pm = out[k].pts_b_in_a;
      for (int v = 0; v < pm.height; ++v)
        for (int u = 0; u < pm.width; ++u)
          if (pm.at(u, v).z() > 0.0f) pm.at(u, v) = error_ * Eigen::Vector3f(pm.at(u, v));
    }
    return out;
  }

 private:
  DepthPointmaps& gt_;
  Eigen::Matrix3f error_;
};

// GT pointmaps of a sphere (radius 0.2 about `centre`) seen by `frames` orbit cameras,
// 64 x 48 with focal 60.
struct OrbitSphere {
  std::vector<core::Rigid3d> cams;
  core::PinholeCamera cam{64, 48, 60.0, 60.0, 32.0, 24.0};
  std::vector<std::vector<float>> depths;
};
OrbitSphere orbit_sphere(int frames, uint64_t seed, const Eigen::Vector3d& centre) {
  core::Rng rng(seed);
  OrbitSceneOptions scene;
  scene.num_frames = frames;
  scene.distance_jitter = 0.0;
  OrbitSphere o;
  o.cams = make_orbit_cameras(scene, rng);
  for (const core::Rigid3d& c : o.cams) {
    const core::Pointmap pm = sphere_pointmap(o.cam, c, centre, 0.2);
    std::vector<float> d(pm.num_pixels());
    for (size_t p = 0; p < d.size(); ++p) d[p] = pm.xyz[3 * p + 2];
    o.depths.push_back(std::move(d));
  }
  return o;
}

// --rotation-gain (infer/pair_measurement.h gain_rotation): a pair whose rotation came out at
// half the angle, turned about the hand-object's centre, is recovered exactly by gain 2, in
// rotation and translation, through both directions and their mean.
TEST(PairMeasurementGain, GainTwoUndoesAHalvedRotationAboutTheCentre) {
  const Eigen::Vector3d axis = Eigen::Vector3d(0.2, 1.0, -0.1).normalized();
  const Eigen::Vector3d c_a(0.01, -0.02, 0.5), c_b(0.0, 0.01, 0.55);  // the object's centre in camera a / b
  auto turn = [&](double deg) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(deg * M_PI / 180.0, axis).toRotationMatrix();
    return core::Rigid3d(r, c_b - r * c_a);  // b_from_a, mapping c_a to c_b
  };
  const core::Rigid3d truth = turn(70.0), shrunk = turn(35.0);
  DirectedPnp forward, backward;  // forward (a = i, b = j): cam_j_from_cam_i; backward the reverse
  forward.ok = backward.ok = true;
  forward.cam_b_from_cam_a = forward.pnp_cam_b_from_cam_a = shrunk;
  backward.cam_b_from_cam_a = backward.pnp_cam_b_from_cam_a = shrunk.inverse();
  forward.centre_in_a = c_a;
  backward.centre_in_a = c_b;
  forward.has_centre = backward.has_centre = true;
  // The pivot keeps its image.
  EXPECT_LT((gain_rotation(shrunk, c_a, 2.0) * c_a - c_b).norm(), 1e-12);
  for (const EdgeDirection direction : {EdgeDirection::kMean, EdgeDirection::kBest}) {
    const PairMeasurement m = measure_pair(forward, backward, direction, RelativePose::kProcrustes, 2.0);
    ASSERT_TRUE(m.ok);
    EXPECT_LT(core::rotation_distance(m.cam_i_from_cam_j, truth.inverse()), 1e-9);
    EXPECT_LT((m.cam_i_from_cam_j.translation - truth.inverse().translation).norm(), 1e-9);
    const PairMeasurement plain = measure_pair(forward, backward, direction, RelativePose::kProcrustes, 1.0);
    EXPECT_NEAR(core::rotation_distance(plain.cam_i_from_cam_j, truth.inverse()) * 180.0 / M_PI, 35.0, 1e-6);
  }
  // A direction without a centre keeps its pose.
  forward.has_centre = backward.has_centre = false;
  const PairMeasurement kept = measure_pair(forward, backward, EdgeDirection::kBest, RelativePose::kProcrustes, 2.0);
  EXPECT_NEAR(core::rotation_distance(kept.cam_i_from_cam_j, truth.inverse()) * 180.0 / M_PI, 35.0, 1e-6);
  // Out-of-range gains are refused by name.
  InferOptions bad;
  bad.rotation_gain = 0.0;
  EXPECT_THROW(bad.check(), core::InputError);
  bad.rotation_gain = std::nan("");
  EXPECT_THROW(bad.check(), core::InputError);
}

TEST(InferPipeline, EdgeMeasurementIsTheMeanOfBothDirections) {
  const OrbitSphere o = orbit_sphere(5, 11, Eigen::Vector3d::Zero());
  const std::vector<core::Rigid3d>& cams = o.cams;
  const core::PinholeCamera& cam = o.cam;
  const std::vector<std::vector<float>>& depths = o.depths;
  DepthPointmaps gt(depths, std::vector<core::PinholeCamera>(cams.size(), cam), cams);
  const double delta = 12.0;  // degrees
  RotatedForward source(gt, core::so3::exp(Eigen::Vector3d(0.3, -0.8, 0.5).normalized() * delta * M_PI / 180.0));
  InferOptions options;
  options.progress = false;
  options.known_focal = cam.fx;
  const std::vector<std::vector<uint8_t>> masks(cams.size());
  for (const EdgeDirection direction : {EdgeDirection::kMean, EdgeDirection::kBest}) {
    options.direction = direction;
    const InferResult r = run_inference(source, masks, options);
    ASSERT_EQ(r.edges.size(), 10u);
    for (const EdgeRecord& e : r.edges) {
      ASSERT_TRUE(e.forward.ok && e.backward.ok);
      const core::Rigid3d truth = cams[e.i] * cams[e.j].inverse();
      const double err = core::rotation_distance(e.edge.cam_i_from_cam_j, truth) * 180.0 / M_PI;
      // The exact direction and the rotated one: their midpoint is delta / 2 off; the direction
      // with more inliers is one of the two.
      if (direction == EdgeDirection::kMean) {
        EXPECT_TRUE(e.used_mean);
        EXPECT_NEAR(err, 0.5 * delta, 0.3) << e.i << "-" << e.j;
        // The translation direction is the mean of the two unit directions.
        const Eigen::Vector3d tf = e.forward.cam_b_from_cam_a.inverse().translation.normalized();
        const Eigen::Vector3d tb = e.backward.cam_b_from_cam_a.translation.normalized();
        EXPECT_NEAR(e.edge.cam_i_from_cam_j.translation.normalized().dot((tf + tb).normalized()), 1.0, 1e-9);
      } else {
        EXPECT_FALSE(e.used_mean);
        EXPECT_NEAR(err, e.backward_preferred ? 0.0 : delta, 0.3) << e.i << "-" << e.j;
      }
    }
  }
}

// A wrong focal biases PnP (it reprojects view b's points with the wrong camera) but not the
// 3-D alignment of view b's two pointmaps, which needs none.
TEST(InferPipeline, ProcrustesPoseNeedsNoFocal) {
  const OrbitSphere o = orbit_sphere(3, 12, Eigen::Vector3d(0.02, -0.01, 0.0));
  const std::vector<core::Rigid3d>& cams = o.cams;
  const core::PinholeCamera& cam = o.cam;
  const std::vector<std::vector<float>>& depths = o.depths;
  DepthPointmaps gt(depths, std::vector<core::PinholeCamera>(cams.size(), cam), cams);
  InferOptions options;
  options.progress = false;
  options.known_focal = 0.7 * cam.fx;
  options.pnp.reprojection_px = 50.0;  // keep the wrong-focal PnP's pixels as inliers
  const std::vector<std::vector<uint8_t>> masks(cams.size());
  double worst_pnp = 0.0, worst_procrustes = 0.0;
  for (const RelativePose pose : {RelativePose::kPnp, RelativePose::kProcrustes}) {
    options.relative_pose = pose;
    const InferResult r = run_inference(gt, masks, options);
    ASSERT_EQ(r.edges.size(), 3u);
    for (const EdgeRecord& e : r.edges) {
      ASSERT_TRUE(e.forward.ok && e.backward.ok) << e.i << "-" << e.j;
      EXPECT_EQ(e.forward.pose_from, pose);
      EXPECT_EQ(e.backward.pose_from, pose);
      const core::Rigid3d truth = cams[e.i] * cams[e.j].inverse();
      const double err = core::rotation_distance(e.edge.cam_i_from_cam_j, truth) * 180.0 / M_PI;
      const double terr = std::acos(std::clamp(
          e.edge.cam_i_from_cam_j.translation.normalized().dot(truth.translation.normalized()), -1.0, 1.0));
      double& worst = pose == RelativePose::kPnp ? worst_pnp : worst_procrustes;
      worst = std::max(worst, err);
      if (pose == RelativePose::kProcrustes) {
        EXPECT_LT(err, 0.05) << e.i << "-" << e.j;
        EXPECT_LT(terr * 180.0 / M_PI, 0.05) << e.i << "-" << e.j;
        // Units: GT pointmaps are metric, so the translation is the true one.
        EXPECT_NEAR(e.edge.cam_i_from_cam_j.translation.norm(), truth.translation.norm(), 1e-4);
      }
    }
  }
  // The premise: the wrong focal does bias PnP (0.54 deg at worst on these edges).
  EXPECT_GT(worst_pnp, 0.3);
  EXPECT_GT(worst_pnp, 10.0 * worst_procrustes);
}

// Ground-truth pointmaps of the sphere with "oracle" descriptors: each pixel's unit outward
// normal (X_world - centre) / |X_world - centre|, so the largest dot product is the nearest
// surface point and the matching head's route sees correct matches up to the pixel grid. The
// cross-view pointmap is replaced by garbage: kMatches must not use it.
class OracleDescriptors final : public PointmapSource {
 public:
  OracleDescriptors(DepthPointmaps& gt, std::vector<core::Rigid3d> cams, Eigen::Vector3d centre)
      : gt_(gt), cams_(std::move(cams)), centre_(centre) {}
  int width() const override { return gt_.width(); }
  int height() const override { return gt_.height(); }
  Eigen::Vector2d principal_point() const override { return gt_.principal_point(); }
  std::vector<uint8_t> focal_mask(int frame) const override { return gt_.focal_mask(frame); }
  const char* name() const override { return "oracle descriptors"; }
  std::vector<PairPointmaps> predict(const std::vector<std::pair<int, int>>& pairs) override {
    std::vector<PairPointmaps> out = gt_.predict(pairs);
    for (size_t k = 0; k < pairs.size(); ++k) {
      PairPointmaps& pm = out[k];
      const core::Rigid3d world_from_a = cams_[size_t(pairs[k].first)].inverse();
      pm.desc_a = describe(pm.pts_a, world_from_a);
      pm.desc_b = describe(pm.pts_b_in_a, world_from_a);
      for (float& x : pm.pts_b_in_a.xyz) x = x * 3.0f + 1.0f;
    }
    return out;
  }

 private:
  DescriptorMap describe(const core::Pointmap& pts, const core::Rigid3d& world_from_cam) const {
    DescriptorMap d{pts.width, pts.height, 3, std::vector<float>(3 * pts.num_pixels(), 0.0f), {}};
    for (size_t p = 0; p < pts.num_pixels(); ++p) {
      const Eigen::Vector3d x(pts.xyz[3 * p], pts.xyz[3 * p + 1], pts.xyz[3 * p + 2]);
      if (!(x.z() > 0)) continue;
      const Eigen::Vector3d n = (world_from_cam * x - centre_).normalized();
      for (int c = 0; c < 3; ++c) d.desc[3 * p + size_t(c)] = float(n[c]);
    }
    return d;
  }
  DepthPointmaps& gt_;
  std::vector<core::Rigid3d> cams_;
  Eigen::Vector3d centre_;
};

TEST(InferPipeline, MatchesPoseFromOracleDescriptors) {
  const Eigen::Vector3d centre(0.01, 0.02, -0.01);
  const OrbitSphere o = orbit_sphere(4, 13, centre);
  DepthPointmaps gt(o.depths, std::vector<core::PinholeCamera>(o.cams.size(), o.cam), o.cams);
  OracleDescriptors source(gt, o.cams, centre);
  InferOptions options;
  options.progress = false;
  options.relative_pose = RelativePose::kMatches;
  options.matching.stride = 2;
  std::vector<std::vector<uint8_t>> masks;
  for (const auto& d : o.depths) {
    std::vector<uint8_t> m(d.size());
    for (size_t p = 0; p < d.size(); ++p) m[p] = d[p] > 0 ? 1 : 0;
    masks.push_back(std::move(m));
  }
  const InferResult r = run_inference(source, masks, options);
  ASSERT_EQ(r.edges.size(), 6u);
  int measured = 0;
  for (const EdgeRecord& e : r.edges) {
    if (!e.forward.ok) continue;  // pairs seeing too little of the same side of the sphere
    ++measured;
    EXPECT_EQ(e.forward.pose_from, RelativePose::kMatches);
    EXPECT_GE(e.forward.num_inliers, options.match_pose.min_inliers);
    const core::Rigid3d truth = o.cams[e.i] * o.cams[e.j].inverse();
    EXPECT_LT(core::rotation_distance(e.edge.cam_i_from_cam_j, truth) * 180.0 / M_PI, 2.0) << e.i << "-" << e.j;
  }
  EXPECT_GE(measured, 3);
  // Pointmaps without descriptors: a clear error.
  try {
    run_inference(gt, masks, options);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs a model with a matching head"), std::string::npos) << e.what();
  }
}

TEST(HandObjectCrop, CentredAspectKeptAndTheUnionInside) {
  // Two 160x120 masks with blobs on either side of the centre: the crop holds their union.
  core::ImageU8 a(160, 120, 1), b(160, 120, 1);
  for (int y = 50; y < 62; ++y)
    for (int x = 70; x < 84; ++x) a.at(x, y) = 255;   // x up to 84 - 80 = 4 right of centre
  for (int y = 58; y < 75; ++y)
    for (int x = 60; x < 78; ++x) b.at(x, y) = 255;   // 20 left, 15 below
  const CropRect r = hand_object_crop({&a, &b}, 160, 120, 128, 96, 0.1);
  ASSERT_FALSE(r.full);
  EXPECT_EQ(r.width * 96, r.height * 128);            // the network input's aspect
  EXPECT_EQ(2 * r.x + r.width, 160);                  // exactly centred
  EXPECT_EQ(2 * r.y + r.height, 120);
  // Half-extents 20 (x) and 15 (y) need 20 / 0.9 = 22.2 -> width >= 44.4, height >= 33.3;
  // multiples of (4, 3) with even margins: 48 x 36.
  EXPECT_EQ(r.width, 48);
  EXPECT_EQ(r.height, 36);
  // The cropped frame reaches the network size with no further crop.
  const nn::PointmapNetConfig config = core::load_config<nn::PointmapNetConfig>(
      fs::path(HOST3R_SOURCE_DIR) / "configs" / "model" / "tiny.yaml");
  core::ImageU8 rgb(160, 120, 3);
  const core::ImageU8 prepared = nn::prepare_image(core::crop_image(rgb, r.x, r.y, r.width, r.height), config);
  const core::ImageU8 whole = nn::prepare_image(rgb, config);
  EXPECT_EQ(prepared.width, whole.width);
  EXPECT_EQ(prepared.height, whole.height);
  // No mask pixel, or a union reaching the border: the whole frame.
  const core::ImageU8 empty(160, 120, 1);
  EXPECT_TRUE(hand_object_crop({&empty}, 160, 120, 128, 96, 0.1).full);
  EXPECT_TRUE(hand_object_crop({}, 160, 120, 128, 96, 0.1).full);
  core::ImageU8 edge = a;
  edge.at(0, 60) = 255;
  const CropRect whole_frame = hand_object_crop({&edge}, 160, 120, 128, 96, 0.1);
  EXPECT_TRUE(whole_frame.full);
  EXPECT_TRUE(whole_frame.clipped);
  EXPECT_FALSE(r.clipped);
  const core::ImageU8 small(80, 60, 1);
  EXPECT_THROW(hand_object_crop({&a, &small}, 160, 120, 128, 96, 0.1), core::InputError);
}

// A 16:9 video whose hand-object spans the frame's height: the crop is the largest centred 4:3
// rectangle (what training's crops look like), not the whole 16:9 frame.
TEST(HandObjectCrop, WideFramesGetTheTrainingAspectAndAreCutLikeTraining) {
  core::ImageU8 tall(1280, 720, 1), compact(1280, 720, 1);
  for (int y = 0; y < 720; ++y)
    for (int x = 600; x < 700; ++x) tall.at(x, y) = 255;
  const CropRect r = hand_object_crop({&tall}, 1280, 720, 4, 3, 0.1);
  ASSERT_FALSE(r.full);
  EXPECT_TRUE(r.clipped);
  EXPECT_EQ(r.width, 960);
  EXPECT_EQ(r.height, 720);
  EXPECT_EQ(r.x, 160);
  EXPECT_EQ(r.y, 0);
  for (int y = 300; y < 420; ++y)
    for (int x = 590; x < 690; ++x) compact.at(x, y) = 255;  // half-extents 50 x 60 about the centre
  const CropRect c = hand_object_crop({&compact}, 1280, 720, 4, 3, 0.1);
  ASSERT_FALSE(c.full);
  EXPECT_FALSE(c.clipped);
  EXPECT_EQ(c.width * 3, c.height * 4);
  EXPECT_GE(c.height, 2 * 60 / 0.9);
  EXPECT_EQ(2 * c.x + c.width, 1280);
  EXPECT_EQ(2 * c.y + c.height, 720);
  // Prepared for the network it is the training size, 128 x 96 for the tiny model.
  const nn::PointmapNetConfig config = core::load_config<nn::PointmapNetConfig>(
      fs::path(HOST3R_SOURCE_DIR) / "configs" / "model" / "tiny.yaml");
  const core::ImageU8 prepared = nn::prepare_image(core::ImageU8(r.width, r.height, 3), config);
  const nn::PrepareGeometry g43 = nn::prepare_geometry(160, 120, config);
  EXPECT_EQ(prepared.width, g43.width);
  EXPECT_EQ(prepared.height, g43.height);
}

TEST(FrameSource, EvenlySpacedAndNumberedFiles) {
  EXPECT_EQ(evenly_spaced_indices(4, 3), (std::vector<int>{0, 2, 3}));
  EXPECT_EQ(evenly_spaced_indices(100, 1), (std::vector<int>{0}));
  EXPECT_EQ(evenly_spaced_indices(5, 60).size(), 5u);
  EXPECT_EQ(evenly_spaced_indices(101, 5), (std::vector<int>{0, 25, 50, 75, 100}));
  core::testing::TempDir tmp("infer");
  fs::create_directories(tmp / "f");
  core::write_image(tmp / "f" / "frame_12.png", core::ImageU8(4, 4, 3, 1));
  core::write_image(tmp / "f" / "frame_3.jpg", core::ImageU8(4, 4, 3, 1));
  core::write_image(tmp / "f" / "notes.png", core::ImageU8(4, 4, 3, 1));
  const auto files = list_numbered_files(tmp / "f");
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0].first, 3);
  EXPECT_EQ(files[1].first, 12);
  core::write_image(tmp / "f" / "other_12.png", core::ImageU8(4, 4, 3, 1));
  EXPECT_THROW(list_numbered_files(tmp / "f"), core::InputError);
}

// --pairs similar:K with the network: the pairs come from the encoder features (every pair says
// why), the consecutive chain is kept; a source without features is a clear error.
TEST(InferPipeline, SimilarPairSelection) {
  const RandomNetwork network = random_network("tiny.yaml", 6, 4);
  NetworkPointmaps source(network.net, network.frames);
  InferOptions options;
  options.progress = false;
  options.known_focal = 50.0;
  options.pairs = PairSelection::kSimilar;
  options.pair_k = 1;
  const std::vector<std::vector<uint8_t>> masks(6);
  const InferResult r = run_inference(source, masks, options);
  ASSERT_GE(r.edges.size(), 5u);
  ASSERT_LT(r.edges.size(), 15u);
  int consecutive = 0;
  for (const EdgeRecord& e : r.edges) {
    EXPECT_TRUE(e.chosen_by == "consecutive" || e.chosen_by == "similar") << e.chosen_by;
    consecutive += e.chosen_by == "consecutive";
  }
  EXPECT_EQ(consecutive, 5);
  const OrbitSphere o = orbit_sphere(3, 14, Eigen::Vector3d::Zero());
  DepthPointmaps gt(o.depths, std::vector<core::PinholeCamera>(o.cams.size(), o.cam), o.cams);
  try {
    run_inference(gt, std::vector<std::vector<uint8_t>>(3), options);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs per-frame features"), std::string::npos) << e.what();
  }
}

TEST(PairSelection, Parse) {
  PairSelection s;
  int k = 0;
  parse_pair_selection("window:3", s, k);
  EXPECT_EQ(s, PairSelection::kWindow);
  EXPECT_EQ(k, 3);
  parse_pair_selection("knn:5", s, k);
  EXPECT_EQ(s, PairSelection::kNearest);
  parse_pair_selection("similar:4", s, k);
  EXPECT_EQ(s, PairSelection::kSimilar);
  EXPECT_EQ(k, 4);
  parse_pair_selection("ladder:5", s, k);
  EXPECT_EQ(s, PairSelection::kLadder);
  EXPECT_EQ(k, 5);
  parse_pair_selection("all", s, k);
  EXPECT_EQ(s, PairSelection::kComplete);
  EXPECT_THROW(parse_pair_selection("window:0", s, k), core::InputError);
  EXPECT_THROW(parse_pair_selection("ring", s, k), core::InputError);
}

}  // namespace
}  // namespace host3r::infer

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
}

namespace host3r::infer {
namespace {

// Writes a lossless FFV1/NUT video whose frame k is filled with colour (10 k, 50, 200 - 10 k).
void write_test_video(const fs::path& path, int frames, int w, int h) {
  AVFormatContext* oc = nullptr;
  ASSERT_GE(avformat_alloc_output_context2(&oc, nullptr, "nut", path.c_str()), 0);
  const AVCodec* enc = avcodec_find_encoder(AV_CODEC_ID_FFV1);
  ASSERT_NE(enc, nullptr);
  AVStream* st = avformat_new_stream(oc, nullptr);
  AVCodecContext* c = avcodec_alloc_context3(enc);
  c->width = w;
  c->height = h;
  c->pix_fmt = AV_PIX_FMT_BGR0;
  c->time_base = {1, 25};
  st->time_base = c->time_base;
  if (oc->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  ASSERT_GE(avcodec_open2(c, enc, nullptr), 0);
  avcodec_parameters_from_context(st->codecpar, c);
  ASSERT_GE(avio_open(&oc->pb, path.c_str(), AVIO_FLAG_WRITE), 0);
  ASSERT_GE(avformat_write_header(oc, nullptr), 0);
  AVPacket* pkt = av_packet_alloc();
  auto drain = [&]() {
    while (avcodec_receive_packet(c, pkt) == 0) {
      av_packet_rescale_ts(pkt, c->time_base, st->time_base);
      pkt->stream_index = st->index;
      av_interleaved_write_frame(oc, pkt);
    }
  };
  for (int k = 0; k < frames; ++k) {
    AVFrame* f = av_frame_alloc();
    f->format = AV_PIX_FMT_BGR0;
    f->width = w;
    f->height = h;
    ASSERT_GE(av_frame_get_buffer(f, 0), 0);
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        uint8_t* p = f->data[0] + y * f->linesize[0] + 4 * x;
        p[0] = static_cast<uint8_t>(200 - 10 * k);  // B
        p[1] = 50;                                  // G
        p[2] = static_cast<uint8_t>(10 * k);        // R
        p[3] = 0;
      }
    }
    f->pts = k;
    ASSERT_GE(avcodec_send_frame(c, f), 0);
    drain();
    av_frame_free(&f);
  }
  avcodec_send_frame(c, nullptr);
  drain();
  av_write_trailer(oc);
  avio_closep(&oc->pb);
  av_packet_free(&pkt);
  avcodec_free_context(&c);
  avformat_free_context(oc);
}

TEST(FrameSource, VideoFramesEvenlySpaced) {
  core::testing::TempDir tmp("infer");
  write_test_video(tmp / "clip.nut", 5, 32, 24);
  std::vector<int64_t> ids;
  int count = 0;
  const std::vector<core::ImageU8> frames = read_video_frames(tmp / "clip.nut", 3, &ids, &count);
  EXPECT_EQ(count, 5);
  ASSERT_EQ(ids, (std::vector<int64_t>{0, 2, 4}));
  ASSERT_EQ(frames.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    ASSERT_EQ(frames[k].width, 32);
    ASSERT_EQ(frames[k].height, 24);
    EXPECT_EQ(frames[k].at(5, 7, 0), 10 * ids[k]);
    EXPECT_EQ(frames[k].at(5, 7, 1), 50);
    EXPECT_EQ(frames[k].at(31, 23, 2), 200 - 10 * ids[k]);
  }
  const std::vector<InputFrame> loaded = load_frames(tmp / "clip.nut", {}, 2);
  ASSERT_EQ(loaded.size(), 2u);
  EXPECT_EQ(loaded[1].id, 4);
  std::ofstream(tmp / "bad.mp4") << "not a video";
  EXPECT_THROW(read_video_frames(tmp / "bad.mp4", 2), core::InputError);
}

// --photometric on ground-truth pointmaps of an object-textured sequence: the exact poses stay
// exact (every refinement starts at the truth), edges.json and infer.json report it, and the
// combinations it cannot serve are input errors.
TEST(InferCommand, PhotometricRefinementKeepsExactPoses) {
  core::testing::TempDir tmp("infer_photometric");
  const int frames = 8;
  write_sequence(tmp / "seq", frames, 128, 96, 60.0, /*object_texture=*/true, /*turntable_step_deg=*/6.0);
  InferCommand c = gt_depth_command(tmp / "seq", tmp / "out");
  // Off by default with GT pointmaps. The complete graph: pairs 6 to 42 deg apart, those under 20
  // refined.
  c.photometric = "on";
  const InferResult r = run_infer_command(c);
  EXPECT_TRUE(r.failed.empty());
  const auto gt = core::read_poses_json(tmp / "seq" / "poses.json");
  const auto est = core::read_poses_json(tmp / "out" / "poses.json");
  const eval::SequencePoseResult m = eval::evaluate_poses(gt, est);
  EXPECT_LT(m.rre_mean_deg, 0.1);
  int tried = 0, kept = 0;
  double worst_change = 0.0;
  std::vector<double> changes;
  for (const EdgeRecord& e : r.edges)
    for (const DirectedPnp* d : {&e.forward, &e.backward}) {
      if (!d->photometric) continue;
      ++tried;
      if (d->photometric->ok) {
        ++kept;
        worst_change = std::max(worst_change, d->photometric->change_deg);
        changes.push_back(d->photometric->change_deg);
        EXPECT_LE(d->photometric->cost_after, d->photometric->cost_before);
      } else {
        EXPECT_FALSE(d->photometric->failure.empty());
      }
    }
  EXPECT_EQ(tried, 2 * (7 + 6 + 5));  // both directions of the pairs 1, 2 and 3 frames apart
  // From the truth a refinement moves by what 8-bit grey levels, bilinear sampling and the
  // spheres' occlusion of each other allow (~1,500 pixels a view here): 0.02-0.62 deg, median
  // ~0.1; the averaged poses stay within 0.05 deg.
  EXPECT_LT(worst_change, 1.0);
  std::sort(changes.begin(), changes.end());
  ASSERT_FALSE(changes.empty());
  EXPECT_LT(changes[changes.size() / 2], 0.2);
  const json edges = json::parse(core::read_file_text(tmp / "out" / "edges.json"));
  int reported = 0;
  for (const json& e : edges["edges"])
    for (const char* dir : {"forward", "backward"})
      if (e[dir].contains("photometric")) {
        ++reported;
        EXPECT_TRUE(e[dir]["photometric"].contains("change_deg"));
      }
  EXPECT_EQ(reported, tried);
  const json info = json::parse(core::read_file_text(tmp / "out" / "infer.json"));
  EXPECT_TRUE(info["timings_s"].contains("pairs_photometric"));
  EXPECT_EQ(info["options"]["photometric"], true);
  EXPECT_GT(kept, 0);

  InferCommand pnp = c;
  pnp.out = tmp / "out_pnp";
  pnp.options.relative_pose = RelativePose::kPnp;
  EXPECT_THROW(run_infer_command(pnp), core::InputError);
  // run_inference without the frames' images: an error naming the need, not a silent skip.
  const OrbitSphere o = orbit_sphere(3, 12, Eigen::Vector3d(0.02, -0.01, 0.0));
  DepthPointmaps source(o.depths, std::vector<core::PinholeCamera>(o.cams.size(), o.cam), o.cams);
  InferOptions options;
  options.progress = false;
  options.photometric = true;
  try {
    run_inference(source, std::vector<std::vector<uint8_t>>(o.cams.size()), options);
    ADD_FAILURE() << "expected an InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--photometric needs the 3 frames' images"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace host3r::infer
