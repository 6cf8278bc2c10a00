// Pairs rendered on the fly (data.online_share, train/online_scenes.h): fresh scenes of the
// small CI datagen config through Mesa's renderer (label "render", like the other tests that
// need EGL), against the shard path over analytic shards.
#include "train/online_scenes.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <thread>

#include "core/io/config.h"
#include "core/io/io_test_util.h"
#include "core/util/fs.h"
#include "train/pair_data.h"
#include "train/testing/pair_checks.h"
#include "train/testing/synthetic_shards.h"
#include "train/trainer.h"

namespace host3r::train {
namespace {

namespace fs = std::filesystem;
using testing::expect_consistent;

class PairDataTest : public testing::SyntheticShardsTest {};

DataOptions online_options(double share) {
  DataOptions o;
  o.resolutions = {{48, 32}};
  o.online_share = share;
  o.online_config = std::string(HOST3R_TEST_SOURCE_DIR) + "/configs/datagen/mv_obman_small.yaml";
  return o;
}

double pair_rotation_deg(const PairSample& p) {
  const Eigen::Matrix3d r = p.cam1_from_cam2.topLeftCorner<3, 3>();
  return std::acos(std::clamp((r.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / M_PI;
}

TEST_F(PairDataTest, PairsRenderedOnTheFlyAreFreshConsistentAndDeterministic) {
  const SceneIndex index(dir_);
  const PairSampler sampler(index, online_options(1.0));
  ASSERT_NE(sampler.online(), nullptr);
  const auto items = draw_items(sampler, 4, 3, 0, 0, 1, 4, true);
  ASSERT_EQ(items.size(), 4u);
  for (int k = 0; k < 2; ++k) {
    const PairSample& p = items[size_t(2 * k)];
    EXPECT_EQ(p.scene, -1);
    const uint64_t first = OnlineScenes::first_scene(3, k);
    ASSERT_GE(uint64_t(p.online_scene), first) << k;
    EXPECT_LT(uint64_t(p.online_scene), first + uint64_t(kOnlineScenesPerPair)) << k;
    EXPECT_NE(p.view1, p.view2);
    EXPECT_GE(p.covisibility, sampler.options().min_covisibility) << k;
    expect_consistent(p, 0.5);  // GT points reproject onto their pixels through the augmented K
    EXPECT_EQ(items[size_t(2 * k + 1)].online_scene, p.online_scene);  // the swapped order
  }
  EXPECT_NE(items[0].online_scene, items[2].online_scene);
  // The same (seed, step, item) renders the same pair, on this thread and on a new one (its own
  // renderer); another step renders other scenes.
  const auto again = draw_items(sampler, 4, 3, 0, 0, 1, 4, true);
  std::vector<PairSample> other_thread;
  std::thread([&] { other_thread = draw_items(sampler, 4, 3, 0, 0, 1, 4, true); }).join();
  for (size_t i = 0; i < items.size(); ++i) {
    EXPECT_EQ(again[i].img1, items[i].img1) << i;
    EXPECT_EQ(again[i].pts2, items[i].pts2) << i;
    ASSERT_EQ(other_thread.size(), items.size());
    EXPECT_EQ(other_thread[i].img1, items[i].img1) << i;
    EXPECT_EQ(other_thread[i].valid2, items[i].valid2) << i;
  }
  const auto next_step = draw_items(sampler, 4, 4, 0, 0, 1, 4, true);
  EXPECT_NE(next_step[0].online_scene, items[0].online_scene);
  EXPECT_NE(next_step[0].img1, items[0].img1);
}

TEST_F(PairDataTest, OnlineShareMixesSourcesAndZeroKeepsTheShardPath) {
  const SceneIndex index(dir_);
  // Share 0 with a config named: no renderer, the items of the shard path bit for bit.
  DataOptions off = online_options(0.0);
  off.min_covisibility = 0.0;
  const PairSampler sampler_off(index, off);
  EXPECT_EQ(sampler_off.online(), nullptr);
  const PairSampler plain(index, options());
  const auto a = draw_items(sampler_off, 9, 2, 0, 0, 1, 8, true);
  const auto b = draw_items(plain, 9, 2, 0, 0, 1, 8, true);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].img1, b[i].img1) << i;
    EXPECT_EQ(a[i].online_scene, -1) << i;
  }
  // Share 0.5: both sources over 16 pairs.
  const PairSampler half(index, online_options(0.5));
  const auto mixed = draw_items(half, 9, 2, 0, 0, 1, 16, false);
  int online = 0;
  for (const PairSample& p : mixed) {
    online += p.online_scene >= 0 ? 1 : 0;
    EXPECT_EQ(p.online_scene >= 0, p.scene == -1);
  }
  EXPECT_GT(online, 0);
  EXPECT_LT(online, 16);
}

TEST_F(PairDataTest, OnlinePairsFollowTheRotationBinWeights) {
  const SceneIndex index(dir_);
  DataOptions o = online_options(1.0);
  o.rotation_bins = 2;
  o.occlusion_bins = 1;
  o.min_covisibility = 0.0;
  for (int bin = 0; bin < 2; ++bin) {
    o.rotation_bin_weights = {bin == 0 ? 1.0 : 0.0, bin == 1 ? 1.0 : 0.0};
    const PairSampler sampler(index, o);
    for (const PairSample& p : draw_items(sampler, 5, 1, 0, 0, 1, 6, false)) {
      const double rot = pair_rotation_deg(p);
      if (bin == 0) EXPECT_LT(rot, 90.0) << p.online_scene;
      else EXPECT_GE(rot, 90.0) << p.online_scene;
    }
  }
}

TEST_F(PairDataTest, OnlineOptionsAreChecked) {
  const SceneIndex index(dir_);
  DataOptions o = online_options(1.5);
  EXPECT_TRUE(core::testing::throws_input_error([&] { PairSampler(index, o); }, {"data.online_share", "1.5"}));
  o = online_options(0.5);
  o.online_config.clear();
  EXPECT_TRUE(core::testing::throws_input_error([&] { PairSampler(index, o); }, {"data.online_config"}));
  o = online_options(0.5);
  o.online_config = (dir_ / "missing.yaml").string();
  EXPECT_TRUE(core::testing::throws_input_error([&] { PairSampler(index, o); }, {"missing.yaml"}));
  o = online_options(0.5);
  o.max_pair_draws = kOnlineScenesPerPair + 1;
  EXPECT_TRUE(core::testing::throws_input_error([&] { PairSampler(index, o); }, {"data.max_pair_draws"}));
  EXPECT_TRUE(core::testing::throws_input_error([&] { OnlineScenes::first_scene(0, kOnlineMaxPairsPerStep); },
                                                {"data.online_share"}));
}

// A run on rendered pairs: the keys are saved with the run, it trains other weights than the
// shard run, and a killed run resumes to byte-identical weights (the rendered pairs depend only
// on the seeds and the step).
TEST_F(PairDataTest, TrainingOnRenderedPairsSavesItsKeysAndResumesBitForBit) {
  TrainConfig c = testing::tiny_train_config(HOST3R_TEST_SOURCE_DIR);
  c.data.online_share = 1.0;
  c.data.online_config = online_options(1.0).online_config;
  auto run = [&](const TrainConfig& config, const std::string& name, bool resume, int stop_after) {
    TrainInputs in;
    in.data_dir = dir_;
    in.out_dir = dir_ / name;
    in.resume = resume;
    if (stop_after > 0) in.after_step = [stop_after](int64_t step) { return step < stop_after; };
    return run_training(config, in);
  };
  auto bytes = [](const fs::path& p) { return core::read_file_text(p); };
  EXPECT_EQ(run(c, "online_whole", false, 0).last_step, 6);
  const TrainConfig saved = core::load_config<TrainConfig>(dir_ / "online_whole" / "train_config.yaml");
  EXPECT_DOUBLE_EQ(saved.data.online_share, 1.0);
  EXPECT_EQ(saved.data.online_config, c.data.online_config);
  TrainConfig shards = c;
  shards.data.online_share = 0.0;
  run(shards, "online_off", false, 0);
  EXPECT_NE(bytes(dir_ / "online_whole" / "model.safetensors"), bytes(dir_ / "online_off" / "model.safetensors"));
  run(c, "online_killed", false, 4);
  EXPECT_EQ(run(c, "online_killed", true, 0).last_step, 6);
  EXPECT_EQ(bytes(dir_ / "online_whole" / "checkpoints" / "step_00000006" / "model.safetensors"),
            bytes(dir_ / "online_killed" / "checkpoints" / "step_00000006" / "model.safetensors"));
}

}  // namespace
}  // namespace host3r::train
