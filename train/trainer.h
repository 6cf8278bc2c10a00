#pragma once
// The training loop of `host3r train` (train/README.md has the commands):
// data (pair_data.h) -> PointmapNet::forward -> loss (loss.h) -> backward -> NaN/inf guard ->
// gradient clip -> AdamW (optimizer.h) with warm-up + cosine; checkpoints (checkpoint.h) every
// run.checkpoint_every steps, on a time bound and at the end; validation every run.val_every
// steps and at the end; JSONL log and SVG curves in the run folder.
//
// Data parallel (`mpirun -np K`): every rank runs this loop on optim.batch_size items per
// micro-batch, so the effective batch is K times larger; the initial weights are broadcast
// from rank 0.
//
// Determinism: with the same thread count, a run resumed from a checkpoint continues exactly
// as an uninterrupted run (same batches, same weights bit for bit): batches depend only on
// (seed, step, item) and the whole optimiser state is saved.
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>

#include "core/util/fs.h"
#include "train/train_config.h"
#include "train/validation.h"

namespace host3r::train {

class Communicator;

struct TrainInputs {
  core::fs::path data_dir;   // training shards
  core::fs::path val_dir;    // held-out shards (empty = no validation)
  core::fs::path out_dir;    // run folder
  bool resume = false;       // continue from out_dir/checkpoints/latest.json
  // Test hook: called after every completed optimiser step with the step count; returning
  // false stops the run at once without a final checkpoint (simulates a kill).
  std::function<bool(int64_t)> after_step;
  // Test hook: may modify every micro-batch before the forward pass (e.g. inject a NaN).
  std::function<void(Batch&)> on_batch;
  // Processes of a data-parallel run (null = Communicator::world(), see dist.h): rank r
  // draws its share of every step's items, gradients are averaged, only rank 0 writes.
  const Communicator* comm = nullptr;
};

struct TrainSummary {
  int64_t first_step = 0, last_step = 0;  // steps run in this invocation: [first, last)
  int64_t skipped_steps = 0;
  double final_loss = std::numeric_limits<double>::quiet_NaN();  // mean loss of the last log interval (NaN: none ran)
  double pairs_per_s = 0;                 // items per second in this invocation
  bool stopped_early = false;  // by --max-minutes or a signal (SIGINT / SIGTERM): resumable
  std::optional<ValidationResult> validation;  // the last one
};

TrainSummary run_training(const TrainConfig& config, const TrainInputs& inputs);

// `host3r train --eval-only`: validation of a model file on held-out shards.
// The model config comes from the file's "host3r.model_config" metadata unless model_config
// (a YAML path) is given.
ValidationResult evaluate_model(const core::fs::path& weights, const core::fs::path& val_dir, const TrainConfig& config,
                                const core::fs::path& model_config = {});

}  // namespace host3r::train
