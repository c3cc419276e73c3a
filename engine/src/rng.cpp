// xoshiro256** (Blackman & Vigna, public domain reference) seeded by SplitMix64.
#include "slgp/engine/rng.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Core>

namespace slgp {
namespace {

uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

}  // namespace

Rng Rng::stream(uint64_t seed, uint64_t index) {
  uint64_t mix = seed;
  uint64_t a = splitmix64(mix);
  uint64_t b = index * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull;
  return Rng(a ^ splitmix64(b));
}

void Rng::reseed(uint64_t seed) {
  uint64_t x = seed;
  for (auto& word : s_) word = splitmix64(x);
  has_cached_normal_ = false;
}


uint64_t Rng::uniform_int(uint64_t n) {
  // Lemire: multiply into 128 bits, reject the small biased band.
  unsigned __int128 m = static_cast<unsigned __int128>(next_u64()) * n;
  uint64_t low = static_cast<uint64_t>(m);
  if (low < n) {
    const uint64_t threshold = -n % n;
    while (low < threshold) {
      m = static_cast<unsigned __int128>(next_u64()) * n;
      low = static_cast<uint64_t>(m);
    }
  }
  return static_cast<uint64_t>(m >> 64);
}

float Rng::normal() {
  if (has_cached_normal_) {
    has_cached_normal_ = false;
    return cached_normal_;
  }
  double u1 = uniform();
  while (u1 <= 0.0) u1 = uniform();
  const double u2 = uniform();
  const double radius = std::sqrt(-2.0 * std::log(u1));
  const double angle = 2.0 * M_PI * u2;
  cached_normal_ = static_cast<float>(radius * std::sin(angle));
  has_cached_normal_ = true;
  return static_cast<float>(radius * std::cos(angle));
}

void Rng::fill_normal(std::span<float> out) {
  // Pairs in chunks: u1, u2 from one draw; the first half of a chunk gets
  // r cos θ, the second half r sin θ. A chunk is always computed whole in
  // aligned fixed-size arrays: Eigen takes the elements before an aligned
  // packet, and those after the last, through libm's scalar functions, so a
  // partial or unaligned chunk would give numbers that depend on where `out`
  // lies in memory. Pairs beyond the request are computed and dropped.
  constexpr int kPairs = 128;
  Eigen::Array<float, kPairs, 1> u1, u2, radius;
  size_t done = 0;
  while (done < out.size()) {
    const size_t left = out.size() - done;
    const size_t pairs = std::min<size_t>(kPairs, (left + 1) / 2);
    for (size_t p = 0; p < kPairs; ++p) {
      const uint64_t bits = p < pairs ? next_u64() : 0;
      u1[p] = (static_cast<float>(bits >> 40) + 0.5f) * 0x1.0p-24f;     // (0, 1)
      u2[p] = static_cast<float>((bits >> 16) & 0xFFFFFF) * 0x1.0p-24f;  // [0, 1)
    }
    radius = -2.0f * u1.log();
    // std::sqrt, exact: Eigen's packet sqrt is an approximation (EIGEN_FAST_MATH)
    // whose bits differ between CPU makers.
    for (float& r : radius) r = std::sqrt(r);
    const Eigen::Array<float, kPairs, 1> angle = (2.0f * std::numbers::pi_v<float>) * u2;
    const Eigen::Array<float, kPairs, 1> first = radius * angle.cos(), second = radius * angle.sin();
    const size_t from_second = std::min(pairs, left - pairs);
    std::copy_n(first.data(), pairs, out.data() + done);
    std::copy_n(second.data(), from_second, out.data() + done + pairs);
    done += pairs + from_second;
  }
}

}  // namespace slgp
