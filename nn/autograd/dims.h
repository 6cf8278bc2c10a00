#pragma once
// Dims: a small fixed-capacity list of extents or strides (at most kMaxDims entries), stored
// inline so that shapes never allocate.
#include <array>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

namespace host3r::nn {

inline constexpr int kMaxDims = 8;

class Dims {
 public:
  Dims() = default;
  Dims(std::initializer_list<int64_t> values);
  explicit Dims(const std::vector<int64_t>& values);
  static Dims filled(int n, int64_t value);

  int size() const { return n_; }
  bool empty() const { return n_ == 0; }
  int64_t operator[](int i) const { return v_[i]; }
  int64_t& operator[](int i) { return v_[i]; }
  int64_t back() const { return v_[n_ - 1]; }
  void push_back(int64_t value);
  void insert(int pos, int64_t value);
  void erase(int pos);
  const int64_t* begin() const { return v_.data(); }
  const int64_t* end() const { return v_.data() + n_; }
  std::vector<int64_t> to_vector() const { return {begin(), end()}; }

  // Product of the entries (1 for an empty list).
  int64_t numel() const;
  // "[2, 3, 4]".
  std::string str() const;

  friend bool operator==(const Dims& a, const Dims& b);
  friend bool operator!=(const Dims& a, const Dims& b) { return !(a == b); }

 private:
  std::array<int64_t, kMaxDims> v_{};
  int n_ = 0;
};

// Row-major (C-order) strides of a shape.
Dims contiguous_strides(const Dims& shape);

}  // namespace host3r::nn
