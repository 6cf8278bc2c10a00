// Training-step benchmark (host3r side; torch_train_bench.py is the PyTorch side, run both with
// run_train_bench.sh).
//   bench_train --config configs/train/host3r_tiny.yaml [--data SHARDS] [--iters 5] [--warmup 1]
//               [--threads N] [--dump DIR]
// One step = the trainer's step: forward of a micro-batch (optim.batch_size items at the
// config's first resolution), masked confidence loss (train/loss.h), backward, global
// gradient norm + clip, AdamW in two groups (train/optimizer.h). Batches come from the real
// pair pipeline (train/pair_data.h) over --data, or over analytic shards (160x120) written to
// a temp folder. Prints one JSON line: median step seconds, pairs/s (items per second; a
// symmetrised batch of 4 = 2 pairs in both orders), data-preparation seconds per batch.
// --dump DIR writes the first batch (raw float32 .bin + meta.json) and the weight table so
// the PyTorch side runs the identical step.
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "core/io/config.h"
#include "core/util/rng.h"
#include "core/util/timer.h"
#include "nn/autograd/gemm.h"
#include "nn/autograd/threads.h"
#include "nn/model/pointmap_net.h"
#include "train/loss.h"
#include "train/optimizer.h"
#include "train/pair_data.h"
#include "train/testing/synthetic_shards.h"

using namespace host3r;

namespace {

void dump(const std::string& path, const nn::Tensor& t) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(t.data()), std::streamsize(t.numel() * 4));
}

}  // namespace

int run(int argc, char** argv) {
  std::string config_path, data, dump_dir;
  int iters = 5, warmup = 1, threads = nn::num_threads();
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--config") config_path = v;
    else if (k == "--data") data = v;
    else if (k == "--dump") dump_dir = v;
    else if (k == "--iters") iters = std::stoi(v);
    else if (k == "--warmup") warmup = std::stoi(v);
    else if (k == "--threads") threads = std::stoi(v);
    else {
      std::fprintf(stderr, "bench_train: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (config_path.empty()) {
    std::fprintf(stderr, "usage: bench_train --config configs/train/X.yaml [--data DIR] [...]\n");
    return 2;
  }
  nn::set_num_threads(threads);
  const train::TrainConfig config = core::load_config<train::TrainConfig>(config_path);
  std::filesystem::path tmp;
  if (data.empty()) {
    tmp = std::filesystem::temp_directory_path() / ("host3r_bench_train_" + std::to_string(::getpid()));
    train::testing::write_synthetic_shards(tmp, 8, 4, 160, 120, 1, 4);
    data = tmp.string();
  }
  train::DataOptions data_options = config.data;
  data_options.resolutions.resize(1);  // time one input size
  const train::SceneIndex index(data);
  const train::PairSampler sampler(index, data_options);
  nn::PointmapNet net(core::load_config<nn::PointmapNetConfig>(config.model));
  {
    core::Rng rng(config.seed, 7);
    net.init_vit(rng);
  }
  train::TrainOptimizer opt(net, config.optim);
  const int items = config.optim.batch_size;
  std::vector<double> step_times, data_times;
  for (int it = 0; it < warmup + iters; ++it) {
    core::Timer data_timer;
    const train::Batch b =
        train::collate(train::draw_items(sampler, config.seed, it, 0, 0, 1, items, config.data.symmetrize), false);
    const double data_s = data_timer.seconds();
    if (it == 0 && !dump_dir.empty()) {
      std::filesystem::create_directories(dump_dir);
      for (auto& [name, t] : std::vector<std::pair<std::string, nn::Tensor>>{
               {"img1", b.img1}, {"img2", b.img2}, {"gt1", b.gt1}, {"gt2", b.gt2}, {"mask1", b.mask1}, {"mask2", b.mask2}})
        dump(dump_dir + "/" + name + ".bin", t);
      const auto& c = net.config();
      nlohmann::json table = nlohmann::json::array();
      for (const auto& w : net.table()) table.push_back({w.name, w.shape.to_vector()});
      const nlohmann::json meta = {
          {"batch", items},
          {"height", b.img1.size(2)},
          {"width", b.img1.size(3)},
          {"alpha", config.optim.alpha},
          {"optim", {{"lr", config.optim.lr}, {"beta1", config.optim.beta1}, {"beta2", config.optim.beta2},
                     {"eps", config.optim.eps}, {"weight_decay", config.optim.weight_decay},
                     {"clip_grad_norm", config.optim.clip_grad_norm}}},
          {"config",
           {{"patch_size", c.patch_size}, {"enc_depth", c.enc_depth}, {"enc_heads", c.enc_heads},
            {"dec_depth", c.dec_depth}, {"dec_heads", c.dec_heads}, {"rope_base", c.rope_base},
            {"head", c.head == nn::HeadKind::kDpt ? "dpt" : "linear"}}},
          {"table", table}};
      std::ofstream(dump_dir + "/meta.json") << meta.dump();
    }
    core::Timer timer;
    opt.zero_grad();
    const nn::PairOutput out = net.forward(b.img1, b.img2);
    const train::LossOutput loss =
        train::confidence_regression_loss(out, b.gt1, b.gt2, b.mask1, b.mask2, float(config.optim.alpha));
    loss.loss.backward();
    const double gn = opt.grad_norm();
    if (config.optim.clip_grad_norm > 0 && gn > config.optim.clip_grad_norm)
      opt.scale_grads(config.optim.clip_grad_norm / gn);
    opt.step(config.optim.lr);
    if (it >= warmup) {
      step_times.push_back(timer.seconds());
      data_times.push_back(data_s);
    }
  }
  if (!tmp.empty()) std::filesystem::remove_all(tmp);
  std::sort(step_times.begin(), step_times.end());
  std::sort(data_times.begin(), data_times.end());
  const double median = step_times[step_times.size() / 2];
  const char* core = std::getenv("OPENBLAS_CORETYPE");
  const nlohmann::json j = {{"impl", "host3r"},
                            {"config", config_path},
                            {"size", {data_options.resolutions[0][0], data_options.resolutions[0][1]}},
                            {"batch", items},
                            {"threads", threads},
                            {"gemm", nn::gemm_backend_name(nn::gemm_backend())},
                            {"parameters", net.num_parameters()},
                            {"median_step_s", median},
                            {"pairs_per_s", items / median},
                            {"step_times_s", step_times},
                            {"median_data_s", data_times[data_times.size() / 2]},
                            {"openblas_coretype", core != nullptr ? core : "(unset)"}};
  std::printf("%s\n", j.dump().c_str());
  return 0;
}

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {  // bad config keys, unreadable shards: the message names the file
    std::fprintf(stderr, "bench_train: error: %s\n", e.what());
    return 1;
  }
}
