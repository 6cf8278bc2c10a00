#pragma once
// Triangle mesh files.
//
// load_mesh reads any format assimp 5.2 reads (OBJ, PLY, STL, OFF, glTF/GLB, FBX, DAE, ...):
// node transforms are baked in, polygons triangulated, identical vertices joined, points and
// lines dropped, smooth normals generated when the file has none; all sub-meshes are
// concatenated into one TriangleMesh. UVs (channel 0) and vertex colours (set 0, RGB, no
// colour-space conversion) are kept when any sub-mesh has them (missing ones are filled with
// (0,0) / white). The first diffuse (or glTF base-colour) texture found is loaded as RGB8:
// embedded textures are decoded, external ones are resolved relative to the mesh file; a
// texture file that is named but missing is an InputError naming it.
// Degenerate input (unreadable, no triangles, NaN/inf vertices, zero extent) throws
// core::InputError naming the file. Sizes that headers declare are checked against the file
// before assimp allocates them, and assimp's reading is bounded: read_budget bytes in all (each
// read or seek also costs 64; 0 means 64 x the file's size + 64 MB, far above a real import),
// past which the load fails instead of looping on malformed input.
//
// save_mesh writes by extension, atomically:
//  .ply  binary little endian: float x,y,z [nx,ny,nz] [uchar red,green,blue] [float s,t],
//        faces as "list uchar int vertex_indices"; with a texture and UVs, a PNG beside it
//        named "<stem>_texture.png" is referenced by a "comment TextureFile" line.
//  .obj  v (with r g b when coloured), vt, vn, f; with a texture and UVs also "<stem>.mtl"
//        (map_Kd) and "<stem>_texture.png".
#include "core/geometry/triangle_mesh.h"
#include "core/util/fs.h"

namespace host3r::core {

TriangleMesh load_mesh(const fs::path& path, uint64_t read_budget = 0);
void save_mesh(const fs::path& path, const TriangleMesh& mesh);

// The InputError checks load_mesh applies (faces present, indices in range, finite vertices,
// non-zero extent, per-vertex arrays sized right); `what` names the mesh in messages.
void validate_mesh(const TriangleMesh& mesh, const std::string& what);

}  // namespace host3r::core
