#pragma once
// Progress for long work: "label  123/1000  12.3%  45.6 items/s  ETA 00:19".
// On a terminal the line is redrawn in place (at most 10 times a second); otherwise one line
// is printed per interval (default 5 s) so that logs stay readable. Thread-safe: advance() may
// be called from worker threads.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

namespace host3r::core {

struct ProgressOptions {
  double log_interval_s = 5.0;  // interval between lines when the stream is not a terminal
  std::FILE* stream = stderr;
  bool enabled = true;
};

class Progress {
 public:
  Progress(std::string label, int64_t total, ProgressOptions options = {});
  ~Progress();  // prints the final line (finish()) if not done yet
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void advance(int64_t n = 1);
  void set_total(int64_t total);
  void finish();

  int64_t done() const;
  double elapsed_s() const;
  // Items per second so far (0 before anything is done).
  double rate() const;
  // Seconds left at the current rate; negative when unknown.
  double eta_s() const;
  // The status line without decoration (for tests and logs).
  std::string line() const;

 private:
  void maybe_print(bool force);
  std::string line_locked() const;

  std::string label_;
  int64_t total_;
  int64_t done_ = 0;
  ProgressOptions options_;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_print_;
  mutable std::mutex mutex_;
};

// "mm:ss" or "h:mm:ss".
std::string format_duration(double seconds);

}  // namespace host3r::core
