// Writes the cases of the pointmap-network cross-check and checks the .pth import.
//   model_crosscheck gen DIR CONFIG.yaml W H [key=value ...]
//     random weights -> DIR/weights.safetensors, config -> DIR/config.json, random images,
//     forward with trace + backward of a fixed linear loss -> DIR/cpp.safetensors.
//   model_crosscheck pth DIR
//     loads DIR/model.pth (written by model_crosscheck.py with torch.save, official names and
//     layer_rn aliases), checks every tensor equals DIR/weights.safetensors, and checks
//     convert_pth_to_safetensors gives a file that loads to the same values.
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "core/io/config.h"
#include "core/io/safetensors.h"
#include "core/util/rng.h"
#include "nn/model/pointmap_net.h"
#include "nn/model/weight_io.h"

namespace host3r {
namespace {

using nn::Tensor;

std::vector<std::string> grad_names(const nn::PointmapNetConfig& c) {
  const std::string le = std::to_string(c.enc_depth - 1), ld = std::to_string(c.dec_depth - 1);
  std::vector<std::string> n = {"patch_embed.proj.weight",
                                "enc_blocks.0.attn.qkv.weight",
                                "enc_blocks." + le + ".mlp.fc1.bias",
                                "enc_norm.weight",
                                "decoder_embed.weight",
                                "dec_blocks.0.cross_attn.projk.weight",
                                "dec_blocks2.0.norm_y.weight",
                                "dec_blocks." + ld + ".mlp.fc2.weight",
                                "dec_blocks2." + ld + ".attn.qkv.bias",
                                "dec_norm.weight"};
  if (c.head == nn::HeadKind::kDpt) {
    for (const char* s : {"downstream_head1.dpt.act_postprocess.0.1.weight", "downstream_head1.dpt.act_postprocess.3.1.weight",
                          "downstream_head2.dpt.scratch.refinenet4.resConfUnit2.conv1.weight",
                          "downstream_head2.dpt.scratch.layer1_rn.weight", "downstream_head1.dpt.head.4.bias",
                          "downstream_head2.dpt.head.0.weight"}) {
      n.emplace_back(s);
    }
  } else {
    n.emplace_back("downstream_head1.proj.weight");
    n.emplace_back("downstream_head2.proj.bias");
  }
  return n;
}

struct Writer {
  core::SafetensorsWriter w;
  std::vector<std::vector<float>> keep;
  void add(const std::string& name, const Tensor& t) {
    keep.push_back(t.contiguous().to_vector());
    w.add<float>(name, t.shape().to_vector(), std::span<const float>(keep.back()));
  }
};

int gen(const core::fs::path& dir, const core::fs::path& config_path, int width, int height, std::vector<std::string> sets) {
  nn::PointmapNetConfig c = core::load_config<nn::PointmapNetConfig>(config_path);
  core::apply_config_overrides(c, sets);
  nn::PointmapNet net(c);
  core::Rng rng(1234);
  net.init_vit(rng);
  // Non-trivial norms and biases, so that every parameter matters.
  for (const auto& w : net.table()) {
    const Tensor& t = net.param(w.name);
    const bool bias = w.name.size() > 5 && w.name.compare(w.name.size() - 5, 5, ".bias") == 0;
    const bool norm = w.name.find("norm") != std::string::npos;
    if (!bias && !norm) continue;
    float* d = t.data();
    for (int64_t i = 0; i < t.numel(); ++i) d[i] += static_cast<float>(rng.normal(0.0, norm ? 0.1 : 0.02));
  }
  core::fs::create_directories(dir);
  nn::save_safetensors(net, dir / "weights.safetensors");
  nlohmann::json j;
  j["patch_size"] = c.patch_size;
  j["enc_dim"] = c.enc_dim;
  j["enc_depth"] = c.enc_depth;
  j["enc_heads"] = c.enc_heads;
  j["dec_dim"] = c.dec_dim;
  j["dec_depth"] = c.dec_depth;
  j["dec_heads"] = c.dec_heads;
  j["mlp_ratio"] = c.mlp_ratio;
  j["rope_base"] = c.rope_base;
  j["head"] = c.head == nn::HeadKind::kDpt ? "dpt" : "linear";
  j["grads"] = grad_names(c);
  std::ofstream(dir / "config.json") << j.dump(1);

  const Tensor img1 = Tensor::uniform({1, 3, height, width}, rng, -1.0f, 1.0f);
  const Tensor img2 = Tensor::uniform({1, 3, height, width}, rng, -1.0f, 1.0f);
  const Tensor g1 = Tensor::randn({1, height, width, 3}, rng), g2 = Tensor::randn({1, height, width}, rng);
  const Tensor g3 = Tensor::randn({1, height, width, 3}, rng), g4 = Tensor::randn({1, height, width}, rng);
  for (const auto& n : grad_names(c)) {
    Tensor t = net.param(n);
    t.set_requires_grad();
  }
  nn::PairTrace trace;
  const nn::PairOutput out = net.forward(img1, img2, &trace);
  const Tensor loss = nn::add(nn::add(nn::sum(nn::mul(out.view1.pts3d, g1)), nn::sum(nn::mul(out.view1.conf, g2))),
                              nn::add(nn::sum(nn::mul(out.view2.pts3d, g3)), nn::sum(nn::mul(out.view2.conf, g4))));
  Writer w;
  w.add("img1", img1);
  w.add("img2", img2);
  w.add("g1", g1);
  w.add("g2", g2);
  w.add("g3", g3);
  w.add("g4", g4);
  w.add("enc1", trace.enc1.detach());
  w.add("enc2", trace.enc2.detach());
  for (size_t i = 0; i < trace.dec1.size(); ++i) {
    w.add("dec1." + std::to_string(i), trace.dec1[i].detach());
    w.add("dec2." + std::to_string(i), trace.dec2[i].detach());
  }
  w.add("head1", trace.head1.detach());
  w.add("head2", trace.head2.detach());
  w.add("pts1", out.view1.pts3d.detach());
  w.add("conf1", out.view1.conf.detach());
  w.add("pts2", out.view2.pts3d.detach());
  w.add("conf2", out.view2.conf.detach());
  w.add("loss", loss.detach());
  trace = nn::PairTrace();
  loss.backward();
  for (const auto& n : grad_names(c)) w.add("grad." + n, net.param(n).grad());
  w.w.write(dir / "cpp.safetensors");
  std::printf("model_crosscheck: %s: %lld parameters, %dx%d, loss %g\n", dir.string().c_str(),
              static_cast<long long>(net.num_parameters()), width, height, loss.item());
  return 0;
}

int check_pth(const core::fs::path& dir, const core::fs::path& config_path, std::vector<std::string> sets) {
  nn::PointmapNetConfig c = core::load_config<nn::PointmapNetConfig>(config_path);
  core::apply_config_overrides(c, sets);
  nn::PointmapNet ref(c), from_pth(c), converted(c);
  nn::load_safetensors(ref, dir / "weights.safetensors");
  nn::load_pth(from_pth, dir / "model.pth");
  const size_t n = nn::convert_pth_to_safetensors(dir / "model.pth", dir / "converted.safetensors");
  nn::load_safetensors(converted, dir / "converted.safetensors");
  int bad = 0;
  for (const auto& w : ref.table()) {
    const auto a = ref.param(w.name).to_vector();
    if (from_pth.param(w.name).to_vector() != a || converted.param(w.name).to_vector() != a) {
      std::fprintf(stderr, "model_crosscheck: %s differs after .pth import\n", w.name.c_str());
      ++bad;
    }
  }
  if (n != ref.table().size()) {
    std::fprintf(stderr, "model_crosscheck: converted file has %zu tensors, expected %zu\n", n, ref.table().size());
    ++bad;
  }
  std::printf("model_crosscheck: .pth import of %zu tensors: %s\n", ref.table().size(), bad ? "FAILED" : "ok");
  return bad ? 1 : 0;
}

}  // namespace
}  // namespace host3r

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "gen" && argc >= 6) {
      return host3r::gen(argv[2], argv[3], std::stoi(argv[4]), std::stoi(argv[5]),
                         std::vector<std::string>(argv + 6, argv + argc));
    }
    if (mode == "pth" && argc >= 4) {
      return host3r::check_pth(argv[2], argv[3], std::vector<std::string>(argv + 4, argv + argc));
    }
    std::fprintf(stderr, "usage: model_crosscheck gen DIR CONFIG W H [k=v...] | pth DIR CONFIG [k=v...]\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "model_crosscheck: %s\n", e.what());
    return 1;
  }
}
