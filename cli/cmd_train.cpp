// host3r train: train the pointmap network on Multi-View ObMan shards, or validate a model.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "core/io/config.h"
#include "core/util/fs.h"
#include "train/validation.h"
#include "train/trainer.h"

namespace host3r::cli {

int cmd_train(int argc, char** argv) {
  CLI::App app{command_description("train"), argv[0]};
  std::string config_path, data, val, out, weights, model_config, pairs_out;
  std::vector<std::string> overrides;
  bool resume = false, eval_only = false;
  double max_minutes = -1;
  int64_t steps = -1;
  app.add_option("--config", config_path, "training config YAML (configs/train/*.yaml)")->check(CLI::ExistingFile);
  app.add_option("--data", data, "training shards folder (datagen output or its shards/)");
  app.add_option("--val", val, "held-out shards folder for validation (with --eval-only: may be given as --data)");
  app.add_option("--out", out, "run folder (checkpoints, log.jsonl, curves, model.safetensors)");
  app.add_flag("--resume", resume, "continue from RUN/checkpoints/latest.json");
  app.add_option("--max-minutes", max_minutes, "stop cleanly with a checkpoint after this many minutes (overrides run.max_minutes)");
  app.add_option("--steps", steps, "schedule length in optimiser steps (overrides optim.steps)");
  app.add_option("--set", overrides, "override a config key, e.g. --set optim.lr=1e-4 (repeatable)");
  app.add_flag("--eval-only", eval_only, "validate --weights on the held-out shards and print the metrics");
  app.add_option("--weights", weights, "model file for --eval-only")->check(CLI::ExistingFile);
  app.add_option("--pairs-out", pairs_out,
                 "with --eval-only: every held-out pair's numbers as JSON lines (scene, views, true rotation, the "
                 "infer route's rotation error and angle, translation error, GT-match bound, pointmap error)");
  app.add_option("--model-config", model_config, "model config YAML (default: the weights' host3r.model_config)")
      ->check(CLI::ExistingFile);
  HOST3R_PARSE(app, argc, argv);

  train::TrainConfig config;
  if (!config_path.empty()) config = core::load_config<train::TrainConfig>(config_path);
  if (!overrides.empty()) core::apply_config_overrides(config, overrides);
  if (max_minutes >= 0) config.run.max_minutes = max_minutes;
  if (steps > 0) config.optim.steps = steps;

  if (eval_only) {
    const std::string dir = !val.empty() ? val : data;
    if (weights.empty() || dir.empty()) {
      std::fprintf(stderr, "host3r train --eval-only needs --weights and --val (or --data)\n");
      return 2;
    }
    const train::ValidationResult r = train::evaluate_model(weights, dir, config, model_config);
    if (!pairs_out.empty()) core::write_file_atomic(pairs_out, std::string_view(train::per_pair_jsonl(r)));
    std::printf("%s\n", train::validation_summary(r).c_str());
    std::printf("%s\n", train::validation_json(r).dump().c_str());
    return 0;
  }
  if (data.empty() || out.empty()) {
    std::fprintf(stderr, "host3r train needs --data and --out (see --help)\n");
    return 2;
  }
  train::TrainInputs inputs;
  inputs.data_dir = data;
  inputs.val_dir = val;
  inputs.out_dir = out;
  inputs.resume = resume;
  const train::TrainSummary s = train::run_training(config, inputs);
  const std::string loss = std::isnan(s.final_loss) ? std::string("n/a (no step ran)") : fmt::format("{:.4f}", s.final_loss);
  std::printf("steps %lld..%lld, %.2f pairs/s, last loss %s, skipped %lld%s\n", static_cast<long long>(s.first_step),
              static_cast<long long>(s.last_step), s.pairs_per_s, loss.c_str(),
              static_cast<long long>(s.skipped_steps), s.stopped_early ? " (stopped early, resumable)" : "");
  if (s.validation) std::printf("validation: %s\n", train::validation_summary(*s.validation).c_str());
  return 0;
}

}  // namespace host3r::cli
