// Layers of the neural-net core as batch kernels over (features, n) blocks:
// Linear, LayerNorm, ReLU, Dropout and Sigmoid. Each forward writes its output
// into a caller-owned buffer; each backward writes the input gradient and ADDS
// to its parameter gradients. Kernels never allocate, so callers can pass
// `buffer.leftCols(n)` of buffers sized for the largest batch. Argument order
// follows llm.c: outputs first, then const inputs, then sizes and options.
// Composition into networks lives in mlp.h; this file holds no training logic.
#pragma once

#include <string>

#include "slgp/engine/nn/tensor.h"
#include "slgp/engine/rng.h"

namespace slgp::nn {

// y = W x + b, and its backward, through the dense kernels (dense_kernels.h).
struct Linear {
  Parameter weight;  // (output, input)
  Parameter bias;    // (output, 1)
  // The inputs are mostly zeros (hashed bag-of-words features): forward and
  // the weight gradient sum over each column's non-zero inputs only
  // (dense_kernels.h sparse_input_*: the same bits), for 16 or more outputs.
  bool sparse_input = false;

  Linear() = default;
  // Zero weights; call init() for PyTorch's default initialisation.
  Linear(int input, int output, const std::string& name = "linear");
  int input() const { return static_cast<int>(weight.value.cols()); }
  int output() const { return static_cast<int>(weight.value.rows()); }

  // W and b ~ U(-1/sqrt(input), 1/sqrt(input)) as torch.nn.Linear; draws W in
  // column-major order, then b.
  void init(Rng& rng);

  // y (output, n) = W x + b, x (input, n).
  void forward(MatrixRef y, const ConstMatrixRef& x) const;
  // dx (input, n) = W^T dy; dW += dy x^T; db += sum over columns of dy.
  // dy (output, n) and x (input, n) are the forward's output gradient and input.
  void backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& x);
  // As backward, for a first layer whose input gradient nobody needs.
  void backward_parameters(const ConstMatrixRef& dy, const ConstMatrixRef& x);

 private:
  Matrix weight_transposed_;  // (input, output): backward's W^T, scratch sized once
};

// Normalises each column over its features, then scales and shifts per feature
// (torch.nn.LayerNorm over the feature dimension, biased variance).
struct LayerNorm {
  static constexpr float kEpsilon = 1e-5f;
  Parameter gain;  // (features, 1), starts at 1
  Parameter bias;  // (features, 1), starts at 0

  LayerNorm() = default;
  explicit LayerNorm(int features, const std::string& name = "layer_norm");
  int features() const { return static_cast<int>(gain.value.rows()); }

  // y (features, n) = gain * x̂ + bias with x̂ = (x - mean) / sqrt(var + eps).
  // Keeps x̂ in `normalized` (features, n) and 1/sqrt(var + eps) in
  // `inverse_std` (1, n) for backward. `normalized` may be the same buffer as x.
  void forward(MatrixRef y, MatrixRef normalized, MatrixRef inverse_std, const ConstMatrixRef& x) const;
  // Inference: y = max(gain * x̂ + bias, 0) in one pass per column, keeping
  // nothing for backward; the same numbers as forward() then relu_forward().
  // y may be the same buffer as x.
  void forward_relu(MatrixRef y, const ConstMatrixRef& x) const;
  // dx (features, n) from dy (features, n); accumulates the gain and bias
  // gradients. dx may be the same buffer as dy.
  void backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& normalized,
                const ConstMatrixRef& inverse_std);
};

// y = max(x, 0), elementwise. y may be the same buffer as x.
void relu_forward(MatrixRef y, const ConstMatrixRef& x);
// dx = dy where the forward OUTPUT y is positive, else 0 (the gradient at the
// kink x = 0 is taken as 0). dx may be the same buffer as dy.
void relu_backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& y);

// y = 1 / (1 + exp(-x)), elementwise. y may be the same buffer as x.
void sigmoid_forward(MatrixRef y, const ConstMatrixRef& x);
// dx = dy * y * (1 - y) from the forward OUTPUT y. dx may be the same buffer as dy.
void sigmoid_backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& y);

// Inverted dropout: each element is kept with probability 1 - p and scaled by
// 1 / (1 - p), so the expected output equals the input and evaluation needs no
// rescaling. Masks hold the factor per element (0 or 1 / (1 - p)), so a mask
// drawn once can be replayed with dropout_apply. Every column draws its own
// mask, so MC-dropout gets M masks per sample by repeating the sample in M
// columns; a fixed seed gives the same masks again.
struct Dropout {
  float probability = 0.0f;  // chance of zeroing each element, in [0, 1)
  bool training = true;      // mode switch: when false, forward is the identity

  // Fills mask (features, n) column by column: element kept when
  // rng.uniform_float() >= probability.
  void sample_mask(MatrixRef mask, Rng& rng) const;
  // Training: draws a mask, then y = x * mask. Evaluation: mask = 1, y = x.
  // y may be the same buffer as x.
  void forward(MatrixRef y, MatrixRef mask, const ConstMatrixRef& x, Rng& rng) const;
};

// y = x * mask elementwise, with a mask from Dropout::sample_mask or supplied
// by the caller. y may be the same buffer as x.
void dropout_apply(MatrixRef y, const ConstMatrixRef& x, const ConstMatrixRef& mask);
// dx = dy * mask. dx may be the same buffer as dy.
void dropout_backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& mask);

// MC-dropout at prediction time, where no mask is kept: y *= keep / (1 - p)
// in place with fresh keeps, column by column. Each 64-bit draw gives four
// 16-bit uniforms u, kept when u >= round(p 2^16), so p is used to within
// 2^-17 (0.1 acts as 0.100006) at a quarter of the draws of sample_mask, in a
// loop the compiler vectorises.
void dropout_in_place(MatrixRef y, float probability, Rng& rng);

}  // namespace slgp::nn
