#pragma once
// Subcommands by table (`host3r datagen <sub>`, `host3r eval <sub>`): each row names a
// subcommand, its one-line help, and a setup function that adds the subcommand's options to its
// CLI::App (binding them to state the setup owns) and returns the body that runs after parsing.
#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <span>
#include <string_view>

namespace host3r::cli {

// The exit code of a CLI11 parse error, after printing it as CLI11 does: 0 for --help, 1 when
// a path option names a file or folder that is missing or of the wrong kind (bad input, like
// every core::InputError), 2 for any other command-line mistake (unknown option, bad value).
int parse_error_exit(CLI::App& app, const CLI::ParseError& e);

// Parses the command line; returns from the calling function with parse_error_exit's code.
#define HOST3R_PARSE(app, argc, argv)                  \
  try {                                                \
    (app).parse((argc), (argv));                       \
  } catch (const CLI::ParseError& parse_error) {       \
    return ::host3r::cli::parse_error_exit((app), parse_error); \
  }

using SubcommandBody = std::function<int()>;

struct Subcommand {
  std::string_view name;
  std::string_view help;
  SubcommandBody (*setup)(CLI::App& sub);
};

// The setup of a subcommand written as a struct T with its options as members,
// `void add(CLI::App&)` (registers them) and `int run()` (the body).
template <typename T>
SubcommandBody subcommand_setup(CLI::App& sub) {
  auto command = std::make_shared<T>();
  command->add(sub);
  return [command] { return command->run(); };
}

// Adds every row to `app` (exactly one must be given), parses argv, and runs the chosen body;
// returns its exit code, or CLI11's for --help and parse errors. `after_parse` (may be empty)
// runs between parsing and the body (e.g. options of the parent command).
int run_subcommands(CLI::App& app, std::span<const Subcommand> table, int argc, char** argv,
                    const std::function<void()>& after_parse = {});

}  // namespace host3r::cli
