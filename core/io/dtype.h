#pragma once
// Element types shared by the array file formats (safetensors, .npy/.npz, HDF5, torch zips),
// plus half-precision conversions. Values are little-endian in memory and in files.
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace host3r::core {

enum class DType : uint8_t {
  kBool, kU8, kI8, kU16, kI16, kU32, kI32, kU64, kI64, kF16, kBF16, kF32, kF64,
};
inline constexpr int kNumDTypes = 13;

size_t dtype_size(DType t);
// Short lowercase name used in messages and `host3r inspect`: "f32", "bf16", "u8", "bool".
std::string_view dtype_name(DType t);
// safetensors names ("F32", "BF16", "BOOL", ...).
std::string_view safetensors_dtype_name(DType t);
std::optional<DType> parse_safetensors_dtype(std::string_view name);
bool is_float(DType t);

// Element count of a shape (1 for rank 0). Returns nullopt on a negative extent or overflow.
std::optional<uint64_t> shape_numel(std::span<const int64_t> shape);
std::string shape_string(std::span<const int64_t> shape);  // "[2,3]"

// IEEE 754 half and bfloat16 <-> float. float -> half rounds to nearest even, overflows to inf,
// keeps NaN; float -> bf16 rounds to nearest even (NaN stays NaN).
float half_to_float(uint16_t h);
uint16_t float_to_half(float f);
inline float bf16_to_float(uint16_t b) {
  const uint32_t bits = uint32_t(b) << 16;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}
uint16_t float_to_bf16(float f);

// Converts `count` elements of type t at `bytes` (unaligned is fine) to float / double.
void convert_to_f32(DType t, const uint8_t* bytes, size_t count, float* out);
void convert_to_f64(DType t, const uint8_t* bytes, size_t count, double* out);
std::vector<float> to_f32(DType t, std::span<const uint8_t> bytes);
std::vector<double> to_f64(DType t, std::span<const uint8_t> bytes);

// The DType of a C++ element type (bool, uint8_t ... double; uint16_t maps to kU16).
template <typename T>
constexpr DType dtype_of();
template <> constexpr DType dtype_of<bool>() { return DType::kBool; }
template <> constexpr DType dtype_of<uint8_t>() { return DType::kU8; }
template <> constexpr DType dtype_of<int8_t>() { return DType::kI8; }
template <> constexpr DType dtype_of<uint16_t>() { return DType::kU16; }
template <> constexpr DType dtype_of<int16_t>() { return DType::kI16; }
template <> constexpr DType dtype_of<uint32_t>() { return DType::kU32; }
template <> constexpr DType dtype_of<int32_t>() { return DType::kI32; }
template <> constexpr DType dtype_of<uint64_t>() { return DType::kU64; }
template <> constexpr DType dtype_of<int64_t>() { return DType::kI64; }
template <> constexpr DType dtype_of<float>() { return DType::kF32; }
template <> constexpr DType dtype_of<double>() { return DType::kF64; }

// Summary statistics of a numeric array (for `host3r inspect --stats`); NaN/inf are counted,
// not included in min/max/mean.
struct ArrayStats {
  uint64_t count = 0;
  uint64_t non_finite = 0;
  double min = 0, max = 0, mean = 0;
};
ArrayStats array_stats(DType t, std::span<const uint8_t> bytes);

}  // namespace host3r::core
