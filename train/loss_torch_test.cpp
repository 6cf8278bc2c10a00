// Cross-check of the loss against PyTorch (label "torch": needs /usr/bin/python3 with torch).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "core/util/fs.h"
#include "core/util/rng.h"
#include "train/loss.h"

namespace host3r::train {
namespace {

using nn::Tensor;

// The same loss in PyTorch (train/tools/loss_reference.py), value and gradients.
TEST(ConfidenceRegressionLoss, MatchesPyTorchReference) {
  core::Rng rng(11);
  const int64_t b = 3, h = 4, w = 5, n = b * h * w;
  Tensor p1 = Tensor::randn({b, h, w, 3}, rng), p2 = Tensor::randn({b, h, w, 3}, rng);
  Tensor c1 = Tensor::uniform({b, h, w}, rng, 1.0f, 4.0f), c2 = Tensor::uniform({b, h, w}, rng, 1.0f, 4.0f);
  const Tensor g1 = Tensor::randn({b, h, w, 3}, rng, 2.0f), g2 = Tensor::randn({b, h, w, 3}, rng, 2.0f);
  Tensor m1 = Tensor::zeros({b, h, w}), m2 = Tensor::zeros({b, h, w});
  for (int64_t i = 0; i < n; ++i) {
    m1.data()[i] = rng.bernoulli(0.6);
    m2.data()[i] = rng.bernoulli(0.5);
  }
  for (Tensor* t : {&p1, &p2, &c1, &c2}) t->set_requires_grad();
  const float alpha = 0.2f;
  const LossOutput out = confidence_regression_loss(p1, c1, p2, c2, g1, g2, m1, m2, alpha);
  out.loss.backward();

  const core::fs::path dir = core::fs::temp_directory_path() / ("host3r_loss_ref_" + std::to_string(::getpid()));
  core::fs::create_directories(dir);
  nlohmann::json in = {{"shape", {b, h, w}}, {"alpha", alpha}};
  for (auto& [k, t] : std::vector<std::pair<std::string, Tensor>>{
           {"pts1", p1}, {"pts2", p2}, {"conf1", c1}, {"conf2", c2}, {"gt1", g1}, {"gt2", g2}, {"mask1", m1}, {"mask2", m2}})
    in[k] = t.to_vector();
  std::ofstream(dir / "in.json") << in.dump();
  const std::string cmd = "/usr/bin/python3 " + std::string(HOST3R_TEST_SOURCE_DIR) + "/train/tools/loss_reference.py " +
                          (dir / "in.json").string() + " " + (dir / "out.json").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const nlohmann::json ref = nlohmann::json::parse(core::read_file_text(dir / "out.json"));
  core::fs::remove_all(dir);
  EXPECT_NEAR(out.value, ref["loss"].get<double>(), 1e-5 * std::abs(ref["loss"].get<double>()));
  for (auto& [k, t] : std::vector<std::pair<std::string, Tensor>>{{"pts1", p1}, {"pts2", p2}, {"conf1", c1}, {"conf2", c2}}) {
    const auto g = t.grad().to_vector();
    const auto r = ref["grad_" + k].get<std::vector<double>>();
    ASSERT_EQ(g.size(), r.size());
    double max_ref = 0;
    for (double x : r) max_ref = std::max(max_ref, std::abs(x));
    for (size_t i = 0; i < g.size(); ++i) EXPECT_NEAR(g[i], r[i], 1e-5 * max_ref + 1e-7) << k << "[" << i << "]";
  }
}

}  // namespace
}  // namespace host3r::train
