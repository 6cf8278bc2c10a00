#include "cli/subcommands.h"

#include <string>
#include <vector>

namespace host3r::cli {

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
  CLI11_PARSE(app, argc, argv);
  if (after_parse) after_parse();
  for (size_t i = 0; i < subs.size(); ++i)
    if (subs[i]->parsed()) return bodies[i]();
  return 0;  // unreachable: require_subcommand(1)
}

}  // namespace host3r::cli
