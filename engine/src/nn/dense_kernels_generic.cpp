// The dense-layer kernels in portable C++: one lane, tiles of 4 rows × 3
// columns, std::fma. The reference order the vector kernels match bit for
// bit, and the path of a CPU without AVX2.
#include <cmath>
#include <cstdint>

#include "dense_kernels_isa.h"

namespace slgp::nn::generic_kernels {

struct V {
  using Reg = float;
  static constexpr int kWidth = 1, kAccumulators = 12, kBigTile = 4, kDotColumns = 1;
  static Reg zero() { return 0.0f; }
  static Reg set1(float value) { return value; }
  static Reg load(const float* p) { return *p; }
  static void store(float* p, Reg v) { *p = v; }
  static Reg broadcast(const float* p) { return *p; }
  static Reg fma(Reg a, Reg b, Reg c) { return __builtin_fmaf(a, b, c); }
  static Reg add(Reg a, Reg b) { return a + b; }
  static Reg sub(Reg a, Reg b) { return a - b; }
  static Reg mul(Reg a, Reg b) { return a * b; }
  static Reg max(Reg a, Reg b) { return a > b ? a : b; }
  static Reg load_first(const float* p, int) { return *p; }
  static void store_first(float* p, Reg v, int) { *p = v; }
  static float halving_sum16(const Reg* reg) {
    float lanes[16];
    for (int l = 0; l < 16; ++l) lanes[l] = reg[l];
    for (int width = 8; width >= 1; width /= 2) {
      for (int l = 0; l < width; ++l) lanes[l] += lanes[l + width];
    }
    return lanes[0];
  }
  static void column_sums(const Reg* acc, float* totals) { totals[0] = halving_sum16(acc); }
};

#include "dense_kernels_impl.h"

}  // namespace slgp::nn::generic_kernels

SLGP_DEFINE_DENSE_KERNEL_ENTRY_POINTS(generic)
