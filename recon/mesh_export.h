#pragma once
// Mesh files of the reconstruction: .ply and .obj through core::save_mesh (core/io/mesh_io.h),
// .glb (binary glTF 2.0, Khronos spec 2.0) written here: one mesh, one primitive (triangles)
// with POSITION, NORMAL when present and COLOR_0 (float RGB) when coloured, uint32 indices.
// Coordinates are written as they are (metres, the input's world frame, OpenCV axes: y down);
// glTF viewers assume y up, so the scene may appear upside down. glTF colours are linear: the
// mesh's colours (the frames' sRGB pixel values, as PLY viewers expect) are linearised.
#include <filesystem>

#include "core/geometry/triangle_mesh.h"

namespace host3r::recon {

void write_glb(const std::filesystem::path& path, const core::TriangleMesh& mesh);

// Writes <stem>.ply, <stem>.obj and <stem>.glb into dir (each atomically).
void write_recon_meshes(const std::filesystem::path& dir, const core::TriangleMesh& mesh,
                        const std::string& stem = "mesh");

}  // namespace host3r::recon
