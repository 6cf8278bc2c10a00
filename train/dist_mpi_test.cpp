// Data-parallel training equals single-process training with the doubled batch.
// Run under `mpiexec -np 2` (ctest test train_mpi, label "mpi"); with one process it checks
// that the single-process communicator is a no-op.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/io/safetensors.h"
#include "train/dist.h"
#include "train/testing/synthetic_shards.h"
#include "train/trainer.h"

namespace host3r::train {
namespace {

namespace fs = std::filesystem;

TEST(DataParallel, TwoRanksEqualOneProcessWithTheDoubledBatch) {
  const Communicator& world = Communicator::world();
  if (std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr) {
    EXPECT_EQ(world.size(), std::atoi(std::getenv("OMPI_COMM_WORLD_SIZE")));
  }
  float id = world.is_root() ? float(::getpid()) : 0.0f;
  world.broadcast(&id, 1);
  const fs::path root = fs::temp_directory_path() / ("host3r_train_mpi_" + std::to_string(int64_t(id)));
  if (world.is_root()) testing::write_synthetic_shards(root / "data", 4, 3, 48, 48, 8, 2);
  world.barrier();

  TrainConfig c;
  c.model = std::string(HOST3R_TEST_SOURCE_DIR) + "/configs/model/tiny.yaml";
  c.seed = 5;
  c.data.resolutions = {{32, 32}};
  c.data.min_covisibility = 0.0;
  c.optim.steps = 3;
  c.optim.warmup_steps = 1;
  c.optim.lr = 1e-3;
  c.optim.clip_grad_norm = 0;  // the clip factor would amplify rounding differences
  c.run.threads = 1;
  c.run.log_every = 1;
  c.run.checkpoint_every = 100;

  TrainConfig per_rank = c;
  per_rank.optim.batch_size = 4 / world.size();
  TrainInputs dp;
  dp.data_dir = root / "data";
  dp.out_dir = root / "dp";
  dp.comm = &world;
  const TrainSummary a = run_training(per_rank, dp);
  EXPECT_EQ(a.last_step, 3);

  if (world.is_root()) {
    TrainConfig single = c;
    single.optim.batch_size = 4;
    TrainInputs one;
    one.data_dir = root / "data";
    one.out_dir = root / "single";
    one.comm = &Communicator::self();
    const TrainSummary b = run_training(single, one);
    EXPECT_NEAR(a.final_loss, b.final_loss, 1e-4 * std::abs(b.final_loss));
    const core::SafetensorsFile fa = core::SafetensorsFile::open(root / "dp" / "model.safetensors");
    const core::SafetensorsFile fb = core::SafetensorsFile::open(root / "single" / "model.safetensors");
    ASSERT_EQ(fa.names(), fb.names());
    double max_diff = 0, max_step = 0;
    for (const auto& name : fa.names()) {
      const auto va = fa.read_f32(name), vb = fb.read_f32(name);
      for (size_t i = 0; i < va.size(); ++i) max_diff = std::max(max_diff, double(std::abs(va[i] - vb[i])));
    }
    // Three AdamW steps move each weight by up to ~3 lr; the two runs agree far below that.
    max_step = 3 * c.optim.lr;
    EXPECT_LT(max_diff, 0.02 * max_step) << "max weight difference " << max_diff;
    std::printf("%d processes: max weight difference %.3g after 3 steps (lr %.0e)\n", world.size(), max_diff,
                c.optim.lr);
    fs::remove_all(root);
  }
  world.barrier();
}

}  // namespace
}  // namespace host3r::train
