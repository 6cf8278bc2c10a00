#include "train/trainer.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <csignal>
#include <fstream>
#include <optional>
#include <sstream>

#include "core/io/json.h"
#include "core/io/config.h"
#include "core/util/check.h"
#include "core/util/log.h"
#include "core/util/progress.h"
#include "core/util/rng.h"
#include "core/util/timer.h"
#include "core/util/svg_plot.h"
#include "nn/autograd/gemm.h"
#include "nn/autograd/threads.h"
#include "nn/model/weight_io.h"
#include "train/checkpoint.h"
#include "train/dist.h"
#include "train/loss.h"
#include "train/matching_loss.h"
#include "train/optimizer.h"
#include "train/pair_data.h"

namespace host3r::train {

namespace fs = std::filesystem;

void RunOptions::check() const {
  if (log_every < 1) core::throw_input_error("run.log_every must be >= 1, got {}", log_every);
  if (checkpoint_every < 1) core::throw_input_error("run.checkpoint_every must be >= 1, got {}", checkpoint_every);
  if (keep_last < 1) core::throw_input_error("run.keep_last must be >= 1, got {}", keep_last);
  if (val_every < 0) core::throw_input_error("run.val_every must be >= 0, got {}", val_every);
  if (val_pairs < 1) core::throw_input_error("run.val_pairs must be >= 1, got {}", val_pairs);
  if (!(max_minutes >= 0)) core::throw_input_error("run.max_minutes must be >= 0, got {}", max_minutes);
  if (threads < 0) core::throw_input_error("run.threads must be >= 0, got {}", threads);
  if (gemm != "auto") nn::parse_gemm_backend(gemm, "run.gemm");
  if (!(val_rotation_gain >= 0.25 && val_rotation_gain <= 4.0))
    core::throw_input_error("run.val_rotation_gain must be in [0.25, 4], got {}", val_rotation_gain);
}

namespace {

// run.threads and run.gemm for the scope of a run (the backend is restored when the returned
// guard goes).
std::optional<nn::ScopedGemmBackend> apply_compute_options(const RunOptions& run) {
  if (run.threads > 0) nn::set_num_threads(run.threads);
  if (run.gemm == "auto") return std::nullopt;
  return std::optional<nn::ScopedGemmBackend>(std::in_place, nn::parse_gemm_backend(run.gemm, "run.gemm"));
}

// The matching loss runs (and the loader samples correspondences) for a model with a matching
// head and a positive weight.
bool trains_matching(const nn::PointmapNetConfig& model, const OptimOptions& optim) {
  return model.has_matching_head() && optim.matching_weight > 0;
}

std::atomic<bool> g_stop_requested{false};
extern "C" void on_stop_signal(int) { g_stop_requested.store(true); }

struct SignalGuard {
  using Handler = void (*)(int);
  Handler old_int, old_term;
  SignalGuard() {
    g_stop_requested.store(false);
    old_int = std::signal(SIGINT, on_stop_signal);
    old_term = std::signal(SIGTERM, on_stop_signal);
  }
  ~SignalGuard() {
    std::signal(SIGINT, old_int);
    std::signal(SIGTERM, old_term);
  }
};

struct History {
  std::vector<double> step, loss, val_step, val_loss, val_rot, val_under15, val_proc, val_gtm_step, val_gtm,
      val_match_step, val_match;
  void add(const nlohmann::json& j) {
    if (j.value("type", "") == "train") {
      step.push_back(j.at("step").get<double>());
      loss.push_back(j.at("loss").get<double>());
    } else if (j.value("type", "") == "val") {
      val_step.push_back(j.at("step").get<double>());
      val_loss.push_back(j.at("loss").get<double>());
      val_rot.push_back(j.at("rotation_median_deg").get<double>());
      val_under15.push_back(100.0 * j.at("rotation_under_15").get<double>());
      // Records of earlier runs may lack the newer fields: their curves then start later.
      val_proc.push_back(j.value("rotation_procrustes_median_deg", 0.0));
      if (j.contains("rotation_gt_matches_median_deg")) {
        val_gtm_step.push_back(j.at("step").get<double>());
        val_gtm.push_back(j.at("rotation_gt_matches_median_deg").get<double>());
      }
      if (j.value("matching_pairs", 0) > 0) {
        val_match_step.push_back(j.at("step").get<double>());
        val_match.push_back(j.at("rotation_matches_median_deg").get<double>());
      }
    }
  }
};

void write_curves(const fs::path& out, const History& h) {
  core::PlotSpec loss;
  loss.id = "loss";
  loss.title = "Training loss";
  loss.x_label = "step";
  loss.y_label = "loss";
  loss.width = 640;
  loss.height = 360;
  loss.series.push_back({"train", "#1f77b4", h.step, h.loss});
  if (!h.val_step.empty()) loss.series.push_back({"validation", "#d62728", h.val_step, h.val_loss});
  core::write_file_atomic(out / "curves_loss.svg", core::svg_plot(loss) + "\n");
  if (h.val_step.empty()) return;
  core::PlotSpec val;
  val.id = "val";
  val.title = "Validation: relative pose of held-out pairs";
  val.x_label = "step";
  val.y_label = "deg / %";
  val.width = 640;
  val.height = 360;
  val.series.push_back({"median rotation error, one-direction PnP (deg)", "#d62728", h.val_step, h.val_rot});
  val.series.push_back({"pairs under 15 deg, one-direction PnP (%)", "#2ca02c", h.val_step, h.val_under15});
  val.series.push_back({"median rotation error as infer measures (deg)", "#1f77b4", h.val_step, h.val_proc});
  if (!h.val_gtm.empty())
    val.series.push_back({"median rotation error from GT matches (deg)", "#9467bd", h.val_gtm_step, h.val_gtm});
  if (!h.val_match.empty())
    val.series.push_back({"median rotation error from the matching head (deg)", "#ff7f0e", h.val_match_step, h.val_match});
  core::write_file_atomic(out / "curves_val.svg", core::svg_plot(val) + "\n");
}

nlohmann::json val_record(int64_t step, const ValidationResult& v) {
  nlohmann::json j = validation_json(v);
  j["type"] = "val";
  j["step"] = step;
  return j;
}

// Keeps the log records up to `step` (a killed run may have logged past its last
// checkpoint) and returns them.
History load_history(const fs::path& log, int64_t step) {
  History h;
  if (!fs::exists(log)) return h;
  std::istringstream in(core::read_file_text(log));
  std::string line, kept;
  int64_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    const std::string where = fmt::format("{}: line {}", log.string(), number);
    const nlohmann::json j = core::parse_json(line, where);
    try {
      if (!j.is_object()) core::throw_input_error("{}: expected a JSON object (a log record)", where);
      if (j.value("step", int64_t(0)) > step) continue;
      h.add(j);
    } catch (const nlohmann::json::exception& e) {
      core::throw_input_error("{}: not a log record of `host3r train` ({})", where, e.what());
    }
    kept += line + "\n";
  }
  core::write_file_atomic(log, kept);
  return h;
}

std::vector<PairSample> load_validation(const fs::path& val_dir, const TrainConfig& config,
                                        std::unique_ptr<SceneIndex>& index, bool verify_checksums) {
  index = std::make_unique<SceneIndex>(val_dir, verify_checksums);
  // Validation pairs follow the default stratification (or run.val_rotation_bin_weights)
  // whatever a recipe's training share of rotations (data.rotation_bin_weights), so that every
  // recipe is measured on the same pairs.
  DataOptions data = config.data;
  check_rotation_bin_weights(config.run.val_rotation_bin_weights, data.rotation_bins, "run.val_rotation_bin_weights");
  data.rotation_bin_weights = config.run.val_rotation_bin_weights;
  data.online_share = 0.0;  // validation pairs come from the validation shards only
  const PairSampler sampler(*index, data);
  return draw_validation_pairs(sampler, config.run.val_seed, config.run.val_pairs);
}

// The run folder: the checkpoint to resume (with --resume) and the model config (the
// checkpoint's, or the train config's for a new run). Refuses a run folder with checkpoints
// without --resume.
struct RunStart {
  std::optional<TrainerState> resumed;
  fs::path resume_dir;
  nn::PointmapNetConfig model_config;
};

RunStart open_run(const TrainConfig& config, const TrainInputs& inputs) {
  const fs::path out = inputs.out_dir;
  RunStart r;
  if (inputs.resume) {
    r.resume_dir = latest_checkpoint(out);
    r.resumed = read_trainer_state(r.resume_dir);
    if (const int stale = remove_stale_temp_files(out))
      HOST3R_LOG_INFO("train: removed {} temp file(s) of an interrupted earlier run from {}", stale, out.string());
  } else if (fs::exists(out / "checkpoints" / "latest.json")) {
    core::throw_input_error("{}: the run folder already has checkpoints; pass --resume or choose a new folder",
                            out.string());
  }
  r.model_config = r.resumed ? core::parse_config<nn::PointmapNetConfig>(
                                   r.resumed->model_config_yaml,
                                   (r.resume_dir / "trainer_state.json").string() + " [model_config]")
                             : core::load_config<nn::PointmapNetConfig>(config.model);
  return r;
}

// The weights and optimiser state the run starts from: the checkpoint (resume), else the ViT
// initialisation and then `init:` weights where given. Returns the trainer state to continue.
TrainerState initial_state(const TrainConfig& config, const RunStart& start, const Communicator& comm,
                           nn::PointmapNet& net, TrainOptimizer& opt) {
  {
    core::Rng rng(config.seed, 7);
    net.init_vit(rng);
  }
  if (!start.resumed && !config.init.empty()) {
    const std::vector<std::string> fresh = nn::load_weights(net, config.init, nn::LoadOptions{true});
    HOST3R_LOG_INFO("train: initial weights from {}", config.init);
    if (!fresh.empty())
      HOST3R_LOG_INFO("train: {} has no matching head: its {} tensors start from the initialisation", config.init,
                      fresh.size());
  }
  TrainerState state;
  if (start.resumed) {
    load_checkpoint(start.resume_dir, net, opt, *start.resumed);
    state = *start.resumed;
    if (state.threads != nn::num_threads())
      HOST3R_LOG_WARN("train: checkpoint written with {} threads, now {}: the continuation is not bit-identical",
                      state.threads, nn::num_threads());
    HOST3R_LOG_INFO("train: resumed from {} at step {}", start.resume_dir.string(), state.step);
    if (state.world_size != comm.size())
      HOST3R_LOG_WARN("train: checkpoint written by {} processes, now {}: batches differ from the original run",
                      state.world_size, comm.size());
  }
  return state;
}

// Rank 0 decides (its clock and signals), so that every rank stops at the same step.
bool stop_requested(const TrainConfig& config, const Communicator& comm, const core::Timer& wall, int64_t step) {
  const bool root = comm.is_root();
  double stop = 0;
  if (root && g_stop_requested.load()) {
    HOST3R_LOG_WARN("train: stop requested by signal at step {}", step);
    stop = 1;
  }
  if (root && config.run.max_minutes > 0 && wall.seconds() > config.run.max_minutes * 60.0) {
    HOST3R_LOG_INFO("train: time bound of {} min reached at step {}", config.run.max_minutes, step);
    stop = 1;
  }
  comm.allreduce_sum(&stop, 1);
  return stop > 0;
}

// One optimisation step's gradients: the micro-batches of `accumulation` forward and backward
// (loss normalised by the global mask counts), summed over the ranks. finite = every rank's
// every micro-batch had a finite loss; grad_norm is NaN when not.
struct StepGradients {
  bool finite = true;
  double loss = 0, regression = 0, grad_norm = NAN;
  double matching = 0, match_accuracy = 0;  // InfoNCE (no confidence) and accuracy, matching head only
  double pose_angle_deg = 0;                // relative-rotation term's mean angle (optim.pose_weight > 0)
  double supervised_pixels = 0;  // valid GT pixels of the step, every process and micro-batch
};

StepGradients accumulate_gradients(const nn::PointmapNet& net, TrainOptimizer& opt, BatchLoader& loader,
                                   const TrainInputs& inputs, const Communicator& comm, const OptimOptions& oo,
                                   float alpha, int64_t step, const std::vector<nn::Tensor>& trainable) {
  opt.zero_grad();
  bool finite = true;
  double step_loss = 0, step_reg = 0, step_match = 0, step_acc = 0, step_pose = 0, supervised = 0;
  const bool matching = trains_matching(net.config(), oo);
  const MatchingLossOptions match_options{float(oo.matching_temperature), float(oo.matching_alpha)};
  for (int m = 0; m < oo.accumulation; ++m) {
    Batch b = loader.next();
    if (inputs.on_batch) inputs.on_batch(b);
    HOST3R_CHECK(b.step == step && b.micro == m);
    double counts[2] = {nn::sum(b.mask1).item(), nn::sum(b.mask2).item()};
    comm.allreduce_sum(counts, 2);
    supervised += counts[0] + counts[1];
    const LossDenominators denominators{counts[0], counts[1]};
    const nn::PairOutput o = net.forward(b.img1, b.img2);
    const LossOutput l = confidence_regression_loss(o, b.gt1, b.gt2, b.mask1, b.mask2, alpha, &denominators,
                                                    float(oo.cross_view_weight));
    nn::Tensor total = l.loss;
    double value = l.value;
    if (matching) {
      double count = 0;
      for (const auto& ms : b.matches) count += double(ms.size());
      comm.allreduce_sum(&count, 1);
      const MatchingLossOutput ml = matching_loss(o.view1.desc, o.view1.desc_conf, o.view2.desc, o.view2.desc_conf,
                                                  b.matches, match_options, count);
      total = nn::add(total, nn::mul(ml.loss, float(oo.matching_weight)));
      value += oo.matching_weight * ml.value;
      step_match += ml.infonce / oo.accumulation;
      step_acc += ml.accuracy / oo.accumulation;
    }
    if (oo.pose_weight > 0) {
      const PoseLossOutput pl = relative_rotation_loss(o.view2.pts3d, b.gt2, b.mask2,
                                                       double(b.img1.size(0)) * double(comm.size()));
      total = nn::add(total, nn::mul(pl.loss, float(oo.pose_weight)));
      value += oo.pose_weight * pl.value;
      step_pose += pl.mean_angle_deg / oo.accumulation;
    }
    if (!std::isfinite(value)) {
      finite = false;
      continue;
    }
    step_loss += value / oo.accumulation;
    step_reg += 0.5 * (l.regression1 + l.regression2) / oo.accumulation;
    if (finite) nn::mul(total, 1.0f / float(oo.accumulation)).backward();
  }
  double shared[6] = {finite ? 0.0 : 1.0, step_loss, step_reg, step_match, step_acc, step_pose};
  comm.allreduce_sum(shared, 6);
  StepGradients g;
  g.finite = shared[0] == 0.0;
  g.loss = shared[1];
  g.regression = shared[2] / comm.size();
  g.matching = shared[3] / comm.size();
  g.match_accuracy = shared[4] / comm.size();
  g.pose_angle_deg = shared[5] / comm.size();
  g.supervised_pixels = supervised;
  if (g.finite) comm.allreduce_sum_grads(trainable);
  g.grad_norm = g.finite ? opt.grad_norm() : NAN;
  return g;
}

}  // namespace

TrainSummary run_training(const TrainConfig& config, const TrainInputs& inputs) {
  config.data.check();
  config.optim.check();
  config.run.check();
  if (config.data.symmetrize && config.optim.batch_size % 2 != 0)
    core::throw_input_error("optim.batch_size must be even with data.symmetrize (got {})", config.optim.batch_size);
  const std::optional<nn::ScopedGemmBackend> gemm = apply_compute_options(config.run);
  HOST3R_LOG_INFO("train: GEMM backend {}", nn::gemm_backend_name(nn::gemm_backend()));
  const Communicator& comm = inputs.comm ? *inputs.comm : Communicator::world();
  const bool root = comm.is_root();
  const fs::path out = inputs.out_dir;
  if (root) core::ensure_directory(out);
  const std::optional<RunLock> lock = root ? std::optional<RunLock>(std::in_place, out) : std::nullopt;
  comm.barrier();
  const fs::path log_path = out / "log.jsonl";

  const RunStart start = open_run(config, inputs);
  const nn::PointmapNetConfig& model_config = start.model_config;
  comm.barrier();  // every rank has checked the run folder before rank 0 writes into it
  if (root) core::save_config(out / "train_config.yaml", config);

  nn::PointmapNet net(model_config);
  TrainOptimizer opt(net, config.optim);
  TrainerState state = initial_state(config, start, comm, net, opt);
  comm.broadcast_tensors(net.parameters());
  state.seed = config.seed;
  state.world_size = comm.size();
  state.threads = nn::num_threads();
  state.train_config_yaml = core::config_to_yaml(config);
  state.model_config_yaml = core::config_to_yaml(model_config);

  // Content checksums when a run starts (about a second per 8 MB shard); a resume continues on
  // data its start verified, and the sidecar size check still runs.
  const bool verify = config.data.verify_checksums && !inputs.resume;
  SceneIndex train_index(inputs.data_dir, verify);
  const PairSampler sampler(train_index, config.data);
  HOST3R_LOG_INFO("train: {} scenes, {} views in {} shards; {} parameters ({} trainable), {} threads",
                  train_index.scenes().size(), train_index.num_views(), train_index.shard_paths().size(),
                  net.num_parameters(), opt.num_trainable(), nn::num_threads());
  for (const LrScale& s : opt.lr_scales())
    HOST3R_LOG_INFO("train: parameters under '{}' learn at {} x the rate ({} parameters)", s.prefix, s.factor,
                    s.parameters);
  std::unique_ptr<SceneIndex> val_index;
  std::vector<PairSample> val_pairs;
  if (!inputs.val_dir.empty() && root) val_pairs = load_validation(inputs.val_dir, config, val_index, verify);

  History history;
  std::ofstream log;
  if (root) {
    history = load_history(log_path, state.step);
    log.open(log_path, std::ios::app);
    if (!log) core::throw_input_error("{}: cannot open for appending", log_path.string());
  }
  auto write_record = [&](const nlohmann::json& j) {
    if (!root) return;
    log << j.dump() << "\n";
    log.flush();
    history.add(j);
  };

  TrainSummary summary;
  summary.first_step = state.step;
  const OptimOptions& oo = config.optim;
  const int items = oo.batch_size;
  const float alpha = float(oo.alpha);
  auto do_validation = [&](int64_t step) {
    if (val_pairs.empty() || !root) return;
    const ValidationResult v = validate(net, val_pairs, alpha, config.run.val_rotation_gain);
    HOST3R_LOG_INFO("train: step {} validation: {} ({:.1f} s)", step, validation_summary(v), v.seconds);
    write_record(val_record(step, v));
    if (state.best_step < 0 || v.loss < state.best_val_loss) {
      state.best_val_loss = v.loss;
      state.best_step = step;
      save_model_file(net, out / "best_model.safetensors", step);
    }
    summary.validation = v;
  };
  auto checkpoint = [&]() {
    if (!root) return;
    const fs::path dir = save_checkpoint(out, net, opt, state, config.run.keep_last);
    save_model_file(net, out / "model.safetensors", state.step);
    write_curves(out, history);
    HOST3R_LOG_INFO("train: checkpoint {}", dir.string());
  };

  SignalGuard signals;
  core::Timer wall;
  const double elapsed_before = state.elapsed_s;
  const bool matching = trains_matching(model_config, oo);
  BatchLoader loader(sampler, config.seed, state.step, oo.accumulation, comm.rank(), comm.size(), items,
                     config.data.symmetrize, config.data.prefetch_batches, matching);
  const std::vector<nn::Tensor> trainable = opt.params();
  const int64_t items_per_step = int64_t(items) * oo.accumulation * comm.size();
  core::Progress progress("train", std::max<int64_t>(oo.steps - state.step, 0), core::ProgressOptions{30.0, stderr, root});
  double acc_loss = 0, acc_reg = 0, acc_gn = 0, acc_match = 0, acc_macc = 0, acc_pose = 0;
  int acc_n = 0;
  core::Timer interval;
  int64_t interval_items = 0;
  bool killed = false;
  while (state.step < oo.steps) {
    if (stop_requested(config, comm, wall, state.step)) {
      summary.stopped_early = true;
      break;
    }
    const int64_t step = state.step;
    const StepGradients grads = accumulate_gradients(net, opt, loader, inputs, comm, oo, alpha, step, trainable);
    const bool finite = grads.finite;
    const double step_loss = grads.loss, step_reg = grads.regression, gn = grads.grad_norm;
    state.pairs_seen += items_per_step;
    interval_items += items_per_step;
    // A step without one valid ground-truth pixel (all-zero depth, empty masks) has loss 0 and
    // would "train" silently: skipped like a non-finite step, and the run stops with an error
    // when the data keeps giving no supervision.
    const bool unsupervised = finite && grads.supervised_pixels == 0;
    if (!finite || !std::isfinite(gn) || unsupervised) {
      opt.zero_grad();
      ++state.skipped_steps;
      ++state.bad_in_row;
      const std::string reason = unsupervised ? "no supervision" : finite ? "gradient" : "loss";
      HOST3R_LOG_WARN("train: step {} skipped: {} ({} in a row, limit {})", step,
                      unsupervised ? "no hand-object pixel with valid depth in the batch" : "non-finite " + reason,
                      state.bad_in_row, oo.max_bad_steps);
      write_record({{"type", "skip"}, {"step", step + 1}, {"reason", reason}});
      if (state.bad_in_row >= oo.max_bad_steps && unsupervised)
        core::throw_input_error("train: {} consecutive steps without one hand-object pixel with valid depth "
                                "(optim.max_bad_steps) at step {}: the shards in {} carry no supervision (depth all "
                                "zero or hand/object masks empty?)",
                                state.bad_in_row, step, inputs.data_dir.string());
      if (state.bad_in_row >= oo.max_bad_steps)
        core::throw_input_error("train: {} consecutive non-finite steps (optim.max_bad_steps) at step {}; last "
                                "checkpoint is in {}",
                                state.bad_in_row, step, (out / "checkpoints").string());
    } else {
      if (oo.clip_grad_norm > 0 && gn > oo.clip_grad_norm) opt.scale_grads(oo.clip_grad_norm / gn);
      opt.step(learning_rate(oo, step));
      state.bad_in_row = 0;
      acc_loss += step_loss;
      acc_reg += step_reg;
      acc_gn += gn;
      acc_match += grads.matching;
      acc_macc += grads.match_accuracy;
      acc_pose += grads.pose_angle_deg;
      ++acc_n;
    }
    state.step = step + 1;
    progress.advance();
    // The schedule's last step closes its interval too, so a run always reports its last loss.
    if ((state.step % config.run.log_every == 0 || state.step == oo.steps) && acc_n > 0) {
      const double rate = double(interval_items) / std::max(interval.seconds(), 1e-9);
      const double eta = rate > 0 ? double((oo.steps - state.step) * items_per_step) / rate : 0;
      const std::string match_text =
          matching ? fmt::format(" match {:.3f} acc {:.2f}", acc_match / acc_n, acc_macc / acc_n) : "";
      const std::string pose_text = oo.pose_weight > 0 ? fmt::format(" pose {:.1f} deg", acc_pose / acc_n) : "";
      if (root)
        HOST3R_LOG_INFO("train: step {}/{} loss {:.4f} regr {:.4f}{}{} lr {:.3g} |g| {:.3g} {:.2f} pairs/s ETA {}",
                      state.step, oo.steps, acc_loss / acc_n, acc_reg / acc_n, match_text, pose_text,
                      learning_rate(oo, step),
                      acc_gn / acc_n, rate, core::format_duration(eta));
      nlohmann::json record = {{"type", "train"},
                               {"step", state.step},
                               {"loss", acc_loss / acc_n},
                               {"regression", acc_reg / acc_n},
                               {"lr", learning_rate(oo, step)},
                               {"grad_norm", acc_gn / acc_n},
                               {"pairs_per_s", rate},
                               {"elapsed_s", elapsed_before + wall.seconds()},
                               {"skipped_steps", state.skipped_steps}};
      if (matching) {
        record["matching"] = acc_match / acc_n;
        record["match_accuracy"] = acc_macc / acc_n;
      }
      if (oo.pose_weight > 0) record["pose_angle_deg"] = acc_pose / acc_n;
      write_record(record);
      summary.final_loss = acc_loss / acc_n;
      acc_loss = acc_reg = acc_gn = acc_match = acc_macc = acc_pose = 0;
      acc_n = 0;
      interval.reset();
      interval_items = 0;
    }
    if (inputs.after_step && !inputs.after_step(state.step)) {
      killed = true;
      break;
    }
    state.elapsed_s = elapsed_before + wall.seconds();
    if (config.run.val_every > 0 && state.step % config.run.val_every == 0 && state.step < oo.steps)
      do_validation(state.step);
    if (state.step % config.run.checkpoint_every == 0 && state.step < oo.steps) checkpoint();
  }
  progress.finish();
  summary.last_step = state.step;
  summary.skipped_steps = state.skipped_steps;
  summary.pairs_per_s = double((state.step - summary.first_step) * items_per_step) / std::max(wall.seconds(), 1e-9);
  if (killed) return summary;
  state.elapsed_s = elapsed_before + wall.seconds();
  if (state.step >= oo.steps || summary.stopped_early) do_validation(state.step);
  checkpoint();
  comm.barrier();
  return summary;
}

ValidationResult evaluate_model(const fs::path& weights, const fs::path& val_dir, const TrainConfig& config,
                                const fs::path& model_config) {
  const std::optional<nn::ScopedGemmBackend> gemm = apply_compute_options(config.run);
  nn::PointmapNet net(model_config.empty() ? model_config_from_file(weights)
                                           : core::load_config<nn::PointmapNetConfig>(model_config));
  nn::load_weights(net, weights);
  std::unique_ptr<SceneIndex> index;
  const std::vector<PairSample> pairs = load_validation(val_dir, config, index, config.data.verify_checksums);
  return validate(net, pairs, float(config.optim.alpha), config.run.val_rotation_gain);
}

}  // namespace host3r::train
