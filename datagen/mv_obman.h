#pragma once
// Multi-View ObMan scenes: sampling (deterministic per (seed, scene index)), rendering with
// render::Renderer, and the rejection rules. Options and the sampling recipe: mv_obman_options.h.
//
// Frames: the world frame has +z up (cameras' azimuth/elevation are taken about it); the object
// frame is the mesh's own (centred on its bounding box); world_from_object is a uniform random
// rotation (the hand-object pose varies in the world); the hand frame is the hand model's output
// frame (hand_model.h), world_from_hand = world_from_object * grasp.object_from_hand.
// Cameras: OpenCV convention (x right, y down, z forward), cam_from_world 4x4, K 3x3 in pixels
// with pixel centres at integer coordinates (core/geometry/camera.h). Depth is metres along the
// optical axis, 0 = background. Mask labels: kLabelBackground, kLabelHand, kLabelObject,
// kLabelForearm.
// Visibility of a view: visible pixels / pixels of the label rendered alone
// (render::Renderer::visibility), per hand and object.
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/geometry/camera.h"
#include "core/geometry/triangle_mesh.h"
#include "core/util/rng.h"
#include "datagen/grasp.h"
#include "datagen/hand_model.h"
#include "datagen/mv_obman_options.h"
#include "render/lighting.h"

namespace host3r::render {
class Renderer;
struct Scene;
}  // namespace host3r::render

namespace host3r::datagen {

inline constexpr uint8_t kLabelBackground = 0;
inline constexpr uint8_t kLabelHand = 1;
inline constexpr uint8_t kLabelObject = 2;
inline constexpr uint8_t kLabelForearm = 3;

struct MvView {
  core::PinholeCamera camera;
  Eigen::Matrix4d cam_from_world = Eigen::Matrix4d::Identity();
  double fov_deg = 0;       // horizontal, edge to edge
  double distance_m = 0;    // camera centre to the hand-object centroid
  double azimuth_deg = 0, elevation_deg = 0, roll_deg = 0;
  double hand_visibility = 0, object_visibility = 0;  // visible / alone
  int64_t hand_pixels = 0, object_pixels = 0;         // visible pixels
  int attempts = 0;                                   // camera draws used
  std::vector<uint8_t> rgb;  // H*W*3 sRGB
  std::vector<float> depth;  // H*W metres
  std::vector<uint8_t> mask; // H*W labels
};

// Everything drawn for one scene before rendering.
struct MvSceneSpec {
  uint64_t seed = 0;
  uint64_t index = 0;
  int attempt = 0;
  std::string category;     // procedural category or the folder's sub-folder name
  std::string object_name;  // generator name or mesh path
  core::TriangleMesh object;  // object frame
  core::TriangleMesh hand;    // hand frame, with skin vertex colours
  std::vector<Eigen::Vector3d> hand_keypoints;  // 21, hand frame
  HandPose hand_pose = HandPose::Zero();
  Eigen::VectorXd hand_shape;  // HandModel shape parameters (options hand_shape); the grasp uses it
  Grasp grasp;
  Eigen::Matrix4d world_from_object = Eigen::Matrix4d::Identity();
  Eigen::Matrix4d world_from_hand = Eigen::Matrix4d::Identity();
  bool has_forearm = false;
  core::TriangleMesh forearm;                    // forearm frame (capsule along z)
  Eigen::Matrix4d world_from_forearm = Eigen::Matrix4d::Identity();
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // world, of hand + object vertices
  render::Lighting lighting;
  render::Material object_material;
  render::Material hand_material;
  double skin_tone = 0;
  std::array<int, 2> resolution = {0, 0};
};

struct MvScene {
  MvSceneSpec spec;  // after reading a shard, the meshes are empty (only poses and parameters)
  std::vector<MvView> views;
};

// Draws scenes; holds the hand model and the object list. Thread-safe (const methods).
class MvSceneGenerator {
 public:
  explicit MvSceneGenerator(const MvObmanOptions& options);
  ~MvSceneGenerator();
  const MvObmanOptions& options() const { return options_; }
  const HandModel& hand() const { return *hand_; }

  // Attempt `attempt` of scene `index`: everything except cameras, from
  // core::Rng(seed, index).substream(attempt).
  MvSceneSpec sample_spec(uint64_t index, int attempt) const;
  // The scene's hand shape (MvHandShapeOptions) from the spec stream's substream 5.
  Eigen::VectorXd sample_hand_shape(core::Rng rng) const;
  // View v, draw k of a spec: from the scene attempt's stream, substream 1000 + v, substream k.
  MvView sample_view(const MvSceneSpec& spec, int view, int draw) const;

  // The accepted scene, rendered (RGB, depth, mask per view). Throws core::InputError if no
  // attempt passes the rejection rules (the message names the scene and the failing rule).
  MvScene generate(render::Renderer& renderer, uint64_t index) const;

  // The renderer scene of a spec (meshes uploaded to `renderer`; call release() after).
  struct Uploaded {
    std::vector<int> meshes;
  };
  render::Scene make_render_scene(render::Renderer& renderer, const MvSceneSpec& spec, Uploaded& up) const;
  static void release(render::Renderer& renderer, Uploaded& up);

 private:
  MvObmanOptions options_;
  std::unique_ptr<HandModel> hand_;
  std::vector<std::filesystem::path> mesh_files_;  // folder source, sorted
  std::vector<std::string> mesh_categories_;
  std::vector<int> procedural_categories_;
};

// Hand vertices and object as one mesh in the object frame (the GT mesh of a sequence).
core::TriangleMesh hand_object_mesh(const MvSceneSpec& spec);
// Look-at camera (OpenCV axes) at `eye` looking at `target`, world up +z, then rolled about the
// optical axis by roll (radians). Returns cam_from_world.
Eigen::Matrix4d look_at_cam_from_world(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, double roll);

}  // namespace host3r::datagen
