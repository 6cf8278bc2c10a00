#include "nn/autograd/dims.h"

#include "core/util/check.h"

namespace host3r::nn {

Dims::Dims(std::initializer_list<int64_t> values) {
  HOST3R_CHECK_MSG(values.size() <= kMaxDims, "at most {} dims, got {}", kMaxDims, values.size());
  for (int64_t v : values) v_[n_++] = v;
}

Dims::Dims(const std::vector<int64_t>& values) {
  HOST3R_CHECK_MSG(values.size() <= kMaxDims, "at most {} dims, got {}", kMaxDims, values.size());
  for (int64_t v : values) v_[n_++] = v;
}

Dims Dims::filled(int n, int64_t value) {
  HOST3R_CHECK(n >= 0 && n <= kMaxDims);
  Dims d;
  for (int i = 0; i < n; ++i) d.push_back(value);
  return d;
}

void Dims::push_back(int64_t value) {
  HOST3R_CHECK_MSG(n_ < kMaxDims, "at most {} dims", kMaxDims);
  v_[n_++] = value;
}

void Dims::insert(int pos, int64_t value) {
  HOST3R_CHECK(n_ < kMaxDims && pos >= 0 && pos <= n_);
  for (int i = n_; i > pos; --i) v_[i] = v_[i - 1];
  v_[pos] = value;
  ++n_;
}

void Dims::erase(int pos) {
  HOST3R_CHECK(pos >= 0 && pos < n_);
  for (int i = pos; i + 1 < n_; ++i) v_[i] = v_[i + 1];
  --n_;
}

int64_t Dims::numel() const {
  int64_t n = 1;
  for (int i = 0; i < n_; ++i) n *= v_[i];
  return n;
}

std::string Dims::str() const {
  std::string s = "[";
  for (int i = 0; i < n_; ++i) {
    if (i) s += ", ";
    s += std::to_string(v_[i]);
  }
  return s + "]";
}

bool operator==(const Dims& a, const Dims& b) {
  if (a.n_ != b.n_) return false;
  for (int i = 0; i < a.n_; ++i)
    if (a.v_[i] != b.v_[i]) return false;
  return true;
}

Dims contiguous_strides(const Dims& shape) {
  Dims s = Dims::filled(shape.size(), 1);
  for (int i = shape.size() - 2; i >= 0; --i) s[i] = s[i + 1] * shape[i + 1];
  return s;
}

}  // namespace host3r::nn
