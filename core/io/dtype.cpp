#include "core/io/dtype.h"

#include <fmt/format.h>

#include <array>
#include <cmath>
#include <limits>

#include "core/util/check.h"

namespace host3r::core {
namespace {

struct DTypeRow {
  DType type;
  size_t size;
  std::string_view name;
  std::string_view safetensors;
};
constexpr std::array<DTypeRow, kNumDTypes> kTable = {{
    {DType::kBool, 1, "bool", "BOOL"},
    {DType::kU8, 1, "u8", "U8"},
    {DType::kI8, 1, "i8", "I8"},
    {DType::kU16, 2, "u16", "U16"},
    {DType::kI16, 2, "i16", "I16"},
    {DType::kU32, 4, "u32", "U32"},
    {DType::kI32, 4, "i32", "I32"},
    {DType::kU64, 8, "u64", "U64"},
    {DType::kI64, 8, "i64", "I64"},
    {DType::kF16, 2, "f16", "F16"},
    {DType::kBF16, 2, "bf16", "BF16"},
    {DType::kF32, 4, "f32", "F32"},
    {DType::kF64, 8, "f64", "F64"},
}};
static_assert(static_cast<int>(DType::kF64) + 1 == kNumDTypes);

const DTypeRow& row(DType t) {
  const auto& r = kTable[static_cast<size_t>(t)];
  HOST3R_CHECK(r.type == t);
  return r;
}

template <typename T>
T load(const uint8_t* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

template <typename Out>
void convert(DType t, const uint8_t* bytes, size_t count, Out* out) {
  const size_t s = dtype_size(t);
  for (size_t i = 0; i < count; ++i) {
    const uint8_t* p = bytes + i * s;
    switch (t) {
      case DType::kBool: out[i] = Out(p[0] != 0); break;
      case DType::kU8: out[i] = Out(p[0]); break;
      case DType::kI8: out[i] = Out(load<int8_t>(p)); break;
      case DType::kU16: out[i] = Out(load<uint16_t>(p)); break;
      case DType::kI16: out[i] = Out(load<int16_t>(p)); break;
      case DType::kU32: out[i] = Out(load<uint32_t>(p)); break;
      case DType::kI32: out[i] = Out(load<int32_t>(p)); break;
      case DType::kU64: out[i] = Out(load<uint64_t>(p)); break;
      case DType::kI64: out[i] = Out(load<int64_t>(p)); break;
      case DType::kF16: out[i] = Out(half_to_float(load<uint16_t>(p))); break;
      case DType::kBF16: out[i] = Out(bf16_to_float(load<uint16_t>(p))); break;
      case DType::kF32: out[i] = Out(load<float>(p)); break;
      case DType::kF64: out[i] = Out(load<double>(p)); break;
    }
  }
}

}  // namespace

size_t dtype_size(DType t) { return row(t).size; }
std::string_view dtype_name(DType t) { return row(t).name; }
std::string_view safetensors_dtype_name(DType t) { return row(t).safetensors; }

std::optional<DType> parse_safetensors_dtype(std::string_view name) {
  for (const auto& r : kTable) {
    if (r.safetensors == name) return r.type;
  }
  return std::nullopt;
}

bool is_float(DType t) { return t == DType::kF16 || t == DType::kBF16 || t == DType::kF32 || t == DType::kF64; }

std::optional<uint64_t> shape_numel(std::span<const int64_t> shape) {
  uint64_t n = 1;
  for (const int64_t d : shape) {
    if (d < 0) return std::nullopt;
    if (d != 0 && n > std::numeric_limits<uint64_t>::max() / uint64_t(d)) return std::nullopt;
    n *= uint64_t(d);
  }
  return n;
}

std::string shape_string(std::span<const int64_t> shape) { return fmt::format("[{}]", fmt::join(shape, ",")); }

float half_to_float(uint16_t h) {
  const uint32_t sign = uint32_t(h & 0x8000) << 16;
  const uint32_t exp = (h >> 10) & 0x1f;
  uint32_t mant = h & 0x3ff;
  uint32_t bits;
  if (exp == 0) {
    if (mant == 0) {
      bits = sign;
    } else {  // subnormal: normalise
      int e = -1;
      do {
        ++e;
        mant <<= 1;
      } while ((mant & 0x400) == 0);
      bits = sign | uint32_t(127 - 15 - e) << 23 | (mant & 0x3ff) << 13;
    }
  } else if (exp == 31) {
    bits = sign | 0x7f800000u | mant << 13;
  } else {
    bits = sign | (exp + 127 - 15) << 23 | mant << 13;
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

uint16_t float_to_half(float f) {
  uint32_t bits;
  std::memcpy(&bits, &f, 4);
  const uint16_t sign = uint16_t((bits >> 16) & 0x8000);
  const uint32_t abs = bits & 0x7fffffff;
  if (abs > 0x7f800000) return uint16_t(sign | 0x7e00 | ((abs >> 13) & 0x3ff));  // NaN, keep payload bits
  if (abs >= 0x477ff000) return uint16_t(sign | 0x7c00);                           // rounds to >= 65520: inf
  if (abs < 0x38800000) {                                                          // half subnormal or zero
    if (abs < 0x33000000) return sign;  // below half the smallest subnormal
    const uint32_t exp = abs >> 23;
    const uint32_t mant = (abs & 0x7fffff) | 0x800000;
    const uint32_t shift = 126 - exp;  // 14 + (113 - exp) ... brings mant to 10 bits
    const uint32_t shifted = mant >> shift;
    const uint32_t rem = mant & ((1u << shift) - 1);
    const uint32_t half = 1u << (shift - 1);
    uint32_t r = shifted;
    if (rem > half || (rem == half && (shifted & 1))) ++r;
    return uint16_t(sign | r);
  }
  const uint32_t rebias = abs - (uint32_t(127 - 15) << 23);
  uint32_t r = rebias >> 13;
  const uint32_t rem = rebias & 0x1fff;
  if (rem > 0x1000 || (rem == 0x1000 && (r & 1))) ++r;
  return uint16_t(sign | r);
}

uint16_t float_to_bf16(float f) {
  uint32_t bits;
  std::memcpy(&bits, &f, 4);
  if ((bits & 0x7fffffff) > 0x7f800000) return uint16_t((bits >> 16) | 0x40);  // quiet NaN
  const uint32_t rounding = 0x7fff + ((bits >> 16) & 1);
  return uint16_t((bits + rounding) >> 16);
}

void convert_to_f32(DType t, const uint8_t* bytes, size_t count, float* out) { convert(t, bytes, count, out); }
void convert_to_f64(DType t, const uint8_t* bytes, size_t count, double* out) { convert(t, bytes, count, out); }

std::vector<float> to_f32(DType t, std::span<const uint8_t> bytes) {
  HOST3R_CHECK(bytes.size() % dtype_size(t) == 0);
  std::vector<float> out(bytes.size() / dtype_size(t));
  convert(t, bytes.data(), out.size(), out.data());
  return out;
}

std::vector<double> to_f64(DType t, std::span<const uint8_t> bytes) {
  HOST3R_CHECK(bytes.size() % dtype_size(t) == 0);
  std::vector<double> out(bytes.size() / dtype_size(t));
  convert(t, bytes.data(), out.size(), out.data());
  return out;
}

ArrayStats array_stats(DType t, std::span<const uint8_t> bytes) {
  ArrayStats s;
  const size_t es = dtype_size(t);
  const size_t n = bytes.size() / es;
  double sum = 0;
  uint64_t finite = 0;
  constexpr size_t kBlock = 4096;
  double buf[kBlock];
  for (size_t start = 0; start < n; start += kBlock) {
    const size_t m = std::min(kBlock, n - start);
    convert(t, bytes.data() + start * es, m, buf);
    for (size_t i = 0; i < m; ++i) {
      const double v = buf[i];
      if (!std::isfinite(v)) {
        ++s.non_finite;
        continue;
      }
      if (finite == 0) s.min = s.max = v;
      s.min = std::min(s.min, v);
      s.max = std::max(s.max, v);
      sum += v;
      ++finite;
    }
  }
  s.count = n;
  s.mean = finite ? sum / double(finite) : 0.0;
  return s;
}

}  // namespace host3r::core
