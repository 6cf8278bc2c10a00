#include "nn/autograd/tensor.h"

#include <fmt/format.h>

#include <cstring>

#include "core/util/check.h"
#include "core/util/rng.h"
#include "nn/autograd/buffer_pool.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/kernels.h"
#include "nn/autograd/ops.h"

namespace host3r::nn {

Storage::Storage(int64_t n) : numel(n) {
  data = static_cast<float*>(BufferPool::instance().allocate(sizeof(float) * std::max<int64_t>(n, 1)));
}

Storage::~Storage() {
  BufferPool::instance().release(data, sizeof(float) * std::max<int64_t>(numel, 1));
}

Tensor make_view(const std::shared_ptr<Storage>& storage, const Dims& shape, const Dims& strides,
                 int64_t offset) {
  auto impl = std::make_shared<TensorImpl>();
  impl->storage = storage;
  impl->shape = shape;
  impl->strides = strides;
  impl->offset = offset;
  return Tensor(std::move(impl));
}

Tensor Tensor::empty(const Dims& shape) {
  for (int64_t e : shape)
    if (e < 0) throw ShapeError(fmt::format("Tensor::empty: negative extent in {}", shape.str()));
  return make_view(std::make_shared<Storage>(shape.numel()), shape, contiguous_strides(shape), 0);
}

Tensor Tensor::zeros(const Dims& shape) { return full(shape, 0.0f); }
Tensor Tensor::ones(const Dims& shape) { return full(shape, 1.0f); }

Tensor Tensor::full(const Dims& shape, float value) {
  Tensor t = empty(shape);
  t.fill_(value);
  return t;
}

Tensor Tensor::from_vector(const Dims& shape, const std::vector<float>& values) {
  if (static_cast<int64_t>(values.size()) != shape.numel())
    throw ShapeError(fmt::format("Tensor::from_vector: {} values for shape {}", values.size(), shape.str()));
  Tensor t = empty(shape);
  if (!values.empty()) std::memcpy(t.data(), values.data(), sizeof(float) * values.size());
  return t;
}

Tensor Tensor::arange(const Dims& shape, float start, float step) {
  Tensor t = empty(shape);
  float* p = t.data();
  for (int64_t i = 0; i < t.numel(); ++i) p[i] = start + step * static_cast<float>(i);
  return t;
}

Tensor Tensor::randn(const Dims& shape, core::Rng& rng, float stddev) {
  Tensor t = empty(shape);
  float* p = t.data();
  for (int64_t i = 0; i < t.numel(); ++i) p[i] = static_cast<float>(rng.normal() * stddev);
  return t;
}

Tensor Tensor::uniform(const Dims& shape, core::Rng& rng, float lo, float hi) {
  Tensor t = empty(shape);
  float* p = t.data();
  for (int64_t i = 0; i < t.numel(); ++i) p[i] = static_cast<float>(rng.uniform(lo, hi));
  return t;
}

int64_t Tensor::size(int d) const { return shape()[kernels::wrap_axis("size", d, ndim())]; }
int64_t Tensor::stride(int d) const { return strides()[kernels::wrap_axis("stride", d, ndim())]; }

bool Tensor::is_contiguous() const {
  int64_t expected = 1;
  for (int i = ndim() - 1; i >= 0; --i) {
    if (shape()[i] == 1) continue;
    if (strides()[i] != expected) return false;
    expected *= shape()[i];
  }
  return true;
}

float Tensor::at(std::initializer_list<int64_t> index) const {
  if (static_cast<int>(index.size()) != ndim())
    throw ShapeError(fmt::format("Tensor::at: {} indices for shape {}", index.size(), shape().str()));
  int64_t off = 0;
  int d = 0;
  for (int64_t i : index) {
    if (i < 0 || i >= shape()[d])
      throw ShapeError(fmt::format("Tensor::at: index {} out of range in dim {} of {}", i, d, shape().str()));
    off += i * strides()[d++];
  }
  return data()[off];
}

std::vector<float> Tensor::to_vector() const {
  std::vector<float> v(numel());
  if (!v.empty()) kernels::copy_to_contiguous(*this, v.data());
  return v;
}

float Tensor::item() const {
  if (numel() != 1) throw ShapeError(fmt::format("Tensor::item: shape {} has {} elements", shape().str(), numel()));
  return to_vector()[0];
}

Tensor& Tensor::set_requires_grad(bool value) {
  HOST3R_CHECK(defined());
  if (impl_->node && impl_->node->op != OpKind::kLeaf)
    throw std::logic_error("set_requires_grad: only leaf tensors can be marked; use detach() first");
  impl_->requires_grad = value;
  if (value && !impl_->node) {
    impl_->node = std::make_shared<Node>();
    impl_->node->shape = shape();
  }
  if (!value) impl_->node.reset();
  return *this;
}

Tensor Tensor::grad() const {
  if (impl_ && impl_->node && impl_->node->op == OpKind::kLeaf) return impl_->node->grad;
  return Tensor();
}

void Tensor::zero_grad() {
  if (impl_ && impl_->node && impl_->node->op == OpKind::kLeaf) impl_->node->grad = Tensor();
}

void Tensor::backward() const {
  if (numel() != 1)
    throw ShapeError(fmt::format("backward: implicit seed needs one element, got shape {}", shape().str()));
  run_backward(*this, Tensor::ones(shape()));
}

void Tensor::backward(const Tensor& grad_output) const { run_backward(*this, grad_output); }

Tensor Tensor::detach() const { return make_view(storage(), shape(), strides(), offset()); }

OpKind Tensor::op() const { return impl_ && impl_->node ? impl_->node->op : OpKind::kLeaf; }

bool Tensor::is_leaf() const { return op() == OpKind::kLeaf; }

Tensor Tensor::contiguous() const { return nn::contiguous(*this); }
Tensor Tensor::reshape(const Dims& s) const { return nn::reshape(*this, s); }
Tensor Tensor::permute(const Dims& order) const { return nn::permute(*this, order); }
Tensor Tensor::transpose(int d0, int d1) const { return nn::transpose(*this, d0, d1); }
Tensor Tensor::slice(int dim, int64_t start, int64_t end) const { return nn::slice(*this, dim, start, end); }

void Tensor::fill_(float value) const {
  const Dims* strides_list[1] = {&strides()};
  const kernels::StridedLoop loop = kernels::make_loop(shape(), strides_list, 1);
  float* p = data();
  if (loop.ndim == 0) {
    if (numel() == 1) p[0] = value;
    return;
  }
  kernels::for_each_row(loop, [&](int64_t o, int64_t, int64_t, int64_t n, int64_t s, int64_t, int64_t) {
    for (int64_t i = 0; i < n; ++i) p[o + i * s] = value;
  });
}

void Tensor::copy_from_(const Tensor& src) const {
  if (src.shape() != shape())
    throw ShapeError(fmt::format("copy_from_: source {} vs destination {}", src.shape().str(), shape().str()));
  if (src.is_contiguous()) {
    kernels::copy_from_contiguous(src.data(), *this);
  } else {
    const Tensor tmp = src.detach().contiguous();
    kernels::copy_from_contiguous(tmp.data(), *this);
  }
}

std::string shape_str(const Tensor& t) { return t.defined() ? t.shape().str() : "undefined"; }

}  // namespace host3r::nn
