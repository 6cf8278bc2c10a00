#pragma once
// Subcommands by table (`host3r datagen <sub>`, `host3r eval <sub>`): each row names a
// subcommand, its one-line help, and a setup function that adds the subcommand's options to its
// CLI::App (binding them to state the setup owns) and returns the body that runs after parsing.
#include <CLI/CLI.hpp>

#include <functional>
#include <span>
#include <string_view>

namespace host3r::cli {

using SubcommandBody = std::function<int()>;

struct Subcommand {
  std::string_view name;
  std::string_view help;
  SubcommandBody (*setup)(CLI::App& sub);
};

// Adds every row to `app` (exactly one must be given), parses argv, and runs the chosen body;
// returns its exit code, or CLI11's for --help and parse errors. `after_parse` (may be empty)
// runs between parsing and the body (e.g. options of the parent command).
int run_subcommands(CLI::App& app, std::span<const Subcommand> table, int argc, char** argv,
                    const std::function<void()>& after_parse = {});

}  // namespace host3r::cli
