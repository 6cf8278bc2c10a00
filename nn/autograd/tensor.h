#pragma once
// Tensor: float32 n-d array with shape, strides (in elements) and an offset into a
// reference-counted buffer from the BufferPool. Views (reshape of contiguous data, permute,
// transpose, slice, expand) share the buffer and copy nothing. A tensor that requires grad
// belongs to the autograd graph (graph.h): ops record how to propagate gradients backward, and
// Tensor::backward() runs the reverse pass. Copying a Tensor copies a handle, not the data.
//
// Errors: shape mismatches in ops throw ShapeError, whose message names the op and prints the
// shapes involved, e.g. "matmul: inner dimensions differ: a [2, 3], b [4, 5]".
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "nn/autograd/dims.h"
#include "nn/autograd/op_kind.h"

namespace host3r::core {
class Rng;
}

namespace host3r::nn {

class ShapeError : public std::invalid_argument {
 public:
  explicit ShapeError(const std::string& what) : std::invalid_argument(what) {}
};

// A pooled float buffer; returned to the pool when the last tensor using it goes away.
struct Storage {
  explicit Storage(int64_t numel);
  ~Storage();
  Storage(const Storage&) = delete;
  Storage& operator=(const Storage&) = delete;
  float* data = nullptr;
  int64_t numel = 0;
};

struct Node;

struct TensorImpl {
  std::shared_ptr<Storage> storage;
  Dims shape;
  Dims strides;
  int64_t offset = 0;
  bool requires_grad = false;
  // For a tensor produced by a recorded op: the node that propagates its gradient. For a leaf
  // that requires grad: its accumulator node (op kLeaf), which holds .grad.
  std::shared_ptr<Node> node;
};

class Tensor {
 public:
  Tensor() = default;
  explicit Tensor(std::shared_ptr<TensorImpl> impl) : impl_(std::move(impl)) {}

  // Factories. New buffers from the pool; empty() leaves the values uninitialised.
  static Tensor empty(const Dims& shape);
  static Tensor zeros(const Dims& shape);
  static Tensor ones(const Dims& shape);
  static Tensor full(const Dims& shape, float value);
  static Tensor from_vector(const Dims& shape, const std::vector<float>& values);
  // Values i * step + start in row-major order.
  static Tensor arange(const Dims& shape, float start = 0.0f, float step = 1.0f);
  static Tensor randn(const Dims& shape, core::Rng& rng, float stddev = 1.0f);
  static Tensor uniform(const Dims& shape, core::Rng& rng, float lo, float hi);

  bool defined() const { return impl_ != nullptr; }
  const Dims& shape() const { return impl_->shape; }
  const Dims& strides() const { return impl_->strides; }
  int64_t offset() const { return impl_->offset; }
  int ndim() const { return impl_->shape.size(); }
  // Extent of dimension d; negative d counts from the back.
  int64_t size(int d) const;
  int64_t stride(int d) const;
  int64_t numel() const { return impl_->shape.numel(); }
  bool is_contiguous() const;

  // Pointer to element 0 (buffer + offset).
  float* data() const { return impl_->storage->data + impl_->offset; }
  const std::shared_ptr<Storage>& storage() const { return impl_->storage; }
  // Element by multi-index (slow; for tests and small tools).
  float at(std::initializer_list<int64_t> index) const;
  std::vector<float> to_vector() const;
  float item() const;

  // Autograd.
  bool requires_grad() const { return impl_ && impl_->requires_grad; }
  // Marks a leaf as a parameter/input whose gradient is wanted. Throws on non-leaves.
  Tensor& set_requires_grad(bool value = true);
  // Accumulated gradient of a leaf (undefined before the first backward or after zero_grad).
  Tensor grad() const;
  void zero_grad();
  // Reverse pass from this tensor. Without an argument the tensor must have one element and
  // the seed gradient is 1. Gradients accumulate into leaves; the graph is freed on the way.
  void backward() const;
  void backward(const Tensor& grad_output) const;
  // Same buffer, outside the graph.
  Tensor detach() const;
  // The op that produced this tensor (kLeaf for leaves and detached tensors).
  OpKind op() const;
  bool is_leaf() const;

  // Shape-changing views and copies (autograd-aware, see ops.h for the full list).
  Tensor contiguous() const;
  Tensor reshape(const Dims& shape) const;
  Tensor permute(const Dims& order) const;
  Tensor transpose(int d0, int d1) const;
  Tensor slice(int dim, int64_t start, int64_t end) const;

  // In-place fills of the values (no graph): used by initialisers and optimisers.
  void fill_(float value) const;
  void copy_from_(const Tensor& src) const;

  TensorImpl* impl() const { return impl_.get(); }
  const std::shared_ptr<TensorImpl>& impl_ptr() const { return impl_; }

 private:
  std::shared_ptr<TensorImpl> impl_;
};

// A tensor over an existing buffer with the given geometry (no graph).
Tensor make_view(const std::shared_ptr<Storage>& storage, const Dims& shape, const Dims& strides,
                 int64_t offset);

std::string shape_str(const Tensor& t);

}  // namespace host3r::nn
