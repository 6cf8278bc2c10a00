#include "core/util/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

namespace host3r::core {
namespace {

// Known-answer vectors of Philox4x32-10 (the Random123 distribution's kat_vectors).
TEST(Philox, KnownAnswers) {
  EXPECT_EQ(philox4x32({0, 0, 0, 0}, {0, 0}),
            (std::array<uint32_t, 4>{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u}));
  EXPECT_EQ(philox4x32({0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu}, {0xffffffffu, 0xffffffffu}),
            (std::array<uint32_t, 4>{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu}));
  EXPECT_EQ(philox4x32({0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}, {0xa4093822u, 0x299f31d0u}),
            (std::array<uint32_t, 4>{0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}));
}

TEST(Rng, SameSeedAndStreamGiveIdenticalSequences) {
  Rng a(42, 7), b(42, 7);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.next_u64(), b.next_u64());
}

TEST(Rng, ItemDrawsDoNotDependOnHowTheJobIsSplit) {
  // Items 0..99 drawn in order, versus items drawn in a scattered order by "workers".
  std::vector<double> in_order(100), scattered(100);
  for (int i = 0; i < 100; ++i) in_order[i] = Rng(5, i).uniform();
  for (int start : {3, 0, 2, 1}) {
    for (int i = start; i < 100; i += 4) scattered[i] = Rng(5, i).uniform();
  }
  EXPECT_EQ(in_order, scattered);
}

TEST(Rng, StreamsAndSubstreamsDiffer) {
  std::set<uint64_t> firsts;
  for (uint64_t s = 0; s < 64; ++s) firsts.insert(Rng(1, s).next_u64());
  const Rng parent(1, 3);
  for (uint64_t k = 0; k < 64; ++k) firsts.insert(parent.substream(k).next_u64());
  EXPECT_EQ(firsts.size(), 128u);
  EXPECT_EQ(parent.substream(9).next_u64(), Rng(1, 3).substream(9).next_u64());
}

TEST(Rng, UniformAndNormalMoments) {
  Rng rng(123);
  const int n = 200000;
  double sum = 0, sum2 = 0, nsum = 0, nsum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
    const double z = rng.normal();
    nsum += z;
    nsum2 += z * z;
  }
  EXPECT_NEAR(sum / n, 0.5, 0.005);
  EXPECT_NEAR(sum2 / n - 0.25, 1.0 / 12.0, 0.003);
  EXPECT_NEAR(nsum / n, 0.0, 0.01);
  EXPECT_NEAR(nsum2 / n, 1.0, 0.015);
}

TEST(Rng, UniformIntCoversRangeUnbiased) {
  Rng rng(9);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 70000; ++i) {
    const int64_t v = rng.uniform_int(-3, 3);
    ASSERT_GE(v, -3);
    ASSERT_LE(v, 3);
    ++counts[v + 3];
  }
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);
}

}  // namespace
}  // namespace host3r::core
