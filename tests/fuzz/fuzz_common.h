#pragma once
// Shared by the fuzz targets (tests/fuzz/README.md). Each target defines
// LLVMFuzzerTestOneInput: libFuzzer calls it in the clang `fuzz` preset; replay_main.cpp calls
// it on every file of the checked-in corpus in the ordinary (GCC, sanitizer) builds.
//
// Outcome rule: a reader given any bytes either returns or throws core::InputError. Every other
// exception (std::bad_alloc, nlohmann's, std::out_of_range, ...) escapes the target and ends
// the process: libFuzzer and the replay test both report it as a finding, with the input.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <span>
#include <string>
#include <system_error>

#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::fuzz {

// The input as a file with the given extension (readers that take paths), one per process,
// rewritten for every input and removed at exit.
inline core::fs::path input_file(const uint8_t* data, size_t size, const std::string& extension) {
  struct Cleanup {
    core::fs::path path;
    ~Cleanup() {
      std::error_code ec;
      if (!path.empty()) core::fs::remove(path, ec);
    }
  };
  static Cleanup cleanup;
  // The name has the same length in every process and the file is written in place: a reader's
  // coverage then does not hang on the process id's digits (error messages quote the path), so a
  // run with a fixed seed and input budget tries the same inputs every time (tests/fuzz/ci_runs.txt).
  char name[64];
  std::snprintf(name, sizeof name, "host3r_fuzz_%010ld_input", static_cast<long>(::getpid()));
  const core::fs::path path = core::fs::temp_directory_path() / (name + extension);
  if (cleanup.path != path) {
    std::error_code ec;
    if (!cleanup.path.empty()) core::fs::remove(cleanup.path, ec);
    cleanup.path = path;
  }
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) throw std::runtime_error("fuzz harness: cannot write " + path.string());
  return path;
}

// Runs the reader; a core::InputError is the expected end of bad input.
template <typename F>
void run_reader(F&& reader) {
  try {
    reader();
  } catch (const core::InputError&) {
  }
}

}  // namespace host3r::fuzz
