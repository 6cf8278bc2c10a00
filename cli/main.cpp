#include <fmt/format.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <algorithm>
#include <vector>

#include "cli/commands.h"
#include "cli/version.h"
#include "core/util/check.h"

namespace host3r::cli {
namespace {

void print_help(std::FILE* out) {
  std::fprintf(out,
               "host3r %s: keypoint-free hand-object 3D reconstruction from RGB video\n\n"
               "Usage: host3r <command> [options]\n"
               "       host3r <command> --help\n\n"
               "Commands:\n",
               kVersion);
  for (const Command& c : commands()) {
    std::fprintf(out, "  %-14.*s %.*s\n", static_cast<int>(c.name.size()), c.name.data(),
                 static_cast<int>(c.summary.size()), c.summary.data());
  }
  std::fprintf(out, "\nOptions:\n  -h, --help     Show this help\n  --version      Show the version\n");
}

// Levenshtein distance, for "did you mean" hints.
size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diag = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

int run(int argc, char** argv) {
  if (argc < 2) {
    print_help(stderr);
    return 2;
  }
  const std::string_view first = argv[1];
  if (first == "-h" || first == "--help" || first == "help") {
    print_help(stdout);
    return 0;
  }
  if (first == "--version" || first == "-V") {
    std::printf("host3r %s\n", kVersion);
    return 0;
  }
  for (const Command& c : commands()) {
    if (c.name == first) {
      std::string name = fmt::format("host3r {}", c.name);
      argv[1] = name.data();
      return c.run(argc - 1, argv + 1);
    }
  }
  std::string hint;
  size_t best = 3;
  for (const Command& c : commands()) {
    const size_t d = edit_distance(first, c.name);
    if (d < best) {
      best = d;
      hint = fmt::format(" (did you mean '{}'?)", c.name);
    }
  }
  if (first.starts_with("-")) {
    std::fprintf(stderr, "host3r: unknown option '%s'; options come after a command. See 'host3r --help'.\n",
                 argv[1]);
  } else {
    std::fprintf(stderr, "host3r: unknown command '%s'%s. See 'host3r --help'.\n", argv[1], hint.c_str());
  }
  return 2;
}

}  // namespace
}  // namespace host3r::cli

int main(int argc, char** argv) {
  try {
    return host3r::cli::run(argc, argv);
  } catch (const host3r::core::InputError& e) {
    std::fprintf(stderr, "host3r: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "host3r: unexpected error: %s\n", e.what());
    return 1;
  }
}
