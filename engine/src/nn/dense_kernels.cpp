// The dense-layer kernels' dispatch: the instruction set of kernel_isa()
// (cpu_features.h), or the one a caller names.
#include "slgp/engine/nn/dense_kernels.h"

#include "dense_kernels_isa.h"

namespace slgp::nn {
namespace {

struct KernelTable {
  void (*forward)(Block, ConstBlock, int64_t, const DenseLayerView&);
  void (*chain_forward)(Block, ConstBlock, int64_t, const DenseLayerView*, int64_t, float*);
  int64_t (*chain_scratch)(const DenseLayerView*, int64_t);
  void (*backward_input)(Block, const float*, int, int, ConstBlock, int64_t, float*);
  void (*backward_weight)(float*, int, int, ConstBlock, ConstBlock, int64_t);
};

const KernelTable& table(KernelIsa isa) {
  static const KernelTable generic{detail::dense_forward_generic, detail::dense_chain_forward_generic,
                                   detail::dense_chain_scratch_generic,
                                   detail::dense_backward_input_generic, detail::dense_backward_weight_generic};
  static const KernelTable avx2{detail::dense_forward_avx2, detail::dense_chain_forward_avx2,
                                detail::dense_chain_scratch_avx2,
                                   detail::dense_backward_input_avx2, detail::dense_backward_weight_avx2};
  static const KernelTable avx512{detail::dense_forward_avx512, detail::dense_chain_forward_avx512,
                                  detail::dense_chain_scratch_avx512,
                                   detail::dense_backward_input_avx512, detail::dense_backward_weight_avx512};
  switch (isa) {
    case KernelIsa::avx2: return avx2;
    case KernelIsa::avx512: return avx512;
    case KernelIsa::generic: break;
  }
  return generic;
}

}  // namespace

void dense_forward(Block y, ConstBlock x, int64_t n, const DenseLayerView& layer) {
  dense_forward(kernel_isa(), y, x, n, layer);
}

void dense_chain_forward(Block y, ConstBlock x, int64_t n, std::span<const DenseLayerView> layers, float* scratch) {
  dense_chain_forward(kernel_isa(), y, x, n, layers, scratch);
}

int64_t dense_chain_scratch(std::span<const DenseLayerView> layers) {
  // The largest of every set's needs, so a buffer sized once serves any set.
  int64_t floats = 0;
  for (KernelIsa isa : {KernelIsa::generic, KernelIsa::avx2, KernelIsa::avx512}) {
    const int64_t need = table(isa).chain_scratch(layers.data(), static_cast<int64_t>(layers.size()));
    floats = need > floats ? need : floats;
  }
  return floats;
}

void dense_forward(KernelIsa isa, Block y, ConstBlock x, int64_t n, const DenseLayerView& layer) {
  if (n > 0) table(isa).forward(y, x, n, layer);
}

void dense_chain_forward(KernelIsa isa, Block y, ConstBlock x, int64_t n, std::span<const DenseLayerView> layers,
                         float* scratch) {
  if (n > 0 && !layers.empty()) {
    table(isa).chain_forward(y, x, n, layers.data(), static_cast<int64_t>(layers.size()), scratch);
  }
}

void dense_backward_input(Block dx, const float* weight, int outputs, int inputs, ConstBlock dy, int64_t n,
                          float* transposed) {
  if (n > 0) table(kernel_isa()).backward_input(dx, weight, outputs, inputs, dy, n, transposed);
}

void dense_backward_weight(float* weight_grad, int outputs, int inputs, ConstBlock dy, ConstBlock x, int64_t n) {
  if (n > 0) table(kernel_isa()).backward_weight(weight_grad, outputs, inputs, dy, x, n);
}

}  // namespace slgp::nn
