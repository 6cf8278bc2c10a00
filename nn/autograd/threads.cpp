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
    done_.store(0, std::memory_order_relaxed);
    const uint32_t gen = generation_.load(std::memory_order_relaxed) + 1;
    claim_.store(static_cast<uint64_t>(gen) << 32 | static_cast<uint64_t>(parts) << 16, std::memory_order_release);
    generation_.store(gen, std::memory_order_seq_cst);
    futex_wake_all(generation_);
    t_in_parallel = true;
    work(gen);
    t_in_parallel = false;
    for (int spin = 0;; ++spin) {
      const uint32_t d = done_.load(std::memory_order_acquire);
      if (d == static_cast<uint32_t>(parts)) break;
      if (spin < kSpin) cpu_relax();
      else futex_wait(done_, d);
    }
  }

 private:
  // Claims and runs parts of job `gen` until none is left. Parts go to whichever thread asks
  // first (a descheduled worker cannot stall the job unless it holds a part); the part
  // boundaries, and so the results, do not depend on which thread runs a part.
  void work(uint32_t gen) {
    uint64_t c = claim_.load(std::memory_order_acquire);
    for (;;) {
      if (static_cast<uint32_t>(c >> 32) != gen) return;
      const uint32_t parts = static_cast<uint32_t>(c >> 16) & 0xffff;
      const uint32_t next = static_cast<uint32_t>(c) & 0xffff;
      if (next >= parts) return;
      if (!claim_.compare_exchange_weak(c, c + 1, std::memory_order_acq_rel, std::memory_order_acquire)) continue;
      task_(ctx_, static_cast<int>(next));
      if (done_.fetch_add(1, std::memory_order_acq_rel) + 1 == parts) futex_wake_all(done_);
      c = claim_.load(std::memory_order_acquire);
    }
  }

  void worker(int, uint32_t seen) {
    t_in_parallel = true;
    for (;;) {
      for (int spin = 0; generation_.load(std::memory_order_acquire) == seen; ++spin) {
        if (spin < kSpin) cpu_relax();
        else futex_wait(generation_, seen);
      }
      seen = generation_.load(std::memory_order_acquire);
      if (stop_) return;
      work(seen);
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
  std::atomic<uint32_t> generation_{0};  // futex word: bumped for every job
  std::atomic<uint32_t> done_{0};        // futex word: parts finished in the current job
  std::atomic<uint64_t> claim_{0};       // generation << 32 | parts << 16 | next part
  void (*task_)(void*, int) = nullptr;
  void* ctx_ = nullptr;
  std::atomic<bool> stop_{false};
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
