#pragma once
// Training pairs rendered on the fly (data.online_share > 0): instead of reading a pair from the
// shards, a pair's item renders a fresh Multi-View ObMan scene with the datagen config named by
// data.online_config (datagen/mv_obman.h: the same sampling, rejection rules and renderer as
// `host3r datagen generate`) and draws its two views from that scene's cameras.
//
// Scene indices: the pair of global index g at step s renders scenes
// kOnlineSceneBase + (s * kOnlineMaxPairsPerStep + g) * kOnlineScenesPerPair + k, k = 0, 1, ...
// (one more per redraw), so every pair sees scenes no other pair and no shard (indices
// 0 .. scenes - 1 of `datagen generate`) renders, and the pair depends only on (config seed,
// train seed, step, g), never on threads or prefetch depth (Mesa's software rasteriser
// renders bit-identically; a GPU driver need not).
//
// Rendering uses one render::Renderer (EGL context) per calling thread, created on first use
// and kept for the thread's life (the trainer's loader thread renders; validation never does).
#include <cstdint>
#include <filesystem>

#include "datagen/mv_obman.h"

namespace host3r::train {

inline constexpr uint64_t kOnlineSceneBase = uint64_t{1} << 40;
inline constexpr int64_t kOnlineMaxPairsPerStep = 1 << 16;  // global pairs per step (micro x ranks x pairs)
inline constexpr int kOnlineScenesPerPair = 256;             // scene redraws per pair (>= data.max_pair_draws)

class OnlineScenes {
 public:
  // Loads the datagen config (core::InputError naming the file and key on bad input).
  explicit OnlineScenes(const std::filesystem::path& datagen_config);
  const std::filesystem::path& config_path() const { return path_; }
  const datagen::MvObmanOptions& options() const { return generator_.options(); }
  // The accepted scene `index` rendered with this thread's renderer.
  datagen::MvScene render(uint64_t index) const;
  // First scene index of the pair of global index g at step s (header comment).
  static uint64_t first_scene(int64_t step, int64_t g);

 private:
  std::filesystem::path path_;
  datagen::MvSceneGenerator generator_;
};

}  // namespace host3r::train
