#include "nn/autograd/buffer_pool.h"

#include <bit>
#include <cstdlib>
#include <new>

namespace host3r::nn {

BufferPool& BufferPool::instance() {
  // Never destroyed: tensors held by static objects may be freed after main returns.
  static BufferPool* pool = new BufferPool();
  return *pool;
}

BufferPool::~BufferPool() { release_cached(); }

size_t BufferPool::size_class(size_t bytes) {
  if (bytes <= 256) return 256;
  const size_t top = std::bit_floor(bytes);
  // Steps of 1/8 of the power of two, at least 64 bytes (aligned_alloc needs multiples of 64).
  const size_t step = top / 8 < 64 ? 64 : top / 8;
  return (bytes + step - 1) / step * step;
}

void* BufferPool::allocate(size_t bytes) {
  const size_t cls = size_class(bytes);
  {
    std::lock_guard lock(mutex_);
    ++stats_.allocations;
    stats_.bytes_in_use += static_cast<int64_t>(cls);
    if (stats_.bytes_in_use > stats_.peak_bytes_in_use) stats_.peak_bytes_in_use = stats_.bytes_in_use;
    auto it = free_.find(cls);
    if (it != free_.end() && !it->second.empty()) {
      void* p = it->second.back();
      it->second.pop_back();
      stats_.bytes_cached -= static_cast<int64_t>(cls);
      return p;
    }
    ++stats_.system_allocations;
  }
  void* p = std::aligned_alloc(64, cls);
  if (!p) throw std::bad_alloc();
  return p;
}

void BufferPool::release(void* ptr, size_t bytes) {
  if (!ptr) return;
  const size_t cls = size_class(bytes);
  std::lock_guard lock(mutex_);
  stats_.bytes_in_use -= static_cast<int64_t>(cls);
  stats_.bytes_cached += static_cast<int64_t>(cls);
  free_[cls].push_back(ptr);
}

PoolStats BufferPool::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void BufferPool::reset_peak() {
  std::lock_guard lock(mutex_);
  stats_.peak_bytes_in_use = stats_.bytes_in_use;
}

void BufferPool::release_cached() {
  std::lock_guard lock(mutex_);
  for (auto& [cls, list] : free_)
    for (void* p : list) std::free(p);
  free_.clear();
  stats_.bytes_cached = 0;
}

}  // namespace host3r::nn
