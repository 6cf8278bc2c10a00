#pragma once
// Sequence mode: a video-like trajectory of one rigid hand-object (scene `sequence.scene` of
// the dataset options, without the forearm occluder) turning in front of a fixed camera, as
// in SHOWMe. The hand-object frame is the object frame; at frame t the object turns by
// 2 pi turns t / frames about an axis tilted by tilt_deg from the camera's up axis (plus a
// sinusoidal wobble), about its centroid, at distance_m in front of the camera.
//
// Folder layout (readable by eval/showme.h and eval/pose_file.h):
//   DIR/rgb/%010d.png                  RGB frames
//   DIR/mask/%010d.png                 255 = hand or object, 0 = background
//   DIR/labels/%010d.png               labels (0 bg, 1 hand, 2 object)
//   DIR/depth/%010d.exr                depth (channel "Z", metres)
//   DIR/icp_res/%010d/f_trans.txt      4x4 text, obj_from_cam (SHOWMe's convention)
//   DIR/poses.json                     host3r.poses: world_from_cam per frame (world = object frame)
//   DIR/intrinsics.json                {"width", "height", "fx", "fy", "cx", "cy", "K"}
//   DIR/gt_mesh/ho/homesh.obj (+ .ply) hand + object mesh, object frame, metres
//   DIR/gt_mesh/obj_mesh/objmesh.obj   object mesh, object frame
//   DIR/sequence.json                  seed, scene, category, options, object_from_hand
#include <filesystem>

#include "datagen/mv_obman.h"

namespace host3r::datagen {

struct MvSequenceReport {
  int frames = 0;
  double seconds = 0;
  std::string category;     // procedural category; empty for a user's mesh
  std::string object_name;  // the object (a user mesh: its file)
};

// cam_from_object of frame t (the camera is fixed; the object moves).
Eigen::Matrix4d sequence_cam_from_object(const MvSequenceOptions& options, const Eigen::Vector3d& centroid_object,
                                         int frame);

MvSequenceReport write_mv_sequence(const MvSceneGenerator& generator, render::Renderer& renderer,
                                   const std::filesystem::path& dir);

}  // namespace host3r::datagen
