// The peak loops of fma_peak.h, each compiled for its instruction set with a
// target attribute and run only where the CPU has it.
#include "fma_peak.h"

#include <chrono>

// GCC 12's _mm512 intrinsics trip -Wuninitialized (GCC bug 105593).
#pragma GCC diagnostic ignored "-Wuninitialized"

#include <immintrin.h>

#include "slgp/engine/nn/cpu_features.h"

namespace slgp::bench {
namespace {

constexpr int kChains = 16;               // independent accumulators: > latency × issue width
constexpr long kRoundsPerCheck = 1 << 16;  // loop rounds between clock reads

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// Each loop keeps its accumulators in registers (no lambda: a captured array
// would live in memory), reads the clock every kRoundsPerCheck rounds, and
// returns GFLOP/s.
#define SLGP_PEAK_LOOP(Reg, fma_step, flops_per_instruction)                          \
  long rounds = 0;                                                                    \
  const auto start = Clock::now();                                                    \
  double elapsed = 0;                                                                 \
  do {                                                                                \
    for (long n = 0; n < kRoundsPerCheck; ++n) {                                      \
      _Pragma("GCC unroll 16") for (int i = 0; i < kChains; ++i) acc[i] = fma_step;   \
    }                                                                                 \
    rounds += kRoundsPerCheck;                                                        \
    elapsed = seconds_since(start);                                                   \
  } while (elapsed < seconds);                                                        \
  for (int i = 1; i < kChains; ++i) acc[0] = add(acc[0], acc[i]);                     \
  Reg sink = acc[0];                                                                  \
  __asm__ volatile("" : "+x"(sink));                                                  \
  return static_cast<double>(rounds) * kChains * (flops_per_instruction) / elapsed * 1e-9;

__attribute__((target("avx512f"))) double fp32_avx512(double seconds) {
  __m512 acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = _mm512_set1_ps(static_cast<float>(i) * 1e-3f);
  const __m512 a = _mm512_set1_ps(0.999999f), b = _mm512_set1_ps(1e-7f);
  const auto add = [](__m512 x, __m512 y) __attribute__((target("avx512f"))) { return _mm512_add_ps(x, y); };
  SLGP_PEAK_LOOP(__m512, _mm512_fmadd_ps(acc[i], a, b), 16 * 2.0)
}

__attribute__((target("avx2,fma"))) double fp32_avx2(double seconds) {
  __m256 acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = _mm256_set1_ps(static_cast<float>(i) * 1e-3f);
  const __m256 a = _mm256_set1_ps(0.999999f), b = _mm256_set1_ps(1e-7f);
  const auto add = [](__m256 x, __m256 y) __attribute__((target("avx2"))) { return _mm256_add_ps(x, y); };
  SLGP_PEAK_LOOP(__m256, _mm256_fmadd_ps(acc[i], a, b), 8 * 2.0)
}

// vdpbf16ps: per lane acc += a[2l]·b[2l] + a[2l+1]·b[2l+1], 4 FLOPs a lane.
__attribute__((target("avx512f,avx512bf16"))) double bf16_avx512(double seconds) {
  __m512 acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = _mm512_set1_ps(static_cast<float>(i) * 1e-3f);
  const __m512bh a = _mm512_cvtne2ps_pbh(_mm512_set1_ps(1e-3f), _mm512_set1_ps(2e-3f));
  const __m512bh b = _mm512_cvtne2ps_pbh(_mm512_set1_ps(1e-3f), _mm512_set1_ps(1e-3f));
  const auto add = [](__m512 x, __m512 y) __attribute__((target("avx512f"))) { return _mm512_add_ps(x, y); };
  SLGP_PEAK_LOOP(__m512, _mm512_dpbf16_ps(acc[i], a, b), 16 * 4.0)
}

FmaPeak measure() {
  const nn::CpuFeatures& cpu = nn::cpu_features();
  FmaPeak peak;
  // The best of three short runs: a slice taken by a neighbour lowers one, not all.
  for (int run = 0; run < 3; ++run) {
    double fp32 = 0;
    if (cpu.avx512) {
      fp32 = fp32_avx512(0.1);
      peak.fp32_instruction = "_mm512_fmadd_ps";
    } else if (cpu.avx2_fma) {
      fp32 = fp32_avx2(0.1);
      peak.fp32_instruction = "_mm256_fmadd_ps";
    }
    if (fp32 > peak.fp32_gflops) peak.fp32_gflops = fp32;
    if (cpu.avx512_bf16) {
      const double bf16 = bf16_avx512(0.1);
      if (bf16 > peak.bf16_gflops) peak.bf16_gflops = bf16;
    }
  }
  return peak;
}

}  // namespace

const FmaPeak& fma_peak() {
  static const FmaPeak peak = measure();
  return peak;
}

}  // namespace slgp::bench
