// bf16 dense layers (opt-in; AVX512-BF16 only): a layer's weights rounded to
// bf16 and packed in pairs of inputs, its input rounded to bf16 pairs as it is
// read, the products accumulated in FP32 (vdpbf16ps), the epilogue, LayerNorm
// and ReLU in FP32, as dense_kernels.h does them. Layers with fewer than 16
// inputs or outputs, or more than kBf16MaxInputs inputs, stay FP32
// (pack_bf16 returns nothing for them): the first layer reads the state
// itself, the last is a few dot products. Not the FP32 numbers: within
// bf16's rounding of them (8 bits of mantissa in weights and inputs).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "slgp/engine/nn/dense_kernels.h"

namespace slgp::nn {

constexpr int kBf16MaxInputs = 1024;

// Whether this CPU runs them (cpu_features().avx512_bf16).
bool bf16_available();

// The layer's weights as bf16 pairs (pair p of output r at (p · padded + r) · 2,
// padded = outputs rounded up to 16, zeros past the ends; nearest, ties to
// even), or empty for a layer that stays FP32.
std::vector<uint16_t> pack_bf16(const DenseLayerView& layer);

// dense_chain_forward with the layers that have packed weights (non-null
// packed[i], pack_bf16 of layers[i]) in bf16, the others in FP32. `scratch` as
// for dense_chain_forward. Throws slgp::Error without AVX512-BF16.
void dense_chain_forward_bf16(Block y, ConstBlock x, int64_t n, std::span<const DenseLayerView> layers,
                              std::span<const uint16_t* const> packed, float* scratch);

}  // namespace slgp::nn
