#pragma once
// BufferPool: the allocator behind every tensor buffer. Freed buffers are kept in per-size
// free lists and handed out again, so a training step that repeats the same shapes reuses the
// same memory and stops calling malloc after the first step. Sizes are rounded up to size
// classes of 1/8 of a power of two (at most 12.5% slack). Accounting: bytes in use by live
// tensors, the peak of that, and bytes held in the free lists. Thread-safe.
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <vector>

namespace host3r::nn {

struct PoolStats {
  int64_t bytes_in_use = 0;       // held by live buffers (size-class rounded)
  int64_t peak_bytes_in_use = 0;  // maximum of bytes_in_use since the last reset_peak()
  int64_t bytes_cached = 0;       // free buffers kept for reuse
  int64_t allocations = 0;        // requests served
  int64_t system_allocations = 0; // requests that had to call the system allocator
};

class BufferPool {
 public:
  static BufferPool& instance();

  // A 64-byte aligned buffer of at least `bytes` bytes.
  void* allocate(size_t bytes);
  void release(void* ptr, size_t bytes);

  PoolStats stats() const;
  void reset_peak();
  // Returns all cached buffers to the system.
  void release_cached();
  // Size class used for a request of `bytes` bytes.
  static size_t size_class(size_t bytes);

  ~BufferPool();

 private:
  BufferPool() = default;
  mutable std::mutex mutex_;
  std::map<size_t, std::vector<void*>> free_;
  PoolStats stats_;
};

}  // namespace host3r::nn
