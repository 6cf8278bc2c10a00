#include "core/io/dtype.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace host3r::core {
namespace {

TEST(DType, HalfRoundTripsEveryFiniteValue) {
  for (uint32_t h = 0; h < 0x10000; ++h) {
    const float f = half_to_float(uint16_t(h));
    if (std::isnan(f)) {
      EXPECT_TRUE(std::isnan(half_to_float(float_to_half(f))));
      continue;
    }
    EXPECT_EQ(float_to_half(f), uint16_t(h)) << "half bits " << h;
  }
}

TEST(DType, HalfKnownValuesAndRounding) {
  EXPECT_EQ(float_to_half(1.0f), 0x3c00);
  EXPECT_EQ(float_to_half(-2.0f), 0xc000);
  EXPECT_EQ(float_to_half(65504.0f), 0x7bff);
  EXPECT_EQ(float_to_half(65520.0f), 0x7c00);               // rounds to inf
  EXPECT_EQ(float_to_half(5.9604645e-08f), 0x0001);         // smallest subnormal
  EXPECT_EQ(float_to_half(2.9802322e-08f), 0x0000);         // half of it: tie to even -> 0
  EXPECT_EQ(float_to_half(1.0f + 1.0f / 2048), 0x3c00);     // tie -> even
  EXPECT_EQ(float_to_half(1.0f + 3.0f / 2048), 0x3c02);     // tie -> even (up)
  EXPECT_FLOAT_EQ(half_to_float(0x3555), 0.333251953125f);
  EXPECT_EQ(half_to_float(0x7c00), std::numeric_limits<float>::infinity());
}

TEST(DType, Bf16) {
  EXPECT_EQ(float_to_bf16(1.0f), 0x3f80);
  EXPECT_FLOAT_EQ(bf16_to_float(0x3f80), 1.0f);
  EXPECT_FLOAT_EQ(bf16_to_float(float_to_bf16(3.140625f)), 3.140625f);
  EXPECT_EQ(float_to_bf16(1.0f + 1.0f / 256), 0x3f80);       // tie -> even
  EXPECT_EQ(float_to_bf16(1.0f + 3.0f / 256), 0x3f82);
  EXPECT_TRUE(std::isnan(bf16_to_float(float_to_bf16(std::numeric_limits<float>::quiet_NaN()))));
}

TEST(DType, ConversionAndStats) {
  const std::vector<int32_t> v = {-3, 5, 10};
  const auto bytes = std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(v.data()), 12);
  EXPECT_EQ(to_f64(DType::kI32, bytes), (std::vector<double>{-3, 5, 10}));
  const auto s = array_stats(DType::kI32, bytes);
  EXPECT_EQ(s.count, 3u);
  EXPECT_EQ(s.min, -3);
  EXPECT_EQ(s.max, 10);
  EXPECT_DOUBLE_EQ(s.mean, 4);
  const std::vector<float> f = {1.0f, std::numeric_limits<float>::quiet_NaN(), 3.0f};
  const auto fs = array_stats(DType::kF32, std::span<const uint8_t>(reinterpret_cast<const uint8_t*>(f.data()), 12));
  EXPECT_EQ(fs.non_finite, 1u);
  EXPECT_DOUBLE_EQ(fs.mean, 2.0);
  EXPECT_EQ(*shape_numel(std::vector<int64_t>{2, 3, 4}), 24u);
  EXPECT_FALSE(shape_numel(std::vector<int64_t>{-1}).has_value());
  EXPECT_FALSE(shape_numel(std::vector<int64_t>{1ll << 40, 1ll << 40}).has_value());
  EXPECT_EQ(parse_safetensors_dtype("BF16"), DType::kBF16);
  EXPECT_FALSE(parse_safetensors_dtype("F8").has_value());
}

}  // namespace
}  // namespace host3r::core
