// Inference kernels for dense layers, y = relu?(layer_norm?(W x + b)), over
// column-major (features, n) blocks: register-blocked micro-kernels with the
// bias, LayerNorm and ReLU done in the GEMM's epilogue while the output tile is
// in L1, and a whole chain of layers run depth-first over blocks of columns so
// that activations never leave L1/L2. One implementation per instruction set
// (cpu_features.h), chosen at run time.
//
// Every path computes every number in the same order, so the generic, AVX2
// and AVX-512 kernels give the same bits (tests DenseKernels.*):
//   - a layer with 16 or more outputs: each output from 0 by one fused
//     multiply-add per input in input order, then + b;
//   - with fewer than 16 outputs (a network's last layer): the inputs in 16
//     lanes (input i in lane i mod 16, an FMA per input), the lanes summed by
//     halving (lane l + lane l+8, then +4, +2, +1), the inputs past the last
//     whole 16 added in order by FMA, then + b;
//   - LayerNorm: the mean, then the mean squared deviation, each summed in the
//     same 16 lanes and halving order, 1/sqrt(var + eps) correctly rounded,
//     then max(gain · (x − mean) · inv_std + bias, 0) element by element.
// A column's numbers never depend on its neighbours, the batch size or the
// blocking. Linear's forward and backward (layers.h) run these too.
#pragma once

#include <cstdint>
#include <span>

#include "slgp/engine/nn/cpu_features.h"

namespace slgp::nn {

// One layer's parameters as views (owned by the Linear and LayerNorm).
struct DenseLayerView {
  const float* weight = nullptr;     // (outputs, inputs), column-major
  const float* bias = nullptr;       // (outputs)
  const float* norm_gain = nullptr;  // LayerNorm gain (outputs), or null for no LayerNorm
  const float* norm_bias = nullptr;  // LayerNorm bias (outputs), with norm_gain
  int inputs = 0;
  int outputs = 0;
  bool relu = false;  // max(·, 0) after the LayerNorm (or after + b without one)
};

// A column-major block: element (i, j) at data[i + j * stride], stride ≥ rows.
struct ConstBlock {
  const float* data = nullptr;
  int64_t stride = 0;
};
struct Block {
  float* data = nullptr;
  int64_t stride = 0;
};

// y (layer.outputs, n) from x (layer.inputs, n). y must not overlap x.
void dense_forward(Block y, ConstBlock x, int64_t n, const DenseLayerView& layer);

// The layers one after the other, y (last outputs, n) from x (first inputs, n),
// depth-first over blocks of columns; `scratch` holds at least
// dense_chain_scratch(layers) floats. Gives the bits of dense_forward layer by layer.
void dense_chain_forward(Block y, ConstBlock x, int64_t n, std::span<const DenseLayerView> layers,
                         float* scratch);
int64_t dense_chain_scratch(std::span<const DenseLayerView> layers);

// Training's products through the same tiles (the same order on every set):
// dx (inputs, n) = W^T dy for W (outputs, inputs), each element from 0 by one
// FMA per output in order; `transposed` holds inputs × outputs floats of scratch.
void dense_backward_input(Block dx, const float* weight, int outputs, int inputs, ConstBlock dy, int64_t n,
                          float* transposed);
// dW (outputs, inputs, contiguous) += dy x^T: each element's sum over the n
// columns from 0 in column order, then added to dW.
void dense_backward_weight(float* weight_grad, int outputs, int inputs, ConstBlock dy, ConstBlock x, int64_t n);

// dense_forward and dense_backward_weight for an x that is mostly zeros (the
// language aligner's hashed bag-of-words features), for layers of 16 or more
// outputs only (fewer take the lane order above): each sum over the non-zero
// inputs only, in the same order. A zero term adds exactly nothing to a sum
// that starts at +0 (its product is ±0, and such a sum is never −0), so with
// finite weights these give the same bits at a cost that grows with the
// non-zero entries, not with the inputs.
void sparse_input_forward(Block y, ConstBlock x, int64_t n, const DenseLayerView& layer);
void sparse_input_backward_weight(float* weight_grad, int outputs, int inputs, ConstBlock dy, ConstBlock x,
                                  int64_t n);

// The same with the kernels of one instruction set (tests and benchmarks);
// the set must be supported (cpu_features.h).
void dense_forward(KernelIsa isa, Block y, ConstBlock x, int64_t n, const DenseLayerView& layer);
void dense_chain_forward(KernelIsa isa, Block y, ConstBlock x, int64_t n, std::span<const DenseLayerView> layers,
                         float* scratch);

}  // namespace slgp::nn
