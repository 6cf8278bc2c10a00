#pragma once
// Counter-based random numbers (Philox4x32-10, Salmon et al., SC 2011).
// Rng(seed, stream) is a pure function of (seed, stream, counter): item i of a job creates
// Rng(seed, i) and draws the same numbers however the job is split over shards, workers or
// machines. Streams may be derived hierarchically with Rng::substream(k).
#include <array>
#include <cstdint>

namespace host3r::core {

// One Philox4x32-10 block: 4 x 32 random bits for (counter, key).
std::array<uint32_t, 4> philox4x32(std::array<uint32_t, 4> counter, std::array<uint32_t, 2> key);

class Rng {
 public:
  explicit Rng(uint64_t seed, uint64_t stream = 0);

  // A statistically independent generator for child k (e.g. view k of scene i).
  Rng substream(uint64_t k) const;

  uint32_t next_u32();
  uint64_t next_u64();
  // Uniform in [0, 1) with 53 random bits.
  double uniform();
  // Uniform in [lo, hi).
  double uniform(double lo, double hi);
  // Uniform integer in [lo, hi] (inclusive), unbiased.
  int64_t uniform_int(int64_t lo, int64_t hi);
  // Standard normal (Box-Muller, both values used).
  double normal();
  double normal(double mean, double stddev);
  bool bernoulli(double p);

  uint64_t seed() const { return seed_; }
  uint64_t stream() const { return stream_; }

 private:
  void refill();

  uint64_t seed_;
  uint64_t stream_;
  uint64_t counter_ = 0;
  std::array<uint32_t, 4> block_{};
  int used_ = 4;
  bool has_spare_normal_ = false;
  double spare_normal_ = 0.0;
};

}  // namespace host3r::core
