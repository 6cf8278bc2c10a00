#pragma once
// The autograd graph (flashlight style). An op computes its result, then calls record() with
// its inputs and a backward closure that captures only what the backward pass needs (often
// nothing but shapes; for exp its own output; for matmul its inputs). Each Node keeps edges to
// the nodes of its inputs, not the inputs' data, so activations that no backward needs are
// freed as soon as the forward pass drops them.
//
// backward() visits the nodes reachable from the root in reverse topological order (Kahn's
// algorithm on consumer counts), sums the gradient arriving at each node, calls its closure,
// then frees the node's gradient and closure (the graph is consumed, like PyTorch's
// retain_graph=false). Leaves keep their accumulated gradient in their kLeaf node.
//
// No-grad mode (NoGradGuard, thread-local): ops record nothing, so inference keeps no graph.
// Backward closures themselves run in no-grad mode.
#include <functional>
#include <memory>
#include <vector>

#include "nn/autograd/tensor.h"

namespace host3r::nn {

// Gradients flowing out of a node, one slot per recorded input.
class InputGrads {
 public:
  explicit InputGrads(std::vector<bool> needed) : needed_(std::move(needed)), grads_(needed_.size()) {}
  bool needed(size_t i) const { return needed_[i]; }
  // Sets the gradient for input i; ignored when that input needs none.
  void set(size_t i, Tensor g) {
    if (needed_[i]) grads_[i] = std::move(g);
  }
  // Sets a gradient that is zero outside elements [start, start + g.size(dim)) of dimension
  // dim of input i (the backward of a slice). The engine adds g into that region of the
  // input's accumulated gradient instead of materialising a zero-padded tensor per slice.
  void set_region(size_t i, Tensor g, int dim, int64_t start) {
    if (!needed_[i]) return;
    grads_[i] = std::move(g);
    regions_.resize(grads_.size());
    regions_[i] = Region{true, dim, start};
  }
  std::vector<Tensor>& grads() { return grads_; }
  struct Region {
    bool active = false;
    int dim = 0;
    int64_t start = 0;
  };
  Region region(size_t i) const { return i < regions_.size() ? regions_[i] : Region{}; }

 private:
  std::vector<bool> needed_;
  std::vector<Tensor> grads_;
  std::vector<Region> regions_;
};

using BackwardFn = std::function<void(const Tensor& grad_output, InputGrads& grads)>;

struct Node {
  OpKind op = OpKind::kLeaf;
  std::vector<std::shared_ptr<Node>> inputs;  // nullptr where the input needs no gradient
  BackwardFn backward;
  Dims shape;   // shape of the tensor this node produces
  Tensor grad;  // accumulated during backward (kept on leaves)
};

bool grad_enabled();

class NoGradGuard {
 public:
  NoGradGuard();
  ~NoGradGuard();
  NoGradGuard(const NoGradGuard&) = delete;
  NoGradGuard& operator=(const NoGradGuard&) = delete;

 private:
  bool previous_;
};

// Sets grad mode (on or off) for its scope, restoring the previous mode at exit.
class GradModeGuard {
 public:
  explicit GradModeGuard(bool enabled);
  ~GradModeGuard();
  GradModeGuard(const GradModeGuard&) = delete;
  GradModeGuard& operator=(const GradModeGuard&) = delete;

 private:
  bool previous_;
};

// True when grad mode is on and any input requires grad: an op should then prepare to record.
bool needs_graph(std::initializer_list<const Tensor*> inputs);
bool needs_graph(const std::vector<Tensor>& inputs);

// Attaches `output` to the graph: makes a node of kind `op` with edges to the inputs' nodes.
// No-op when needs_graph(inputs) is false.
void record(Tensor& output, OpKind op, const std::vector<Tensor>& inputs, BackwardFn backward);

// Runs the reverse pass from `root` with seed gradient `seed` (same shape as root).
void run_backward(const Tensor& root, const Tensor& seed);

// Activation recomputation (gradient checkpointing, Chen et al. 2016, "Training Deep Nets
// with Sublinear Memory Cost"): runs fn(inputs) without recording, so none of its
// intermediate activations is kept, and records one kCheckpoint node. Its backward runs fn
// again with grad on, from fresh leaves holding the inputs' values, and backpropagates through
// that recomputed graph: gradients reach the inputs through the node and every tensor fn
// captured (parameters) directly, as in a plain forward pass. `params` lists the captured
// tensors that may require grad: they decide whether the node is recorded. fn must be
// deterministic (same values when run again). Costs one extra forward pass of fn.
using CheckpointFn = std::function<Tensor(const std::vector<Tensor>& inputs)>;
Tensor checkpoint(const CheckpointFn& fn, const std::vector<Tensor>& inputs, const std::vector<Tensor>& params);

// Time per op kind of recorded (training) passes, for profiles. Forward: the time since the
// previous record() on this thread is charged to the op being recorded (an op computes, then
// records, so that is its own work plus any unrecorded glue before it). Backward: each node's
// closure, timed exactly. Off by default; costs two clock reads per op when on.
struct OpTime {
  double forward_s = 0.0;
  double backward_s = 0.0;
  int64_t forward_calls = 0;
  int64_t backward_calls = 0;
};
void op_profile_enable(bool on);
// One entry per OpKind (index = static_cast<int>(kind)).
std::vector<OpTime> op_profile();
void op_profile_reset();

}  // namespace host3r::nn
