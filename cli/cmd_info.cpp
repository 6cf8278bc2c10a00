#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <fmt/format.h>
#include <omp.h>
#include <spdlog/version.h>

#include <cstdlib>
#include <thread>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "cli/version.h"

namespace host3r::cli {

int cmd_info(int argc, char** argv) {
  CLI::App app{command_description("info"), argv[0]};
  bool json = false;
  app.add_flag("--json", json, "Print as JSON");
  HOST3R_PARSE(app, argc, argv);
  const char* env_coretype = std::getenv("OPENBLAS_CORETYPE");
  const char* env_omp = std::getenv("OMP_NUM_THREADS");
  const unsigned hw = std::thread::hardware_concurrency();
  if (json) {
    fmt::print(
        "{{\"version\": \"{}\", \"build_type\": \"{}\", \"compiler\": \"{}\", \"hardware_threads\": {}, "
        "\"omp_max_threads\": {}, \"OMP_NUM_THREADS\": \"{}\", \"OPENBLAS_CORETYPE\": \"{}\", "
        "\"eigen\": \"{}.{}.{}\", \"spdlog\": \"{}.{}.{}\"}}\n",
        kVersion, kBuildType, kCompiler, hw, omp_get_max_threads(), env_omp ? env_omp : "",
        env_coretype ? env_coretype : "", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION,
        SPDLOG_VER_MAJOR, SPDLOG_VER_MINOR, SPDLOG_VER_PATCH);
    return 0;
  }
  fmt::print("host3r {} ({} build, {})\n", kVersion, kBuildType, kCompiler);
  fmt::print("hardware threads   {}\n", hw);
  fmt::print("OpenMP threads     {} (OMP_NUM_THREADS={})\n", omp_get_max_threads(), env_omp ? env_omp : "unset");
  fmt::print("OPENBLAS_CORETYPE  {}\n", env_coretype ? env_coretype : "unset");
  fmt::print("Eigen              {}.{}.{}\n", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION);
  fmt::print("spdlog             {}.{}.{}\n", SPDLOG_VER_MAJOR, SPDLOG_VER_MINOR, SPDLOG_VER_PATCH);
  return 0;
}

}  // namespace host3r::cli
