// The entry points every instruction set's kernel file defines (internal to
// the library: dense_kernels.cpp dispatches to them).
#pragma once

#include <cstdint>

#include "slgp/engine/nn/dense_kernels.h"

#define SLGP_DENSE_KERNEL_ENTRY_POINTS(isa)                                                                    \
  void dense_forward_##isa(Block y, ConstBlock x, int64_t n, const DenseLayerView& layer);                     \
  void dense_chain_forward_##isa(Block y, ConstBlock x, int64_t n, const DenseLayerView* layers, int64_t count, \
                                 float* scratch);                                                              \
  int64_t dense_chain_scratch_##isa(const DenseLayerView* layers, int64_t count);                               \
  void dense_backward_input_##isa(Block dx, const float* weight, int outputs, int inputs, ConstBlock dy, int64_t n, \
                                  float* transposed);                                                          \
  void dense_backward_weight_##isa(float* weight_grad, int outputs, int inputs, ConstBlock dy, ConstBlock x,     \
                                   int64_t n);

namespace slgp::nn::detail {
SLGP_DENSE_KERNEL_ENTRY_POINTS(generic)
SLGP_DENSE_KERNEL_ENTRY_POINTS(avx2)
SLGP_DENSE_KERNEL_ENTRY_POINTS(avx512)
}  // namespace slgp::nn::detail

// Defines the entry points of `isa` from the functions of dense_kernels_impl.h.
#define SLGP_DEFINE_DENSE_KERNEL_ENTRY_POINTS(isa)                                                              \
  namespace slgp::nn::detail {                                                                                  \
  void dense_forward_##isa(Block y, ConstBlock x, int64_t n, const DenseLayerView& layer) {                     \
    isa##_kernels::forward(y, x, n, layer);                                                                     \
  }                                                                                                             \
  void dense_chain_forward_##isa(Block y, ConstBlock x, int64_t n, const DenseLayerView* layers, int64_t count, \
                                 float* scratch) {                                                              \
    isa##_kernels::chain_forward(y, x, n, layers, count, scratch);                                              \
  }                                                                                                             \
  int64_t dense_chain_scratch_##isa(const DenseLayerView* layers, int64_t count) {                              \
    return isa##_kernels::chain_scratch(layers, count);                                                         \
  }                                                                                                             \
  void dense_backward_input_##isa(Block dx, const float* weight, int outputs, int inputs, ConstBlock dy, int64_t n, \
                                  float* transposed) {                                                          \
    isa##_kernels::backward_input(dx, weight, outputs, inputs, dy, n, transposed);                              \
  }                                                                                                             \
  void dense_backward_weight_##isa(float* weight_grad, int outputs, int inputs, ConstBlock dy, ConstBlock x,     \
                                   int64_t n) {                                                                 \
    isa##_kernels::backward_weight(weight_grad, outputs, inputs, dy, x, n);                                     \
  }                                                                                                             \
  }
