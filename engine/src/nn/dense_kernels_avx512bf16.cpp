// bf16 dense layers for AVX512-BF16: a hidden layer's weights as bf16 pairs
// (dense_kernels.h, pack_bf16), its input block rounded to bf16 pairs, the
// products by vdpbf16ps into FP32 accumulators (per lane: acc += a₁b₁, then
// + a₀b₀, each rounded to nearest even, denormals flushed), then the FP32
// epilogue, LayerNorm and ReLU of the AVX-512 kernels. Tiles of 64 rows × 6
// columns as in FP32; each vdpbf16ps covers two inputs, so a tile does half
// the instructions. Compiled with AVX512-BF16 on top of the AVX-512 set
// (engine/CMakeLists.txt); called only where cpu_features().avx512_bf16.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wuninitialized"
#endif

#include <immintrin.h>

#include <cmath>
#include <cstdint>
#include <cstring>

#include "dense_kernels_isa.h"
#include "slgp/engine/nn/dense_kernels_bf16.h"

namespace slgp::nn::avx512bf16_kernels {

#include "dense_kernels_avx512_traits.h"
#include "dense_kernels_impl.h"

namespace {

constexpr int kRowsPerVector = 16;
constexpr int kBf16MaxPairs = (kBf16MaxInputs + 1) / 2;

// f rounded to bf16 (nearest, ties to even), as bits; NaN stays NaN.
uint16_t bf16_bits(float f) {
  uint32_t u;
  std::memcpy(&u, &f, sizeof(u));
  if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((u >> 16) | 0x40u);
  u += 0x7fffu + ((u >> 16) & 1u);
  return static_cast<uint16_t>(u >> 16);
}

// y tile (kVectors · 16 rows, kColumns) = W x + b (ReLU when kRelu) from
// packed pairs (pair p of rows [row, row + 16) at packed + (p · padded_rows + row) · 2)
// and the block's bf16 input (column j's pairs at xb + j · 2 · pairs).
template <int kVectors, int kColumns, bool kMaskLast, bool kRelu>
inline void bf16_tile(float* y, int64_t ldy, const uint16_t* packed, int padded_rows, const uint16_t* xb,
                      int pairs, const float* bias, int last_rows) {
  __m512 acc[kVectors][kColumns];
#pragma GCC unroll 32
  for (int m = 0; m < kVectors; ++m) {
#pragma GCC unroll 32
    for (int j = 0; j < kColumns; ++j) acc[m][j] = _mm512_setzero_ps();
  }
  for (int p = 0; p < pairs; ++p) {
    const uint16_t* wp = packed + static_cast<int64_t>(p) * padded_rows * 2;
    __m512bh wv[kVectors];
#pragma GCC unroll 32
    for (int m = 0; m < kVectors; ++m) wv[m] = (__m512bh)_mm512_loadu_si512(wp + m * kRowsPerVector * 2);
#pragma GCC unroll 32
    for (int j = 0; j < kColumns; ++j) {
      int32_t pair;
      std::memcpy(&pair, xb + (static_cast<int64_t>(j) * pairs + p) * 2, sizeof(pair));
      const __m512bh xv = (__m512bh)_mm512_set1_epi32(pair);
#pragma GCC unroll 32
      for (int m = 0; m < kVectors; ++m) acc[m][j] = _mm512_dpbf16_ps(acc[m][j], wv[m], xv);
    }
  }
#pragma GCC unroll 32
  for (int m = 0; m < kVectors; ++m) {
    const bool partial = kMaskLast && m == kVectors - 1;
    const __m512 b = partial ? V::load_first(bias + m * kWidth, last_rows) : V::load(bias + m * kWidth);
#pragma GCC unroll 32
    for (int j = 0; j < kColumns; ++j) {
      __m512 out = _mm512_add_ps(acc[m][j], b);
      if constexpr (kRelu) out = _mm512_max_ps(out, _mm512_setzero_ps());
      if (partial) {
        V::store_first(y + j * ldy + m * kWidth, out, last_rows);
      } else {
        V::store(y + j * ldy + m * kWidth, out);
      }
    }
  }
}

template <int kVectors, bool kMaskLast, bool kRelu, int kColumns = 1>
inline void bf16_narrow_tile(int columns, float* y, int64_t ldy, const uint16_t* packed, int padded_rows,
                             const uint16_t* xb, int pairs, const float* bias, int last_rows) {
  if constexpr (kColumns < kTileColumns<kVectors>) {
    if (columns == kColumns) {
      return bf16_tile<kVectors, kColumns, kMaskLast, kRelu>(y, ldy, packed, padded_rows, xb, pairs, bias, last_rows);
    }
    bf16_narrow_tile<kVectors, kMaskLast, kRelu, kColumns + 1>(columns, y, ldy, packed, padded_rows, xb, pairs, bias,
                                                              last_rows);
  }
}

template <int kVectors, bool kMaskLast, bool kRelu>
void bf16_row_panel(float* y, int64_t ldy, int64_t n, const uint16_t* packed, int padded_rows, const uint16_t* xb,
                    int pairs, const float* bias, int row, int last_rows) {
  constexpr int kColumns = kTileColumns<kVectors>;
  int64_t j = 0;
  for (; j + kColumns <= n; j += kColumns) {
    bf16_tile<kVectors, kColumns, kMaskLast, kRelu>(y + row + j * ldy, ldy, packed + row * 2, padded_rows,
                                                    xb + j * pairs * 2, pairs, bias + row, last_rows);
  }
  if (j < n) {
    bf16_narrow_tile<kVectors, kMaskLast, kRelu>(static_cast<int>(n - j), y + row + j * ldy, ldy, packed + row * 2,
                                                 padded_rows, xb + j * pairs * 2, pairs, bias + row, last_rows);
  }
}

// One column block (n ≤ kColumnBlock) of a bf16 layer: the input rounded to
// bf16 pairs, the tiles, then LayerNorm and ReLU in FP32.
void bf16_layer_block(float* y, int64_t ldy, const float* x, int64_t ldx, int64_t n, const DenseLayerView& layer,
                      const uint16_t* packed) {
  const int pairs = (layer.inputs + 1) / 2, padded_rows = (layer.outputs + 15) / 16 * 16;
  uint16_t xb[kColumnBlock * kBf16MaxPairs * 2];
  for (int64_t j = 0; j < n; ++j) {
    uint16_t* out = xb + j * pairs * 2;
    const float* column = x + j * ldx;
    int k = 0;
    for (; k + 16 <= layer.inputs; k += 16) {
      _mm256_storeu_si256(reinterpret_cast<__m256i*>(out + k), (__m256i)_mm512_cvtneps_pbh(_mm512_loadu_ps(column + k)));
    }
    for (; k < layer.inputs; ++k) out[k] = bf16_bits(column[k]);
    if (layer.inputs % 2 != 0) out[layer.inputs] = 0;
  }
  const bool norm = layer.norm_gain != nullptr, relu_here = layer.relu && !norm;
  const int outputs = layer.outputs;
  int row = 0;
  constexpr int kBig = V::kBigTile;
  for (; row + kBig * kWidth <= outputs; row += kBig * kWidth) {
    if (relu_here) {
      bf16_row_panel<kBig, false, true>(y, ldy, n, packed, padded_rows, xb, pairs, layer.bias, row, kWidth);
    } else {
      bf16_row_panel<kBig, false, false>(y, ldy, n, packed, padded_rows, xb, pairs, layer.bias, row, kWidth);
    }
  }
  for (; row < outputs; row += kWidth) {
    const int rows = outputs - row < kWidth ? outputs - row : kWidth;
    if (relu_here) {
      bf16_row_panel<1, true, true>(y, ldy, n, packed, padded_rows, xb, pairs, layer.bias, row, rows);
    } else {
      bf16_row_panel<1, true, false>(y, ldy, n, packed, padded_rows, xb, pairs, layer.bias, row, rows);
    }
  }
  if (!norm) return;
  if (layer.relu) {
    normalize_block<true>(y, ldy, n, outputs, layer.norm_gain, layer.norm_bias);
  } else {
    normalize_block<false>(y, ldy, n, outputs, layer.norm_gain, layer.norm_bias);
  }
}

}  // namespace

void bf16_chain(Block y, ConstBlock x, int64_t n, const DenseLayerView* layers, const uint16_t* const* packed,
                int64_t count, float* scratch) {
  chain_blocks(y, x, n, layers, count, scratch,
               [&](int64_t i, float* out, int64_t out_stride, const float* in, int64_t in_stride, int64_t columns,
                   const float* transposed) {
                 if (packed[i] != nullptr) {
                   bf16_layer_block(out, out_stride, in, in_stride, columns, layers[i], packed[i]);
                 } else {
                   layer_block(out, out_stride, in, in_stride, columns, layers[i], transposed);
                 }
               });
}

}  // namespace slgp::nn::avx512bf16_kernels
