#include "core/io/inspect.h"

#include <fmt/format.h>

#include <algorithm>

#include "core/io/dtype.h"
#include "core/io/exr.h"
#include "core/io/hdf5.h"
#include "core/io/image.h"
#include "core/io/mesh_io.h"
#include "core/io/npy.h"
#include "core/io/pickle.h"
#include "core/io/safetensors.h"

namespace host3r::core {
namespace {

using Out = fmt::memory_buffer;

template <typename... Args>
void line(Out& out, int indent, fmt::format_string<Args...> f, Args&&... args) {
  fmt::format_to(std::back_inserter(out), "{:{}}", "", indent * 2);
  fmt::format_to(std::back_inserter(out), f, std::forward<Args>(args)...);
  out.push_back('\n');
}

std::string stats_text(DType t, std::span<const uint8_t> bytes) {
  const ArrayStats s = array_stats(t, bytes);
  std::string text = fmt::format("  min {:.6g}  max {:.6g}  mean {:.6g}", s.min, s.max, s.mean);
  if (s.non_finite) text += fmt::format("  non-finite {}", s.non_finite);
  return text;
}

std::string array_line(const std::string& name, DType t, std::span<const int64_t> shape, std::span<const uint8_t> bytes,
                       const InspectOptions& o) {
  std::string text = fmt::format("{}  {} {}", name, dtype_name(t), shape_string(shape));
  if (o.stats && !bytes.empty()) text += stats_text(t, bytes);
  return text;
}

void inspect_safetensors(Out& out, const fs::path& path, const InspectOptions& o) {
  const auto f = SafetensorsFile::open(path);
  uint64_t total = 0;
  for (const auto& t : f.tensors()) total += t.numel();
  line(out, 0, "safetensors: {} tensors, {} parameters, header {} bytes", f.tensors().size(), total, f.header_size());
  for (const auto& [k, v] : f.metadata()) line(out, 1, "metadata {} = {}", k, v);
  int shown = 0;
  for (const auto& t : f.tensors()) {
    if (shown++ >= o.max_items) break;
    line(out, 1, "{}", array_line(t.name, t.dtype, t.shape, t.bytes, o));
  }
  if (int(f.tensors().size()) > o.max_items) line(out, 1, "... {} more", f.tensors().size() - size_t(o.max_items));
}

std::string attr_value(const h5::Node& node, const h5::AttrInfo& a) {
  if (a.is_string) return fmt::format("\"{}\"", node.attr_string(a.name));
  const bool integer = !is_float(a.dtype);
  if (a.shape.empty()) return integer ? fmt::format("{}", node.attr_i64(a.name)) : fmt::format("{:.9g}", node.attr_f64(a.name));
  if (integer) return fmt::format("[{}]", fmt::join(node.attr_i64_array(a.name), ", "));
  return fmt::format("[{:.9g}]", fmt::join(node.attr_f64_array(a.name), ", "));
}

void inspect_attrs(Out& out, int indent, const h5::Node& node) {
  for (const auto& name : node.attr_names()) {
    const auto a = node.attr_info(name);
    line(out, indent, "@{} = {}", name, a.is_string && !a.shape.empty() ? std::string("(string array)") : attr_value(node, a));
  }
}

void inspect_group(Out& out, int indent, const h5::Group& g, const InspectOptions& o) {
  inspect_attrs(out, indent, g);
  const auto children = g.children();
  int shown = 0;
  for (const auto& name : children) {
    if (shown++ >= o.max_items) {
      line(out, indent, "... {} more", children.size() - size_t(o.max_items));
      break;
    }
    switch (g.child_kind(name)) {
      case h5::ChildKind::kGroup: {
        line(out, indent, "{}/", name);
        inspect_group(out, indent + 1, g.open_group(name), o);
        break;
      }
      case h5::ChildKind::kDataset: {
        const h5::Dataset d = g.open_dataset(name);
        if (d.is_string()) {
          const auto v = d.read_strings();
          line(out, indent, "{}  string {}{}", name, shape_string(d.shape()),
               v.size() == 1 ? fmt::format("  \"{}\"", v[0]) : std::string());
        } else {
          const DType t = d.dtype();
          std::vector<uint8_t> bytes;
          if (o.stats) {
            d.check_declared(d.numel(), t);
            bytes.resize(d.numel() * dtype_size(t));
            if (!bytes.empty()) d.read_raw(t, bytes.data(), -1);
          }
          line(out, indent, "{}", array_line(name, t, d.shape(), bytes, o));
        }
        inspect_attrs(out, indent + 1, d);
        break;
      }
      case h5::ChildKind::kOther: line(out, indent, "{}  (other object)", name); break;
    }
  }
}

void inspect_hdf5(Out& out, const fs::path& path, const InspectOptions& o) {
  const h5::File f = h5::File::open(path);
  line(out, 0, "hdf5: {} bytes", fs::file_size(path));
  inspect_group(out, 1, f, o);
}

void inspect_npy(Out& out, const fs::path& path, const InspectOptions& o) {
  const auto a = read_npy(path);
  line(out, 0, "npy: {}", array_line(path.filename().string(), a.dtype, a.shape, a.data, o));
}

void inspect_npz(Out& out, const fs::path& path, const InspectOptions& o) {
  const auto f = NpzFile::open(path);
  line(out, 0, "npz: {} arrays", f.names().size());
  int shown = 0;
  for (const auto& name : f.names()) {
    if (shown++ >= o.max_items) break;
    const auto a = f.read(name);
    line(out, 1, "{}", array_line(name, a.dtype, a.shape, a.data, o));
  }
}

template <typename T>
void channel_stats(Out& out, const Image<T>& im, const std::vector<std::string>& names) {
  std::vector<uint8_t> plane(size_t(im.width) * im.height * sizeof(T));
  for (int c = 0; c < im.channels; ++c) {
    for (size_t i = 0; i < size_t(im.width) * im.height; ++i) {
      std::memcpy(plane.data() + i * sizeof(T), &im.data[i * size_t(im.channels) + size_t(c)], sizeof(T));
    }
    line(out, 1, "{}{}", c < int(names.size()) ? names[size_t(c)] : fmt::format("channel {}", c),
         stats_text(dtype_of<T>(), plane));
  }
}

void inspect_exr(Out& out, const fs::path& path, const InspectOptions& o) {
  const auto info = read_exr_info(path);
  line(out, 0, "exr: {}x{}, {} channels, {} compression", info.width, info.height, info.channels.size(), info.compression);
  for (const auto& c : info.channels) {
    std::string text = fmt::format("{}  {}", c.name, c.type);
    if (c.x_sampling != 1 || c.y_sampling != 1) text += fmt::format(" (subsampled {}x{})", c.x_sampling, c.y_sampling);
    if (o.stats && c.type == "float" && c.x_sampling == 1 && c.y_sampling == 1) {
      const auto im = read_exr(path, {c.name});
      const auto& p = im.planes[0];
      text += stats_text(DType::kF32, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(p.data()), p.size() * 4));
    }
    line(out, 1, "{}", text);
  }
}

void inspect_image(Out& out, const fs::path& path, const InspectOptions& o) {
  const auto info = read_image_info(path);
  line(out, 0, "image ({}): {}x{}, {} channels [{}], {}", info.format, info.width, info.height, info.channels,
       fmt::join(info.channel_names, ","), info.pixel_type);
  if (!o.stats) return;
  if (info.pixel_type == "uint8") channel_stats(out, read_image_u8(path), info.channel_names);
  else channel_stats(out, read_image_f32(path), info.channel_names);
}

void inspect_torch(Out& out, const fs::path& path, const InspectOptions& o) {
  const auto c = TorchCheckpoint::open(path);
  const auto& root = c.root();
  line(out, 0, "torch checkpoint: root {}", root.kind_name());
  for (const auto& [k, v] : root.entries) {
    if (!k->is(PickleNode::Kind::kString) || is_torch_tensor(*v)) continue;
    std::string value = v->kind_name();
    if (v->is(PickleNode::Kind::kInt)) value = fmt::format("{}", v->integer);
    else if (v->is(PickleNode::Kind::kFloat)) value = fmt::format("{:.9g}", v->real);
    else if (v->is(PickleNode::Kind::kString)) value = fmt::format("\"{}\"", v->text);
    else if (v->is(PickleNode::Kind::kDict)) value = fmt::format("dict of {}", v->entries.size());
    line(out, 1, "{}: {}", k->text, value);
  }
  if (!root.is(PickleNode::Kind::kDict)) return;
  const auto tensors = c.state_dict();
  uint64_t total = 0;
  for (const auto& [name, t] : tensors) total += t.numel();
  line(out, 1, "{} tensors, {} elements", tensors.size(), total);
  int shown = 0;
  for (const auto& [name, t] : tensors) {
    if (shown++ >= o.max_items) {
      line(out, 2, "... {} more", tensors.size() - size_t(o.max_items));
      break;
    }
    std::vector<uint8_t> bytes;
    if (o.stats) bytes = t.contiguous_bytes();
    line(out, 2, "{}{}", array_line(name, t.dtype, t.shape, bytes, o), t.is_contiguous() ? "" : "  (strided view)");
  }
}

void inspect_mesh(Out& out, const fs::path& path, const InspectOptions&) {
  const auto m = load_mesh(path);
  const auto b = bounds(m);
  line(out, 0, "mesh: {} vertices, {} triangles", m.num_vertices(), m.num_faces());
  line(out, 1, "normals {}  uvs {}  colors {}  texture {}", m.normals.empty() ? "no" : "yes", m.uvs.empty() ? "no" : "yes",
       m.colors.empty() ? "no" : "yes", m.texture.empty() ? std::string("none") : fmt::format("{}x{}", m.texture.width, m.texture.height));
  line(out, 1, "bounds min ({:.6g}, {:.6g}, {:.6g})  max ({:.6g}, {:.6g}, {:.6g})  extent ({:.6g}, {:.6g}, {:.6g})", b.min.x(),
       b.min.y(), b.min.z(), b.max.x(), b.max.y(), b.max.z(), b.extent().x(), b.extent().y(), b.extent().z());
}

}  // namespace

std::string inspect_file(const fs::path& path, const InspectOptions& options) {
  if (!fs::exists(path)) throw_input_error("{}: file does not exist", path.string());
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  Out out;
  line(out, 0, "{}", path.string());
  if (ext == ".safetensors") inspect_safetensors(out, path, options);
  else if (ext == ".h5" || ext == ".hdf5") inspect_hdf5(out, path, options);
  else if (ext == ".npy") inspect_npy(out, path, options);
  else if (ext == ".npz") inspect_npz(out, path, options);
  else if (ext == ".exr") inspect_exr(out, path, options);
  else if (ext == ".pth" || ext == ".pt" || ext == ".ckpt") inspect_torch(out, path, options);
  else if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff" || ext == ".bmp" || ext == ".hdr")
    inspect_image(out, path, options);
  else if (ext == ".obj" || ext == ".ply" || ext == ".stl" || ext == ".off" || ext == ".glb" || ext == ".gltf" || ext == ".fbx" || ext == ".dae")
    inspect_mesh(out, path, options);
  else
    throw_input_error("{}: unknown file type '{}' (known: .safetensors .h5 .hdf5 .npy .npz .exr .pth .pt .ckpt .png .jpg .jpeg .tif .tiff "
                      ".bmp .hdr .obj .ply .stl .off .glb .gltf .fbx .dae)", path.string(), ext);
  return fmt::to_string(out);
}

}  // namespace host3r::core
