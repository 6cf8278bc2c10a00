#pragma once
// Training checkpoints and the exported model file.
//
// Layout of a run folder RUN:
//   RUN/train_config.yaml                 resolved options of the latest invocation
//   RUN/log.jsonl                         one JSON record per log interval / validation
//   RUN/curves_loss.svg, RUN/curves_val.svg
//   RUN/model.safetensors                 latest weights, plain model file (see below)
//   RUN/best_model.safetensors            weights of the best validation loss so far
//   RUN/checkpoints/step_%08d/            one folder per checkpoint:
//       model.safetensors                   weights (same format as RUN/model.safetensors)
//       optimizer.safetensors               AdamW moments (train/optimizer.h) + "steps"
//       trainer_state.json                  TrainerState, with the size and CRC-32 of the two
//                                           files above ("files"), checked before a resume
//                                           loads them (a damaged copy is named, not loaded)
//   RUN/checkpoints/latest.json           {"checkpoint": "step_%08d", "step": N}
// A checkpoint folder is written under a temporary name and renamed into place, then
// latest.json is replaced atomically, so a kill at any point leaves the previous checkpoint
// usable. Only the newest keep_last step folders are kept.
//
// Model file: safetensors, F32, the weight_table() names in table order, metadata
// "host3r.model_config" = the PointmapNetConfig as YAML (shared interfaces: `--weights FILE`
// alone rebuilds the network) and "host3r.step".
#include <cstdint>
#include <map>
#include <string>

#include "core/util/fs.h"
#include "nn/model/pointmap_net.h"

namespace host3r::train {

class TrainOptimizer;

inline constexpr int kTrainerStateVersion = 1;

struct TrainerState {
  int64_t step = 0;          // optimiser steps completed (the next step to run)
  int64_t skipped_steps = 0; // non-finite steps skipped so far
  int bad_in_row = 0;        // consecutive non-finite steps at the checkpoint
  int64_t pairs_seen = 0;    // items consumed (all processes)
  double elapsed_s = 0;      // training wall time over every invocation
  double best_val_loss = 0;  // valid when best_step >= 0
  int64_t best_step = -1;
  uint64_t seed = 0;
  int world_size = 1;
  int threads = 0;
  std::string train_config_yaml;
  std::string model_config_yaml;
  // Digests of the checkpoint's files (name -> size, CRC-32), written by save_checkpoint;
  // empty in states written before they existed (then nothing is checked).
  struct FileDigest {
    uint64_t bytes = 0;
    uint32_t crc32 = 0;
  };
  std::map<std::string, FileDigest> files;
};

void save_model_file(const nn::PointmapNet& net, const core::fs::path& path, int64_t step);
// The model config stored in a model file's metadata; throws InputError naming the file when
// the key is absent or invalid.
nn::PointmapNetConfig model_config_from_file(const core::fs::path& path);

std::string trainer_state_to_json(const TrainerState& s);
// Throws InputError naming `source` on bad JSON, missing keys or an unknown version.
TrainerState trainer_state_from_json(const std::string& text, const std::string& source);

// Writes RUN/checkpoints/step_%08d atomically, updates latest.json, prunes old folders.
// Returns the checkpoint folder.
core::fs::path save_checkpoint(const core::fs::path& run_dir, const nn::PointmapNet& net,
                               const TrainOptimizer& optimizer, const TrainerState& state, int keep_last);
// The folder named by RUN/checkpoints/latest.json; throws InputError naming the file when it is
// missing or corrupt, or when the folder it names is missing.
core::fs::path latest_checkpoint(const core::fs::path& run_dir);
// An exclusive lock on RUN/.lock held by a training process for its lifetime (flock: the kernel
// releases it when the process ends, however it ends, so a killed run never leaves it held).
// Two trainers on one run folder would remove each other's temp checkpoints and interleave
// their logs; the second is refused with an InputError naming the folder and the holder's pid.
class RunLock {
 public:
  explicit RunLock(const core::fs::path& run_dir);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

 private:
  int fd_ = -1;
};

// Removes the temp files that atomic writes of a killed invocation left in RUN and
// RUN/checkpoints ("<name>.tmp.<pid>.<n>" of another process: never renamed into place, never
// read). Returns how many were removed.
int remove_stale_temp_files(const core::fs::path& run_dir);
// Reads trainer_state.json of a checkpoint folder.
TrainerState read_trainer_state(const core::fs::path& checkpoint_dir);
// Loads weights and optimiser moments (every file is checked against state.files first, then
// parsed; errors name the file).
void load_checkpoint(const core::fs::path& checkpoint_dir, nn::PointmapNet& net, TrainOptimizer& optimizer,
                     const TrainerState& state);

}  // namespace host3r::train
