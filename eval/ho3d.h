#pragma once
// HO3D v2/v3 layout and conventions (../shared/spec/evaluation.md, "Dataset layouts"):
//   <root>/{train,evaluation}/<SEQ>/rgb/%04d.png|jpg, depth/%04d.png, meta/%04d.pkl; 640x480
//   depth (m) = (R + 256 G) * 0.00012498664727900177, R and G the depth PNG's red and green
//   meta: camMat, objRot (axis-angle), objTrans, objName (YCB model
//   models/<name>/textured_simple.obj), handPose (48), handBeta, handTrans, handJoints3D;
//   annotations in OpenGL camera convention: X_cv = diag(1, -1, -1) X_gl.
// The object pose (cam_gl_from_obj = [R(objRot) | objTrans]) gives the GT rigid hand-object
// trajectory.
//
// The meta pickles are read with core/io/pickle.h (the unpickler the .pth import uses; nothing
// is executed): a dict whose values are numpy arrays (protocol 2 pickles written by Python 2
// or 3, or protocols 3-5), lists/tuples of numbers, numbers, strings or None (the evaluation
// split leaves the hand fields None).
#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/io/pose_file.h"

namespace host3r::eval {

inline constexpr double kHo3dDepthScale = 0.00012498664727900177;  // metres per unit of R + 256 G
inline constexpr int kHo3dWidth = 640;
inline constexpr int kHo3dHeight = 480;

struct Ho3dFrame {
  int64_t id = 0;
  std::filesystem::path rgb, depth, meta;  // depth/meta may not exist (evaluation split)
};

// Frames of <root>/<split>/<seq>, by the rgb/%04d.{png,jpg} files, increasing id. Throws
// InputError when the folder or its rgb/ is missing, or split is not train/evaluation.
std::vector<Ho3dFrame> list_ho3d_frames(const std::filesystem::path& root, const std::string& split,
                                        const std::string& sequence);

// Sequence names of <root>/<split>, sorted.
std::vector<std::string> list_ho3d_sequences(const std::filesystem::path& root, const std::string& split);

// Decodes an HO3D depth PNG already read as 8-bit interleaved pixels (channels 3 or 4, order
// R, G, B[, A]): depth[i] = (R + 256 G) * kHo3dDepthScale metres, row-major HxW.
std::vector<float> decode_ho3d_depth(std::span<const uint8_t> pixels, int width, int height, int channels);

// diag(1, -1, -1, 1) * m: a transform into an OpenGL camera frame re-expressed in the OpenCV
// camera frame (applied on the camera side). Its own inverse.
Eigen::Matrix4d opengl_to_opencv(const Eigen::Matrix4d& cam_gl_from_x);

// Reads depth/%04d.png (8-bit RGB or RGBA) and decodes it: HxW metres, row-major.
struct Ho3dDepth {
  int width = 0, height = 0;
  std::vector<float> metres;
};
Ho3dDepth read_ho3d_depth(const std::filesystem::path& png);

struct Ho3dMeta {
  Eigen::Matrix3d cam_mat = Eigen::Matrix3d::Identity();
  Eigen::Vector3d obj_rot = Eigen::Vector3d::Zero();    // axis-angle, radians, OpenGL camera frame
  Eigen::Vector3d obj_trans = Eigen::Vector3d::Zero();  // metres, OpenGL camera frame
  std::string obj_name;                                 // YCB model name
  std::vector<double> hand_pose;                        // 48
  std::vector<double> hand_beta;                        // 10
  Eigen::Vector3d hand_trans = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector3d> hand_joints3d;           // 21 (1 in the evaluation split), OpenGL camera frame
  bool has_object_pose = false;                         // objRot and objTrans present (not None)
};

// Parses a meta pickle: camMat (3x3) is required; objRot (3 or 3x1), objTrans (3), objName,
// handPose (48), handBeta (10), handTrans (3), handJoints3D (Kx3) are read when present and
// not None. Throws InputError naming the file and key on an unexpected type or shape.
Ho3dMeta parse_ho3d_meta(std::span<const uint8_t> pickle_bytes, const std::string& source);
Ho3dMeta read_ho3d_meta(const std::filesystem::path& pkl);

// True when dir has a meta/ folder with at least one %04d.pkl (an HO3D sequence folder).
bool is_ho3d_sequence(const std::filesystem::path& dir);
// GT poses of an HO3D sequence folder (<root>/<split>/<SEQ>): one per meta/%04d.pkl with an
// object pose, world = object frame, OpenCV camera convention. InputError when none has one.
std::vector<core::FramePose> read_ho3d_gt_poses(const std::filesystem::path& sequence_dir);

// The OpenCV cam_from_obj of a frame: diag(1,-1,-1) [Rodrigues(objRot) | objTrans].
Eigen::Matrix4d ho3d_cam_from_obj(const Ho3dMeta& meta);
// The GT pose of a frame in the evaluator's form (world = object frame).
core::FramePose ho3d_gt_pose(int64_t frame, const Ho3dMeta& meta);
// <models_root>/<objName>/textured_simple.obj
std::filesystem::path ho3d_object_mesh_path(const std::filesystem::path& models_root, const std::string& obj_name);

}  // namespace host3r::eval
