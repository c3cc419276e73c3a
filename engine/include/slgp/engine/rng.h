// Seeded pseudo-random numbers: xoshiro256** seeded through SplitMix64, with
// our own uniform and normal transforms so the same seed gives the same numbers
// with any standard library. Streams derived from (seed, index) make parallel
// work independent of the thread count: item i always draws from stream i.
#pragma once

#include <cstdint>
#include <span>

namespace slgp {

class Rng {
 public:
  explicit Rng(uint64_t seed = 0) { reseed(seed); }

  // An independent generator for item `index` of a job seeded with `seed`.
  static Rng stream(uint64_t seed, uint64_t index);

  void reseed(uint64_t seed);
  // xoshiro256**; inline, since bulk draws (MC-dropout masks) make a call per draw.
  uint64_t next_u64() {
    const uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }
  // Uniform in [0, 1) with 24 bits (float) or 53 bits (double) of resolution.
  float uniform_float() { return static_cast<float>(next_u64() >> 40) * 0x1.0p-24f; }
  double uniform() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  float uniform(float lo, float hi) { return lo + (hi - lo) * uniform_float(); }
  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift, unbiased).
  uint64_t uniform_int(uint64_t n);
  // Standard normal (Box-Muller; the second value is cached).
  float normal();
  // Fills `out` with standard normals a packet at a time: Box–Muller in float
  // with Eigen's vectorised log, sine and cosine, one 64-bit draw per pair
  // (two 24-bit uniforms, the radius's kept off 0, so |z| < 5.9). The same
  // distribution as normal() to float precision, but not the same stream;
  // for bulk draws (the planner's sampling noise). Ignores and keeps the
  // cached value of normal().
  void fill_normal(std::span<float> out);
  bool bernoulli(double p) { return uniform() < p; }

 private:
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }

  uint64_t s_[4];
  float cached_normal_ = 0.0f;
  bool has_cached_normal_ = false;
};

}  // namespace slgp
