#include "core/io/mesh_io.h"

#include <gtest/gtest.h>

#include <cstring>
#include <limits>

#include "core/io/io_test_util.h"

namespace host3r::core {
namespace {

using testing::TempDir;
using testing::throws_input_error;

// A unit cube with per-face vertices (24), so normals, uvs and colours are per face.
TriangleMesh textured_cube() {
  TriangleMesh m;
  const Eigen::Vector3f axes[3] = {Eigen::Vector3f::UnitX(), Eigen::Vector3f::UnitY(), Eigen::Vector3f::UnitZ()};
  for (int a = 0; a < 3; ++a) {
    for (int s = -1; s <= 1; s += 2) {
      const Eigen::Vector3f n = axes[a] * float(s);
      const Eigen::Vector3f u = axes[(a + 1) % 3] * float(s), v = axes[(a + 2) % 3];
      const int base = int(m.vertices.size());
      const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
      for (const auto& c : corners) {
        m.vertices.push_back(0.5f * (n + c[0] * u + c[1] * v));
        m.normals.push_back(n);
        m.uvs.emplace_back(0.5f * (c[0] + 1) * 0.5f + 0.25f * float(s > 0), 0.5f * (c[1] + 1) / 3.0f + float(a) / 3.0f);
        m.colors.emplace_back(float(a) / 2.0f, float(s > 0), 0.2f);
      }
      m.faces.emplace_back(base, base + 1, base + 2);
      m.faces.emplace_back(base, base + 2, base + 3);
    }
  }
  m.texture.width = 8;
  m.texture.height = 4;
  for (int i = 0; i < 32; ++i) {
    m.texture.rgb.push_back(uint8_t(i * 8));
    m.texture.rgb.push_back(uint8_t(255 - i * 8));
    m.texture.rgb.push_back(uint8_t(i % 3 * 100));
  }
  return m;
}

// Every loaded vertex matches some original one (position, normal, uv, colour).
void expect_same_surface(const TriangleMesh& a, const TriangleMesh& b, bool check_colors) {
  EXPECT_EQ(a.faces.size(), b.faces.size());
  ASSERT_EQ(b.normals.size(), b.vertices.size());
  ASSERT_EQ(b.uvs.size(), b.vertices.size());
  for (size_t i = 0; i < b.vertices.size(); ++i) {
    bool found = false;
    for (size_t j = 0; j < a.vertices.size() && !found; ++j) {
      found = (a.vertices[j] - b.vertices[i]).norm() < 1e-6f && (a.normals[j] - b.normals[i]).norm() < 1e-5f &&
              (a.uvs[j] - b.uvs[i]).norm() < 1e-6f &&
              (!check_colors || (a.colors[j] - b.colors[i]).norm() < 1.0f / 255);
    }
    EXPECT_TRUE(found) << "vertex " << i << " = " << b.vertices[i].transpose();
  }
  EXPECT_EQ(b.texture.width, a.texture.width);
  EXPECT_EQ(b.texture.rgb, a.texture.rgb);
}

TEST(MeshIo, PlyAndObjRoundTripWithTexture) {
  TempDir dir("mesh");
  const auto cube = textured_cube();
  for (const std::string ext : {".ply", ".obj"}) {
    const fs::path path = dir / ("cube" + ext);
    save_mesh(path, cube);
    EXPECT_TRUE(fs::exists(dir / "cube_texture.png"));
    EXPECT_EQ(fs::exists(dir / "cube.mtl"), ext == ".obj");
    const auto back = load_mesh(path);
    EXPECT_EQ(back.vertices.size(), 24u) << ext;
    ASSERT_EQ(back.colors.size(), back.vertices.size()) << ext;
    expect_same_surface(cube, back, true);
    EXPECT_EQ(back.name, path.string());
    EXPECT_NEAR(bounds(back).extent().x(), 1.0f, 1e-6f);
  }
}

TEST(MeshIo, NormalsAreGeneratedWhenAbsent) {
  TempDir dir("mesh");
  auto cube = textured_cube();
  cube.normals.clear();
  cube.colors.clear();
  cube.uvs.clear();
  save_mesh(dir / "plain.obj", cube);
  const auto back = load_mesh(dir / "plain.obj");
  ASSERT_EQ(back.normals.size(), back.vertices.size());
  for (const auto& n : back.normals) EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);
  EXPECT_TRUE(back.uvs.empty());
  EXPECT_TRUE(back.texture.empty());
}

std::vector<uint8_t> binary_ply(const std::vector<float>& xyz, const std::vector<int>& faces) {
  std::string h = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(xyz.size() / 3) +
                  "\nproperty float x\nproperty float y\nproperty float z\nelement face " + std::to_string(faces.size() / 3) +
                  "\nproperty list uchar int vertex_indices\nend_header\n";
  std::vector<uint8_t> out(h.begin(), h.end());
  const auto* p = reinterpret_cast<const uint8_t*>(xyz.data());
  out.insert(out.end(), p, p + xyz.size() * 4);
  for (size_t f = 0; f < faces.size(); f += 3) {
    out.push_back(3);
    const auto* q = reinterpret_cast<const uint8_t*>(&faces[f]);
    out.insert(out.end(), q, q + 12);
  }
  return out;
}

TEST(MeshIo, DegenerateAndBrokenInputsAreInputErrors) {
  TempDir dir("mesh");
  const auto put = [&](const std::string& name, const std::string& text) {
    write_file_atomic(dir / name, std::string_view(text));
    return dir / name;
  };
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "none.obj"); }, {"none.obj", "does not exist"}));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(put("empty.obj", "")); }, {"empty.obj"}));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(put("garbage.ply", "ply\nformat nonsense\n\x01\x02")); }, {"garbage.ply"}));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(put("points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n")); }, {"points.obj"}));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  testing::write_bytes(dir / "nan.ply", binary_ply({0, 0, 0, 1, 0, 0, nan, 1, 0}, {0, 1, 2}));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "nan.ply"); }, {"nan.ply", "not finite"}));
  const float inf = std::numeric_limits<float>::infinity();
  testing::write_bytes(dir / "inf.ply", binary_ply({0, 0, 0, inf, 0, 0, 0, 1, 0}, {0, 1, 2}));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "inf.ply"); }, {"inf.ply", "not finite"}));
  testing::write_bytes(dir / "flat.ply", binary_ply({1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2, 3}, {0, 1, 2, 1, 2, 3}));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "flat.ply"); }, {"flat.ply"}));
  put("tex.mtl", "newmtl m\nKd 1 1 1\nmap_Kd missing_texture.png\n");
  EXPECT_TRUE(throws_input_error(
      [&] { load_mesh(put("tex.obj", "mtllib tex.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")); },
      {"tex.obj", "texture 'missing_texture.png' does not exist"}));
  TriangleMesh empty;
  EXPECT_TRUE(throws_input_error([&] { save_mesh(dir / "e.ply", empty); }, {"e.ply", "no triangles"}));
  EXPECT_TRUE(throws_input_error([&] { save_mesh(dir / "cube.stl", textured_cube()); }, {"cube.stl", "expected .ply or .obj"}));
  EXPECT_FALSE(fs::exists(dir / "e.ply"));
}

// Headers that declare far more than the file holds are refused from the file size, before
// the importer allocates what they declare (a 24-byte GLB declaring a 4 GB chunk made it clear
// 3.6 GB and keep going).
TEST(MeshIo, DeclaredSizesBeyondTheFileAreRefused) {
  TempDir dir("mesh");
  const auto u32 = [](std::vector<uint8_t>& b, uint32_t v) {
    for (int k = 0; k < 4; ++k) b.push_back(uint8_t(v >> (8 * k)));
  };
  std::vector<uint8_t> glb = {'g', 'l', 'T', 'F'};
  u32(glb, 2);
  u32(glb, 24);           // total length: the file's
  u32(glb, 0xfffffff0u);  // chunk 0 length: 4 GB
  u32(glb, 0x4e4f534a);   // "JSON"
  u32(glb, 0);
  testing::write_bytes(dir / "chunk.glb", glb);
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "chunk.glb"); },
                                 {"chunk.glb", "chunk 0", "declares 4294967280 bytes"}));
  std::vector<uint8_t> long_glb(glb.begin(), glb.begin() + 8);
  u32(long_glb, 1u << 30);
  testing::write_bytes(dir / "length.glb", long_glb);
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "length.glb"); },
                                 {"length.glb", "declares 1073741824 bytes, the file has 12"}));
  // A total length short of the first chunk does not hide it (assimp reads it regardless).
  std::vector<uint8_t> short_glb = glb;
  short_glb[8] = 8;
  testing::write_bytes(dir / "short.glb", short_glb);
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "short.glb"); },
                                 {"short.glb", "declares 8 bytes in all, fewer than its 12-byte header"}));
  std::vector<uint8_t> v1_glb(glb.begin(), glb.begin() + 4);
  u32(v1_glb, 1);
  u32(v1_glb, 24);
  u32(v1_glb, 0xfffffff0u);  // content length: 4 GB
  u32(v1_glb, 0);
  u32(v1_glb, 0);
  testing::write_bytes(dir / "v1.glb", v1_glb);
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "v1.glb"); },
                                 {"v1.glb", "(version 1) declares 4294967280 bytes of content in a file of 24"}));
  // Version 0 (no such glTF): assimp read it as glTF 1 text past its buffer's end (fuzzing).
  std::vector<uint8_t> v0_glb = v1_glb;
  v0_glb[4] = 0;
  testing::write_bytes(dir / "v0.glb", v0_glb);
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "v0.glb"); }, {"v0.glb", "version 0, expected 1 or 2"}));
  std::vector<uint8_t> stl(80, 'x');
  u32(stl, 1000000000u);
  stl.resize(84 + 50, 0);
  testing::write_bytes(dir / "many.stl", stl);
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "many.stl"); }, {"many.stl", "declares 1000000000 triangles"}));
  const std::string ply_header =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  write_file_atomic(dir / "many.ply", ply_header + std::string(64, '\0'));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "many.ply"); },
                                 {"many.ply", "declares 1000000000000 vertex elements"}));
  // Garbled property lines leave the vertices with no properties: assimp walked 10^12 of them.
  write_file_atomic(dir / "bare.ply", std::string("ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000\n"
                                                  "prope\1rty float x\nend_header\n") + std::string(24, '\0'));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "bare.ply"); },
                                 {"bare.ply", "declares 1000000000000 vertex elements with no properties"}));
  // assimp reads the PLY magic in any case and looped for ever on this header without an end.
  write_file_atomic(dir / "case.ply", std::string("pLy\nformat ascii 1.\r`len0\nelement vertex 3\nprop"));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "case.ply"); }, {"case.ply", "no end_header"}));
  // The read budget: a real file loads within its default and fails cleanly past a small one.
  save_mesh(dir / "budget.ply", textured_cube());
  EXPECT_EQ(load_mesh(dir / "budget.ply").faces.size(), textured_cube().faces.size());
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "budget.ply", 200); },
                                 {"budget.ply", "read past its budget of 200 bytes"}));
  write_file_atomic(dir / "obj.ply", std::string("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "obj.ply"); }, {"obj.ply", "not a PLY file"}));
  // OFF faces are checked against the vertices (assimp 5.2 read out of range and crashed).
  write_file_atomic(dir / "index.off", std::string("OFF\n1 1 0\n0 0 0\n3 0 1 2\n"));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "index.off"); },
                                 {"index.off:4:", "face 0 uses vertex 1, the file has 1 vertices"}));
  write_file_atomic(dir / "short.off", std::string("OFF\n3 1 0\n0 0 0\n1 0 0\n# the third vertex is missing\n"));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "short.off"); }, {"short.off", "ends at vertex 2 of 3"}));
  write_file_atomic(dir / "counts.off", std::string("OFF\n4 2 0\n0 0 0\n1 0 0\n"));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "counts.off"); },
                                 {"counts.off", "declares 4 vertices and 2 faces, more than its 22 bytes"}));
  // The keyword is a whole word: assimp reads counts glued to it ('OFF88888888888888000' took 11 GB).
  write_file_atomic(dir / "glued.off", std::string("OFF88888888888888000\n1 0 0\n0 1 0\n"));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "glued.off"); },
                                 {"glued.off:1:", "OFF keyword 'OFF88888888888888000'", "a space before the counts"}));
  write_file_atomic(dir / "dimension.off", std::string("nOFF\n3\n1 0 0\n0 0 0\n"));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "dimension.off"); },
                                 {"dimension.off", "'nOFF' declares its own vertex dimension"}));
  write_file_atomic(dir / "nul.off", std::string("OFF\n1 0 0\n0 0 0\0 9\n", 18));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "nul.off"); }, {"nul.off", "NUL byte at offset 15"}));
  // assimp offers a file its extension's importer declines to every importer that recognises the
  // content: OFF text under another extension is checked as OFF (a .glb holding one crashed
  // assimp's OFF reader), and a .glb must be binary glTF.
  for (const char* name : {"index.stl", "index.obj", "index.dat"}) {
    write_file_atomic(dir / name, std::string("off\n1 1 0\n0 0 0\n3 0 1 2\n"));
    EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / name); },
                                   {name, ":4:", "face 0 uses vertex 1, the file has 1 vertices"}));
  }
  write_file_atomic(dir / "off.glb", std::string("OFF\n1 1 0\n0 0 0\n3 0 1 2\n"));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "off.glb"); }, {"off.glb", "not a binary glTF file"}));
  write_file_atomic(dir / "cut.glb", std::string("glTF\2"));
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "cut.glb"); }, {"cut.glb", "of 5 bytes, shorter than its 12-byte header"}));
  fs::create_directories(dir / "folder.obj");
  EXPECT_TRUE(throws_input_error([&] { load_mesh(dir / "folder.obj"); }, {"folder.obj", "not a regular file"}));
  // The checks pass real files of every format they look at.
  std::vector<uint8_t> one(80, 'x');
  u32(one, 1);
  const float tri[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0};  // normal, then three vertices
  for (const float f : tri) {
    uint32_t bits;
    std::memcpy(&bits, &f, 4);
    u32(one, bits);
  }
  one.push_back(0);
  one.push_back(0);
  testing::write_bytes(dir / "one.stl", one);
  EXPECT_EQ(load_mesh(dir / "one.stl").faces.size(), 1u);
  std::memcpy(one.data(), "off the shelf", 13);  // a binary STL's header is free text
  testing::write_bytes(dir / "off_header.stl", one);
  EXPECT_EQ(load_mesh(dir / "off_header.stl").faces.size(), 1u);
  write_file_atomic(dir / "tetra.off",
                    std::string("OFF # a comment\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n3 0 1 3\n3 0 2 3\n"
                                "3 1 2 3 255 0 0\n"));
  EXPECT_EQ(load_mesh(dir / "tetra.off").faces.size(), 4u);
  write_file_atomic(dir / "colour.off",  // prefixed keywords (colours per vertex) stay readable
                    std::string("COFF\n3 1 0\n0 0 0 1 0 0 1\n1 0 0 0 1 0 1\n0 1 0 0 0 1 1\n3 0 1 2\n"));
  EXPECT_EQ(load_mesh(dir / "colour.off").faces.size(), 1u);
  fs::copy_file(dir / "tetra.off", dir / "tetra.txt");  // found by its content
  EXPECT_EQ(load_mesh(dir / "tetra.txt").faces.size(), 4u);
  const TriangleMesh cube = textured_cube();
  save_mesh(dir / "cube.ply", cube);
  EXPECT_EQ(load_mesh(dir / "cube.ply").faces.size(), cube.faces.size());
}

}  // namespace
}  // namespace host3r::core
