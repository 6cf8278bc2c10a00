#pragma once
// Pixel matches from the matching head's dense descriptors (MASt3R's "fast reciprocal nearest
// neighbours", shared/spec/matching-head.md "Matching at inference"):
//  - start from the masked pixels of view a on a grid (every `stride`-th pixel on each axis);
//  - each start's nearest descriptor (largest dot product) among view b's masked pixels, then
//    that one's nearest among view a's masked pixels; a start whose round trip returns to it is
//    a reciprocal match; the others restart from where they arrived, up to max_iterations
//    rounds (a pixel already visited is not restarted);
//  - the same from a grid of view b, and the union of both ways without duplicates.
// A match's confidence is the smaller of its two descriptor confidences (1 without them).
// Nearest neighbours are exact (dense products), so a pair of 128 x 96 views takes well under
// a millisecond per round; masks bound the work at larger sizes.
#include <cstdint>
#include <span>
#include <vector>

namespace host3r::infer {

struct DescriptorMap {
  int width = 0, height = 0, dim = 0;
  std::vector<float> desc;  // H * W * dim, row-major pixels
  std::vector<float> conf;  // H * W, or empty (no descriptor confidence)
  int num_pixels() const { return width * height; }
};

// Item `item` of a batch of dense descriptors stored contiguously: desc [B, H, W, dim] and
// conf [B, H, W] (or null: no confidence).
DescriptorMap descriptor_map(int width, int height, int dim, const float* desc, const float* conf, size_t item);

struct PixelMatch {
  int pixel_a = 0;  // v * W + u in view a
  int pixel_b = 0;
  float confidence = 1.0f;
  bool operator==(const PixelMatch& o) const { return pixel_a == o.pixel_a && pixel_b == o.pixel_b; }
};

struct MatchOptions {
  int stride = 4;           // start grid spacing, pixels (MASt3R: 8 at 512 px; 4 at the tiny model's 128 px)
  int max_iterations = 10;  // rounds of the reciprocal search
  void check() const;       // throws InputError on out-of-range values
};

// masks: H * W, non-zero = in play, or empty (all pixels). Sorted by (pixel_a, pixel_b).
std::vector<PixelMatch> reciprocal_matches(const DescriptorMap& a, const DescriptorMap& b,
                                           std::span<const uint8_t> mask_a, std::span<const uint8_t> mask_b,
                                           const MatchOptions& options = {});

}  // namespace host3r::infer
