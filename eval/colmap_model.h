#pragma once
// COLMAP sparse models in text form (cameras.txt, images.txt, points3D.txt, as written by
// `colmap model_converter --output_type TXT`; format of COLMAP 3.x, see its "Output format"
// documentation) and their conversion to the evaluator's poses.
//   cameras.txt  CAMERA_ID MODEL WIDTH HEIGHT PARAMS...
//   images.txt   IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, then one line of POINTS2D
//                (possibly empty); (q, t) is cam_from_world, q = Hamilton quaternion
//   points3D.txt POINT3D_ID X Y Z R G B ERROR TRACK...
// Lines starting with '#' are comments. Units: pixels; the world is COLMAP's (arbitrary
// similarity of the scene).
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/io/pose_file.h"

namespace host3r::eval {

struct ColmapCamera {
  int64_t id = 0;
  std::string model;  // SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, ...
  int width = 0, height = 0;
  std::vector<double> params;
  // Focal lengths and principal point of the models with a known layout (InputError otherwise).
  double fx() const;
  double fy() const;
  double cx() const;
  double cy() const;
};

struct ColmapImage {
  int64_t id = 0;
  Eigen::Vector4d qvec = {1, 0, 0, 0};  // w, x, y, z
  Eigen::Vector3d tvec = Eigen::Vector3d::Zero();
  int64_t camera_id = 0;
  std::string name;
  Eigen::Matrix4d cam_from_world() const;
};

struct ColmapPoint {
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  std::array<uint8_t, 3> rgb = {0, 0, 0};
  double error = 0;
};

struct ColmapModel {
  std::map<int64_t, ColmapCamera> cameras;
  std::vector<ColmapImage> images;
  std::vector<ColmapPoint> points;
};

// Reads DIR/cameras.txt, DIR/images.txt and DIR/points3D.txt. InputError naming the file and
// line on malformed input, and for images whose camera is not in cameras.txt.
ColmapModel read_colmap_text_model(const std::filesystem::path& dir);

struct ColmapPoses {
  std::vector<core::FramePose> poses;            // world_from_cam per registered frame, increasing id
  std::map<int64_t, int64_t> camera_of;    // frame id -> COLMAP camera id
};

// Poses of the registered images; the frame id is the number in the image's file name
// (e.g. "0000000012.png" -> 12). InputError when a name holds no number or two images share one.
ColmapPoses colmap_frame_poses(const ColmapModel& model);

// Writes the points as an ASCII PLY (x y z float, red green blue uchar), atomically.
void write_points_ply(const std::filesystem::path& path, const std::vector<ColmapPoint>& points);

}  // namespace host3r::eval
