#include "infer/matching.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/util/check.h"
#include "core/util/rng.h"

namespace host3r::infer {
namespace {

// View b holds view a's (random, unit) descriptors at permuted pixels: pixel p of a matches
// pixel perm[p] of b, and nothing else is as close.
struct Scene {
  DescriptorMap a, b;
  std::vector<int> perm;
};

Scene permuted_scene(int w, int h, int dim, uint64_t seed) {
  core::Rng rng(seed);
  Scene s;
  s.a = {w, h, dim, std::vector<float>(size_t(w * h * dim)), {}};
  s.b = s.a;
  s.perm.resize(size_t(w * h));
  std::iota(s.perm.begin(), s.perm.end(), 0);
  for (size_t i = s.perm.size() - 1; i > 0; --i) std::swap(s.perm[i], s.perm[size_t(rng.uniform_int(0, int64_t(i)))]);
  for (int p = 0; p < w * h; ++p) {
    double n = 0;
    for (int c = 0; c < dim; ++c) {
      const double x = rng.normal();
      s.a.desc[size_t(p * dim + c)] = float(x);
      n += x * x;
    }
    for (int c = 0; c < dim; ++c) {
      float& x = s.a.desc[size_t(p * dim + c)];
      x = float(x / std::sqrt(n));
      s.b.desc[size_t(s.perm[size_t(p)] * dim + c)] = x;
    }
  }
  return s;
}

TEST(ReciprocalMatches, StrideOneFindsEveryKnownMatchExactly) {
  const Scene s = permuted_scene(16, 12, 8, 1);
  const std::vector<PixelMatch> m = reciprocal_matches(s.a, s.b, {}, {}, MatchOptions{1, 10});
  ASSERT_EQ(m.size(), 16u * 12u);
  for (const PixelMatch& x : m) EXPECT_EQ(x.pixel_b, s.perm[size_t(x.pixel_a)]);
}

TEST(ReciprocalMatches, GridStartsFromBothViewsAreCorrectAndDeduplicated) {
  const Scene s = permuted_scene(16, 12, 8, 2);
  const std::vector<PixelMatch> m = reciprocal_matches(s.a, s.b, {}, {}, MatchOptions{4, 10});
  // 4 x 3 grid starts in each view; a start of b may hit a grid pixel of a (one match, once).
  EXPECT_GE(m.size(), 12u);
  EXPECT_LE(m.size(), 24u);
  for (const PixelMatch& x : m) EXPECT_EQ(x.pixel_b, s.perm[size_t(x.pixel_a)]);
  for (int v = 0; v < 12; v += 4)
    for (int u = 0; u < 16; u += 4) {
      const int p = v * 16 + u;
      EXPECT_NE(std::find(m.begin(), m.end(), PixelMatch{p, s.perm[size_t(p)], 1}), m.end()) << "grid pixel " << p;
    }
  EXPECT_TRUE(std::is_sorted(m.begin(), m.end(), [](const PixelMatch& x, const PixelMatch& y) {
    return x.pixel_a != y.pixel_a ? x.pixel_a < y.pixel_a : x.pixel_b < y.pixel_b;
  }));
}

TEST(ReciprocalMatches, MasksAndConfidences) {
  Scene s = permuted_scene(8, 6, 6, 3);
  std::vector<uint8_t> mask_a(48, 1), mask_b(48, 1);
  for (int p = 0; p < 48; p += 3) mask_a[size_t(p)] = 0;
  mask_b[size_t(s.perm[1])] = 0;
  s.a.conf.assign(48, 2.0f);
  s.b.conf.assign(48, 3.0f);
  s.b.conf[size_t(s.perm[2])] = 0.5f;
  const std::vector<PixelMatch> m = reciprocal_matches(s.a, s.b, mask_a, mask_b, MatchOptions{1, 10});
  for (const PixelMatch& x : m) {
    EXPECT_TRUE(mask_a[size_t(x.pixel_a)] && mask_b[size_t(x.pixel_b)]);
    EXPECT_FLOAT_EQ(x.confidence, x.pixel_a == 2 ? 0.5f : 2.0f);
  }
  // Every pixel whose partner is in play is matched to it.
  for (int p = 0; p < 48; ++p) {
    if (mask_a[size_t(p)] && mask_b[size_t(s.perm[size_t(p)])]) {
      EXPECT_NE(std::find(m.begin(), m.end(), PixelMatch{p, s.perm[size_t(p)], 1}), m.end()) << p;
    }
  }
  EXPECT_TRUE(reciprocal_matches(s.a, s.b, std::vector<uint8_t>(48, 0), mask_b).empty());
  EXPECT_THROW(reciprocal_matches(s.a, s.b, {}, {}, MatchOptions{0, 10}), core::InputError);
}

}  // namespace
}  // namespace host3r::infer
