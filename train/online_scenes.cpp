#include "train/online_scenes.h"

#include <memory>

#include "core/io/config.h"
#include "core/util/check.h"
#include "render/renderer.h"

namespace host3r::train {

namespace {

datagen::MvObmanOptions load_options(const std::filesystem::path& path) {
  if (path.empty()) core::throw_input_error("data.online_config: a datagen config is needed when data.online_share > 0");
  return core::load_config<datagen::MvObmanOptions>(path);
}

}  // namespace

OnlineScenes::OnlineScenes(const std::filesystem::path& datagen_config)
    : path_(datagen_config), generator_(load_options(datagen_config)) {}

datagen::MvScene OnlineScenes::render(uint64_t index) const {
  // One renderer per thread, destroyed by the thread that made it (an EGL context is current
  // to one thread), which then frees its EGL thread state.
  struct ThreadRenderer {
    std::unique_ptr<render::Renderer> renderer;
    ~ThreadRenderer() {
      if (!renderer) return;
      renderer.reset();
      render::release_egl_thread();
    }
  };
  thread_local ThreadRenderer local;
  if (!local.renderer) local.renderer = std::make_unique<render::Renderer>();
  return generator_.generate(*local.renderer, index);
}

uint64_t OnlineScenes::first_scene(int64_t step, int64_t g) {
  if (step < 0 || g < 0 || g >= kOnlineMaxPairsPerStep)
    core::throw_input_error("data.online_share: pair {} of step {} is outside the online scene index range (at most {} "
                            "pairs per step over micro-batches and processes)",
                            g, step, kOnlineMaxPairsPerStep);
  return kOnlineSceneBase + (uint64_t(step) * uint64_t(kOnlineMaxPairsPerStep) + uint64_t(g)) * kOnlineScenesPerPair;
}

}  // namespace host3r::train
