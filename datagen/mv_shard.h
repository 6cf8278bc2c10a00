#pragma once
// HDF5 shards of Multi-View ObMan scenes, and their reader (for the trainer).
//
// Shard file layout (core/io/hdf5.h; image datasets chunked one view per chunk, deflate +
// shuffle):
//   /  attrs: format = "host3r.mv_obman", version = kMvShardVersion, shard (index),
//             first_scene, num_scenes, config_hash (hex FNV-1a of the resolved config YAML),
//             complete = 1 (written last: a shard without it is partial)
//   /scene_<index %08d>/   one group per scene, in scene order; attrs: index, seed, attempt,
//             category, object_name, has_forearm, grasp_valid, grasp_score, skin_tone,
//             width, height, views
//     rgb               u8  [V, H, W, 3]  sRGB
//     depth             f32 [V, H, W]     metres along the optical axis, 0 = background
//     mask              u8  [V, H, W]     labels (mv_obman.h: 0 bg, 1 hand, 2 object, 3 forearm)
//     K                 f64 [V, 3, 3]
//     cam_from_world    f64 [V, 4, 4]
//     visibility        f64 [V, 2]        hand, object (visible / alone pixels)
//     pixels            i64 [V, 2]        visible hand, object pixels
//     camera_params     f64 [V, 5]        fov_deg, distance_m, azimuth_deg, elevation_deg, roll_deg
//     world_from_object f64 [4, 4];  world_from_hand f64 [4, 4];  world_from_forearm f64 [4, 4]
//     object_from_hand  f64 [4, 4]
//     hand_pose         f64 [48]  (MANO-style; global rotation zero, see datagen/grasp.h)
//     hand_shape        f64 [S]
//     hand_keypoints    f64 [21, 3]  hand frame
// Checksum: FNV-1a 64 over every scene's datasets (name, shape and bytes, in layout order) -
// a function of the content, not of HDF5's file bytes, so equal content gives equal checksums.
#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/geometry/pointmap.h"
#include "datagen/mv_obman.h"

namespace host3r::datagen {

inline constexpr int kMvShardVersion = 1;
// Bounds the reader checks before it allocates from a scene's attributes (width x height is
// bounded by core::kMaxImagePixels).
inline constexpr int64_t kMaxSceneViews = 10'000;
inline constexpr int64_t kMaxHandShapeSize = 4096;

struct MvShardInfo {
  int64_t shard = 0;
  int64_t first_scene = 0;
  int64_t num_scenes = 0;
  int64_t num_views = 0;
  uint64_t checksum = 0;
  int64_t bytes = 0;  // file size
  std::string config_hash;
};

// Writes the scenes atomically (temp + rename) and returns the shard's info.
MvShardInfo write_mv_shard(const std::filesystem::path& path, const std::vector<MvScene>& scenes, int64_t shard,
                           int64_t first_scene, const std::string& config_hash, int deflate_level);

// Reads and checks a shard whole (format, version, complete flag, every dataset's shape) and
// recomputes its checksum. Throws core::InputError naming the file and what is wrong.
MvShardInfo verify_mv_shard(const std::filesystem::path& path);

// Hex FNV-1a 64 of a text.
std::string fnv1a_hex(std::string_view text);

// Reads scenes of one shard. Not thread-safe (HDF5).
class MvShardReader {
 public:
  explicit MvShardReader(const std::filesystem::path& path);
  ~MvShardReader();
  MvShardReader(MvShardReader&&) noexcept;
  const MvShardInfo& info() const { return info_; }
  int64_t num_scenes() const { return int64_t(groups_.size()); }
  // Scene i of this shard (0-based): parameters and poses in spec (meshes empty), views with
  // images unless with_images is false.
  MvScene read_scene(int64_t i, bool with_images = true) const;
  // One view of scene i (images included).
  MvView read_view(int64_t i, int view) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  MvShardInfo info_;
  std::vector<std::string> groups_;
};

// The view's pointmap in its own camera frame (depth + K at load time), and in the world.
core::Pointmap view_pointmap(const MvView& view);
core::Pointmap view_pointmap_world(const MvView& view);

}  // namespace host3r::datagen
