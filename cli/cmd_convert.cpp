// host3r convert: official DUSt3R .pth checkpoint -> safetensors.
#include <CLI/CLI.hpp>

#include <cstdio>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "core/io/config.h"
#include "core/util/log.h"
#include "nn/model/weight_io.h"

namespace host3r::cli {

int cmd_convert(int argc, char** argv) {
  CLI::App app{command_description("convert"), argv[0]};
  std::string in, out, config;
  app.add_option("input", in, "input .pth")->required()->check(CLI::ExistingFile);
  app.add_option("output", out, "output .safetensors")->required();
  app.add_option("--config", config,
                 "model config YAML (configs/model/*.yaml): check every name and shape against it and write the "
                 "canonical tensor set");
  HOST3R_PARSE(app, argc, argv);
  if (!config.empty()) {
    nn::PointmapNet net(core::load_config<nn::PointmapNetConfig>(config));
    nn::load_pth(net, in);
    nn::save_safetensors(net, out);
    std::printf("%s: %zu tensors, %lld parameters checked against %s\n", out.c_str(), net.table().size(),
                static_cast<long long>(net.num_parameters()), config.c_str());
  } else {
    const size_t n = nn::convert_pth_to_safetensors(in, out);
    std::printf("%s: %zu tensors\n", out.c_str(), n);
  }
  return 0;
}

}  // namespace host3r::cli
