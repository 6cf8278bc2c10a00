#pragma once
// Wall-clock timer and peak resident memory of this process.
#include <chrono>
#include <cstdint>

namespace host3r::core {

class Timer {
 public:
  Timer() : start_(std::chrono::steady_clock::now()) {}
  void reset() { start_ = std::chrono::steady_clock::now(); }
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  double milliseconds() const { return seconds() * 1e3; }

 private:
  std::chrono::steady_clock::time_point start_;
};

// Peak resident set size of this process in bytes (getrusage ru_maxrss).
int64_t peak_rss_bytes();
// Current resident set size in bytes (/proc/self/statm), 0 if unavailable.
int64_t current_rss_bytes();

}  // namespace host3r::core
