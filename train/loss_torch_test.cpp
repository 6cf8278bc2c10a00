// Cross-check of the loss against PyTorch (label "torch": needs /usr/bin/python3 with torch).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "core/util/fs.h"
#include <Eigen/Geometry>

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


// The relative-rotation term in PyTorch (train/tools/pose_loss_reference.py: torch.linalg.svd and
// its backward), value and gradient; item 2 has too few valid pixels and must count for nothing.
TEST(RelativeRotationLoss, MatchesPyTorchReference) {
  core::Rng rng(13);
  const int64_t b = 3, h = 4, w = 6, n = h * w;
  const Tensor g2 = Tensor::randn({b, h, w, 3}, rng, 2.0f);
  std::vector<float> p(size_t(g2.numel()));
  for (int64_t item = 0; item < b; ++item) {
    const Eigen::Matrix3d r =
        Eigen::AngleAxisd(0.4 + 0.8 * double(item), Eigen::Vector3d(1, -2, 0.5 + double(item)).normalized())
            .toRotationMatrix();
    for (int64_t i = 0; i < n; ++i) {
      const float* x = g2.data() + 3 * (item * n + i);
      const Eigen::Vector3d y = 0.7 * (r * Eigen::Vector3d(x[0], x[1], x[2]));
      for (int k = 0; k < 3; ++k) p[size_t(3 * (item * n + i) + k)] = float(y(k) + 0.3 * rng.normal());
    }
  }
  Tensor p2 = Tensor::from_vector({b, h, w, 3}, p);
  Tensor m2 = Tensor::zeros({b, h, w});
  for (int64_t i = 0; i < b * n; ++i) m2.data()[i] = i / n == 2 ? (i % n < 10) : rng.bernoulli(0.8);
  p2.set_requires_grad();
  const PoseLossOutput out = relative_rotation_loss(p2, g2, m2);
  out.loss.backward();
  EXPECT_EQ(out.items, 2);

  const core::fs::path dir = core::fs::temp_directory_path() / ("host3r_pose_ref_" + std::to_string(::getpid()));
  core::fs::create_directories(dir);
  const nlohmann::json in = {{"shape", {b, h, w}}, {"pts2", p2.to_vector()}, {"gt2", g2.to_vector()}, {"mask2", m2.to_vector()}};
  std::ofstream(dir / "in.json") << in.dump();
  const std::string cmd = "/usr/bin/python3 " + std::string(HOST3R_TEST_SOURCE_DIR) +
                          "/train/tools/pose_loss_reference.py " + (dir / "in.json").string() + " " +
                          (dir / "out.json").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const nlohmann::json ref = nlohmann::json::parse(core::read_file_text(dir / "out.json"));
  core::fs::remove_all(dir);
  EXPECT_GT(ref["loss"].get<double>(), 0.1);
  EXPECT_NEAR(out.value, ref["loss"].get<double>(), 1e-5 * std::abs(ref["loss"].get<double>()));
  const auto g = p2.grad().to_vector();
  const auto r = ref["grad_pts2"].get<std::vector<double>>();
  ASSERT_EQ(g.size(), r.size());
  double max_ref = 0;
  for (double x : r) max_ref = std::max(max_ref, std::abs(x));
  EXPECT_GT(max_ref, 0.0);
  for (size_t i = 0; i < g.size(); ++i) EXPECT_NEAR(g[i], r[i], 1e-5 * max_ref + 1e-7) << "pts2[" << i << "]";
}

}  // namespace
}  // namespace host3r::train
