#pragma once
// Multi-View ObMan shards of an analytic scene for the trainer's tests (no renderer needed):
// an ellipsoid at the world origin (semi-axes 6, 4, 3 cm), label hand (1) where world x > 0
// and object (2) elsewhere, colour from the world position; cameras look at the origin from
// random directions at 0.25-0.35 m with a 50 deg horizontal field of view. Depth is the exact
// ray-ellipsoid intersection (z along the optical axis).
#include <cstdint>
#include <filesystem>

namespace host3r::train::testing {

// Writes ceil(scenes / scenes_per_shard) shards shard_%05d.h5 into dir.
void write_synthetic_shards(const std::filesystem::path& dir, int scenes, int views, int width, int height,
                            uint64_t seed, int scenes_per_shard);

}  // namespace host3r::train::testing
