#pragma once
// The Multi-View ObMan dataset driver: shards, workers, reruns, manifest, exports, inspection.
//
// Output folder layout:
//   DIR/config.yaml                  resolved options (core::save_config)
//   DIR/shards/shard_<s %05d>.h5     scenes [s S, min((s + 1) S, scenes)) (mv_shard.h)
//   DIR/shards/shard_<s %05d>.json   sidecar: {"shard", "first_scene", "num_scenes", "num_views",
//                                    "checksum" (hex), "bytes", "config_hash"} written after it
//   DIR/manifest.json                {"format": "host3r.mv_obman.manifest", "version",
//                                    "generator_version", "config" (the YAML text),
//                                    "config_hash", "scenes", "scenes_per_shard",
//                                    "shards_total", "shards_complete", "views",
//                                    "shards": [sidecars...]}, rebuilt from the sidecars
//                                    present at the end of every run (so concurrent SLURM/MPI
//                                    ranks each leave a valid manifest; the last one is complete)
//   DIR/exr/scene_<i %08d>/view_<v %02d>.exr (channels depth, X, Y, Z (camera frame), mask)
//          + view_<v %02d>.png (RGB)      with --export-exr
// Shard s belongs to run (i, n) when s mod n == i (--shard i/n; an MPI rank or SLURM array
// task passes its rank). A shard is skipped when its file verifies (verify_mv_shard: complete
// flag, shapes, checksum equal to the sidecar's, same config hash); otherwise (missing,
// truncated, partial, stale) it is regenerated. Scenes depend only on (seed, scene index), so
// the output does not depend on --workers or the shard split.
// A DIR already holding a config.yaml of different options is an error (no silent mixing).
#include <cstdint>
#include <filesystem>
#include <string>

#include "datagen/mv_obman_options.h"

namespace host3r::datagen {

inline constexpr const char* kMvGeneratorVersion = "host3r-mv-obman 1";

struct MvRunOptions {
  std::filesystem::path out;
  int shard_index = 0;  // this run's part i of n
  int shard_count = 1;
  int workers = 1;      // render threads (one EGL context each)
  bool export_exr = false;
  bool progress = true;
};

struct MvRunReport {
  int64_t shards_total = 0;      // in the dataset
  int64_t shards_assigned = 0;   // to this run
  int64_t shards_skipped = 0;    // already complete
  int64_t shards_written = 0;
  int64_t scenes_written = 0;
  int64_t views_written = 0;
  int64_t bytes_written = 0;
  int64_t scene_redraws = 0;     // rejected scene attempts
  double seconds = 0;            // whole run, including verification, rendering and writing
};

// Parses "i/n" (0 <= i < n); throws InputError naming `what`.
void parse_shard_spec(const std::string& text, int& index, int& count, const std::string& what = "--shard");

MvRunReport generate_mv_obman(const MvObmanOptions& options, const MvRunOptions& run);

// Rebuilds DIR/manifest.json from the sidecars present.
void write_mv_manifest(const std::filesystem::path& dir, const MvObmanOptions& options);

// `host3r datagen inspect DIR`: counts and text histograms (hand / object visibility, field of
// view, camera distance), returned as text; writes DIR/contact_sheet.png (up to `tiles`
// views, scene-major, each resized to tile_width pixels wide) and returns its path in
// *contact_sheet.
std::string inspect_mv_obman(const std::filesystem::path& dir, int tiles, int tile_width,
                             std::filesystem::path* contact_sheet);

}  // namespace host3r::datagen
