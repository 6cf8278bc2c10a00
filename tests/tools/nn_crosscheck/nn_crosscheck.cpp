// Writes the inputs, outputs and gradients of the nn ops and of a full ViT block for
// nn_crosscheck.py to recompute with PyTorch. Each case is y = op(inputs) with the scalar
// loss sum(y * r) for a saved random r; the gradients are those of that loss.
//   nn_crosscheck OUT_DIR      -> OUT_DIR/manifest.json + one raw float32 file per tensor
#include <fmt/format.h>

#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/util/fs.h"
#include "core/util/rng.h"
#include "nn/autograd/ops.h"
#include "nn/autograd/testing/vit_block.h"

namespace nn = host3r::nn;
using nn::Dims;
using nn::Tensor;

namespace {

struct Writer {
  std::string dir;
  nlohmann::json cases = nlohmann::json::array();
  int counter = 0;

  nlohmann::json save(const Tensor& t) {
    const std::string name = fmt::format("t{:04d}.bin", counter++);
    const std::vector<float> v = t.to_vector();
    std::string bytes(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
    host3r::core::write_file_atomic(dir + "/" + name, bytes);
    return {{"file", name}, {"shape", t.shape().to_vector()}};
  }

  // Runs op on fresh leaves, back-propagates sum(y * r) and records everything.
  void run(const std::string& op, const nlohmann::json& params, std::vector<Tensor> inputs,
           const std::function<Tensor(const std::vector<Tensor>&)>& f, uint64_t seed) {
    for (Tensor& t : inputs) t.set_requires_grad();
    const Tensor y = f(inputs);
    host3r::core::Rng rng(seed);
    const Tensor r = Tensor::uniform(y.shape(), rng, -1.0f, 1.0f);
    nn::sum(nn::mul(y, r)).backward();
    nlohmann::json c = {{"op", op}, {"params", params}, {"output", save(y)}, {"r", save(r)}};
    c["inputs"] = nlohmann::json::array();
    c["grads"] = nlohmann::json::array();
    for (const Tensor& t : inputs) {
      c["inputs"].push_back(save(t));
      c["grads"].push_back(save(t.grad()));
    }
    cases.push_back(c);
  }
};

Tensor rnd(const Dims& shape, uint64_t seed, float lo = -1.0f, float hi = 1.0f) {
  host3r::core::Rng rng(seed);
  return Tensor::uniform(shape, rng, lo, hi);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: nn_crosscheck OUT_DIR\n");
    return 2;
  }
  Writer w;
  w.dir = argv[1];
  host3r::core::ensure_directory(w.dir);
  using V = const std::vector<Tensor>&;
  w.run("gelu", {}, {rnd({4, 33}, 1, -4, 4)}, [](V x) { return nn::gelu(x[0]); }, 101);
  w.run("sigmoid", {}, {rnd({4, 33}, 2, -6, 6)}, [](V x) { return nn::sigmoid(x[0]); }, 102);
  w.run("tanh", {}, {rnd({4, 33}, 3, -3, 3)}, [](V x) { return nn::tanh(x[0]); }, 103);
  w.run("exp", {}, {rnd({4, 33}, 4, -5, 5)}, [](V x) { return nn::exp(x[0]); }, 104);
  w.run("log", {}, {rnd({4, 33}, 5, 0.1f, 5)}, [](V x) { return nn::log(x[0]); }, 105);
  w.run("expm1", {}, {rnd({4, 33}, 6, -2, 2)}, [](V x) { return nn::expm1(x[0]); }, 106);
  w.run("div", {}, {rnd({3, 4, 5}, 7), rnd({4, 1}, 8, 0.5f, 2)}, [](V x) { return nn::div(x[0], x[1]); }, 107);
  w.run("norm", {{"axes", {1}}}, {rnd({3, 4, 5}, 9)}, [](V x) { return nn::norm(x[0], {1}); }, 108);
  w.run("max", {{"axes", {2}}}, {rnd({3, 4, 5}, 10)}, [](V x) { return nn::max(x[0], {2}); }, 109);
  w.run("matmul", {}, {rnd({2, 3, 17, 9}, 11), rnd({3, 9, 5}, 12)}, [](V x) { return nn::matmul(x[0], x[1]); }, 110);
  w.run("linear", {}, {rnd({2, 7, 24}, 13), rnd({12, 24}, 14), rnd({12}, 15)},
        [](V x) { return nn::linear(x[0], x[1], x[2]); }, 111);
  w.run("layer_norm", {{"eps", 1e-6}}, {rnd({2, 9, 48}, 16, -3, 3), rnd({48}, 17), rnd({48}, 18)},
        [](V x) { return nn::layer_norm(x[0], x[1], x[2], 1e-6f); }, 112);
  w.run("softmax", {}, {rnd({3, 5, 40}, 19, -5, 5)}, [](V x) { return nn::softmax(x[0]); }, 113);
  w.run("attention", {}, {rnd({2, 3, 50, 64}, 20), rnd({2, 3, 70, 64}, 21), rnd({2, 3, 70, 64}, 22)},
        [](V x) { return nn::attention(x[0], x[1], x[2]); }, 114);
  const nn::RopePositions grid = nn::RopePositions::grid(4, 5);
  w.run("rope2d", {{"h", 4}, {"w", 5}, {"base", 100.0}}, {rnd({2, 3, 20, 64}, 23)},
        [grid](V x) { return nn::rope2d(x[0], grid, 100.0f); }, 115);
  w.run("conv2d", {{"stride", 2}, {"padding", 1}}, {rnd({2, 5, 11, 9}, 24), rnd({6, 5, 3, 3}, 25), rnd({6}, 26)},
        [](V x) { return nn::conv2d(x[0], x[1], x[2], 2, 1); }, 116);
  w.run("conv2d", {{"stride", 16}, {"padding", 0}}, {rnd({1, 3, 32, 48}, 27), rnd({8, 3, 16, 16}, 28), rnd({8}, 29)},
        [](V x) { return nn::conv2d(x[0], x[1], x[2], 16, 0); }, 117);
  w.run("conv_transpose2d", {{"stride", 4}, {"padding", 0}},
        {rnd({2, 6, 3, 4}, 30), rnd({6, 5, 4, 4}, 31), rnd({5}, 32)},
        [](V x) { return nn::conv_transpose2d(x[0], x[1], x[2], 4, 0); }, 118);
  w.run("conv_transpose2d", {{"stride", 2}, {"padding", 1}},
        {rnd({1, 4, 5, 5}, 33), rnd({4, 3, 3, 3}, 34), rnd({3}, 35)},
        [](V x) { return nn::conv_transpose2d(x[0], x[1], x[2], 2, 1); }, 119);
  for (bool align : {true, false}) {
    w.run("upsample_bilinear", {{"size", {13, 10}}, {"align_corners", align}}, {rnd({2, 3, 6, 5}, 36)},
          [align](V x) { return nn::upsample_bilinear(x[0], 13, 10, align); }, 120);
    w.run("upsample_bilinear", {{"size", {4, 3}}, {"align_corners", align}}, {rnd({2, 3, 9, 7}, 37)},
          [align](V x) { return nn::upsample_bilinear(x[0], 4, 3, align); }, 121);
  }
  w.run("pixel_shuffle", {{"r", 4}}, {rnd({2, 32, 3, 5}, 38)}, [](V x) { return nn::pixel_shuffle(x[0], 4); }, 122);

  // A full ViT block: width 128, 2 heads of 64, 12 + 8 tokens from a 4x5 grid, batch 2.
  {
    host3r::core::Rng rng(7);
    const nn::testing::VitBlock block = nn::testing::VitBlock::random(128, 2, 4, rng);
    Tensor x = Tensor::randn({2, 20, 128}, rng);
    x.set_requires_grad();
    const Tensor y = block.forward(x, grid);
    host3r::core::Rng rr(123);
    const Tensor r = Tensor::uniform(y.shape(), rr, -1.0f, 1.0f);
    nn::sum(nn::mul(y, r)).backward();
    nlohmann::json c = {{"op", "vit_block"},
                        {"params", {{"dim", 128}, {"heads", 2}, {"h", 4}, {"w", 5}}},
                        {"output", w.save(y)},
                        {"r", w.save(r)}};
    c["inputs"] = nlohmann::json::array({w.save(x)});
    c["grads"] = nlohmann::json::array({w.save(x.grad())});
    c["param_names"] = nn::testing::VitBlock::parameter_names();
    for (const Tensor& p : block.parameters()) {
      c["inputs"].push_back(w.save(p));
      c["grads"].push_back(w.save(p.grad()));
    }
    w.cases.push_back(c);
  }
  host3r::core::write_file_atomic(w.dir + "/manifest.json", w.cases.dump(1));
  std::printf("nn_crosscheck: wrote %zu cases to %s\n", w.cases.size(), w.dir.c_str());
  return 0;
}
