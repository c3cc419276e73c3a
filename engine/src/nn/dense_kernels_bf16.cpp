// bf16 weights packed for dense_kernels_bf16.h, and the dispatch to the
// AVX512-BF16 kernels (dense_kernels_avx512bf16.cpp) where the CPU has them.
#include "slgp/engine/nn/dense_kernels_bf16.h"

#include <cstring>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/nn/cpu_features.h"

namespace slgp::nn::avx512bf16_kernels {
void bf16_chain(Block y, ConstBlock x, int64_t n, const DenseLayerView* layers, const uint16_t* const* packed,
                int64_t count, float* scratch);
}  // namespace slgp::nn::avx512bf16_kernels

namespace slgp::nn {

bool bf16_available() { return cpu_features().avx512_bf16; }

std::vector<uint16_t> pack_bf16(const DenseLayerView& layer) {
  if (layer.inputs < 16 || layer.outputs < 16 || layer.inputs > kBf16MaxInputs) return {};
  const int pairs = (layer.inputs + 1) / 2, padded = (layer.outputs + 15) / 16 * 16;
  std::vector<uint16_t> packed(static_cast<size_t>(pairs) * padded * 2, 0);
  const auto bits = [](float f) {  // nearest, ties to even (as vcvtneps2bf16)
    uint32_t u;
    std::memcpy(&u, &f, sizeof(u));
    if ((u & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((u >> 16) | 0x40u);
    u += 0x7fffu + ((u >> 16) & 1u);
    return static_cast<uint16_t>(u >> 16);
  };
  for (int k = 0; k < layer.inputs; ++k) {
    for (int r = 0; r < layer.outputs; ++r) {
      packed[(static_cast<size_t>(k / 2) * padded + r) * 2 + k % 2] =
          bits(layer.weight[static_cast<int64_t>(k) * layer.outputs + r]);
    }
  }
  return packed;
}

void dense_chain_forward_bf16(Block y, ConstBlock x, int64_t n, std::span<const DenseLayerView> layers,
                              std::span<const uint16_t* const> packed, float* scratch) {
  if (!bf16_available()) {
    throw Error(fmt::format("bf16 needs AVX512-BF16, which this CPU ({}) lacks: use precision fp32", cpu_model()));
  }
  if (packed.size() != layers.size()) throw Error("dense_chain_forward_bf16: one packed entry per layer");
  if (n > 0 && !layers.empty()) {
    avx512bf16_kernels::bf16_chain(y, x, n, layers.data(), packed.data(), static_cast<int64_t>(layers.size()),
                                   scratch);
  }
}

}  // namespace slgp::nn
