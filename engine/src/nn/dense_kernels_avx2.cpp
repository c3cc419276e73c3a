// The dense-layer kernels for AVX2 + FMA: 8 lanes, tiles of 16 rows × 6
// columns (12 accumulators of the 16 registers). Compiled with -mavx2 -mfma
// -mno-avx512f (engine/CMakeLists.txt), so nothing here needs AVX-512.
#include <immintrin.h>

#include <cmath>
#include <cstdint>

#include "dense_kernels_isa.h"

namespace slgp::nn::avx2_kernels {

struct V {
  using Reg = __m256;
  static constexpr int kWidth = 8, kAccumulators = 12, kBigTile = 2, kDotColumns = 4;
  static Reg zero() { return _mm256_setzero_ps(); }
  static Reg set1(float value) { return _mm256_set1_ps(value); }
  static Reg load(const float* p) { return _mm256_loadu_ps(p); }
  static void store(float* p, Reg v) { _mm256_storeu_ps(p, v); }
  static Reg broadcast(const float* p) { return _mm256_broadcast_ss(p); }
  static Reg fma(Reg a, Reg b, Reg c) { return _mm256_fmadd_ps(a, b, c); }
  static Reg add(Reg a, Reg b) { return _mm256_add_ps(a, b); }
  static Reg sub(Reg a, Reg b) { return _mm256_sub_ps(a, b); }
  static Reg mul(Reg a, Reg b) { return _mm256_mul_ps(a, b); }
  static Reg max(Reg a, Reg b) { return _mm256_max_ps(a, b); }
  static __m256i first(int count) {
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(count), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  }
  static Reg load_first(const float* p, int count) { return _mm256_maskload_ps(p, first(count)); }
  static void store_first(float* p, Reg v, int count) { _mm256_maskstore_ps(p, first(count), v); }
  static float halving_sum16(const Reg* reg) {
    const __m256 s8 = _mm256_add_ps(reg[0], reg[1]);
    const __m128 s4 = _mm_add_ps(_mm256_castps256_ps128(s8), _mm256_extractf128_ps(s8, 1));
    const __m128 s2 = _mm_add_ps(s4, _mm_movehl_ps(s4, s4));
    return _mm_cvtss_f32(_mm_add_ss(s2, _mm_shuffle_ps(s2, s2, 1)));
  }
  // The halving sums of 4 columns' lanes (acc[2g], acc[2g + 1]: column g's
  // lanes 0–7 and 8–15), each level adding lane l and l + width of every column.
  static void column_sums(const Reg* acc, float* totals) {
    Reg half[4];
    for (int g = 0; g < 4; ++g) half[g] = _mm256_add_ps(acc[2 * g], acc[2 * g + 1]);  // l + l+8
    Reg quarter[2];
    for (int p = 0; p < 2; ++p) {  // l + l+4: 128-bit half h of quarter[p] is column 2p + h
      quarter[p] = _mm256_add_ps(_mm256_permute2f128_ps(half[2 * p], half[2 * p + 1], 0x20),
                                 _mm256_permute2f128_ps(half[2 * p], half[2 * p + 1], 0x31));
    }
    // l + l+2: half h holds columns h and 2 + h; then l + l+1.
    const Reg eighth = _mm256_add_ps(_mm256_shuffle_ps(quarter[0], quarter[1], 0x44),
                                     _mm256_shuffle_ps(quarter[0], quarter[1], 0xEE));
    const Reg sums = _mm256_add_ps(_mm256_shuffle_ps(eighth, eighth, 0x88), _mm256_shuffle_ps(eighth, eighth, 0xDD));
    // Lane 4h + i (i < 2) is column 2i + h.
    float lanes[8];
    _mm256_storeu_ps(lanes, sums);
    totals[0] = lanes[0];
    totals[1] = lanes[4];
    totals[2] = lanes[1];
    totals[3] = lanes[5];
  }
};

#include "dense_kernels_impl.h"

}  // namespace slgp::nn::avx2_kernels

SLGP_DEFINE_DENSE_KERNEL_ENTRY_POINTS(avx2)
