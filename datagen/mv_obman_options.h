#pragma once
// Options of the Multi-View ObMan generator (configs/datagen/mv_obman.yaml), loaded with
// core::load_config: every range is a key with the default below; unknown keys are errors
// naming the key path. Units: metres, degrees, pixels. The recipe follows
// ../shared/spec/datasets.md ("What Multi-View ObMan adds").
//
// Per scene (index i, drawn from core::Rng(seed, i).substream(attempt)):
//   object (a procedural category or a mesh of a user folder), hand shape (`hand_shape`) and
//   skin tone, a grasp synthesised with that shape (datagen/grasp.h), a random rotation of the rigid hand-object in the world,
//   one resolution from `intrinsics.resolutions` (all views of a scene share it), lighting and
//   object tint, an optional forearm occluder;
// per view v (substream v of the scene's view stream):
//   a look-at camera on a sphere around the hand-object centroid (distance, azimuth,
//   elevation, roll, look-at jitter) and intrinsics (horizontal field of view, principal point
//   jitter, square pixels). A view that breaks the rejection rules is redrawn (up to
//   rejection.max_view_attempts); a scene whose grasp is invalid or whose views cannot all be
//   accepted is redrawn with the next attempt (up to rejection.max_scene_attempts).
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/util/check.h"

namespace host3r::datagen {

struct MvCameraOptions {
  int views_per_scene = 16;                               // V (recipe: 16-32)
  std::pair<double, double> distance_m = {0.35, 0.9};     // camera to look-at point
  std::pair<double, double> azimuth_deg = {0.0, 360.0};   // about the world up axis (+z)
  std::pair<double, double> elevation_deg = {-60.0, 60.0};
  std::pair<double, double> roll_deg = {-30.0, 30.0};     // about the optical axis
  double look_at_jitter_m = 0.03;  // per-axis uniform offset of the look-at point from the centroid
  template <typename V>
  void visit(V& v) {
    v("views_per_scene", views_per_scene, "views per scene (grasp)");
    v("distance_m", distance_m, "camera distance range to the look-at point, metres");
    v("azimuth_deg", azimuth_deg, "azimuth range, degrees");
    v("elevation_deg", elevation_deg, "elevation range, degrees");
    v("roll_deg", roll_deg, "roll about the optical axis, degrees");
    v("look_at_jitter_m", look_at_jitter_m, "look-at point jitter per axis (uniform +-), metres");
  }
  void check() const;
};

struct MvIntrinsicsOptions {
  std::pair<double, double> fov_deg = {35.0, 75.0};  // horizontal field of view, edge to edge
  double principal_point_jitter = 0.05;              // fraction of width/height about the centre
  // {width, height}; one is drawn per scene.
  std::vector<std::array<int, 2>> resolutions = {{512, 384}, {384, 512}, {224, 224}};
  template <typename V>
  void visit(V& v) {
    v("fov_deg", fov_deg, "horizontal field of view range, degrees");
    v("principal_point_jitter", principal_point_jitter, "principal point offset, fraction of the size");
    v("resolutions", resolutions, "[width, height] list, one drawn per scene");
  }
  void check() const;
};

struct MvAppearanceOptions {
  // Ambient (SH band 0) irradiance range, and the amplitude of random bands 1-2 relative to it.
  std::pair<double, double> ambient = {0.35, 0.9};
  double sh_variation = 0.4;
  std::pair<int, int> directional_lights = {1, 3};
  std::pair<double, double> light_intensity = {0.3, 1.2};
  double object_tint = 0.3;          // per-channel albedo multiplier in [1 - t, 1 + t] (clamped)
  double procedural_probability = 0.3;  // object gets an extra procedural checker/noise layer
  std::pair<double, double> skin_tone = {0.0, 1.0};
  std::pair<double, double> specular = {0.0, 0.3};
  // Procedural objects' textures: "category" (each category's own styles) or one style of
  // datagen/objects.h for every object ("product": printed packaging); ignored for user meshes.
  std::string texture_style = "category";
  // With texture_style "category": the probability that a scene's procedural object gets the
  // "product" style instead (printed packaging in training data; drawn on its own stream).
  double product_texture_probability = 0.0;
  int texture_size = 256;  // procedural texture side, texels (1024 suits 1280x720 renders)
  // Skin texture on the hand and forearm: value noise of 2-4 mm blobs that darkens the skin
  // colour by up to this fraction (0 = the vertex colours alone).
  double skin_detail = 0.0;
  template <typename V>
  void visit(V& v) {
    v("ambient", ambient, "SH ambient irradiance range");
    v("sh_variation", sh_variation, "SH bands 1-2 amplitude relative to the ambient");
    v("directional_lights", directional_lights, "number of directional lights (min, max)");
    v("light_intensity", light_intensity, "directional light intensity range");
    v("object_tint", object_tint, "object albedo tint amplitude");
    v("procedural_probability", procedural_probability, "probability of a procedural object texture layer");
    v("skin_tone", skin_tone, "hand skin tone range (0 light .. 1 dark)");
    v("specular", specular, "object specular coefficient range");
    v("texture_style", texture_style, "procedural object textures: 'category' or one style (solid, stripes, checker, noise, label, product)");
    v("product_texture_probability", product_texture_probability,
      "with texture_style 'category': probability of the 'product' style per scene");
    v("texture_size", texture_size, "procedural object texture side, texels");
    v("skin_detail", skin_detail, "skin texture on the hand: darkening amplitude of 2-4 mm noise (0 = none)");
  }
  void check() const;
};

struct MvOccluderOptions {
  double forearm_probability = 0.5;   // a forearm capsule continues the wrist
  std::pair<double, double> forearm_length_m = {0.12, 0.25};
  std::pair<double, double> forearm_radius_m = {0.025, 0.035};
  template <typename V>
  void visit(V& v) {
    v("forearm_probability", forearm_probability, "probability of a forearm occluder per scene");
    v("forearm_length_m", forearm_length_m, "forearm length range, metres");
    v("forearm_radius_m", forearm_radius_m, "forearm radius range, metres");
  }
  void check() const;
};

struct MvRejectionOptions {
  int min_hand_pixels = 100;       // visible hand pixels per view
  int min_object_pixels = 100;     // visible object pixels per view
  double min_object_visibility = 0.2;  // visible / alone object pixels per view (ObMan: 0.4, one view)
  int max_view_attempts = 8;
  int max_scene_attempts = 8;
  bool require_valid_grasp = true;
  template <typename V>
  void visit(V& v) {
    v("min_hand_pixels", min_hand_pixels, "minimum visible hand pixels per view");
    v("min_object_pixels", min_object_pixels, "minimum visible object pixels per view");
    v("min_object_visibility", min_object_visibility, "minimum object visibility ratio per view");
    v("max_view_attempts", max_view_attempts, "camera redraws before the scene is redrawn");
    v("max_scene_attempts", max_scene_attempts, "scene redraws before giving up (error)");
    v("require_valid_grasp", require_valid_grasp, "redraw scenes whose grasp is invalid");
  }
  void check() const;
};

// Per-scene hand shape (HandModel shape parameters, hand_model.h). Open hand: overall scale
// factor about the wrist and an independent length factor per finger, each uniform in its
// range (stored as their logs, the open hand's parameters). MANO: every beta drawn from
// N(0, mano_beta_std^2), clipped to +-mano_beta_max (the shape space's training range is about
// +-2-3 standard deviations). Equal bounds / std 0 give the neutral shape.
struct MvHandShapeOptions {
  std::pair<double, double> scale = {0.9, 1.1};
  std::pair<double, double> finger_length = {0.92, 1.08};
  double mano_beta_std = 1.0;
  double mano_beta_max = 2.0;
  template <typename V>
  void visit(V& v) {
    v("scale", scale, "open hand: overall size factor range");
    v("finger_length", finger_length, "open hand: per-finger length factor range");
    v("mano_beta_std", mano_beta_std, "MANO: standard deviation of each shape beta");
    v("mano_beta_max", mano_beta_max, "MANO: betas clipped to +- this");
  }
  void check() const;
};

struct MvObjectSourceOptions {
  // "procedural" or a folder of meshes (any format core::load_mesh reads), searched
  // recursively; with a folder, `categories` filters by the first sub-folder name (empty = all).
  std::string source = "procedural";
  std::vector<std::string> categories;  // procedural: names of datagen/objects.h (empty = all)
  std::pair<double, double> size_m = {0.06, 0.22};  // largest box side
  template <typename V>
  void visit(V& v) {
    v("source", source, "'procedural' or a folder of meshes");
    v("categories", categories, "categories to use (empty = all)");
    v("size_m", size_m, "largest bounding-box side range, metres");
  }
  void check() const;
};

struct MvStorageOptions {
  int scenes_per_shard = 8;  // S
  int deflate_level = 4;     // 0..9
  template <typename V>
  void visit(V& v) {
    v("scenes_per_shard", scenes_per_shard, "scenes per HDF5 shard");
    v("deflate_level", deflate_level, "HDF5 deflate level (0 = none)");
  }
  void check() const;
};

// Sequence mode: the rigid hand-object of scene `scene` (sampled as in the dataset, same seed)
// turns in front of a fixed camera (SHOWMe-like).
struct MvSequenceOptions {
  uint64_t scene = 0;            // scene index of the grasp (same sampling as the dataset)
  int frames = 60;
  double turns = 1.0;            // full rotations over the sequence
  double tilt_deg = 20.0;        // tilt of the rotation axis from the camera's up axis
  double wobble_deg = 5.0;       // sinusoidal wobble of the axis over the sequence
  double distance_m = 0.5;
  double fov_deg = 55.0;
  std::array<int, 2> resolution = {512, 384};
  template <typename V>
  void visit(V& v) {
    v("scene", scene, "scene index of the grasp");
    v("frames", frames, "number of frames");
    v("turns", turns, "rotations over the sequence");
    v("tilt_deg", tilt_deg, "tilt of the rotation axis, degrees");
    v("wobble_deg", wobble_deg, "axis wobble amplitude, degrees");
    v("distance_m", distance_m, "camera distance, metres");
    v("fov_deg", fov_deg, "horizontal field of view, degrees");
    v("resolution", resolution, "[width, height]");
  }
  void check() const;
};

struct MvObmanOptions {
  uint64_t seed = 1;
  int64_t scenes = 1000;
  std::string hand = "open";  // "open" (shipped asset), a .txt open-hand asset or a MANO .npz
  int grasp_max_attempts = 16;
  MvHandShapeOptions hand_shape;
  MvObjectSourceOptions objects;
  MvCameraOptions cameras;
  MvIntrinsicsOptions intrinsics;
  MvAppearanceOptions appearance;
  MvOccluderOptions occluder;
  MvRejectionOptions rejection;
  MvStorageOptions storage;
  MvSequenceOptions sequence;
  template <typename V>
  void visit(V& v) {
    v("seed", seed, "dataset seed");
    v("scenes", scenes, "number of scenes (grasps)");
    v("hand", hand, "'open', an open-hand asset .txt or a MANO .npz");
    v("grasp_max_attempts", grasp_max_attempts, "grasp synthesis attempts per scene attempt");
    v("hand_shape", hand_shape);
    v("objects", objects);
    v("cameras", cameras);
    v("intrinsics", intrinsics);
    v("appearance", appearance);
    v("occluder", occluder);
    v("rejection", rejection);
    v("storage", storage);
    v("sequence", sequence);
  }
  void check() const;
};

}  // namespace host3r::datagen
