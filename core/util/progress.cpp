#include "core/util/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>

namespace host3r::core {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const auto total = static_cast<int64_t>(std::llround(seconds));
  const int64_t h = total / 3600, m = (total / 60) % 60, s = total % 60;
  if (h > 0) return fmt::format("{}:{:02d}:{:02d}", h, m, s);
  return fmt::format("{:02d}:{:02d}", m, s);
}

Progress::Progress(std::string label, int64_t total, ProgressOptions options)
    : label_(std::move(label)),
      total_(total),
      options_(options),
      tty_(options.stream != nullptr && isatty(fileno(options.stream))),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

Progress::~Progress() {
  if (!finished_) finish();
}

void Progress::advance(int64_t n) {
  std::lock_guard lock(mutex_);
  done_ += n;
  maybe_print(false);
}

void Progress::set_total(int64_t total) {
  std::lock_guard lock(mutex_);
  total_ = total;
}

void Progress::finish() {
  std::lock_guard lock(mutex_);
  if (finished_) return;
  finished_ = true;
  maybe_print(true);
  if (tty_ && options_.enabled && options_.stream) std::fputc('\n', options_.stream);
}

int64_t Progress::done() const {
  std::lock_guard lock(mutex_);
  return done_;
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

double Progress::rate() const {
  std::lock_guard lock(mutex_);
  const double t = elapsed_s();
  return (done_ > 0 && t > 0) ? static_cast<double>(done_) / t : 0.0;
}

double Progress::eta_s() const {
  std::lock_guard lock(mutex_);
  const double t = elapsed_s();
  if (done_ <= 0 || total_ <= 0 || t <= 0) return -1.0;
  const double r = static_cast<double>(done_) / t;
  return static_cast<double>(std::max<int64_t>(total_ - done_, 0)) / r;
}

std::string Progress::line() const {
  std::lock_guard lock(mutex_);
  return line_locked();
}

std::string Progress::line_locked() const {
  const double t = elapsed_s();
  const double r = (done_ > 0 && t > 0) ? static_cast<double>(done_) / t : 0.0;
  std::string s = fmt::format("{}  {}", label_, done_);
  if (total_ > 0) {
    s += fmt::format("/{}  {:.1f}%", total_, 100.0 * static_cast<double>(done_) / static_cast<double>(total_));
  }
  s += fmt::format("  {:.2f}/s  elapsed {}", r, format_duration(t));
  if (total_ > 0 && r > 0) {
    s += fmt::format("  ETA {}", format_duration(static_cast<double>(std::max<int64_t>(total_ - done_, 0)) / r));
  }
  return s;
}

void Progress::maybe_print(bool force) {
  if (!options_.enabled || options_.stream == nullptr) return;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_print_).count();
  const double interval = tty_ ? 0.1 : options_.log_interval_s;
  if (!force && since < interval) return;
  last_print_ = now;
  const std::string s = line_locked();
  if (tty_) {
    std::fprintf(options_.stream, "\r\033[2K%s", s.c_str());
  } else {
    std::fprintf(options_.stream, "%s\n", s.c_str());
  }
  std::fflush(options_.stream);
}

}  // namespace host3r::core
