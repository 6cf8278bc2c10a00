// Fuzz target: Multi-View ObMan shards as the trainer reads them (datagen/mv_shard.h): the
// root's format / version / complete attributes, each scene's sizing attributes (views, width,
// height, hand_shape) checked before anything is allocated from them, every dataset against
// the shape they give, intrinsics and cam_from_world, one view's image slabs and its pointmaps,
// then the whole-shard verification (every scene with images, the checksum).
#include <algorithm>

#include "datagen/mv_shard.h"
#include "tests/fuzz/fuzz_common.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace dg = host3r::datagen;
  const auto path = host3r::fuzz::input_file(data, size, ".h5");
  host3r::fuzz::run_reader([&] {
    const dg::MvShardReader reader(path);
    for (int64_t i = 0; i < std::min<int64_t>(reader.num_scenes(), 2); ++i) {
      const dg::MvScene scene = reader.read_scene(i, false);
      const dg::MvView view = reader.read_view(i, int(scene.views.size()) - 1);
      (void)dg::view_pointmap_world(view);
    }
    (void)dg::verify_mv_shard(path);
  });
  return 0;
}
