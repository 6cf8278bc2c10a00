#include "core/io/safetensors.h"

#include "core/io/json.h"

#include <fcntl.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>

#include "core/util/check.h"

namespace host3r::core {
namespace {

using nlohmann::json;

// The reference implementation refuses headers above 100 MB; so do we.
constexpr uint64_t kMaxHeaderBytes = 100'000'000;

uint64_t read_u64_le(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

std::string json_type(const json& j) { return j.type_name(); }

}  // namespace

SafetensorsFile SafetensorsFile::open(const fs::path& path) {
  SafetensorsFile f;
  f.map_ = MappedFile(path);
  const std::string file = path.string();
  const auto bytes = f.map_.bytes();
  if (bytes.size() < 8) throw_input_error("{}: truncated safetensors file ({} bytes, need at least 8)", file, bytes.size());
  const uint64_t n = read_u64_le(bytes.data());
  if (n > bytes.size() - 8) {
    throw_input_error("{}: safetensors header length {} exceeds the file size {} (truncated or not safetensors)", file,
                      n, bytes.size());
  }
  if (n > kMaxHeaderBytes) throw_input_error("{}: safetensors header length {} is above the 100 MB limit", file, n);
  if (n < 2 || bytes[8] != '{') throw_input_error("{}: safetensors header does not start with '{{'", file);
  f.header_size_ = n;
  const std::string_view text(reinterpret_cast<const char*>(bytes.data() + 8), n);
  const uint64_t buffer_size = bytes.size() - 8 - n;
  const uint8_t* buffer = bytes.data() + 8 + n;

  // nlohmann keeps the last of duplicate keys silently; a callback sees every key first.
  std::string duplicate;
  std::vector<std::set<std::string>> seen;
  const auto callback = [&](int depth, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) {
      seen.emplace_back();
    } else if (event == json::parse_event_t::object_end) {
      seen.pop_back();
    } else if (event == json::parse_event_t::key && !seen.empty()) {
      const std::string key = parsed.get<std::string>();
      if (!seen.back().insert(key).second && duplicate.empty()) duplicate = depth == 1 ? key : "(nested) " + key;
    }
    return true;
  };
  const json header = parse_json(text, fmt::format("{}: safetensors header", file), kMaxJsonDepth, callback);
  if (!duplicate.empty()) throw_input_error("{}: duplicate key '{}' in the safetensors header", file, duplicate);
  if (!header.is_object()) throw_input_error("{}: safetensors header is a JSON {}, expected an object", file, json_type(header));

  struct Span {
    uint64_t begin, end;
    size_t index;
  };
  std::vector<Span> spans;
  for (const auto& [name, entry] : header.items()) {
    if (name == "__metadata__") {
      if (!entry.is_object()) throw_input_error("{}: __metadata__ is a JSON {}, expected an object", file, json_type(entry));
      for (const auto& [k, v] : entry.items()) {
        if (!v.is_string()) {
          throw_input_error("{}: __metadata__ value '{}' is a JSON {}, expected a string", file, k, json_type(v));
        }
        f.metadata_[k] = v.get<std::string>();
      }
      continue;
    }
    if (!entry.is_object()) throw_input_error("{}: tensor '{}' is a JSON {}, expected an object", file, name, json_type(entry));
    for (const auto& [k, v] : entry.items()) {
      if (k != "dtype" && k != "shape" && k != "data_offsets") {
        throw_input_error("{}: tensor '{}' has unknown field '{}' (expected dtype, shape, data_offsets)", file, name, k);
      }
    }
    if (!entry.contains("dtype") || !entry["dtype"].is_string()) {
      throw_input_error("{}: tensor '{}' has no string field 'dtype'", file, name);
    }
    const std::string dtype_str = entry["dtype"].get<std::string>();
    const auto dtype = parse_safetensors_dtype(dtype_str);
    if (!dtype) {
      throw_input_error("{}: tensor '{}' has unknown dtype '{}' (expected one of BOOL U8 I8 U16 I16 U32 I32 U64 I64 F16 BF16 F32 F64)",
                        file, name, dtype_str);
    }
    if (!entry.contains("shape") || !entry["shape"].is_array()) {
      throw_input_error("{}: tensor '{}' has no array field 'shape'", file, name);
    }
    std::vector<int64_t> shape;
    for (const auto& d : entry["shape"]) {
      if (!d.is_number_unsigned()) throw_input_error("{}: tensor '{}' has a shape entry {} that is not a non-negative integer", file, name, d.dump());
      shape.push_back(static_cast<int64_t>(d.get<uint64_t>()));
    }
    const auto& off = entry.contains("data_offsets") ? entry["data_offsets"] : json();
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned()) {
      throw_input_error("{}: tensor '{}' needs 'data_offsets' as two non-negative integers, got {}", file, name, off.dump());
    }
    const uint64_t begin = off[0].get<uint64_t>();
    const uint64_t end = off[1].get<uint64_t>();
    if (begin > end) throw_input_error("{}: tensor '{}' has data_offsets [{}, {}] with begin > end", file, name, begin, end);
    if (end > buffer_size) {
      throw_input_error("{}: tensor '{}' has data_offsets [{}, {}] past the end of the {}-byte data buffer", file, name,
                        begin, end, buffer_size);
    }
    const auto numel = shape_numel(shape);
    if (!numel || *numel > buffer_size) {
      throw_input_error("{}: tensor '{}' has shape {} that does not fit in the file", file, name, shape_string(shape));
    }
    const uint64_t expected = *numel * dtype_size(*dtype);
    if (expected != end - begin) {
      throw_input_error("{}: tensor '{}' has shape {} and dtype {} = {} bytes, but data_offsets [{}, {}] span {} bytes",
                        file, name, shape_string(shape), dtype_str, expected, begin, end, end - begin);
    }
    spans.push_back({begin, end, f.tensors_.size()});
    f.tensors_.push_back(TensorView{name, *dtype, std::move(shape), std::span<const uint8_t>(buffer + begin, end - begin)});
  }
  std::sort(spans.begin(), spans.end(), [](const Span& a, const Span& b) {
    return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
  });
  uint64_t cursor = 0;
  for (const auto& s : spans) {
    const auto& t = f.tensors_[s.index];
    if (s.begin < cursor) {
      throw_input_error("{}: tensor '{}' data_offsets [{}, {}] overlap the previous tensor (which ends at {})", file,
                        t.name, s.begin, s.end, cursor);
    }
    if (s.begin > cursor) {
      throw_input_error("{}: hole in the data buffer: bytes [{}, {}) before tensor '{}' belong to no tensor", file,
                        cursor, s.begin, t.name);
    }
    cursor = s.end;
  }
  if (cursor != buffer_size) {
    throw_input_error("{}: the data buffer has {} bytes but the tensors cover only {} (trailing bytes)", file,
                      buffer_size, cursor);
  }
  std::vector<TensorView> ordered;
  ordered.reserve(spans.size());
  for (const auto& s : spans) ordered.push_back(std::move(f.tensors_[s.index]));
  f.tensors_ = std::move(ordered);
  for (size_t i = 0; i < f.tensors_.size(); ++i) {
    f.names_.push_back(f.tensors_[i].name);
    f.index_[f.tensors_[i].name] = i;
  }
  return f;
}

const TensorView& SafetensorsFile::tensor(const std::string& name) const {
  const auto it = index_.find(name);
  if (it == index_.end()) throw_input_error("{}: no tensor '{}' ({} tensors in the file)", path().string(), name, tensors_.size());
  return tensors_[it->second];
}

std::vector<float> SafetensorsFile::read_f32(const std::string& name) const {
  const auto& t = tensor(name);
  return to_f32(t.dtype, t.bytes);
}

std::vector<float> SafetensorsFile::read_f32(const std::string& name, std::span<const int64_t> expected_shape) const {
  const auto& t = tensor(name);
  if (!std::equal(t.shape.begin(), t.shape.end(), expected_shape.begin(), expected_shape.end())) {
    throw_input_error("{}: tensor '{}' has shape {}, expected {}", path().string(), name, shape_string(t.shape),
                      shape_string(expected_shape));
  }
  return to_f32(t.dtype, t.bytes);
}

void SafetensorsWriter::add_entry(Entry entry) {
  const auto numel = shape_numel(entry.shape);
  HOST3R_CHECK_MSG(numel.has_value(), "tensor '{}': bad shape {}", entry.name, shape_string(entry.shape));
  const std::span<const uint8_t> b = entry.owned.empty() ? entry.bytes : std::span<const uint8_t>(entry.owned);
  HOST3R_CHECK_MSG(b.size() == *numel * dtype_size(entry.dtype), "tensor '{}': {} bytes for shape {} of {}",
                   entry.name, b.size(), shape_string(entry.shape), dtype_name(entry.dtype));
  HOST3R_CHECK_MSG(entry.name != "__metadata__" && !entry.name.empty(), "bad tensor name '{}'", entry.name);
  for (const auto& e : entries_) HOST3R_CHECK_MSG(e.name != entry.name, "tensor '{}' added twice", entry.name);
  entries_.push_back(std::move(entry));
}

void SafetensorsWriter::add(const std::string& name, DType dtype, std::vector<int64_t> shape,
                            std::span<const uint8_t> bytes) {
  add_entry(Entry{name, dtype, std::move(shape), std::vector<uint8_t>(bytes.begin(), bytes.end()), {}});
}

void SafetensorsWriter::add_view(const std::string& name, DType dtype, std::vector<int64_t> shape,
                                 std::span<const uint8_t> bytes) {
  add_entry(Entry{name, dtype, std::move(shape), {}, bytes});
}

void SafetensorsWriter::add_f32_as(const std::string& name, DType half_type, std::vector<int64_t> shape,
                                   std::span<const float> values) {
  HOST3R_CHECK(half_type == DType::kF16 || half_type == DType::kBF16);
  std::vector<uint8_t> bytes(values.size() * 2);
  for (size_t i = 0; i < values.size(); ++i) {
    const uint16_t h = half_type == DType::kF16 ? float_to_half(values[i]) : float_to_bf16(values[i]);
    bytes[2 * i] = uint8_t(h & 0xff);
    bytes[2 * i + 1] = uint8_t(h >> 8);
  }
  add_entry(Entry{name, half_type, std::move(shape), std::move(bytes), {}});
}

void SafetensorsWriter::write(const fs::path& path) const {
  nlohmann::ordered_json header = nlohmann::ordered_json::object();
  if (!metadata_.empty()) header["__metadata__"] = metadata_;
  uint64_t offset = 0;
  for (const auto& e : entries_) {
    const uint64_t size = (e.owned.empty() ? e.bytes : std::span<const uint8_t>(e.owned)).size();
    header[e.name] = {{"dtype", safetensors_dtype_name(e.dtype)}, {"shape", e.shape}, {"data_offsets", {offset, offset + size}}};
    offset += size;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');
  write_atomic_via(path, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw_input_error("{}: cannot create ({})", tmp.string(), std::strerror(errno));
    uint8_t len[8];
    for (int i = 0; i < 8; ++i) len[i] = uint8_t(uint64_t(text.size()) >> (8 * i));
    out.write(reinterpret_cast<const char*>(len), 8);
    out.write(text.data(), std::streamsize(text.size()));
    for (const auto& e : entries_) {
      const auto b = e.owned.empty() ? e.bytes : std::span<const uint8_t>(e.owned);
      out.write(reinterpret_cast<const char*>(b.data()), std::streamsize(b.size()));
    }
    out.flush();
    if (!out) throw_input_error("{}: write failed ({})", path.string(), std::strerror(errno));
  });
}

}  // namespace host3r::core
