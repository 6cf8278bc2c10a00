#include "nn/autograd/threads.h"

#include <cblas.h>
#include <linux/futex.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <mutex>
#include <thread>
#include <vector>

#include "core/util/check.h"

namespace host3r::nn {
namespace {

thread_local bool t_in_parallel = false;
// About 0.1 ms of pause instructions before a waiter sleeps.
constexpr int kSpin = 2000;

inline void cpu_relax() { __builtin_ia32_pause(); }

// Raw futex calls: libstdc++ 12's std::atomic::wait/notify lost wake-ups here under load.
void futex_wait(std::atomic<uint32_t>& word, uint32_t expected) {
  syscall(SYS_futex, reinterpret_cast<uint32_t*>(&word), FUTEX_WAIT_PRIVATE, expected, nullptr, nullptr, 0);
}
void futex_wake_all(std::atomic<uint32_t>& word) {
  syscall(SYS_futex, reinterpret_cast<uint32_t*>(&word), FUTEX_WAKE_PRIVATE, INT32_MAX, nullptr, nullptr, 0);
}

int default_threads() {
  for (const char* var : {"HOST3R_NUM_THREADS", "OMP_NUM_THREADS"})
    if (const char* v = std::getenv(var)) {
      const int n = std::atoi(v);
      if (n >= 1) return n;
    }
  const unsigned hc = std::thread::hardware_concurrency();
  return hc ? static_cast<int>(hc) : 1;
}

class Pool {
 public:
  Pool() {
    openblas_set_num_threads(1);
    resize(default_threads());
  }
  ~Pool() { stop_workers(); }

  int threads() const { return threads_; }

  void resize(int n) {
    std::lock_guard lock(run_mutex_);
    stop_workers();
    threads_ = n;
    stop_ = false;
    // Workers start from the generation current now, not whenever they first get scheduled
    // (a job posted before a new thread runs must still be seen as new).
    const uint32_t start = generation_.load();
    for (int i = 1; i < n; ++i) workers_.emplace_back([this, i, start] { worker(i, start); });
  }

  void run(int parts, void (*task)(void*, int), void* ctx) {
    std::lock_guard lock(run_mutex_);
    task_ = task;
    ctx_ = ctx;
    parts_ = parts;
    pending_.store(static_cast<uint32_t>(threads_ - 1), std::memory_order_relaxed);
    generation_.fetch_add(1, std::memory_order_seq_cst);
    futex_wake_all(generation_);
    t_in_parallel = true;
    task(ctx, 0);
    t_in_parallel = false;
    for (int spin = 0; pending_.load(std::memory_order_acquire) != 0; ++spin) {
      if (spin < kSpin) {
        cpu_relax();
      } else {
        const uint32_t p = pending_.load(std::memory_order_acquire);
        if (p != 0) futex_wait(pending_, p);
      }
    }
  }

 private:
  void worker(int index, uint32_t seen) {
    t_in_parallel = true;
    for (;;) {
      for (int spin = 0; generation_.load(std::memory_order_acquire) == seen; ++spin) {
        if (spin < kSpin) cpu_relax();
        else futex_wait(generation_, seen);
      }
      seen = generation_.load(std::memory_order_acquire);
      if (stop_) return;
      if (index < parts_) task_(ctx_, index);
      if (pending_.fetch_sub(1, std::memory_order_acq_rel) == 1) futex_wake_all(pending_);
    }
  }

  void stop_workers() {
    if (workers_.empty()) return;
    stop_ = true;
    generation_.fetch_add(1, std::memory_order_seq_cst);
    futex_wake_all(generation_);
    for (auto& w : workers_) w.join();
    workers_.clear();
  }

  std::mutex run_mutex_;
  std::vector<std::thread> workers_;
  int threads_ = 1;
  std::atomic<uint32_t> generation_{0};  // futex words
  std::atomic<uint32_t> pending_{0};
  void (*task_)(void*, int) = nullptr;
  void* ctx_ = nullptr;
  int parts_ = 0;
  bool stop_ = false;
};

Pool& pool() {
  // Never destroyed: worker threads must outlive static tensors released at exit.
  static Pool* p = new Pool();
  return *p;
}

}  // namespace

void set_num_threads(int n) {
  HOST3R_CHECK_MSG(n >= 1, "thread count must be >= 1, got {}", n);
  if (n != pool().threads()) pool().resize(n);
  openblas_set_num_threads(1);
}

int num_threads() { return pool().threads(); }

bool in_parallel() { return t_in_parallel; }

void parallel_run(int parts, void (*task)(void*, int), void* ctx) {
  HOST3R_CHECK(parts >= 1);
  if (parts == 1 || t_in_parallel || pool().threads() == 1) {
    for (int p = 0; p < parts; ++p) task(ctx, p);
    return;
  }
  HOST3R_CHECK_MSG(parts <= pool().threads(), "{} parts for {} threads", parts, pool().threads());
  pool().run(parts, task, ctx);
}

}  // namespace host3r::nn
