// The dense-layer kernels for AVX-512 (F, BW, DQ, VL): 16 lanes, tiles of
// 64 rows × 6 columns (24 accumulators of the 32 registers). Compiled with
// -mavx512f -mavx512bw -mavx512dq -mavx512vl -mfma (engine/CMakeLists.txt);
// run only where cpu_features() says the CPU has them.
// GCC 12's own _mm512_set1_ps trips -Wuninitialized (GCC bug 105593, fixed in GCC 13).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif

#include <immintrin.h>

#include <cmath>
#include <cstdint>

#include "dense_kernels_isa.h"

namespace slgp::nn::avx512_kernels {

#include "dense_kernels_avx512_traits.h"

#include "dense_kernels_impl.h"

}  // namespace slgp::nn::avx512_kernels

SLGP_DEFINE_DENSE_KERNEL_ENTRY_POINTS(avx512)
