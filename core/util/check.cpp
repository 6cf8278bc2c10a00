#include "core/util/check.h"

#include <cstdio>
#include <cstdlib>

namespace host3r::core {

void check_failed(const char* condition, const char* file, int line, const std::string& message) {
  std::fprintf(stderr, "host3r: internal check failed: %s at %s:%d%s%s\n", condition, file, line,
               message.empty() ? "" : ": ", message.c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace host3r::core
