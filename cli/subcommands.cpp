#include "cli/subcommands.h"

#include <string>
#include <vector>

namespace host3r::cli {

int parse_error_exit(CLI::App& app, const CLI::ParseError& e) {
  const int cli11 = app.exit(e);
  if (cli11 == 0) return 0;
  // CLI11's path validators (ExistingFile, ExistingDirectory, ExistingPath, NonexistentPath).
  const std::string what = e.what();
  for (const char* path_problem : {"File does not exist", "File is actually a directory", "Directory does not exist",
                                   "Directory is actually a file", "Path does not exist", "Path already exists"})
    if (what.find(path_problem) != std::string::npos) return 1;
  return 2;
}

int run_subcommands(CLI::App& app, std::span<const Subcommand> table, int argc, char** argv,
                    const std::function<void()>& after_parse) {
  app.require_subcommand(1);
  std::vector<CLI::App*> subs;
  std::vector<SubcommandBody> bodies;
  for (const Subcommand& row : table) {
    CLI::App* sub = app.add_subcommand(std::string(row.name), std::string(row.help));
    subs.push_back(sub);
    bodies.push_back(row.setup(*sub));
  }
  HOST3R_PARSE(app, argc, argv);
  if (after_parse) after_parse();
  for (size_t i = 0; i < subs.size(); ++i)
    if (subs[i]->parsed()) return bodies[i]();
  return 0;  // unreachable: require_subcommand(1)
}

}  // namespace host3r::cli
