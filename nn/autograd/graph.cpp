#include "nn/autograd/graph.h"

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <mutex>
#include <unordered_map>

#include "core/util/check.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

thread_local bool t_grad_enabled = true;

std::atomic<bool> g_profile_on{false};
std::mutex g_profile_mutex;
std::vector<OpTime> g_profile(static_cast<size_t>(OpKind::kCount));
thread_local std::chrono::steady_clock::time_point t_last_record;

double profile_now_since(std::chrono::steady_clock::time_point& last) {
  const auto now = std::chrono::steady_clock::now();
  const double s = last.time_since_epoch().count() == 0 ? 0.0 : std::chrono::duration<double>(now - last).count();
  last = now;
  return s;
}

std::shared_ptr<Node> node_of(const Tensor& t) {
  TensorImpl* impl = t.impl();
  if (!impl->node) {
    impl->node = std::make_shared<Node>();
    impl->node->shape = impl->shape;
  }
  return impl->node;
}

void accumulate(Node& node, Tensor g) {
  HOST3R_CHECK_MSG(g.shape() == node.shape, "backward of a {} input: gradient {} for a tensor {}",
                   op_name(node.op), g.shape().str(), node.shape.str());
  if (!node.grad.defined()) {
    node.grad = std::move(g);
    return;
  }
  Tensor& acc = node.grad;
  const bool exclusive = acc.impl_ptr().use_count() == 1 && acc.storage().use_count() == 1 &&
                         acc.is_contiguous() && g.is_contiguous();
  if (exclusive) {
    float* a = acc.data();
    const float* b = g.data();
    const int64_t n = acc.numel();
    kernels::parallel_for(n, 1, [&](int64_t begin, int64_t end) {
#pragma omp simd
      for (int64_t i = begin; i < end; ++i) a[i] += b[i];
    });
  } else {
    acc = add(acc, g);
  }
}

// Adds g into elements [start, start + g.size(dim)) of dimension dim of node.grad.
void accumulate_region(Node& node, const Tensor& g, int dim, int64_t start) {
  Dims region = node.shape;
  region[dim] = g.size(dim);
  HOST3R_CHECK_MSG(g.shape() == region && start + region[dim] <= node.shape[dim],
                   "backward of a {} input: region gradient {} at {} of dim {} for a tensor {}", op_name(node.op),
                   g.shape().str(), start, dim, node.shape.str());
  Tensor& acc = node.grad;
  if (!acc.defined()) {
    acc = Tensor::zeros(node.shape);
  } else if (!(acc.impl_ptr().use_count() == 1 && acc.storage().use_count() == 1 && acc.is_contiguous())) {
    acc = contiguous(add(acc, 0.0f));
  }
  const Tensor dst = make_view(acc.storage(), region, acc.strides(), acc.offset() + start * acc.stride(dim));
  const Dims* strides[2] = {&dst.strides(), &g.strides()};
  const kernels::StridedLoop loop = kernels::make_loop(region, strides, 2);
  float* pd = dst.data();
  const float* pg = g.data();
  if (loop.ndim == 0) {
    if (dst.numel() == 1) pd[0] += pg[0];
    return;
  }
  kernels::for_each_row(loop, [&](int64_t od, int64_t og, int64_t, int64_t n, int64_t sd, int64_t sg, int64_t) {
    if (sd == 1 && sg == 1) {
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) pd[od + i] += pg[og + i];
    } else {
      for (int64_t i = 0; i < n; ++i) pd[od + i * sd] += pg[og + i * sg];
    }
  });
}

}  // namespace

bool grad_enabled() { return t_grad_enabled; }

NoGradGuard::NoGradGuard() : previous_(t_grad_enabled) { t_grad_enabled = false; }
NoGradGuard::~NoGradGuard() { t_grad_enabled = previous_; }

GradModeGuard::GradModeGuard(bool enabled) : previous_(t_grad_enabled) { t_grad_enabled = enabled; }
GradModeGuard::~GradModeGuard() { t_grad_enabled = previous_; }

bool needs_graph(std::initializer_list<const Tensor*> inputs) {
  if (!t_grad_enabled) return false;
  for (const Tensor* t : inputs)
    if (t && t->requires_grad()) return true;
  return false;
}

bool needs_graph(const std::vector<Tensor>& inputs) {
  if (!t_grad_enabled) return false;
  for (const Tensor& t : inputs)
    if (t.requires_grad()) return true;
  return false;
}

void op_profile_enable(bool on) {
  g_profile_on = on;
  t_last_record = {};
}

std::vector<OpTime> op_profile() {
  std::lock_guard lock(g_profile_mutex);
  return g_profile;
}

void op_profile_reset() {
  std::lock_guard lock(g_profile_mutex);
  g_profile.assign(static_cast<size_t>(OpKind::kCount), OpTime{});
  t_last_record = {};
}

void record(Tensor& output, OpKind op, const std::vector<Tensor>& inputs, BackwardFn backward) {
  if (!needs_graph(inputs)) return;
  if (g_profile_on.load(std::memory_order_relaxed)) {
    const double s = profile_now_since(t_last_record);
    std::lock_guard lock(g_profile_mutex);
    g_profile[static_cast<size_t>(op)].forward_s += s;
    ++g_profile[static_cast<size_t>(op)].forward_calls;
  }
  auto node = std::make_shared<Node>();
  node->op = op;
  node->shape = output.shape();
  node->backward = std::move(backward);
  node->inputs.reserve(inputs.size());
  for (const Tensor& t : inputs) node->inputs.push_back(t.requires_grad() ? node_of(t) : nullptr);
  output.impl()->requires_grad = true;
  output.impl()->node = std::move(node);
}

void run_backward(const Tensor& root, const Tensor& seed) {
  if (!root.requires_grad())
    throw std::logic_error("backward: the tensor does not require grad (no graph was recorded)");
  if (seed.shape() != root.shape())
    throw ShapeError(fmt::format("backward: seed gradient {} for a tensor {}", seed.shape().str(),
                                 root.shape().str()));
  Node* start = root.impl()->node.get();
  // Consumer counts of every node reachable from the root.
  std::unordered_map<Node*, int> pending;
  std::vector<Node*> stack{start};
  pending[start] = 0;
  while (!stack.empty()) {
    Node* n = stack.back();
    stack.pop_back();
    for (const auto& in : n->inputs) {
      if (!in) continue;
      auto [it, inserted] = pending.try_emplace(in.get(), 0);
      ++it->second;
      if (inserted) stack.push_back(in.get());
    }
  }
  // Keeps the root's node alive while its own tensor may be dropped by a closure.
  const std::shared_ptr<Node> keep = root.impl()->node;
  NoGradGuard no_grad;
  // The next forward op must not be charged with this backward pass (nor what follows it).
  t_last_record = {};
  accumulate(*start, seed);
  std::vector<Node*> ready{start};
  while (!ready.empty()) {
    Node* n = ready.back();
    ready.pop_back();
    if (n->op == OpKind::kLeaf) continue;
    if (n->grad.defined() && n->backward) {
      std::vector<bool> needed(n->inputs.size());
      for (size_t i = 0; i < n->inputs.size(); ++i) needed[i] = n->inputs[i] != nullptr;
      InputGrads grads(std::move(needed));
      const bool profiled = g_profile_on.load(std::memory_order_relaxed);
      const auto t0 = profiled ? std::chrono::steady_clock::now() : std::chrono::steady_clock::time_point{};
      n->backward(n->grad, grads);
      if (profiled) {
        const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        std::lock_guard lock(g_profile_mutex);
        g_profile[static_cast<size_t>(n->op)].backward_s += s;
        ++g_profile[static_cast<size_t>(n->op)].backward_calls;
      }
      for (size_t i = 0; i < n->inputs.size(); ++i) {
        if (!n->inputs[i] || !grads.grads()[i].defined()) continue;
        const InputGrads::Region r = grads.region(i);
        if (r.active) {
          accumulate_region(*n->inputs[i], grads.grads()[i], r.dim, r.start);
        } else {
          accumulate(*n->inputs[i], std::move(grads.grads()[i]));
        }
      }
    }
    n->grad = Tensor();
    n->backward = nullptr;
    for (const auto& in : n->inputs)
      if (in && --pending[in.get()] == 0) ready.push_back(in.get());
  }
}

}  // namespace host3r::nn

namespace host3r::nn {

Tensor checkpoint(const CheckpointFn& fn, const std::vector<Tensor>& inputs, const std::vector<Tensor>& params) {
  std::vector<Tensor> all = inputs;
  all.insert(all.end(), params.begin(), params.end());
  if (!needs_graph(all)) return fn(inputs);
  std::vector<Tensor> detached;
  detached.reserve(inputs.size());
  for (const Tensor& t : inputs) detached.push_back(t.detach());
  Tensor out;
  {
    NoGradGuard no_grad;
    out = fn(detached);
  }
  // The recomputation starts from the inputs' buffers: they are alive as long as the node is.
  record(out, OpKind::kCheckpoint, all, [fn, detached](const Tensor& g, InputGrads& grads) {
    std::vector<Tensor> leaves;
    leaves.reserve(detached.size());
    for (size_t i = 0; i < detached.size(); ++i) {
      Tensor leaf = detached[i].detach();
      if (grads.needed(i)) leaf.set_requires_grad(true);
      leaves.push_back(std::move(leaf));
    }
    Tensor again;
    {
      GradModeGuard grad_on(true);
      again = fn(leaves);
    }
    if (!again.requires_grad()) return;
    run_backward(again, g);
    for (size_t i = 0; i < leaves.size(); ++i)
      if (grads.needed(i) && leaves[i].grad().defined()) grads.set(i, leaves[i].grad());
  });
  return out;
}

}  // namespace host3r::nn
