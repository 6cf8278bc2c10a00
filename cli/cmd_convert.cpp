// host3r convert: official DUSt3R .pth checkpoint -> safetensors; or --grow-decoder: a model with
// more decoder blocks that computes the same function (nn/model/grow.h).
#include <CLI/CLI.hpp>

#include <cstdio>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "core/io/config.h"
#include "core/util/log.h"
#include "nn/model/grow.h"
#include "nn/model/weight_io.h"
#include "train/checkpoint.h"

namespace host3r::cli {

int cmd_convert(int argc, char** argv) {
  CLI::App app{command_description("convert"), argv[0]};
  std::string in, out, config;
  int64_t grow = 0;
  app.add_option("input", in, "input .pth (or, with --grow-decoder, any model file)")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("output", out, "output .safetensors")->required();
  app.add_option("--config", config,
                 "model config YAML (configs/model/*.yaml): check every name and shape against it and write the "
                 "canonical tensor set (default with --grow-decoder: the config in the input file's metadata)");
  app.add_option("--grow-decoder", grow,
                 "write a model with this many decoder blocks per view that computes the input's function: new "
                 "blocks copy the block before them with zeroed residual outputs, placed so the DPT head's levels "
                 "are kept; the output carries its model config (train it with a model config of this depth)")
      ->check(CLI::PositiveNumber);
  HOST3R_PARSE(app, argc, argv);
  if (grow > 0) {
    nn::PointmapNet net(config.empty() ? train::model_config_from_file(in)
                                       : core::load_config<nn::PointmapNetConfig>(config));
    nn::load_weights(net, in);
    const nn::PointmapNet grown = nn::grow_decoder(net, grow);
    train::save_model_file(grown, out, 0);
    std::printf("%s: decoder %lld -> %lld blocks per view, %lld -> %lld parameters, same outputs\n", out.c_str(),
                static_cast<long long>(net.config().dec_depth), static_cast<long long>(grow),
                static_cast<long long>(net.num_parameters()), static_cast<long long>(grown.num_parameters()));
  } else if (!config.empty()) {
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
