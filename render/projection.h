#pragma once
// The OpenGL clip transform that reproduces OpenCV pinhole intrinsics exactly.
//
// Camera convention (shared/design/ARCHITECTURE.md): x right, y down, z forward; pixel (u, v)
// has its centre at the integer coordinates (u, v); K = [[fx, 0, cx], [0, fy, cy], [0, 0, 1]];
// a camera-frame point X projects to u = fx X/Z + cx, v = fy Y/Z + cy.
//
// OpenGL rasterises at window coordinates (i + 0.5, j + 0.5). The clip transform below maps
// pixel u to window x = u + 0.5 and pixel v to window y = v + 0.5 (no sign flip), so that
// glReadPixels' row 0 (window y in [0, 1)) is image row v = 0, the top row. The y axis of the
// window is therefore mirrored with respect to OpenGL's usual "y up", which reverses the
// on-screen winding: faces counter-clockwise from outside appear clockwise (glFrontFace(GL_CW)).
//
// Depth uses reversed Z with glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE): window depth is 1 at
// `near` and 0 at `far` (depth test GL_GREATER, clear 0). With a float32 depth buffer this keeps
// near-uniform relative precision over the whole range (Reed 2015, "Depth precision visualized").
#include <Eigen/Core>

#include "core/geometry/camera.h"

#include <utility>

namespace host3r::render {

// Intrinsics are core::PinholeCamera (core/geometry/camera.h): fx, fy, cx, cy in pixels and
// the image size.
using Intrinsics = core::PinholeCamera;

// Clip-from-camera matrix (column vector convention, clip = P * [X Y Z 1]^T) for reversed-Z,
// zero-to-one depth: x_ndc = 2 (u + 0.5) / width - 1, y_ndc = 2 (v + 0.5) / height - 1,
// z_ndc = near (far - Z) / (Z (far - near)), w_clip = Z. Requires 0 < near < far.
Eigen::Matrix4d clip_from_camera(const Intrinsics& intrinsics, double near, double far);

// Near/far planes (metres) that enclose the given camera-frame depth range [z_min, z_max] of
// the scene's bounds with a small margin. Where the scene reaches behind the camera
// (z_min <= min_near) near becomes min_near. Returns {0, 0} when z_max <= 0 (nothing in front).
std::pair<double, double> near_far_from_depth_range(double z_min, double z_max, double min_near);

}  // namespace host3r::render
