// C++ side of the host3r_data (python/) cross-check: writes analytic Multi-View ObMan shards,
// and dumps what the C++ reader and the trainer's pair sampler make of them as .npy files for
// python/tests/test_host3r_data.py to compare against the Python reader and PairDataset.
//
//   host3r_data_dump write-shards DIR NAME SCENES VIEWS W H SEED PER_SHARD [forearm]
//       train::testing::write_synthetic_shards into DIR as NAME_%05d.h5, each with the sidecar
//       NAME_%05d.json that `datagen generate` writes (size and content checksum); "forearm"
//       relabels the hand pixels of every view's top quarter as forearm (3), which the
//       trainer excludes from the ground truth.
//   host3r_data_dump dump-scenes DIR OUT
//       Every scene of the shards, in SceneIndex order (shard files sorted, scenes by group
//       name), via datagen::MvShardReader: OUT/scene_K/<dataset>.npy and attrs.json.
//   host3r_data_dump dump-pairs DIR OUT DATA_YAML SEED COUNT PAIRS_PER_STEP [validation]
//       Items 0..COUNT-1 of draw_items (pair g = k mod P of step k / P, one process, no
//       symmetrisation) or of draw_validation_pairs, with train::DataOptions from DATA_YAML:
//       OUT/pair_K/{pts1,pts2,valid1,valid2,img1,img2}.npy and meta.json.
//   host3r_data_dump index DIR
//       Opens DIR as `host3r train` does (train::SceneIndex) and reads every view: prints the
//       scene count, or the reader's error (the Python reader's errors are compared with it).
//   host3r_data_dump dump-rng OUT.json SEED STREAM SUB N
//       N draws of each core::Rng method from Rng(SEED, STREAM).substream(SUB), a fresh
//       generator per method, plus an interleaved sequence (the port's bit-exactness check).
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "core/io/config.h"
#include "core/io/npy.h"
#include "core/util/check.h"
#include "core/util/fs.h"
#include "core/util/rng.h"
#include "datagen/mv_shard.h"
#include "train/pair_data.h"
#include "train/testing/synthetic_shards.h"

namespace host3r {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

template <typename T>
void npy(const fs::path& path, std::vector<int64_t> shape, const std::vector<T>& values) {
  core::write_npy(path, core::NpyArray::from<T>(std::move(shape), std::span<const T>(values)));
}

std::vector<double> flat4(const Eigen::Matrix4d& m) {
  std::vector<double> v;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v.push_back(m(r, c));
  return v;
}

std::vector<double> flat3(const Eigen::Matrix3d& m) {
  std::vector<double> v;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) v.push_back(m(r, c));
  return v;
}

void relabel_forearm(const fs::path& path) {
  std::vector<datagen::MvScene> scenes;
  datagen::MvShardInfo info;
  {
    const datagen::MvShardReader reader(path);
    info = reader.info();
    for (int64_t i = 0; i < reader.num_scenes(); ++i) scenes.push_back(reader.read_scene(i, true));
  }
  for (auto& s : scenes) {
    s.spec.has_forearm = true;
    const int w = s.spec.resolution[0], h = s.spec.resolution[1];
    for (auto& v : s.views)
      for (int y = 0; y < h / 4; ++y)
        for (int x = 0; x < w; ++x) {
          uint8_t& label = v.mask[size_t(y * w + x)];
          if (label == datagen::kLabelHand) label = datagen::kLabelForearm;
        }
  }
  datagen::write_mv_shard(path, scenes, info.shard, info.first_scene, info.config_hash, 1);
}

int write_shards(const fs::path& dir, const std::string& name, int scenes, int views, int w, int h, uint64_t seed,
                 int per_shard, bool forearm) {
  const fs::path tmp = dir / (name + ".tmp");
  fs::remove_all(tmp);
  train::testing::write_synthetic_shards(tmp, scenes, views, w, h, seed, per_shard);
  std::vector<fs::path> written;
  for (const auto& e : fs::directory_iterator(tmp)) written.push_back(e.path());
  std::sort(written.begin(), written.end());
  for (size_t k = 0; k < written.size(); ++k) {
    const fs::path h5 = dir / fmt::format("{}_{:05d}.h5", name, k);
    fs::rename(written[k], h5);
    if (forearm) relabel_forearm(h5);
    const datagen::MvShardInfo i = datagen::verify_mv_shard(h5);
    const json side = {{"shard", i.shard},         {"first_scene", i.first_scene},
                       {"num_scenes", i.num_scenes}, {"num_views", i.num_views},
                       {"checksum", fmt::format("{:016x}", i.checksum)},
                       {"bytes", int64_t(fs::file_size(h5))}, {"config_hash", i.config_hash}};
    core::write_file_atomic(fs::path(h5).replace_extension(".json"), side.dump(2) + "\n");
  }
  fs::remove_all(tmp);
  std::printf("host3r_data_dump: %zu shards %s_*.h5 (%d scenes x %d views, %dx%d) in %s\n", written.size(),
              name.c_str(), scenes, views, w, h, dir.string().c_str());
  return 0;
}

int dump_scenes(const fs::path& dir, const fs::path& out) {
  fs::path shard_dir = fs::is_directory(dir / "shards") ? dir / "shards" : dir;
  std::vector<fs::path> paths;
  for (const auto& e : fs::directory_iterator(shard_dir))
    if (e.is_regular_file() && e.path().extension() == ".h5") paths.push_back(e.path());
  std::sort(paths.begin(), paths.end());
  int64_t k = 0;
  for (const fs::path& p : paths) {
    const datagen::MvShardReader reader(p);
    for (int64_t i = 0; i < reader.num_scenes(); ++i, ++k) {
      const datagen::MvScene s = reader.read_scene(i, true);
      const fs::path d = out / fmt::format("scene_{}", k);
      fs::create_directories(d);
      const int64_t V = int64_t(s.views.size()), W = s.spec.resolution[0], H = s.spec.resolution[1];
      std::vector<uint8_t> rgb, mask;
      std::vector<float> depth;
      std::vector<double> K, cfw, vis, params;
      std::vector<int64_t> pixels;
      for (const auto& v : s.views) {
        rgb.insert(rgb.end(), v.rgb.begin(), v.rgb.end());
        depth.insert(depth.end(), v.depth.begin(), v.depth.end());
        mask.insert(mask.end(), v.mask.begin(), v.mask.end());
        const auto k3 = flat3(v.camera.K()), m4 = flat4(v.cam_from_world);
        K.insert(K.end(), k3.begin(), k3.end());
        cfw.insert(cfw.end(), m4.begin(), m4.end());
        vis.insert(vis.end(), {v.hand_visibility, v.object_visibility});
        pixels.insert(pixels.end(), {v.hand_pixels, v.object_pixels});
        params.insert(params.end(), {v.fov_deg, v.distance_m, v.azimuth_deg, v.elevation_deg, v.roll_deg});
      }
      npy(d / "rgb.npy", {V, H, W, 3}, rgb);
      npy(d / "depth.npy", {V, H, W}, depth);
      npy(d / "mask.npy", {V, H, W}, mask);
      npy(d / "K.npy", {V, 3, 3}, K);
      npy(d / "cam_from_world.npy", {V, 4, 4}, cfw);
      npy(d / "visibility.npy", {V, 2}, vis);
      npy(d / "pixels.npy", {V, 2}, pixels);
      npy(d / "camera_params.npy", {V, 5}, params);
      npy(d / "world_from_object.npy", {4, 4}, flat4(s.spec.world_from_object));
      npy(d / "world_from_hand.npy", {4, 4}, flat4(s.spec.world_from_hand));
      npy(d / "world_from_forearm.npy", {4, 4}, flat4(s.spec.world_from_forearm));
      npy(d / "object_from_hand.npy", {4, 4}, flat4(s.spec.grasp.object_from_hand));
      npy(d / "hand_pose.npy", {datagen::kHandPoseSize},
          std::vector<double>(s.spec.hand_pose.data(), s.spec.hand_pose.data() + datagen::kHandPoseSize));
      npy(d / "hand_shape.npy", {int64_t(s.spec.hand_shape.size())},
          std::vector<double>(s.spec.hand_shape.data(), s.spec.hand_shape.data() + s.spec.hand_shape.size()));
      std::vector<double> kp;
      for (const auto& q : s.spec.hand_keypoints) kp.insert(kp.end(), {q.x(), q.y(), q.z()});
      npy(d / "hand_keypoints.npy", {int64_t(s.spec.hand_keypoints.size()), 3}, kp);
      const json attrs = {{"shard", p.filename().string()}, {"local", i},
                          {"index", s.spec.index},          {"seed", s.spec.seed},
                          {"attempt", s.spec.attempt},      {"category", s.spec.category},
                          {"object_name", s.spec.object_name}, {"has_forearm", s.spec.has_forearm},
                          {"grasp_valid", s.spec.grasp.valid}, {"grasp_score", s.spec.grasp.score},
                          {"skin_tone", s.spec.skin_tone},  {"width", W},
                          {"height", H},                    {"views", V}};
      core::write_file_atomic(d / "attrs.json", attrs.dump(2) + "\n");
    }
  }
  std::printf("host3r_data_dump: %lld scenes dumped to %s\n", static_cast<long long>(k), out.string().c_str());
  return 0;
}

void dump_pair(const fs::path& d, const train::PairSample& p) {
  fs::create_directories(d);
  const int64_t W = p.width, H = p.height;
  npy(d / "pts1.npy", {H, W, 3}, p.pts1);
  npy(d / "pts2.npy", {H, W, 3}, p.pts2);
  npy(d / "valid1.npy", {H, W}, p.valid1);
  npy(d / "valid2.npy", {H, W}, p.valid2);
  npy(d / "img1.npy", {3, H, W}, p.img1);
  npy(d / "img2.npy", {3, H, W}, p.img2);
  const json meta = {{"scene", p.scene},
                     {"online_scene", p.online_scene},
                     {"view1", p.view1},
                     {"view2", p.view2},
                     {"covisibility", p.covisibility},
                     {"width", W},
                     {"height", H},
                     {"K1", flat3(p.camera1.K())},
                     {"K2", flat3(p.camera2.K())},
                     {"cam1_from_cam2", flat4(p.cam1_from_cam2)}};
  core::write_file_atomic(d / "meta.json", meta.dump(2) + "\n");
}

int dump_pairs(const fs::path& dir, const fs::path& out, const fs::path& data_yaml, uint64_t seed, int count,
               int pairs_per_step, bool validation) {
  const train::DataOptions options = core::load_config<train::DataOptions>(data_yaml);
  const train::SceneIndex index(dir);
  const train::PairSampler sampler(index, options);
  if (validation) {
    const auto pairs = train::draw_validation_pairs(sampler, seed, count);
    for (int k = 0; k < count; ++k) dump_pair(out / fmt::format("pair_{}", k), pairs[size_t(k)]);
  } else {
    for (int k = 0; k < count;) {
      const int64_t step = k / pairs_per_step;
      const auto items = train::draw_items(sampler, seed, step, 0, 0, 1, pairs_per_step, false);
      for (int g = 0; g < pairs_per_step && k < count; ++g, ++k) dump_pair(out / fmt::format("pair_{}", k), items[size_t(g)]);
    }
  }
  std::printf("host3r_data_dump: %d %s pairs dumped to %s\n", count, validation ? "validation" : "training",
              out.string().c_str());
  return 0;
}

int index_shards(const fs::path& dir) {
  const train::SceneIndex index(dir);
  for (size_t s = 0; s < index.scenes().size(); ++s)
    for (size_t v = 0; v < index.scenes()[s].views.size(); ++v) index.read_view(int64_t(s), int(v));
  std::printf("host3r_data_dump: %zu scenes, %lld views\n", index.scenes().size(),
              static_cast<long long>(index.num_views()));
  return 0;
}

int dump_rng(const fs::path& out, uint64_t seed, uint64_t stream, uint64_t sub, int n) {
  const core::Rng base = core::Rng(seed, stream).substream(sub);
  json j;
  j["stream"] = base.stream();
  core::Rng a = base, b = base, c = base, d = base, e = base, f = base;
  for (int i = 0; i < n; ++i) {
    j["next_u64"].push_back(a.next_u64());
    j["uniform"].push_back(b.uniform());
    j["uniform_int"].push_back(c.uniform_int(-3, 1000));
    j["normal"].push_back(d.normal());
    j["bernoulli"].push_back(e.bernoulli(0.3));
    // Interleaved: the block position carries over between methods of one generator.
    j["mixed"].push_back(f.next_u32());
    j["mixed"].push_back(f.uniform(-2.0, 5.0));
    j["mixed"].push_back(f.uniform_int(0, 6));
    j["mixed"].push_back(f.normal(1.0, 0.5));
  }
  // How this build compiled Rng::uniform(lo, hi): lo + (hi - lo) u rounded once (fused
  // multiply-add, the default -march=native build on an FMA CPU) or twice.
  j["fused"] = nullptr;
  for (uint64_t k = 0; k < 10000 && j["fused"].is_null(); ++k) {
    core::Rng p = base.substream(k), q = base.substream(k);
    const double u = p.uniform(), x = q.uniform(-2.0, 5.0);
    volatile double scaled = 7.0 * u;
    const double twice = -2.0 + scaled, once = std::fma(7.0, u, -2.0);
    if (twice != once) j["fused"] = x == once;
  }
  core::write_file_atomic(out, j.dump(1) + "\n");
  return 0;
}

}  // namespace
}  // namespace host3r

int main(int argc, char** argv) {
  try {
    const std::vector<std::string> a(argv + 1, argv + argc);
    if (a.size() >= 9 && a[0] == "write-shards")
      return host3r::write_shards(a[1], a[2], std::stoi(a[3]), std::stoi(a[4]), std::stoi(a[5]), std::stoi(a[6]),
                                  std::stoull(a[7]), std::stoi(a[8]), a.size() > 9 && a[9] == "forearm");
    if (a.size() == 3 && a[0] == "dump-scenes") return host3r::dump_scenes(a[1], a[2]);
    if (a.size() >= 7 && a[0] == "dump-pairs")
      return host3r::dump_pairs(a[1], a[2], a[3], std::stoull(a[4]), std::stoi(a[5]), std::stoi(a[6]),
                                a.size() > 7 && a[7] == "validation");
    if (a.size() == 2 && a[0] == "index") return host3r::index_shards(a[1]);
    if (a.size() == 6 && a[0] == "dump-rng")
      return host3r::dump_rng(a[1], std::stoull(a[2]), std::stoull(a[3]), std::stoull(a[4]), std::stoi(a[5]));
    std::fprintf(stderr,
                 "usage: host3r_data_dump write-shards DIR NAME SCENES VIEWS W H SEED PER_SHARD [forearm]\n"
                 "       host3r_data_dump dump-scenes DIR OUT\n"
                 "       host3r_data_dump dump-pairs DIR OUT DATA_YAML SEED COUNT PAIRS_PER_STEP [validation]\n"
                 "       host3r_data_dump index DIR\n"
                 "       host3r_data_dump dump-rng OUT.json SEED STREAM SUB N\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "host3r_data_dump: %s\n", e.what());
    return 1;
  }
}
