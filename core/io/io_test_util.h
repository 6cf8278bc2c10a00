#pragma once
// Test helpers (core/io tests and others): a fresh temp folder per test and an InputError matcher.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <vector>
#include <string>

#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::core::testing {

class TempDir {
 public:
  explicit TempDir(const std::string& name) {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("host3r_io_" + name + "_" + (info ? std::string(info->name()) : "x") + "_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const std::string& name) const { return path_ / name; }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

// Runs fn, expects an InputError whose message contains every one of `parts`.
inline ::testing::AssertionResult throws_input_error(const std::function<void()>& fn,
                                                      const std::vector<std::string>& parts) {
  try {
    fn();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const auto& p : parts) {
      if (msg.find(p) == std::string::npos) {
        return ::testing::AssertionFailure() << "message lacks '" << p << "': " << msg;
      }
    }
    // HOST3R_PRINT_ERRORS=1 shows every message the tests provoke, for reviewing their wording.
    if (std::getenv("HOST3R_PRINT_ERRORS") != nullptr) std::fprintf(stderr, "  InputError: %s\n", msg.c_str());
    return ::testing::AssertionSuccess() << msg;
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw a non-InputError: " << e.what();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

inline void write_bytes(const fs::path& path, const std::vector<uint8_t>& bytes) { write_file_atomic(path, bytes); }
inline void truncate_file(const fs::path& path, size_t keep) {
  auto bytes = read_file_bytes(path);
  bytes.resize(std::min(bytes.size(), keep));
  write_file_atomic(path, bytes);
}

}  // namespace host3r::core::testing
