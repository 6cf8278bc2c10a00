#include "core/io/mesh_io.h"

// triangle_mesh.h calls cross() but includes only Eigen/Core; the definition lives here.
#include <Eigen/Geometry>

#include <assimp/DefaultIOSystem.h>
#include <assimp/IOStream.hpp>
#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cctype>
#include <cstring>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>

#include "core/io/image.h"
#include "core/util/check.h"

namespace host3r::core {
namespace {

TextureImage to_texture(const ImageU8& image) {
  TextureImage t;
  t.width = image.width;
  t.height = image.height;
  t.rgb = image.data;
  return t;
}

TextureImage decode_embedded(const aiTexture* tex, const std::string& file) {
  if (tex->mHeight == 0) {
    // Compressed bytes (PNG/JPEG...): OIIO opens files by name, so decode via a temp file.
    static std::atomic<int> counter{0};
    std::string hint = tex->achFormatHint;
    if (hint.empty()) hint = "png";
    const fs::path tmp = fs::temp_directory_path() /
                         fmt::format("host3r_tex_{}_{}.{}", ::getpid(), counter++, hint);
    write_file_atomic(tmp, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(tex->pcData), tex->mWidth));
    try {
      TextureImage t = to_texture(read_image_u8(tmp, 3));
      fs::remove(tmp);
      return t;
    } catch (const InputError& e) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw_input_error("{}: cannot decode the embedded texture ({})", file, e.what());
    }
  }
  TextureImage t;
  t.width = int(tex->mWidth);
  t.height = int(tex->mHeight);
  t.rgb.resize(size_t(t.width) * t.height * 3);
  for (size_t i = 0; i < size_t(t.width) * t.height; ++i) {
    t.rgb[3 * i] = tex->pcData[i].r;
    t.rgb[3 * i + 1] = tex->pcData[i].g;
    t.rgb[3 * i + 2] = tex->pcData[i].b;
  }
  return t;
}

TextureImage load_first_texture(const aiScene* scene, const fs::path& path) {
  const std::string file = path.string();
  for (unsigned m = 0; m < scene->mNumMaterials; ++m) {
    const aiMaterial* mat = scene->mMaterials[m];
    for (const aiTextureType type : {aiTextureType_DIFFUSE, aiTextureType_BASE_COLOR}) {
      if (mat->GetTextureCount(type) == 0) continue;
      aiString name;
      if (mat->GetTexture(type, 0, &name) != AI_SUCCESS) continue;
      if (const aiTexture* embedded = scene->GetEmbeddedTexture(name.C_Str())) return decode_embedded(embedded, file);
      std::string rel = name.C_Str();
      std::replace(rel.begin(), rel.end(), '\\', '/');
      const fs::path tex_path = path.parent_path() / rel;
      if (!fs::exists(tex_path)) {
        throw_input_error("{}: texture '{}' does not exist (looked for {})", file, name.C_Str(), tex_path.string());
      }
      return to_texture(read_image_u8(tex_path, 3));
    }
  }
  return {};
}

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

// PLY: every element's declared count times the fewest bytes one element can take (binary: its
// fixed-size properties plus each list's count; ASCII: two characters per property) must fit in
// the bytes after the header.
void check_ply_counts(std::ifstream& in, uint64_t size, const std::string& file) {
  in.clear();
  in.seekg(0);
  std::string line;
  bool binary = false;
  struct Element {
    std::string name;
    uint64_t count = 0;
    uint64_t min_bytes = 0;
    uint64_t properties = 0;
  };
  std::vector<Element> elements;
  const auto scalar_size = [&](const std::string& type) -> uint64_t {
    if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
    if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
    if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" || type == "float32")
      return 4;
    if (type == "double" || type == "float64") return 8;
    throw_input_error("{}: PLY header names unknown property type '{}'", file, type);
  };
  for (int n = 0; std::getline(in, line); ++n) {
    if (n > 10000) throw_input_error("{}: PLY header has no end_header within 10000 lines", file);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "format") {
      std::string format;
      words >> format;
      binary = format != "ascii";
    } else if (key == "element") {
      Element e;
      std::string count;
      words >> e.name >> count;
      if (count.empty() || count.find_first_not_of("0123456789") != std::string::npos || count.size() > 19)
        throw_input_error("{}: PLY element '{}' has count '{}', expected a non-negative integer", file, e.name, count);
      e.count = std::stoull(count);
      elements.push_back(e);
    } else if (key == "property" && !elements.empty()) {
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type;
        words >> count_type;
        elements.back().min_bytes += scalar_size(count_type);
      } else {
        elements.back().min_bytes += scalar_size(type);
      }
      ++elements.back().properties;
    } else if (key == "end_header") {
      const uint64_t header = uint64_t(in.tellg());
      const uint64_t body = size > header ? size - header : 0;
      uint64_t need = 0;
      for (const Element& e : elements) {
        const uint64_t per = binary ? e.min_bytes : 2 * e.properties;
        // An element with no property the check recognises takes no bytes, and assimp walks its
        // count all the same: a 154-byte file declaring 10^12 such vertices hung it. Such a count
        // may not exceed the bytes after the header (real files have none of these).
        if (per == 0 && e.count > body)
          throw_input_error("{}: PLY header declares {} {} elements with no properties, more than the {} bytes after its "
                            "header", file, e.count, e.name, body);
        if (per != 0 && e.count > (body - std::min(need, body)) / per + 1)
          throw_input_error("{}: PLY header declares {} {} elements (at least {} bytes each), the file has {} bytes after "
                            "its header", file, e.count, e.name, per, body);
        need += per * e.count;
      }
      return;
    }
  }
  throw_input_error("{}: PLY header has no end_header", file);
}

// OFF (text): assimp 5.2 reads face indices without a range check (a 92-byte file with an index
// past its one vertex crashed host3r), so the whole file is checked here: the header's counts,
// then every face's vertex count and indices against the vertices declared.
void check_off(const fs::path& path, uint64_t size, const std::string& file) {
  const std::string text = read_file_text(path);
  // assimp reads C strings: a NUL ends its view of the file where this check would read on.
  if (const size_t nul = text.find('\0'); nul != std::string::npos)
    throw_input_error("{}: OFF file has a NUL byte at offset {} (expected text)", file, nul);
  std::istringstream lines(text);
  std::string line;
  long line_no = 0;
  // Next line with content (comments after '#' dropped), split into words.
  const auto next = [&](std::vector<std::string>& words) {
    while (std::getline(lines, line)) {
      ++line_no;
      const size_t hash = line.find('#');
      if (hash != std::string::npos) line.resize(hash);
      std::istringstream w(line);
      words.clear();
      for (std::string t; w >> t;) words.push_back(t);
      if (!words.empty()) return true;
    }
    return false;
  };
  const auto integer = [&](const std::string& w, const char* what) -> uint64_t {
    if (w.empty() || w.size() > 18 || w.find_first_not_of("0123456789") != std::string::npos)
      throw_input_error("{}:{}: OFF {} '{}', expected a non-negative integer", file, line_no, what, w);
    return std::stoull(w);
  };
  std::vector<std::string> words;
  const std::string keyword = next(words) ? words[0] : std::string();
  // The keyword is a whole word: assimp reads the counts straight after the letters OFF, so
  // 'OFF88888888888888000' declared 8.9e16 vertices to it and a word this check did not count
  // (assimp then allocated 11 GB; tests/fuzz: mesh target, CI run of 2026-12-25).
  if (keyword.size() >= 4 && keyword.compare(keyword.size() - 4, 4, "nOFF") == 0)
    throw_input_error("{}: OFF keyword '{}' declares its own vertex dimension, which is not supported", file, keyword);
  std::string upper = keyword;
  std::transform(upper.begin(), upper.end(), upper.begin(), [](unsigned char c) { return char(std::toupper(c)); });
  static const std::regex kKeyword("(ST)?C?N?4?OFF");
  if (!std::regex_match(upper, kKeyword)) {
    if (upper.find("OFF") == std::string::npos)
      throw_input_error("{}: not an OFF file (no OFF keyword on the first line)", file);
    throw_input_error("{}:{}: OFF keyword '{}', expected OFF with its prefixes (ST, C, N, 4) and a space before the "
                      "counts", file, line_no, keyword.size() > 40 ? keyword.substr(0, 40) + "..." : keyword);
  }
  if (words.size() > 1 && words[1] == "BINARY") throw_input_error("{}: binary OFF is not supported", file);
  words.erase(words.begin());
  if (words.empty() && !next(words)) throw_input_error("{}: OFF file ends before its counts", file);
  if (words.size() < 2) throw_input_error("{}:{}: OFF counts line has {} values, expected 'vertices faces [edges]'",
                                          file, line_no, words.size());
  const uint64_t vertices = integer(words[0], "vertex count"), faces = integer(words[1], "face count");
  if (vertices > size / 6 || faces > size / 6)
    throw_input_error("{}: OFF header declares {} vertices and {} faces, more than its {} bytes can hold", file,
                      vertices, faces, size);
  for (uint64_t v = 0; v < vertices; ++v) {
    if (!next(words)) throw_input_error("{}: OFF file ends at vertex {} of {}", file, v, vertices);
    if (words.size() < 3) throw_input_error("{}:{}: OFF vertex {} has {} values, expected x y z", file, line_no, v,
                                            words.size());
  }
  for (uint64_t f = 0; f < faces; ++f) {
    if (!next(words)) throw_input_error("{}: OFF file ends at face {} of {}", file, f, faces);
    const uint64_t k = integer(words[0], "face size");
    if (k < 1 || words.size() < k + 1)
      throw_input_error("{}:{}: OFF face {} declares {} vertices and lists {}", file, line_no, f, k, words.size() - 1);
    for (uint64_t i = 1; i <= k; ++i)
      if (integer(words[i], "vertex index") >= vertices)
        throw_input_error("{}:{}: OFF face {} uses vertex {}, the file has {} vertices", file, line_no, f, words[i],
                          vertices);
  }
}

// Sizes that binary mesh formats declare up front, checked against the file's size before
// assimp sees the file: assimp allocates (and clears) what a header declares, so a 24-byte GLB
// declaring a 4 GB chunk, or an STL / PLY declaring 10^9 triangles, would take gigabytes
// before it found the data missing. Returns the file's size.
uint64_t check_declared_sizes(const fs::path& path, const std::string& file) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw_input_error("{}: is not a regular file (expected a mesh file)", file);
  const uint64_t size = fs::file_size(path, ec);
  if (ec) throw_input_error("{}: cannot read the file size ({})", file, ec.message());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw_input_error("{}: cannot open", file);
  const auto read_u32 = [&](uint64_t offset) -> std::optional<uint32_t> {
    if (offset + 4 > size) return std::nullopt;
    uint8_t b[4];
    in.seekg(std::streamoff(offset));
    if (!in.read(reinterpret_cast<char*>(b), 4)) return std::nullopt;
    return uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24;
  };
  char magic[5] = {};
  in.read(magic, 5);
  const std::string ext = lower_extension(path);
  const auto starts_with = [&](const char* word) {  // case-insensitive, as assimp's content detection
    for (int i = 0; i < 3; ++i)
      if (uint64_t(i) >= size || std::tolower(static_cast<unsigned char>(magic[i])) != word[i]) return false;
    return true;
  };
  const bool ply_magic = starts_with("ply"), off_magic = starts_with("off");
  const bool gltf_magic = size >= 4 && std::memcmp(magic, "glTF", 4) == 0;
  // When the importer the extension names declines a file, assimp offers it to every importer that
  // recognises its content: a .glb holding OFF text reached assimp's OFF reader unchecked (and
  // crashed it). So a .glb must be binary glTF, and text that starts like OFF is checked as OFF
  // whatever its extension (unless it is an exactly sized binary STL, whose header is free text).
  bool binary_stl = false;
  if (ext == ".glb" && !gltf_magic)
    throw_input_error("{}: not a binary glTF file (it does not start with 'glTF')", file);
  if (ext == ".glb" && size < 12)
    throw_input_error("{}: binary glTF file of {} bytes, shorter than its 12-byte header", file, size);
  if (size >= 12 && gltf_magic) {
    // Binary glTF: 12-byte header (magic, version, total length), then chunks (length, type, data).
    const uint32_t version = *read_u32(4), length = *read_u32(8);
    if (length > size)
      throw_input_error("{}: binary glTF header declares {} bytes, the file has {}", file, length, size);
    // Only versions 1 and 2 exist: assimp took a 'glTF' header of version 0 as glTF 1 text and ran
    // strlen past the end of its unterminated buffer (tests/fuzz: mesh target, 2026-12-25).
    if (version != 1 && version != 2)
      throw_input_error("{}: binary glTF header declares version {}, expected 1 or 2", file, version);
    // assimp reads the first chunk (and allocates what it declares) whatever the total length says:
    // a header declaring 8 bytes in all, then a 4 GB JSON chunk, took 4 GB. So a binary glTF must
    // have room for at least one chunk (v2) or its content header (v1), and those are checked too.
    if (version == 2) {
      if (length < 20)
        throw_input_error("{}: binary glTF header declares {} bytes in all, fewer than its 12-byte header and one "
                          "8-byte chunk header", file, length);
      uint64_t at = 12;
      for (int chunk = 0; at < length; ++chunk) {
        const auto chunk_length = read_u32(at);
        if (!chunk_length || at + 8 + uint64_t(*chunk_length) > length)
          throw_input_error("{}: binary glTF chunk {} at byte {} declares {} bytes, past the file's {} bytes", file, chunk,
                            at, chunk_length ? std::to_string(*chunk_length) : std::string("(truncated)"), length);
        at += 8 + uint64_t(*chunk_length);
      }
    } else if (version == 1) {
      // glTF 1 binary: the header goes on with the JSON content's length and format (20 bytes).
      const auto content_length = read_u32(12);
      if (length < 20 || !content_length || 20 + uint64_t(*content_length) > length)
        throw_input_error("{}: binary glTF (version 1) declares {} bytes of content in a file of {} bytes", file,
                          content_length ? std::to_string(*content_length) : std::string("(truncated)"), length);
    }
  } else if (ext == ".stl" && size >= 84 && std::memcmp(magic, "solid", 5) != 0) {
    // Binary STL: 80-byte header, triangle count, 50 bytes per triangle.
    const uint64_t triangles = *read_u32(80);
    if (84 + 50 * triangles > size)
      throw_input_error("{}: binary STL declares {} triangles ({} bytes), the file has {}", file, triangles,
                        84 + 50 * triangles, size);
    binary_stl = 84 + 50 * triangles == size;
  } else if (ext == ".ply" || ply_magic) {
    // assimp takes the magic in any case ("pLy") and, without an end_header, loops for ever
    // (a 47-byte file hung host3r), so every file it may read as PLY has its header checked.
    if (!ply_magic) throw_input_error("{}: not a PLY file (it does not start with 'ply')", file);
    check_ply_counts(in, size, file);
  }
  if ((ext == ".off" || off_magic) && !binary_stl && !ply_magic) check_off(path, size, file);
  return size;
}

// Bounded reading for assimp: its streaming PLY reader looped on a truncated header, re-seeking
// and re-reading the end of the file for ever, and nothing outside the importer can stop it.
// Every stream the importer opens charges each Read and Seek (kReadCallCost plus the bytes read)
// against one budget per load (load_mesh's read_budget; by default kReadFactor times the file's
// size plus kReadSlack, far above what a real import reads: each byte once or twice). Past it,
// the stream throws; assimp's importer boundary turns that into a failed import with the message.
constexpr uint64_t kReadFactor = 64, kReadSlack = uint64_t(64) << 20, kReadCallCost = 64;

class BudgetIOStream final : public Assimp::IOStream {
 public:
  BudgetIOStream(Assimp::IOStream* inner, uint64_t& left, uint64_t budget)
      : inner_(inner), left_(left), budget_(budget) {}
  ~BudgetIOStream() override { delete inner_; }
  size_t Read(void* buffer, size_t size, size_t count) override {
    const size_t n = inner_->Read(buffer, size, count);
    charge(kReadCallCost + uint64_t(n) * size);
    return n;
  }
  size_t Write(const void* buffer, size_t size, size_t count) override { return inner_->Write(buffer, size, count); }
  aiReturn Seek(size_t offset, aiOrigin origin) override {
    charge(kReadCallCost);
    return inner_->Seek(offset, origin);
  }
  size_t Tell() const override { return inner_->Tell(); }
  size_t FileSize() const override { return inner_->FileSize(); }
  void Flush() override { inner_->Flush(); }

 private:
  void charge(uint64_t cost) {
    if (cost > left_)
      throw std::runtime_error(fmt::format("the importer read past its budget of {} bytes (a loop on malformed "
                                           "input?)", budget_));
    left_ -= cost;
  }

  Assimp::IOStream* inner_;
  uint64_t& left_;
  uint64_t budget_;
};

class BudgetIOSystem final : public Assimp::DefaultIOSystem {
 public:
  explicit BudgetIOSystem(uint64_t budget) : left_(budget), budget_(budget) {}
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    Assimp::IOStream* inner = Assimp::DefaultIOSystem::Open(file, mode);
    return inner == nullptr ? nullptr : new BudgetIOStream(inner, left_, budget_);
  }
  void Close(Assimp::IOStream* stream) override { delete stream; }

 private:
  uint64_t left_, budget_;
};

}  // namespace

void validate_mesh(const TriangleMesh& mesh, const std::string& what) {
  if (mesh.faces.empty()) throw_input_error("{}: mesh has no triangles", what);
  if (mesh.vertices.empty()) throw_input_error("{}: mesh has no vertices", what);
  const int n = int(mesh.vertices.size());
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      throw_input_error("{}: vertex {} is not finite ({}, {}, {})", what, i, mesh.vertices[i].x(), mesh.vertices[i].y(),
                        mesh.vertices[i].z());
    }
  }
  for (size_t i = 0; i < mesh.faces.size(); ++i) {
    const auto& f = mesh.faces[i];
    if (f.minCoeff() < 0 || f.maxCoeff() >= n) {
      throw_input_error("{}: face {} has vertex indices ({}, {}, {}) outside [0, {})", what, i, f[0], f[1], f[2], n);
    }
  }
  const auto box = bounds(mesh);
  if (!(box.extent().maxCoeff() > 0)) throw_input_error("{}: mesh has zero extent (all vertices coincide)", what);
  const auto check_size = [&](size_t size, const char* name) {
    if (size != 0 && size != mesh.vertices.size()) {
      throw_input_error("{}: mesh has {} {} for {} vertices", what, size, name, mesh.vertices.size());
    }
  };
  check_size(mesh.normals.size(), "normals");
  check_size(mesh.uvs.size(), "uvs");
  check_size(mesh.colors.size(), "colors");
  if (!mesh.texture.empty() && mesh.texture.rgb.size() != size_t(mesh.texture.width) * mesh.texture.height * 3) {
    throw_input_error("{}: texture has {} bytes for {}x{} RGB", what, mesh.texture.rgb.size(), mesh.texture.width,
                      mesh.texture.height);
  }
}

TriangleMesh load_mesh(const fs::path& path, uint64_t read_budget) {
  const std::string file = path.string();
  if (!fs::exists(path)) throw_input_error("{}: mesh file does not exist", file);
  const uint64_t size = check_declared_sizes(path, file);
  Assimp::Importer importer;
  if (read_budget == 0) read_budget = kReadFactor * size + kReadSlack;
  importer.SetIOHandler(new BudgetIOSystem(read_budget));  // the importer owns it
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals |
                         aiProcess_PreTransformVertices | aiProcess_SortByPType | aiProcess_ValidateDataStructure;
  // Check the raw vertices before post-processing: vertex joining silently drops NaNs.
  const aiScene* scene = importer.ReadFile(file, 0);
  if (scene == nullptr) throw_input_error("{}: cannot load mesh ({})", file, importer.GetErrorString());
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      const aiVector3D& p = am->mVertices[v];
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
        throw_input_error("{}: vertex {} of mesh {} is not finite ({}, {}, {})", file, v, m, p.x, p.y, p.z);
      }
    }
  }
  scene = importer.ApplyPostProcessing(flags);
  if (scene == nullptr) throw_input_error("{}: cannot process mesh ({})", file, importer.GetErrorString());
  if (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) throw_input_error("{}: mesh file is incomplete", file);

  bool any_uv = false, any_color = false;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    any_uv = any_uv || scene->mMeshes[m]->HasTextureCoords(0);
    any_color = any_color || scene->mMeshes[m]->HasVertexColors(0);
  }
  TriangleMesh mesh;
  mesh.name = file;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* am = scene->mMeshes[m];
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
    const int base = int(mesh.vertices.size());
    for (unsigned v = 0; v < am->mNumVertices; ++v) {
      mesh.vertices.emplace_back(am->mVertices[v].x, am->mVertices[v].y, am->mVertices[v].z);
      if (am->HasNormals()) mesh.normals.emplace_back(am->mNormals[v].x, am->mNormals[v].y, am->mNormals[v].z);
      else mesh.normals.emplace_back(0.f, 0.f, 0.f);
      if (any_uv) {
        if (am->HasTextureCoords(0)) mesh.uvs.emplace_back(am->mTextureCoords[0][v].x, am->mTextureCoords[0][v].y);
        else mesh.uvs.emplace_back(0.f, 0.f);
      }
      if (any_color) {
        if (am->HasVertexColors(0)) mesh.colors.emplace_back(am->mColors[0][v].r, am->mColors[0][v].g, am->mColors[0][v].b);
        else mesh.colors.emplace_back(1.f, 1.f, 1.f);
      }
    }
    for (unsigned f = 0; f < am->mNumFaces; ++f) {
      const aiFace& face = am->mFaces[f];
      if (face.mNumIndices != 3) continue;
      mesh.faces.emplace_back(base + int(face.mIndices[0]), base + int(face.mIndices[1]), base + int(face.mIndices[2]));
    }
  }
  validate_mesh(mesh, file);
  bool normals_ok = true;
  for (auto& n : mesh.normals) {
    const float len = n.norm();
    if (!(len > 0) || !std::isfinite(len)) {
      normals_ok = false;
      break;
    }
    n /= len;
  }
  if (!normals_ok) compute_vertex_normals(mesh);
  mesh.texture = load_first_texture(scene, path);
  return mesh;
}

namespace {

void put_f32(std::vector<uint8_t>& out, float v) {
  uint8_t b[4];
  std::memcpy(b, &v, 4);
  out.insert(out.end(), b, b + 4);
}

uint8_t to_u8(float c) { return uint8_t(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f)); }

void write_texture(const fs::path& path, const TextureImage& t) {
  ImageU8 image(t.width, t.height, 3);
  image.data = t.rgb;
  write_image(path, image);
}

void save_ply(const fs::path& path, const TriangleMesh& mesh, const std::string& texture_name) {
  const bool normals = !mesh.normals.empty(), colors = !mesh.colors.empty(), uvs = !mesh.uvs.empty();
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by host3r\n";
  if (!texture_name.empty()) header += "comment TextureFile " + texture_name + "\n";
  header += fmt::format("element vertex {}\nproperty float x\nproperty float y\nproperty float z\n", mesh.vertices.size());
  if (normals) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (colors) header += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  if (uvs) header += "property float s\nproperty float t\n";
  header += fmt::format("element face {}\nproperty list uchar int vertex_indices\nend_header\n", mesh.faces.size());
  std::vector<uint8_t> out(header.begin(), header.end());
  out.reserve(out.size() + mesh.vertices.size() * 36 + mesh.faces.size() * 13);
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) put_f32(out, mesh.vertices[i][k]);
    if (normals) for (int k = 0; k < 3; ++k) put_f32(out, mesh.normals[i][k]);
    if (colors) for (int k = 0; k < 3; ++k) out.push_back(to_u8(mesh.colors[i][k]));
    if (uvs) for (int k = 0; k < 2; ++k) put_f32(out, mesh.uvs[i][k]);
  }
  for (const auto& f : mesh.faces) {
    out.push_back(3);
    for (int k = 0; k < 3; ++k) {
      const int32_t idx = f[k];
      uint8_t b[4];
      std::memcpy(b, &idx, 4);
      out.insert(out.end(), b, b + 4);
    }
  }
  write_file_atomic(path, out);
}

void save_obj(const fs::path& path, const TriangleMesh& mesh, const std::string& mtl_name) {
  const bool normals = !mesh.normals.empty(), colors = !mesh.colors.empty(), uvs = !mesh.uvs.empty();
  fmt::memory_buffer b;
  fmt::format_to(std::back_inserter(b), "# written by host3r: {} vertices, {} faces\n", mesh.vertices.size(), mesh.faces.size());
  if (!mtl_name.empty()) fmt::format_to(std::back_inserter(b), "mtllib {}\nusemtl material0\n", mtl_name);
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    const auto& v = mesh.vertices[i];
    if (colors) {
      const auto& c = mesh.colors[i];
      fmt::format_to(std::back_inserter(b), "v {} {} {} {} {} {}\n", v.x(), v.y(), v.z(), c.x(), c.y(), c.z());
    } else {
      fmt::format_to(std::back_inserter(b), "v {} {} {}\n", v.x(), v.y(), v.z());
    }
  }
  if (uvs) for (const auto& t : mesh.uvs) fmt::format_to(std::back_inserter(b), "vt {} {}\n", t.x(), t.y());
  if (normals) for (const auto& n : mesh.normals) fmt::format_to(std::back_inserter(b), "vn {} {} {}\n", n.x(), n.y(), n.z());
  for (const auto& f : mesh.faces) {
    b.push_back('f');
    for (int k = 0; k < 3; ++k) {
      const int i = f[k] + 1;
      if (uvs && normals) fmt::format_to(std::back_inserter(b), " {}/{}/{}", i, i, i);
      else if (uvs) fmt::format_to(std::back_inserter(b), " {}/{}", i, i);
      else if (normals) fmt::format_to(std::back_inserter(b), " {}//{}", i, i);
      else fmt::format_to(std::back_inserter(b), " {}", i);
    }
    b.push_back('\n');
  }
  write_file_atomic(path, std::string_view(b.data(), b.size()));
}

}  // namespace

void save_mesh(const fs::path& path, const TriangleMesh& mesh) {
  validate_mesh(mesh, mesh.name.empty() ? path.string() : mesh.name);
  const std::string ext = lower_extension(path);
  const bool textured = !mesh.texture.empty() && !mesh.uvs.empty();
  const std::string stem = path.stem().string();
  const std::string texture_name = textured ? stem + "_texture.png" : "";
  if (ext == ".ply") {
    if (textured) write_texture(path.parent_path() / texture_name, mesh.texture);
    save_ply(path, mesh, texture_name);
  } else if (ext == ".obj") {
    std::string mtl_name;
    if (textured) {
      write_texture(path.parent_path() / texture_name, mesh.texture);
      mtl_name = stem + ".mtl";
      write_file_atomic(path.parent_path() / mtl_name,
                        std::string_view(fmt::format("newmtl material0\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd {}\n", texture_name)));
    }
    save_obj(path, mesh, mtl_name);
  } else {
    throw_input_error("{}: cannot write meshes with extension '{}' (expected .ply or .obj)", path.string(), ext);
  }
}

}  // namespace host3r::core
