#pragma once
// NumPy .npy arrays (format versions 1.0, 2.0, 3.0) and .npz archives of them.
// https://numpy.org/doc/stable/reference/generated/numpy.lib.format.html
//
// Reading: dtypes b1, u1/i1, u2/i2, u4/i4, u8/i8, f2, f4, f8 with '<', '|', '=' or '>' byte
// order (big-endian data is byte-swapped to little-endian). fortran_order True arrays are
// transposed into C order on read, so NpyArray::data is always C order. Structured, object,
// string and complex dtypes are rejected. The data size must match the shape exactly.
// Errors are core::InputError naming the source ("a.npy" or "a.npz:name") and the problem.
// Writing: version 1.0 headers (2.0 when the header exceeds 65535 bytes), data aligned to 64
// bytes, '<' byte order, C order; atomic. .npz writing deflates entries by default.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/io/dtype.h"
#include "core/io/zip.h"
#include "core/util/check.h"
#include "core/util/fs.h"

namespace host3r::core {

struct NpyArray {
  DType dtype = DType::kF32;
  std::vector<int64_t> shape;
  std::vector<uint8_t> data;  // little-endian, C order
  std::string source;         // for messages

  uint64_t numel() const { return *shape_numel(shape); }
  // Typed copy; the stored dtype must be exactly T's, else InputError naming source.
  template <typename T>
  std::vector<T> as() const {
    if (dtype != dtype_of<T>()) {
      throw_input_error("{}: array has dtype {}, expected {}", source, dtype_name(dtype), dtype_name(dtype_of<T>()));
    }
    std::vector<T> out(numel());
    if (!out.empty()) std::memcpy(out.data(), data.data(), data.size());
    return out;
  }
  std::vector<float> to_f32() const { return core::to_f32(dtype, data); }
  std::vector<double> to_f64() const { return core::to_f64(dtype, data); }
  // InputError "<source>: array has shape [a,b], expected [c,d]".
  void check_shape(std::span<const int64_t> expected) const;

  template <typename T>
  static NpyArray from(std::vector<int64_t> shape, std::span<const T> values) {
    NpyArray a;
    a.dtype = dtype_of<T>();
    a.shape = std::move(shape);
    HOST3R_CHECK(a.numel() == values.size());
    const auto* p = reinterpret_cast<const uint8_t*>(values.data());
    a.data.assign(p, p + values.size_bytes());
    return a;
  }
};

NpyArray parse_npy(std::span<const uint8_t> bytes, const std::string& source);
// The DType of a numpy type string such as "<f4", "|u1", ">i8" (nullopt if unsupported);
// *big_endian says whether the data needs byte-swapping.
std::optional<DType> npy_dtype_from_descr(const std::string& descr, bool* big_endian);
// Reorders column-major (Fortran) element data into row-major (C) order.
std::vector<uint8_t> fortran_to_c_order(const std::vector<uint8_t>& data, const std::vector<int64_t>& shape, size_t elem_size);
// Byte-swaps every element in place (big-endian -> little-endian).
void byteswap_elements(std::vector<uint8_t>& data, size_t elem_size);
NpyArray read_npy(const fs::path& path);
std::vector<uint8_t> encode_npy(const NpyArray& array);
void write_npy(const fs::path& path, const NpyArray& array);

class NpzFile {
 public:
  static NpzFile open(const fs::path& path);
  const fs::path& path() const { return zip_.path(); }
  // Array names: entry names without the ".npy" suffix, in archive order.
  const std::vector<std::string>& names() const { return names_; }
  bool contains(const std::string& name) const;
  NpyArray read(const std::string& name) const;  // InputError naming the file when absent

 private:
  ZipReader zip_;
  std::vector<std::string> names_;
};

class NpzWriter {
 public:
  void add(const std::string& name, const NpyArray& array);
  template <typename T>
  void add(const std::string& name, std::vector<int64_t> shape, std::span<const T> values) {
    add(name, NpyArray::from<T>(std::move(shape), values));
  }
  void write(const fs::path& path, bool compress = true) const;

 private:
  std::vector<std::pair<std::string, std::vector<uint8_t>>> entries_;
};

}  // namespace host3r::core
