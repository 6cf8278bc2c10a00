#pragma once
// safetensors files (https://huggingface.co/docs/safetensors): 8-byte little-endian header
// length N, N bytes of JSON {"name": {"dtype": "F32", "shape": [..], "data_offsets": [b, e]},
// "__metadata__": {"k": "v"}}, then the data buffer; offsets are relative to the buffer start.
//
// SafetensorsFile::open maps the file (read-only mmap) and validates the whole header before
// returning: length vs file size, JSON syntax, duplicate keys, every entry's fields and dtype,
// shape product * dtype size == byte span, offsets in range, spans sorted by offset are
// non-overlapping and cover the buffer exactly from 0 with no holes, metadata values are
// strings. Any violation throws core::InputError naming the file and the tensor.
// Tensor views point into the mapping and stay valid while the SafetensorsFile lives.
//
// SafetensorsWriter collects tensors and writes the file atomically (temp + rename); tensors
// are stored in insertion order, the header is padded with spaces to a multiple of 8 bytes.
// fp16/bf16 <-> f32 conversions live in core/io/dtype.h (half_to_float, float_to_bf16, ...).
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/io/dtype.h"
#include "core/io/mapped_file.h"
#include "core/util/fs.h"

namespace host3r::core {

struct TensorView {
  std::string name;
  DType dtype = DType::kF32;
  std::vector<int64_t> shape;
  std::span<const uint8_t> bytes;  // numel * dtype_size(dtype) bytes, little-endian, C order
  uint64_t numel() const { return *shape_numel(shape); }
};

class SafetensorsFile {
 public:
  static SafetensorsFile open(const fs::path& path);

  const fs::path& path() const { return map_.path(); }
  // Tensor names in buffer order.
  const std::vector<std::string>& names() const { return names_; }
  bool contains(const std::string& name) const { return index_.count(name) != 0; }
  // Throws InputError "<file>: no tensor '<name>'" when absent.
  const TensorView& tensor(const std::string& name) const;
  const std::vector<TensorView>& tensors() const { return tensors_; }
  // Converts any numeric dtype (F16/BF16 included) to float.
  std::vector<float> read_f32(const std::string& name) const;
  // As read_f32, but first checks the shape; mismatch -> InputError
  // "<file>: tensor 'x' has shape [a,b], expected [c,d]".
  std::vector<float> read_f32(const std::string& name, std::span<const int64_t> expected_shape) const;
  const std::map<std::string, std::string>& metadata() const { return metadata_; }
  size_t header_size() const { return header_size_; }

 private:
  MappedFile map_;
  size_t header_size_ = 0;
  std::vector<std::string> names_;
  std::vector<TensorView> tensors_;
  std::unordered_map<std::string, size_t> index_;
  std::map<std::string, std::string> metadata_;
};

class SafetensorsWriter {
 public:
  // Copies the bytes. bytes.size() must equal numel(shape) * dtype_size(dtype) (checked).
  void add(const std::string& name, DType dtype, std::vector<int64_t> shape, std::span<const uint8_t> bytes);
  // Keeps only the span: the caller's memory must stay alive until write() (for large models).
  void add_view(const std::string& name, DType dtype, std::vector<int64_t> shape, std::span<const uint8_t> bytes);
  template <typename T>
  void add(const std::string& name, std::vector<int64_t> shape, std::span<const T> values) {
    add(name, dtype_of<T>(), std::move(shape),
        std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(values.data()), values.size_bytes()));
  }
  // Stores float values converted to F16 or BF16.
  void add_f32_as(const std::string& name, DType half_type, std::vector<int64_t> shape, std::span<const float> values);
  void set_metadata(const std::string& key, const std::string& value) { metadata_[key] = value; }
  void write(const fs::path& path) const;
  size_t size() const { return entries_.size(); }

 private:
  struct Entry {
    std::string name;
    DType dtype;
    std::vector<int64_t> shape;
    std::vector<uint8_t> owned;
    std::span<const uint8_t> bytes;
  };
  void add_entry(Entry entry);
  std::vector<Entry> entries_;
  std::map<std::string, std::string> metadata_;
};

}  // namespace host3r::core
