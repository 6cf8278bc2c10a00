#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "core/io/inspect.h"

namespace host3r::cli {

int cmd_inspect(int argc, char** argv) {
  CLI::App app{command_description("inspect"), argv[0]};
  std::vector<std::string> files;
  core::InspectOptions options;
  app.add_option("files", files, "Files to inspect")->required();
  app.add_flag("--stats", options.stats, "Also print min/max/mean of every numeric array");
  app.add_option("--max-items", options.max_items, "List at most this many entries per group")->check(CLI::PositiveNumber);
  HOST3R_PARSE(app, argc, argv);
  for (size_t i = 0; i < files.size(); ++i) {
    if (i > 0) fmt::print("\n");
    fmt::print("{}", core::inspect_file(files[i], options));
  }
  return 0;
}

}  // namespace host3r::cli
