#pragma once
// Errors, the house way (shared/design/STYLE.md rule 1):
//  - HOST3R_CHECK(cond) / HOST3R_CHECK_MSG(cond, fmt, ...): an internal invariant. Always on
//    (also in release builds); on failure prints condition, file and line and aborts.
//  - InputError: anything that comes from outside (files, configs, flags, weights, meshes) and
//    is wrong. The message names the path or key and says expected vs got. main() prints it
//    and exits non-zero.
#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace host3r::core {

class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& what) : std::runtime_error(what) {}
};

// Throws InputError with a formatted message.
template <typename... Args>
[[noreturn]] void throw_input_error(fmt::format_string<Args...> format, Args&&... args) {
  throw InputError(fmt::format(format, std::forward<Args>(args)...));
}

[[noreturn]] void check_failed(const char* condition, const char* file, int line,
                               const std::string& message);

}  // namespace host3r::core

#define HOST3R_CHECK(cond)                                                          \
  do {                                                                              \
    if (!(cond)) [[unlikely]]                                                       \
      ::host3r::core::check_failed(#cond, __FILE__, __LINE__, std::string());       \
  } while (0)

#define HOST3R_CHECK_MSG(cond, ...)                                                 \
  do {                                                                              \
    if (!(cond)) [[unlikely]]                                                       \
      ::host3r::core::check_failed(#cond, __FILE__, __LINE__, fmt::format(__VA_ARGS__)); \
  } while (0)
