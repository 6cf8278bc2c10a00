// Pointmap network benchmark (host3r side; torch_pointmap_bench.py is the PyTorch side).
//   bench_nn_model --config configs/model/X.yaml --mode forward|decode|train [--width 512] [--height 384]
//                  [--batch 1] [--iters 3] [--warmup 1] [--threads N] [--table-out table.json]
//                  [--profile 1] [--compare avx512,openblas,avx512_bf16]
// forward: no-grad inference of `batch` pairs (random ViT initialisation); decode: the same
// pairs from encoder outputs computed once before timing (what a pair costs when `host3r infer`
// reuses each frame's encoding, infer/pointmap_source.h); train: forward +
// DUSt3R confidence-weighted regression loss + backward + AdamW step. Prints one JSON line:
// median seconds, peak RSS and peak RSS above the state after setup (weights allocated).
// --profile 1 prints to stderr the time per op kind (train: forward and backward, the optimiser
// step and the unattributed rest, averaged over the timed iterations; forward: one extra pass
// after the timed ones, run with the autograd graph recorded because ops time themselves where
// they record; every saved activation gets fresh pages, so that pass takes ~3x the no-graph
// median for ViT-L and raises the reported peak RSS: time and memory rows are the runs without
// --profile; bench/nn_model/README.md has the perf command) and the GEMM share: calls,
// GFLOP and GFLOP/s of the GEMMs issued outside the thread pool's jobs (attention's are inside).
// --compare B1,B2,... (forward mode): after the timed passes, one forward per listed GEMM backend
// on the same inputs; the JSON line gets each one's largest difference from B1's outputs
// (pts3d and confidence), absolute and relative to B1's largest magnitude.
// --table-out writes the weight table (names, shapes) so the PyTorch side builds the same model.
#include <nlohmann/json.hpp>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "core/io/config.h"
#include "core/util/rng.h"
#include "core/util/timer.h"
#include "nn/autograd/gemm.h"
#include "nn/autograd/graph.h"
#include "nn/autograd/threads.h"
#include "nn/model/pointmap_net.h"
#include "nn/optim/adamw.h"

using namespace host3r;
using nn::Tensor;

namespace {
// CPU seconds of all threads of the process: on a shared, overloaded machine a steadier
// measure of the work than wall time.
double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * (u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace

int main(int argc, char** argv) {
  std::string config, mode = "forward", table_out, compare;
  int width = 512, height = 384, batch = 1, iters = 3, warmup = 1, threads = nn::num_threads(), profile = 0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--config") config = v;
    else if (k == "--mode") mode = v;
    else if (k == "--table-out") table_out = v;
    else if (k == "--width") width = std::stoi(v);
    else if (k == "--height") height = std::stoi(v);
    else if (k == "--batch") batch = std::stoi(v);
    else if (k == "--iters") iters = std::stoi(v);
    else if (k == "--warmup") warmup = std::stoi(v);
    else if (k == "--threads") threads = std::stoi(v);
    else if (k == "--profile") profile = std::stoi(v);
    else if (k == "--compare") compare = v;
    else {
      std::fprintf(stderr, "bench_nn_model: unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (config.empty() || (mode != "forward" && mode != "decode" && mode != "train")) {
    std::fprintf(stderr, "usage: bench_nn_model --config X.yaml --mode forward|decode|train [...]\n");
    return 2;
  }
  nn::set_num_threads(threads);
  nn::PointmapNet net(core::load_config<nn::PointmapNetConfig>(config));
  if (!table_out.empty()) {
    const auto& c = net.config();
    nlohmann::json t = nlohmann::json::array();
    for (const auto& w : net.table()) t.push_back({w.name, w.shape.to_vector()});
    const nlohmann::json j = {{"config",
                               {{"patch_size", c.patch_size}, {"enc_depth", c.enc_depth}, {"enc_heads", c.enc_heads},
                                {"dec_depth", c.dec_depth}, {"dec_heads", c.dec_heads}, {"rope_base", c.rope_base},
                                {"head", c.head == nn::HeadKind::kDpt ? "dpt" : "linear"}}},
                              {"table", t}};
    std::ofstream(table_out) << j.dump();
  }
  core::Rng rng(5);
  net.init_vit(rng);
  const Tensor img1 = Tensor::uniform({batch, 3, height, width}, rng, -1.0f, 1.0f);
  const Tensor img2 = Tensor::uniform({batch, 3, height, width}, rng, -1.0f, 1.0f);
  const Tensor gt1 = Tensor::randn({batch, height, width, 3}, rng), gt2 = Tensor::randn({batch, height, width, 3}, rng);
  std::unique_ptr<nn::AdamW> opt;
  if (mode == "train") {
    net.set_requires_grad(true);
    opt = std::make_unique<nn::AdamW>(net.parameters(), nn::AdamWOptions{1e-4f, 0.9f, 0.95f, 1e-8f, 0.05f});
  }
  nn::PointmapNet::Encoded enc1, enc2;
  if (mode == "decode") {
    nn::NoGradGuard no_grad;
    enc1 = net.encode_views(img1);
    enc2 = net.encode_views(img2);
  }
  const double setup_rss = static_cast<double>(core::peak_rss_bytes());
  std::vector<double> times, cpu_times;
  double fwd_s = 0.0, bwd_s = 0.0, opt_s = 0.0;
  for (int it = 0; it < warmup + iters; ++it) {
    if (profile && it == warmup) {
      nn::op_profile_reset();
      nn::op_profile_enable(mode == "train");
      nn::gemm_stats_reset();
      nn::gemm_stats_enable(true);
    }
    core::Timer timer;
    const double cpu0 = cpu_seconds();
    if (mode == "forward") {
      const nn::PairOutput out = net.infer(img1, img2);
      (void)out;
    } else if (mode == "decode") {
      nn::NoGradGuard no_grad;
      const nn::PairOutput out = net.decode(enc1, enc2);
      (void)out;
    } else {
      const nn::PairOutput out = net.forward(img1, img2);
      auto term = [](const nn::ViewOutput& v, const Tensor& gt) {
        const Tensor l = nn::norm(nn::sub(v.pts3d, gt), {3});
        return nn::mean(nn::sub(nn::mul(v.conf, l), nn::mul(nn::log(v.conf), 0.2f)));
      };
      const Tensor loss = nn::add(term(out.view1, gt1), term(out.view2, gt2));
      const double t_fwd = timer.seconds();
      opt->zero_grad();
      loss.backward();
      const double t_bwd = timer.seconds();
      opt->step();
      if (it >= warmup) {
        fwd_s += t_fwd;
        bwd_s += t_bwd - t_fwd;
        opt_s += timer.seconds() - t_bwd;
      }
    }
    if (it >= warmup) {
      times.push_back(timer.seconds());
      cpu_times.push_back(cpu_seconds() - cpu0);
    }
  }
  double profiled_forward_s = 0.0;
  if (profile && mode != "train") {
    nn::gemm_stats_enable(false);
    if (mode == "forward") {
      // Ops time themselves where they record a graph node: one forward with the graph on.
      net.set_requires_grad(true);
      nn::op_profile_reset();
      nn::op_profile_enable(true);
      core::Timer timer;
      {
        const nn::PairOutput out = net.forward(img1, img2);
        profiled_forward_s = timer.seconds();
      }
      nn::op_profile_enable(false);
      net.set_requires_grad(false);
    }
  }
  if (profile) {
    const auto prof = nn::op_profile();
    const bool train = mode == "train";
    const double n = train ? iters : 1.0;
    if (!train) fwd_s = profiled_forward_s;
    double f_sum = 0.0, b_sum = 0.0;
    std::fprintf(stderr, "%-20s %10s %10s %8s\n", "op (ms per step)", "forward", "backward", "calls");
    for (size_t k = 0; k < prof.size(); ++k) {
      if (prof[k].forward_calls == 0 && prof[k].backward_calls == 0) continue;
      f_sum += prof[k].forward_s;
      b_sum += prof[k].backward_s;
      std::fprintf(stderr, "%-20s %10.1f %10.1f %8.0f\n", nn::op_name(static_cast<nn::OpKind>(k)),
                   1e3 * prof[k].forward_s / n, 1e3 * prof[k].backward_s / n, prof[k].forward_calls / n);
    }
    std::fprintf(stderr, "%-20s %10.1f %10.1f\n", "unattributed", 1e3 * (fwd_s - f_sum) / n,
                 1e3 * (bwd_s - b_sum) / n);
    std::fprintf(stderr, "%-20s %10.1f %10.1f   adamw %.1f ms\n", "total", 1e3 * fwd_s / n, 1e3 * bwd_s / n,
                 1e3 * opt_s / n);
    const nn::GemmStats g = nn::gemm_stats();
    const double timed = iters;  // GEMM statistics always cover the timed iterations
    std::fprintf(stderr, "sgemm (%s): %.1f ms per %s, %.0f calls, %.2f GFLOP, %.1f GFLOP/s\n", nn::gemm_backend_name(nn::gemm_backend()),
                 1e3 * g.seconds / timed, train ? "step" : "pass", g.calls / timed, 1e-9 * g.flops / timed,
                 1e-9 * g.flops / g.seconds);
  }
  nlohmann::json comparison = nlohmann::json::object();
  if (!compare.empty() && mode == "forward") {
    std::vector<std::string> names;
    for (size_t a = 0; a <= compare.size();) {
      const size_t b = std::min(compare.find(',', a), compare.size());
      names.push_back(compare.substr(a, b - a));
      a = b + 1;
    }
    // Largest |x - ref| over a tensor and ref's largest magnitude.
    auto diff = [](const Tensor& x, const Tensor& ref) {
      const Tensor xc = x.contiguous(), rc = ref.contiguous();
      double d = 0.0, m = 0.0;
      for (int64_t i = 0; i < rc.numel(); ++i) {
        d = std::max(d, std::abs(double(xc.data()[i]) - double(rc.data()[i])));
        m = std::max(m, std::abs(double(rc.data()[i])));
      }
      return std::pair<double, double>{d, d / std::max(m, 1e-30)};
    };
    const nn::GemmBackend active = nn::gemm_backend();
    nn::PairOutput ref;
    for (size_t i = 0; i < names.size(); ++i) {
      nn::set_gemm_backend(nn::parse_gemm_backend(names[i], "--compare"));
      nn::PairOutput out = net.infer(img1, img2);
      if (i == 0) {
        ref = std::move(out);
        continue;
      }
      nlohmann::json row = nlohmann::json::object();
      const std::pair<const char*, std::pair<const Tensor*, const Tensor*>> fields[] = {
          {"pts3d_1", {&out.view1.pts3d, &ref.view1.pts3d}}, {"pts3d_2", {&out.view2.pts3d, &ref.view2.pts3d}},
          {"conf_1", {&out.view1.conf, &ref.view1.conf}}, {"conf_2", {&out.view2.conf, &ref.view2.conf}}};
      for (const auto& [name, pair] : fields) {
        const auto [abs_d, rel_d] = diff(*pair.first, *pair.second);
        row[name] = {{"max_abs", abs_d}, {"max_rel", rel_d}};
      }
      comparison[names[i] + "_vs_" + names[0]] = row;
    }
    nn::set_gemm_backend(active);
  }
  std::sort(times.begin(), times.end());
  std::sort(cpu_times.begin(), cpu_times.end());
  const char* core = std::getenv("OPENBLAS_CORETYPE");
  nlohmann::json j = {{"impl", "host3r"},
                      {"mode", mode},
                      {"config", config},
                      {"size", {width, height}},
                      {"batch", batch},
                      {"threads", threads},
                      {"gemm", nn::gemm_backend_name(nn::gemm_backend())},
                      {"parameters", net.num_parameters()},
                      {"median_s", times[times.size() / 2]},
                      {"times_s", times},
                      {"median_cpu_s", cpu_times[cpu_times.size() / 2]},
                      {"peak_rss_mb", core::peak_rss_bytes() / 1048576.0},
                      {"peak_over_setup_mb", (core::peak_rss_bytes() - setup_rss) / 1048576.0},
                      {"openblas_coretype", core != nullptr ? core : "(unset)"}};
  if (!comparison.empty()) j["compare"] = comparison;
  std::printf("%s\n", j.dump().c_str());
  return 0;
}
