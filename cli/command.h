#pragma once
// One executable, one dispatch table (cli/main.cpp). A command's function parses its own
// options with CLI11 (argv[0] is "host3r <name>"), calls one library function and returns the
// process exit code. Bad input throws core::InputError; main() prints it and exits 1.
#include <string_view>

namespace host3r::cli {

using CommandFn = int (*)(int argc, char** argv);

struct Command {
  std::string_view name;
  std::string_view summary;
  CommandFn run;
};

}  // namespace host3r::cli
