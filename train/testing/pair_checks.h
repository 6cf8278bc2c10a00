#pragma once
// Checks shared by the pair-data tests (gtest assertions; include from tests only).
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <filesystem>
#include <string>

#include "train/pair_data.h"
#include "train/train_config.h"
#include "train/testing/synthetic_shards.h"

namespace host3r::train::testing {

// A suite over analytic shards (4 scenes of 4 views at 64 x 48) in a temp folder of its own.
class SyntheticShardsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    static int suites = 0;
    dir_ = std::filesystem::temp_directory_path() /
           ("host3r_pair_tests_" + std::to_string(::getpid()) + "_" + std::to_string(suites++));
    write_synthetic_shards(dir_, 4, 4, 64, 48, 5, 2);
  }
  static void TearDownTestSuite() { std::filesystem::remove_all(dir_); }
  // The suite's default options: one 48 x 32 size, every pair accepted.
  static DataOptions options() {
    DataOptions o;
    o.resolutions = {{48, 32}};
    o.min_covisibility = 0.0;
    return o;
  }
  inline static std::filesystem::path dir_;
};

// Every valid GT pixel of view 1 projects back onto its own pixel through the augmented
// intrinsics, and view 2's GT (in view 1's frame) does so through camera 2 after the inverse
// relative pose: crop, rescale and K stay consistent.
inline void expect_consistent(const PairSample& p, double tol_px) {
  const Eigen::Matrix4d cam2_from_cam1 = p.cam1_from_cam2.inverse();
  int checked = 0;
  for (int view = 0; view < 2; ++view) {
    const auto& pts = view == 0 ? p.pts1 : p.pts2;
    const auto& valid = view == 0 ? p.valid1 : p.valid2;
    const core::PinholeCamera& cam = view == 0 ? p.camera1 : p.camera2;
    for (int v = 0; v < p.height; ++v)
      for (int u = 0; u < p.width; ++u) {
        const size_t i = size_t(v * p.width + u);
        if (!valid[i]) continue;
        Eigen::Vector3d x(pts[3 * i], pts[3 * i + 1], pts[3 * i + 2]);
        if (view == 1) x = cam2_from_cam1.topLeftCorner<3, 3>() * x + cam2_from_cam1.topRightCorner<3, 1>();
        const Eigen::Vector2d uv = cam.project(x);
        ASSERT_NEAR(uv.x(), u, tol_px) << "view " << view + 1 << " pixel " << u << "," << v;
        ASSERT_NEAR(uv.y(), v, tol_px) << "view " << view + 1 << " pixel " << u << "," << v;
        ++checked;
      }
  }
  EXPECT_GT(checked, 100);
}

// The trainer tests' run: configs/model/tiny.yaml (under source_dir) at 32 x 32, 6 steps of 2
// items, checkpoints every 3 steps, no periodic validation, 2 threads.
inline TrainConfig tiny_train_config(const std::string& source_dir) {
  TrainConfig c;
  c.model = source_dir + "/configs/model/tiny.yaml";
  c.seed = 3;
  c.data.resolutions = {{32, 32}};
  c.data.min_covisibility = 0.0;
  c.data.prefetch_batches = 2;
  c.optim.batch_size = 2;
  c.optim.steps = 6;
  c.optim.warmup_steps = 2;
  c.optim.lr = 1e-3;
  c.run.log_every = 1;
  c.run.checkpoint_every = 3;
  c.run.keep_last = 1;
  c.run.val_every = 0;
  c.run.val_pairs = 2;
  c.run.threads = 2;
  return c;
}

}  // namespace host3r::train::testing
