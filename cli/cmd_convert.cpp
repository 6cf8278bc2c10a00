// host3r convert: official DUSt3R .pth checkpoint -> safetensors; or --grow-decoder: a model with
// more decoder blocks that computes the same function (nn/model/grow.h); or --add-conv-stem: the
// model with a convolutional stem beside its patch projection, same function.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <vector>

#include "cli/commands.h"
#include "cli/subcommands.h"
#include "core/io/config.h"
#include "core/util/check.h"
#include "core/util/log.h"
#include "nn/model/grow.h"
#include "nn/model/weight_io.h"
#include "train/checkpoint.h"

namespace host3r::cli {

int cmd_convert(int argc, char** argv) {
  CLI::App app{command_description("convert"), argv[0]};
  std::string in, out, config;
  int64_t grow = 0;
  std::vector<int64_t> stem;
  uint64_t seed = 0;
  app.add_option("input", in, "input .pth (or, with --grow-decoder / --add-conv-stem, any model file)")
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
  app.add_option("--add-conv-stem", stem,
                 "write the model with a convolutional stem of these widths beside its patch projection (one 3x3 "
                 "stride-2 convolution each, 2^count = patch size, e.g. 16,32,64,128 for patch 16; model key "
                 "conv_stem): its 1x1 output starts at zero, so the output computes the input's function")
      ->delimiter(',')
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "--add-conv-stem: seed of the stem's initial weights")->capture_default_str();
  HOST3R_PARSE(app, argc, argv);
  if (grow > 0 && !stem.empty()) core::throw_input_error("host3r convert: give --grow-decoder or --add-conv-stem, not both");
  if (!stem.empty()) {
    nn::PointmapNet net(config.empty() ? train::model_config_from_file(in)
                                       : core::load_config<nn::PointmapNetConfig>(config));
    nn::load_weights(net, in);
    const nn::PointmapNet out_net = nn::add_conv_stem(net, stem, seed);
    train::save_model_file(out_net, out, 0);
    std::printf("%s: convolutional stem of %zu convolutions added, %lld -> %lld parameters, same outputs\n",
                out.c_str(), stem.size(), static_cast<long long>(net.num_parameters()),
                static_cast<long long>(out_net.num_parameters()));
  } else if (grow > 0) {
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
