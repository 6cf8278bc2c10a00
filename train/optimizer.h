#pragma once
// Optimisation pieces of the trainer: AdamW (nn/optim/adamw.h) in parameter groups - weights
// with decoupled weight decay, and norms / biases / mask_token without, each split again by its
// learning-rate factor (optim.lr_scale) - plus the learning-rate schedule, the global
// gradient-norm clip and freezing by name prefix.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/util/fs.h"
#include "nn/model/pointmap_net.h"
#include "nn/optim/adamw.h"
#include "train/train_config.h"

namespace host3r::train {

// Linear warm-up from 0 over warmup_steps (lr * (step + 1) / warmup), then half-cosine from
// lr to min_lr at `steps`; min_lr after. step is the 0-based index of the update.
double learning_rate(const OptimOptions& o, int64_t step);

// True for parameters that get no weight decay: 1-D tensors (LayerNorm weights and biases,
// every bias) and mask_token.
bool no_weight_decay(const std::string& name, const nn::Dims& shape);

// One optim.lr_scale entry ("prefix=factor") and the trainable parameters (elements) it decides the
// rate of (those whose longest matching prefix it is).
struct LrScale {
  std::string prefix;
  double factor = 1;
  int64_t parameters = 0;
};

class TrainOptimizer {
 public:
  // Marks the trainable parameters (all but the frozen prefixes) as requiring grad, the
  // frozen ones as not. Throws InputError when a freeze prefix matches nothing.
  TrainOptimizer(const nn::PointmapNet& net, const OptimOptions& options);

  void zero_grad();
  // Global L2 norm of all gradients (double accumulation; +inf/NaN when any is non-finite).
  double grad_norm() const;
  // Multiplies every gradient by f.
  void scale_grads(double f);
  // One AdamW update at learning rate lr.
  void step(double lr);
  int64_t steps() const { return groups_.front().adamw->steps(); }
  const std::vector<std::string>& names() const { return names_; }
  // The learning-rate factor of a trainable parameter (1 unless optim.lr_scale names it).
  double lr_factor(const std::string& name) const;
  // optim.lr_scale's entries, in config order, with the parameters each decides.
  const std::vector<LrScale>& lr_scales() const { return scales_; }
  // The trainable parameters, in table order.
  std::vector<nn::Tensor> params() const;
  int64_t num_trainable() const;

  // Moments as safetensors: "exp_avg.<name>", "exp_avg_sq.<name>", metadata "steps".
  void save(const core::fs::path& path) const;
  // Loads saved moments and the step count; throws core::InputError naming the file and the
  // first tensor that is missing or has the wrong shape, or when its step count is not
  // expected_steps (the trainer state's steps minus its skipped steps).
  void load(const core::fs::path& path, int64_t expected_steps);

 private:
  struct Slot {
    std::string name;
    nn::Tensor param;
    size_t group;
    size_t index;  // within its group
  };
  struct Group {
    bool decay;
    double factor;
    std::unique_ptr<nn::AdamW> adamw;
  };
  const nn::Tensor& moment(const Slot& s, bool second) const;
  OptimOptions options_;
  std::vector<Slot> slots_;
  std::vector<std::string> names_;
  std::vector<Group> groups_;
  std::vector<LrScale> scales_;
};

}  // namespace host3r::train
