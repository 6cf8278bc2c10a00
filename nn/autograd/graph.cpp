#include "nn/autograd/graph.h"

#include <fmt/format.h>

#include <unordered_map>

#include "core/util/check.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {
namespace {

thread_local bool t_grad_enabled = true;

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

}  // namespace

bool grad_enabled() { return t_grad_enabled; }

NoGradGuard::NoGradGuard() : previous_(t_grad_enabled) { t_grad_enabled = false; }
NoGradGuard::~NoGradGuard() { t_grad_enabled = previous_; }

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

void record(Tensor& output, OpKind op, const std::vector<Tensor>& inputs, BackwardFn backward) {
  if (!needs_graph(inputs)) return;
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
      n->backward(n->grad, grads);
      for (size_t i = 0; i < n->inputs.size(); ++i)
        if (n->inputs[i] && grads.grads()[i].defined()) accumulate(*n->inputs[i], std::move(grads.grads()[i]));
    }
    n->grad = Tensor();
    n->backward = nullptr;
    for (const auto& in : n->inputs)
      if (in && --pending[in.get()] == 0) ready.push_back(in.get());
  }
}

}  // namespace host3r::nn
