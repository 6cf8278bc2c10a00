#include "train/trainer.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

#include "core/io/config.h"
#include "core/io/io_test_util.h"
#include "core/io/safetensors.h"
#include "core/util/rng.h"
#include "core/util/check.h"
#include "nn/autograd/gemm.h"
#include "nn/autograd/ops.h"
#include "nn/model/weight_io.h"
#include "train/checkpoint.h"
#include "train/optimizer.h"
#include "datagen/mv_shard.h"
#include "train/testing/pair_checks.h"
#include "train/testing/synthetic_shards.h"

namespace host3r::train {
namespace {

namespace fs = std::filesystem;

class TrainerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("host3r_trainer_" + std::to_string(::getpid()));
    testing::write_synthetic_shards(root_ / "data", 4, 3, 48, 48, 2, 2);
    testing::write_synthetic_shards(root_ / "val", 2, 3, 48, 48, 99, 2);
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  static TrainConfig config() { return testing::tiny_train_config(HOST3R_TEST_SOURCE_DIR); }
  static TrainInputs inputs(const std::string& name) {
    TrainInputs in;
    in.data_dir = root_ / "data";
    in.out_dir = root_ / name;
    return in;
  }
  static std::string bytes(const fs::path& p) { return core::read_file_text(p); }
  // The values of `key` in the train records of a run's log.jsonl that have it.
  static std::vector<double> train_record_values(const fs::path& run, const std::string& key) {
    std::istringstream log(bytes(run / "log.jsonl"));
    std::string line;
    std::vector<double> out;
    while (std::getline(log, line)) {
      const nlohmann::json j = nlohmann::json::parse(line);
      if (j["type"] == "train" && j.contains(key)) out.push_back(j[key].get<double>());
    }
    return out;
  }
  static fs::path root_;
};
fs::path TrainerTest::root_;

TEST_F(TrainerTest, ResumeAfterKillContinuesBitIdentically) {
  const TrainSummary whole = run_training(config(), inputs("whole"));
  EXPECT_EQ(whole.last_step, 6);

  TrainInputs killed = inputs("killed");
  killed.after_step = [](int64_t step) { return step < 4; };  // dies after step 4, checkpoint at 3
  const TrainSummary first = run_training(config(), killed);
  EXPECT_EQ(first.last_step, 4);
  EXPECT_EQ(read_trainer_state(latest_checkpoint(killed.out_dir)).step, 3);
  TrainInputs resumed = inputs("killed");
  resumed.resume = true;
  const TrainSummary second = run_training(config(), resumed);
  EXPECT_EQ(second.first_step, 3);
  EXPECT_EQ(second.last_step, 6);

  const fs::path a = root_ / "whole" / "checkpoints" / "step_00000006";
  const fs::path b = root_ / "killed" / "checkpoints" / "step_00000006";
  EXPECT_EQ(bytes(a / "model.safetensors"), bytes(b / "model.safetensors"));
  EXPECT_EQ(bytes(a / "optimizer.safetensors"), bytes(b / "optimizer.safetensors"));
  // Keep-last-1: step 3 was pruned after step 6.
  EXPECT_FALSE(fs::exists(root_ / "whole" / "checkpoints" / "step_00000003"));
  // The exported model carries its config.
  EXPECT_EQ(model_config_from_file(root_ / "whole" / "model.safetensors").enc_dim, 64);
  // The log of the resumed run has no records past the checkpoint from the killed part twice.
  std::istringstream log(bytes(root_ / "killed" / "log.jsonl"));
  std::string line;
  std::vector<int64_t> steps;
  while (std::getline(log, line)) steps.push_back(nlohmann::json::parse(line)["step"].get<int64_t>());
  EXPECT_EQ(steps, (std::vector<int64_t>{1, 2, 3, 4, 5, 6}));
  EXPECT_TRUE(fs::exists(root_ / "whole" / "curves_loss.svg"));
}

// One trainer per run folder: a second lock is refused with the holder's pid; released by the
// holder's end (flock), so a killed run never leaves it held.
TEST_F(TrainerTest, RunFolderLockRefusesASecondTrainer) {
  const fs::path run = root_ / "locked";
  fs::create_directories(run);
  {
    const RunLock first(run);
    EXPECT_TRUE(core::testing::throws_input_error([&] { const RunLock second(run); },
                                                  {run.string(), "pid " + std::to_string(::getpid())}));
    TrainInputs in = inputs("locked");
    EXPECT_THROW(run_training(config(), in), core::InputError);
  }
  const RunLock again(run);  // the first one's end released it
}

// A new run compares every shard's content checksum with its sidecar (data.verify_checksums,
// on by default); a resume does not read the data twice (the size check still runs).
TEST_F(TrainerTest, NewRunsVerifyShardChecksumsResumesDoNot) {
  const fs::path data = root_ / "checked_data";
  testing::write_synthetic_shards(data, 4, 3, 48, 48, 2, 2);
  const fs::path shard = data / "shard_00000.h5";
  const datagen::MvShardInfo info = datagen::verify_mv_shard(shard);
  std::ofstream(data / "shard_00000.json") << "{\"bytes\": " << core::fs::file_size(shard) << ", \"checksum\": \""
                                            << fmt::format("{:016x}", info.checksum ^ 1) << "\"}";
  TrainConfig c = config();
  c.optim.steps = 2;
  TrainInputs in = inputs("checked");
  in.data_dir = data;
  EXPECT_TRUE(core::testing::throws_input_error([&] { run_training(c, in); }, {shard.string(), "content checksum"}));
  c.data.verify_checksums = false;
  EXPECT_EQ(run_training(c, in).last_step, 2);
  c.data.verify_checksums = true;
  c.optim.steps = 3;
  TrainInputs resumed = in;
  resumed.resume = true;
  EXPECT_EQ(run_training(c, resumed).last_step, 3);
}

// A model with a matching head: the matching loss is trained and logged, its config keys are
// saved with the run, a kill + resume continues bit-identically, validation reports the
// matches route, and a file without the head (a DUSt3R-style model) can start the run.
TEST_F(TrainerTest, MatchingHeadTrainsLogsResumesAndStartsFromAModelWithoutHead) {
  TrainConfig c = config();
  c.model = std::string(HOST3R_TEST_SOURCE_DIR) + "/configs/model/tiny_match.yaml";
  c.data.matches_per_pair = 64;
  c.optim.matching_weight = 0.5;
  c.optim.matching_temperature = 0.1;
  c.optim.matching_alpha = 2.0;
  const TrainSummary whole = run_training(c, inputs("match_whole"));
  EXPECT_EQ(whole.last_step, 6);
  const TrainConfig saved = core::load_config<TrainConfig>(root_ / "match_whole" / "train_config.yaml");
  EXPECT_EQ(saved.data.matches_per_pair, 64);
  EXPECT_DOUBLE_EQ(saved.optim.matching_weight, 0.5);
  EXPECT_DOUBLE_EQ(saved.optim.matching_temperature, 0.1);
  EXPECT_DOUBLE_EQ(saved.optim.matching_alpha, 2.0);
  EXPECT_EQ(model_config_from_file(root_ / "match_whole" / "model.safetensors").desc_dim, 8);
  const std::vector<double> matching = train_record_values(root_ / "match_whole", "matching");
  EXPECT_EQ(matching.size(), 6u);
  for (const double v : matching) EXPECT_GT(v, 0.0);

  TrainInputs killed = inputs("match_killed");
  killed.after_step = [](int64_t step) { return step < 4; };
  run_training(c, killed);
  TrainInputs resumed = inputs("match_killed");
  resumed.resume = true;
  run_training(c, resumed);
  EXPECT_EQ(bytes(root_ / "match_whole" / "checkpoints" / "step_00000006" / "model.safetensors"),
            bytes(root_ / "match_killed" / "checkpoints" / "step_00000006" / "model.safetensors"));

  // Validation with the head reports the matches route.
  TrainInputs with_val = inputs("match_val");
  with_val.val_dir = root_ / "val";
  const TrainSummary v = run_training(c, with_val);
  ASSERT_TRUE(v.validation.has_value());
  EXPECT_EQ(v.validation->matching_pairs, 2);
  EXPECT_GE(v.validation->match_precision, 0.0);

  // Start from a model without a matching head (the plain tiny model of another run).
  const TrainSummary plain = run_training(config(), inputs("match_plain"));
  EXPECT_EQ(plain.last_step, 6);
  TrainConfig from_plain = c;
  from_plain.init = (root_ / "match_plain" / "model.safetensors").string();
  EXPECT_EQ(run_training(from_plain, inputs("match_from_plain")).last_step, 6);
}

TEST_F(TrainerTest, NanBatchIsSkipped) {
  TrainInputs in = inputs("nan");
  in.on_batch = [](Batch& b) {
    if (b.step == 2) b.img1.data()[5] = std::numeric_limits<float>::quiet_NaN();
  };
  TrainConfig c = config();
  c.optim.steps = 4;
  const TrainSummary s = run_training(c, in);
  EXPECT_EQ(s.skipped_steps, 1);
  EXPECT_EQ(s.last_step, 4);
  const core::SafetensorsFile f = core::SafetensorsFile::open(in.out_dir / "model.safetensors");
  for (const auto& name : f.names())
    for (float x : f.read_f32(name)) ASSERT_TRUE(std::isfinite(x)) << name;
  const core::SafetensorsFile o = core::SafetensorsFile::open(latest_checkpoint(in.out_dir) / "optimizer.safetensors");
  EXPECT_EQ(o.metadata().at("steps"), "3");  // AdamW did not step on the skipped batch
  EXPECT_NE(bytes(in.out_dir / "log.jsonl").find("\"skip\""), std::string::npos);
}

TEST_F(TrainerTest, StopsAfterTooManyNonFiniteStepsInARow) {
  TrainInputs in = inputs("nan_all");
  in.on_batch = [](Batch& b) { b.img2.data()[0] = std::numeric_limits<float>::infinity(); };
  TrainConfig c = config();
  c.optim.max_bad_steps = 3;
  try {
    run_training(c, in);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("3 consecutive non-finite steps"), std::string::npos) << e.what();
  }
}

// Data without one valid ground-truth pixel (all-zero depth or empty masks: every mask 0) gave
// loss 0.0000 and "trained"; now its steps are skipped and the run stops naming the shards.
TEST_F(TrainerTest, DataWithoutSupervisionStopsTheRun) {
  TrainInputs in = inputs("unsupervised");
  in.on_batch = [](Batch& b) {
    std::fill(b.mask1.data(), b.mask1.data() + b.mask1.numel(), 0.f);
    std::fill(b.mask2.data(), b.mask2.data() + b.mask2.numel(), 0.f);
  };
  TrainConfig c = config();
  c.optim.max_bad_steps = 3;
  EXPECT_TRUE(core::testing::throws_input_error(
      [&] { run_training(c, in); },
      {"3 consecutive steps without one hand-object pixel with valid depth", (root_ / "data").string()}));
  // Nothing was learnt from it: no checkpoint was written.
  EXPECT_FALSE(fs::exists(in.out_dir / "checkpoints" / "latest.json"));
}

TEST_F(TrainerTest, LatestJsonMustNameACheckpointOfThisRun) {
  TrainConfig c = config();
  c.optim.steps = 2;
  const TrainInputs in = inputs("latest_outside");
  run_training(c, in);
  const fs::path latest = in.out_dir / "checkpoints" / "latest.json";
  for (const char* name : {"../../../x", "/etc", "step_1/../../y", "step_", "latest", "step_12a"}) {
    core::write_file_atomic(latest, "{\"checkpoint\": \"" + std::string(name) + "\", \"step\": 2}");
    try {
      latest_checkpoint(in.out_dir);
      FAIL() << "accepted '" << name << "'";
    } catch (const core::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(latest.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("expected a checkpoint folder of this run"), std::string::npos) << e.what();
    }
  }
}

TEST_F(TrainerTest, BadLogRecordOnResumeIsAnErrorNamingTheLine) {
  // Before: a record without "loss" gave "unexpected error" (a JSON type error, no file).
  TrainConfig c = config();
  c.optim.steps = 2;
  c.run.log_every = 1;
  const TrainInputs in = inputs("bad_log");
  run_training(c, in);
  TrainInputs again = in;
  again.resume = true;
  c.optim.steps = 3;
  const fs::path log = in.out_dir / "log.jsonl";
  const std::string good = bytes(log);
  for (const std::string& bad : {std::string("{\"type\": \"train\", \"step\": 1}\n"),
                                 std::string("{\"type\": \"train\", \"step\": \"one\", \"loss\": 1}\n"),
                                 std::string("[1, 2]\n"), std::string("{\"type\": \"val\", \"step\": 1, \"loss\": [\n")}) {
    core::write_file_atomic(log, good + bad);
    try {
      run_training(c, again);
      FAIL() << "no error for " << bad;
    } catch (const core::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(log.string() + ": line "), std::string::npos) << e.what();
    }
  }
}

TEST_F(TrainerTest, OptimizerAndTrainerStepsMustAgreeOnResume) {
  // Before: a trainer step of 1e15 resumed (and wrote checkpoints/step_1000000000000000), and
  // an optimiser step count of 1e15 looped for ever restoring it.
  TrainConfig c = config();
  c.optim.steps = 3;
  const TrainInputs in = inputs("steps_disagree");
  run_training(c, in);
  const fs::path ckpt = latest_checkpoint(in.out_dir);
  const std::string good_state = bytes(ckpt / "trainer_state.json");
  TrainInputs again = in;
  again.resume = true;
  c.optim.steps = 5;
  for (const std::string& step : {std::string("1000000000000000"), std::string("2")}) {
    std::string state = good_state;
    const size_t at = state.find("\"step\": 3");
    ASSERT_NE(at, std::string::npos) << state;
    state.replace(at, std::string("\"step\": 3").size(), "\"step\": " + step);
    core::write_file_atomic(ckpt / "trainer_state.json", state);
    try {
      run_training(c, again);
      FAIL() << "resumed with trainer step " << step;
    } catch (const core::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("optimizer.safetensors: optimiser state has 3 steps"), std::string::npos)
          << e.what();
    }
  }
  core::write_file_atomic(ckpt / "trainer_state.json", good_state);
  EXPECT_EQ(run_training(c, again).last_step, 5);
}

// A kill between the two renames of a rewritten checkpoint: latest.json names step_N, which
// sits as .step_N.old.PID; the next resume puts it back. Temp folders of killed runs go.
TEST_F(TrainerTest, CheckpointLeftMidRewriteIsRestoredAndTempFoldersCleaned) {
  TrainConfig c = config();
  c.optim.steps = 3;
  const TrainInputs in = inputs("mid_rewrite");
  run_training(c, in);
  const fs::path ckpt = latest_checkpoint(in.out_dir);
  const fs::path old = ckpt.parent_path() / ("." + ckpt.filename().string() + ".old.12345");
  fs::rename(ckpt, old);
  fs::create_directories(ckpt.parent_path() / ".step_00000009.tmp.4242");
  EXPECT_EQ(latest_checkpoint(in.out_dir), ckpt);
  EXPECT_TRUE(fs::exists(ckpt / "model.safetensors"));
  EXPECT_FALSE(fs::exists(old));
  TrainInputs again = in;
  again.resume = true;
  c.optim.steps = 5;
  EXPECT_EQ(run_training(c, again).last_step, 5);
  EXPECT_FALSE(fs::exists(ckpt.parent_path() / ".step_00000009.tmp.4242"));
}

// A trainer_state.json from before the file digests (no "files") still resumes.
// run.gemm picks the GEMM backend for the run (restored afterwards); bad names are errors.
TEST_F(TrainerTest, GemmBackendKey) {
  const nn::GemmBackend before = nn::gemm_backend();
  TrainConfig c = config();
  c.optim.steps = 2;
  c.run.gemm = nn::gemm_backend_supported(nn::GemmBackend::kAvx512Bf16) ? "avx512_bf16" : "openblas";
  const nn::GemmBackend want = nn::parse_gemm_backend(c.run.gemm, "test");
  TrainInputs in = inputs("gemm_key");
  std::vector<nn::GemmBackend> seen;
  in.after_step = [&](int64_t) {
    seen.push_back(nn::gemm_backend());
    return true;
  };
  EXPECT_EQ(run_training(c, in).last_step, 2);
  EXPECT_EQ(seen, (std::vector<nn::GemmBackend>{want, want}));
  EXPECT_EQ(nn::gemm_backend(), before);
  EXPECT_EQ(core::load_config<TrainConfig>(root_ / "gemm_key" / "train_config.yaml").run.gemm, c.run.gemm);
  c.run.gemm = "fp8";
  try {
    c.run.check();
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("run.gemm=fp8"), std::string::npos) << e.what();
  }
}

// optim.cross_view_weight: saved with the run, changes the trained weights, bad values refused.
TEST_F(TrainerTest, CrossViewWeightKey) {
  TrainConfig c = config();
  c.optim.steps = 2;
  run_training(c, inputs("cross_w1"));
  c.optim.cross_view_weight = 3.0;
  run_training(c, inputs("cross_w3"));
  EXPECT_DOUBLE_EQ(core::load_config<TrainConfig>(root_ / "cross_w3" / "train_config.yaml").optim.cross_view_weight,
                   3.0);
  EXPECT_NE(bytes(root_ / "cross_w1" / "model.safetensors"), bytes(root_ / "cross_w3" / "model.safetensors"));
  for (const double bad : {0.0, -1.0, std::nan("")}) {
    c.optim.cross_view_weight = bad;
    EXPECT_TRUE(core::testing::throws_input_error([&] { c.optim.check(); }, {"optim.cross_view_weight"}));
  }
}

// optim.pose_weight: saved with the run, logged, changes the trained weights, a killed run
// resumes to byte-identical weights, bad values refused; 0 (the default) is DUSt3R's loss.
TEST_F(TrainerTest, PoseWeightKeyTrainsLogsAndResumes) {
  TrainConfig c = config();
  c.optim.pose_weight = 0.5;
  const TrainSummary whole = run_training(c, inputs("pose_whole"));
  EXPECT_EQ(whole.last_step, 6);
  EXPECT_DOUBLE_EQ(core::load_config<TrainConfig>(root_ / "pose_whole" / "train_config.yaml").optim.pose_weight, 0.5);
  const std::vector<double> angles = train_record_values(root_ / "pose_whole", "pose_angle_deg");
  EXPECT_EQ(angles.size(), 6u);
  for (const double v : angles) {
    EXPECT_GT(v, 0.0);
    EXPECT_LE(v, 180.0);
  }
  run_training(config(), inputs("pose_off"));
  EXPECT_NE(bytes(root_ / "pose_whole" / "model.safetensors"), bytes(root_ / "pose_off" / "model.safetensors"));

  TrainInputs killed = inputs("pose_killed");
  killed.after_step = [](int64_t step) { return step < 4; };
  run_training(c, killed);
  TrainInputs resumed = inputs("pose_killed");
  resumed.resume = true;
  EXPECT_EQ(run_training(c, resumed).last_step, 6);
  EXPECT_EQ(bytes(root_ / "pose_whole" / "checkpoints" / "step_00000006" / "model.safetensors"),
            bytes(root_ / "pose_killed" / "checkpoints" / "step_00000006" / "model.safetensors"));
  for (const double bad : {-0.1, std::nan(""), HUGE_VAL}) {
    c.optim.pose_weight = bad;
    EXPECT_TRUE(core::testing::throws_input_error([&] { c.optim.check(); }, {"optim.pose_weight"}));
  }
}

TEST_F(TrainerTest, CheckpointWithoutDigestsStillResumes) {
  TrainConfig c = config();
  c.optim.steps = 3;
  const TrainInputs in = inputs("no_digests");
  run_training(c, in);
  const fs::path state = latest_checkpoint(in.out_dir) / "trainer_state.json";
  nlohmann::json j = nlohmann::json::parse(bytes(state));
  ASSERT_TRUE(j.contains("files"));
  EXPECT_EQ(j["files"].size(), 2u);
  j.erase("files");
  core::write_file_atomic(state, j.dump(2) + "\n");
  TrainInputs again = in;
  again.resume = true;
  c.optim.steps = 5;
  EXPECT_EQ(run_training(c, again).last_step, 5);
}

TEST_F(TrainerTest, CorruptCheckpointIsAnErrorNamingTheFile) {
  TrainConfig c = config();
  c.optim.steps = 3;
  const TrainInputs in = inputs("corrupt");
  run_training(c, in);
  const fs::path ckpt = latest_checkpoint(in.out_dir);
  TrainInputs again = in;
  again.resume = true;
  c.optim.steps = 5;
  const std::string good_state = bytes(ckpt / "trainer_state.json");
  core::write_file_atomic(ckpt / "trainer_state.json", std::string("{\"format\": \"host3r.trainer_state\", \"step\": "));
  try {
    run_training(c, again);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find((ckpt / "trainer_state.json").string()), std::string::npos) << e.what();
  }
  core::write_file_atomic(ckpt / "trainer_state.json", good_state);
  // One flipped byte in the optimiser file (same size, still valid safetensors framing): the
  // digest in trainer_state.json catches it before anything loads.
  const std::string good_optimizer = bytes(ckpt / "optimizer.safetensors");
  {
    std::string opt = good_optimizer;
    opt[opt.size() - 3] = char(opt[opt.size() - 3] ^ 0x40);
    core::write_file_atomic(ckpt / "optimizer.safetensors", opt);
  }
  try {
    run_training(c, again);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find((ckpt / "optimizer.safetensors").string()), std::string::npos) << m;
    EXPECT_NE(m.find("CRC-32"), std::string::npos) << m;
  }
  core::write_file_atomic(ckpt / "optimizer.safetensors", good_optimizer);
  {
    std::string model = bytes(ckpt / "model.safetensors");
    model.resize(model.size() - 100);
    core::write_file_atomic(ckpt / "model.safetensors", model);
  }
  try {
    run_training(c, again);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find((ckpt / "model.safetensors").string()), std::string::npos) << e.what();
  }
}

TEST_F(TrainerTest, ValidationReportsPoseMetrics) {
  TrainConfig c = config();
  c.optim.steps = 2;
  TrainInputs in = inputs("val");
  in.val_dir = root_ / "val";
  const TrainSummary s = run_training(c, in);
  ASSERT_TRUE(s.validation.has_value());
  EXPECT_EQ(s.validation->pairs, 2);
  EXPECT_TRUE(std::isfinite(s.validation->loss));
  EXPECT_GE(s.validation->rotation_median_deg, 0.0);
  EXPECT_LE(s.validation->rotation_median_deg, 180.0);
  const ValidationResult r = evaluate_model(in.out_dir / "model.safetensors", root_ / "val", c);
  EXPECT_EQ(r.pairs, 2);
  EXPECT_DOUBLE_EQ(r.loss, s.validation->loss);
  EXPECT_TRUE(fs::exists(in.out_dir / "curves_val.svg"));
  // A recipe's training share of rotations does not move the validation pairs.
  TrainConfig w = c;
  w.data.rotation_bin_weights.assign(size_t(w.data.rotation_bins), 0.0);
  w.data.rotation_bin_weights.back() = 1.0;
  w.data.rotation_bin_weights.front() = 1.0;
  const ValidationResult rw = evaluate_model(in.out_dir / "model.safetensors", root_ / "val", w);
  EXPECT_DOUBLE_EQ(rw.loss, r.loss);
  EXPECT_DOUBLE_EQ(rw.rotation_median_deg, r.rotation_median_deg);
  // run.val_rotation_bin_weights does: only the last bin's pairs, or a refusal by name.
  TrainConfig far = c;
  far.run.val_rotation_bin_weights.assign(size_t(far.data.rotation_bins), 0.0);
  far.run.val_rotation_bin_weights.back() = 1.0;
  try {  // the synthetic shards may have no pair in the last bin: then the refusal must name the key
    const ValidationResult rf = evaluate_model(in.out_dir / "model.safetensors", root_ / "val", far);
    for (const auto& p : rf.per_pair)
      EXPECT_GE(p.true_rotation_deg, far.data.max_rotation_deg * (far.data.rotation_bins - 1) / far.data.rotation_bins);
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("rotation_bin_weights"), std::string::npos) << e.what();
  }
  TrainConfig first = c;
  first.run.val_rotation_bin_weights.assign(size_t(first.data.rotation_bins), 0.0);
  first.run.val_rotation_bin_weights.front() = 1.0;
  const ValidationResult r0 = evaluate_model(in.out_dir / "model.safetensors", root_ / "val", first);
  for (const auto& p : r0.per_pair)
    EXPECT_LT(p.true_rotation_deg, first.data.max_rotation_deg / first.data.rotation_bins + 1e-9);
  first.run.val_rotation_bin_weights = {1.0};
  EXPECT_TRUE(core::testing::throws_input_error(
      [&] { evaluate_model(in.out_dir / "model.safetensors", root_ / "val", first); },
      {"run.val_rotation_bin_weights", "one weight per rotation bin"}));
  // Per-pair records (--pairs-out): one per pair, their infer-route errors give the median.
  ASSERT_EQ(r.per_pair.size(), 2u);
  std::vector<double> errs;
  for (const auto& p : r.per_pair) {
    EXPECT_GT(p.true_rotation_deg, 0.0);
    EXPECT_GT(p.pointmap_error_mm, 0.0);
    errs.push_back(p.rotation_deg);
  }
  EXPECT_NEAR(0.5 * (errs[0] + errs[1]), r.rotation_procrustes_median_deg, 1e-9);
  const std::string lines = per_pair_jsonl(r);
  EXPECT_EQ(std::count(lines.begin(), lines.end(), '\n'), 2);
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(lines.substr(0, lines.find('\n')))["rotation_deg"].get<double>(),
                   r.per_pair[0].rotation_deg);
}

TEST_F(TrainerTest, FrozenPrefixesKeepTheirInitialWeights) {
  TrainConfig c = config();
  c.optim.steps = 2;
  c.optim.freeze = {"enc_blocks.0.", "patch_embed"};
  const TrainInputs in = inputs("freeze");
  run_training(c, in);
  nn::PointmapNet init(core::load_config<nn::PointmapNetConfig>(c.model));
  core::Rng rng(c.seed, 7);  // the trainer's initialisation stream
  init.init_vit(rng);
  const core::SafetensorsFile f = core::SafetensorsFile::open(in.out_dir / "model.safetensors");
  EXPECT_EQ(f.read_f32("enc_blocks.0.attn.qkv.weight"), init.param("enc_blocks.0.attn.qkv.weight").to_vector());
  EXPECT_EQ(f.read_f32("patch_embed.proj.weight"), init.param("patch_embed.proj.weight").to_vector());
  EXPECT_NE(f.read_f32("enc_blocks.1.attn.qkv.weight"), init.param("enc_blocks.1.attn.qkv.weight").to_vector());
  TrainConfig bad = c;
  bad.optim.freeze = {"no_such_layer"};
  EXPECT_THROW(run_training(bad, inputs("freeze_bad")), core::InputError);
}

// The schedule's last step closes its log interval: 6 steps logged every 4 give records at steps
// 4 and 6, and the summary's loss is the last one's (a run shorter than log_every reported 0).
TEST_F(TrainerTest, TheLastStepIsAlwaysLogged) {
  TrainConfig c = config();
  c.run.log_every = 4;
  const TrainSummary s = run_training(c, inputs("log_tail"));
  EXPECT_EQ(train_record_values(root_ / "log_tail", "step"), (std::vector<double>{4, 6}));
  const std::vector<double> losses = train_record_values(root_ / "log_tail", "loss");
  ASSERT_EQ(losses.size(), 2u);
  EXPECT_DOUBLE_EQ(s.final_loss, losses.back());
  EXPECT_GT(s.final_loss, 0.0);
}

// optim.lr_scale: one AdamW step with every gradient 1 moves each parameter by exactly its
// group's rate (p <- p * (1 - lr f wd) - lr f / (1 + eps), f the longest matching prefix's factor,
// wd 0 for norms and biases); bad entries and unmatched prefixes are input errors; the moments of
// the split groups save and load by name.
TEST_F(TrainerTest, LearningRateFactorsByPrefix) {
  const TrainConfig c = config();
  nn::PointmapNet net(core::load_config<nn::PointmapNetConfig>(c.model));
  core::Rng rng(c.seed, 7);
  net.init_vit(rng);
  OptimOptions o = c.optim;
  o.lr = 1e-3;
  o.weight_decay = 0.05;
  o.lr_scale = {"dec_blocks.0.=10", "dec_blocks.0.mlp.=4", "dec_blocks2.=0.5"};
  TrainOptimizer opt(net, o);
  std::map<std::string, std::vector<float>> before;
  for (const std::string& name : opt.names()) before[name] = net.param(name).to_vector();
  opt.zero_grad();
  for (const std::string& name : opt.names()) nn::sum(net.param(name)).backward();
  opt.step(o.lr);
  int checked[3] = {0, 0, 0};
  std::map<double, int64_t> elements;  // per factor
  for (const std::string& name : opt.names()) {
    double f = 1;
    if (name.rfind("dec_blocks.0.mlp.", 0) == 0) f = 4;
    else if (name.rfind("dec_blocks.0.", 0) == 0) f = 10;
    else if (name.rfind("dec_blocks2.", 0) == 0) f = 0.5;
    EXPECT_EQ(opt.lr_factor(name), f) << name;
    elements[f] += net.param(name).numel();
    checked[f == 1 ? 0 : f == 0.5 ? 1 : 2]++;
    const nn::Tensor& p = net.param(name);
    const double wd = no_weight_decay(name, p.shape()) ? 0.0 : o.weight_decay;
    const std::vector<float> now = p.to_vector();
    for (size_t i = 0; i < now.size(); ++i) {
      const double want = before[name][i] * (1 - o.lr * f * wd) - o.lr * f / (1 + o.eps);
      ASSERT_NEAR(now[i], want, 1e-6 + 1e-6 * std::abs(want)) << name << "[" << i << "]";
    }
  }
  EXPECT_GT(checked[0], 0);
  EXPECT_GT(checked[1], 0);
  EXPECT_GT(checked[2], 0);
  ASSERT_EQ(opt.lr_scales().size(), 3u);  // config order, each with the elements it decides
  EXPECT_EQ(opt.lr_scales()[0].prefix, "dec_blocks.0.");
  EXPECT_EQ(opt.lr_scales()[0].parameters, elements[10]);
  EXPECT_EQ(opt.lr_scales()[1].parameters, elements[4]);
  EXPECT_EQ(opt.lr_scales()[2].parameters, elements[0.5]);
  const fs::path state = fs::path(::testing::TempDir()) / "lr_scale_optim.safetensors";
  opt.save(state);
  TrainOptimizer again(net, o);
  again.load(state, 1);
  EXPECT_EQ(again.steps(), 1);
  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"dec_blocks.0."}, {"=3"}, {"dec_blocks.0.="}, {"dec_blocks.0.=0"},
        {"dec_blocks.0.=-1"}, {"dec_blocks.0.=nan"}, {"dec_blocks.0.=2x"}, {"dec_blocks.0.=2", "dec_blocks.0.=3"},
        {"no_such_layer=2"}}) {
    OptimOptions b = o;
    b.lr_scale = bad;
    EXPECT_THROW(TrainOptimizer(net, b), core::InputError) << bad.back();
  }
  OptimOptions frozen = o;  // a prefix that names only frozen parameters matches nothing trainable
  frozen.freeze = {"dec_blocks2."};
  EXPECT_THROW(TrainOptimizer(net, frozen), core::InputError);
}

// Every shipped train config loads, names a model config that loads, and trains at sizes the
// model runs at (long side = the model's image_size); the shipped weights carry the config of
// the recipe that made them (configs/train/host3r_tiny_r256.yaml).
TEST(TrainConfigs, ShippedConfigsLoadAndMatchTheirModels) {
  const fs::path root = HOST3R_TEST_SOURCE_DIR;
  int n = 0;
  for (const auto& e : fs::directory_iterator(root / "configs" / "train")) {
    if (e.path().extension() != ".yaml") continue;
    const TrainConfig c = core::load_config<TrainConfig>(e.path());
    const nn::PointmapNetConfig m = core::load_config<nn::PointmapNetConfig>(root / c.model);
    for (const auto& r : c.data.resolutions) {
      if (m.resize == nn::ResizeMode::kLongSide) {
        EXPECT_EQ(std::max(r[0], r[1]), m.image_size) << e.path();
      }
    }
    ++n;
  }
  EXPECT_GE(n, 4);
  const auto shipped = nn::read_model_config_metadata(root / "assets" / "models" / "host3r-tiny.safetensors");
  ASSERT_TRUE(shipped.has_value());
  const TrainConfig recipe = core::load_config<TrainConfig>(root / "configs" / "train" / "host3r_tiny_r256.yaml");
  EXPECT_EQ(core::config_to_yaml(*shipped),
            core::config_to_yaml(core::load_config<nn::PointmapNetConfig>(root / recipe.model)));
}

TEST_F(TrainerTest, RefusesToOverwriteARunWithoutResume) {
  TrainConfig c = config();
  c.optim.steps = 1;
  const TrainInputs in = inputs("twice");
  run_training(c, in);
  EXPECT_THROW(run_training(c, in), core::InputError);
}

}  // namespace
}  // namespace host3r::train
