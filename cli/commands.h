#pragma once
// The dispatch table of the `host3r` executable: every command's name, its one-line summary
// (written here once: `host3r --help` lists it and the command's own --help starts with it)
// and its entry point. Each command's body lives in cli/cmd_<name>.cpp: it parses its options
// with CLI11 (argv[0] is "host3r <name>"), checks paths, calls one library function and
// returns the process exit code. Bad input throws core::InputError; main() prints it and
// exits 1.
#include <span>
#include <string>
#include <string_view>

namespace host3r::cli {

using CommandFn = int (*)(int argc, char** argv);

struct Command {
  std::string_view name;
  std::string_view summary;  // one line, for `host3r --help`
  std::string_view details;  // more, for `host3r <name> --help` (may be empty)
  CommandFn run;
};

// Every command, in the order `host3r --help` lists them.
std::span<const Command> commands();
// The command's --help description: its summary, then its details. Throws std::logic_error for
// a name that is not in the table (a programming error).
std::string command_description(std::string_view name);

int cmd_info(int argc, char** argv);
int cmd_inspect(int argc, char** argv);
int cmd_eval(int argc, char** argv);
int cmd_datagen(int argc, char** argv);
int cmd_render(int argc, char** argv);
int cmd_convert(int argc, char** argv);
int cmd_train(int argc, char** argv);
int cmd_recon(int argc, char** argv);
int cmd_infer(int argc, char** argv);

}  // namespace host3r::cli
