// Batch kernels for the layers in layers.h. Products go to Eigen's GEMM
// through .noalias(); per-column work runs over contiguous columns.

// GCC 12 flags Eigen's AVX-512 packet code with false -Wmaybe-uninitialized
// warnings (GCC bug 105593, fixed in GCC 13).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "slgp/engine/nn/layers.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

namespace slgp::nn {
namespace {

Parameter make_parameter(const std::string& name, Eigen::Index rows, Eigen::Index cols) {
  return Parameter{name, Matrix::Zero(rows, cols), Matrix::Zero(rows, cols)};
}

// A LayerNorm column's mean and 1 / sqrt(var + eps) (two passes, as PyTorch).
template <typename Column>
std::pair<float, float> column_moments(const Column& x) {
  const float mean = x.mean();
  const float variance = (x.array() - mean).square().mean();
  return {mean, 1.0f / std::sqrt(variance + LayerNorm::kEpsilon)};
}

}  // namespace

Linear::Linear(int input, int output, const std::string& name)
    : weight(make_parameter(name + ".weight", output, input)),
      bias(make_parameter(name + ".bias", output, 1)) {}

void Linear::init(Rng& rng) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(input()));
  for (Eigen::Index i = 0; i < weight.value.size(); ++i) weight.value.data()[i] = rng.uniform(-bound, bound);
  for (Eigen::Index i = 0; i < bias.value.size(); ++i) bias.value.data()[i] = rng.uniform(-bound, bound);
}

void Linear::forward(MatrixRef y, const ConstMatrixRef& x) const {
  assert(x.rows() == input() && y.rows() == output() && y.cols() == x.cols());
  // Eigen's `y = W x` zero-fills y before accumulating; filling it with b instead
  // saves a pass.
  y.colwise() = bias.value.col(0);
  y.noalias() += weight.value * x;
}

void Linear::backward_parameters(const ConstMatrixRef& dy, const ConstMatrixRef& x) {
  assert(dy.rows() == output() && x.rows() == input() && dy.cols() == x.cols());
  weight.grad.noalias() += dy * x.transpose();
  bias.grad.col(0) += dy.rowwise().sum();
}

void Linear::backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& x) {
  assert(dx.rows() == input() && dx.cols() == dy.cols());
  backward_parameters(dy, x);
  dx.noalias() = weight.value.transpose() * dy;
}

LayerNorm::LayerNorm(int features, const std::string& name)
    : gain{name + ".gain", Matrix::Ones(features, 1), Matrix::Zero(features, 1)},
      bias(make_parameter(name + ".bias", features, 1)) {}

void LayerNorm::forward(MatrixRef y, MatrixRef normalized, MatrixRef inverse_std,
                        const ConstMatrixRef& x) const {
  assert(x.rows() == features() && y.rows() == features() && normalized.rows() == features());
  assert(y.cols() == x.cols() && normalized.cols() == x.cols() && inverse_std.cols() == x.cols());
  const auto gain_column = gain.value.col(0).array();
  const auto bias_column = bias.value.col(0).array();
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    const auto [mean, column_inverse_std] = column_moments(x.col(j));
    inverse_std(0, j) = column_inverse_std;
    normalized.col(j).array() = (x.col(j).array() - mean) * column_inverse_std;
    y.col(j).array() = gain_column * normalized.col(j).array() + bias_column;
  }
}

void LayerNorm::forward_relu(MatrixRef y, const ConstMatrixRef& x) const {
  assert(x.rows() == features() && y.rows() == features() && y.cols() == x.cols());
  const auto gain_column = gain.value.col(0).array();
  const auto bias_column = bias.value.col(0).array();
  for (Eigen::Index j = 0; j < x.cols(); ++j) {
    const auto [mean, column_inverse_std] = column_moments(x.col(j));
    y.col(j).array() = (gain_column * ((x.col(j).array() - mean) * column_inverse_std) + bias_column).cwiseMax(0.0f);
  }
}

void LayerNorm::backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& normalized,
                         const ConstMatrixRef& inverse_std) {
  assert(dy.rows() == features() && dx.rows() == features() && normalized.rows() == features());
  const auto gain_column = gain.value.col(0).array();
  const float inverse_features = 1.0f / static_cast<float>(features());
  for (Eigen::Index j = 0; j < dy.cols(); ++j) {
    const auto dy_column = dy.col(j).array();
    const auto normalized_column = normalized.col(j).array();
    // Parameter gradients first: dx may overwrite dy.
    gain.grad.col(0).array() += dy_column * normalized_column;
    bias.grad.col(0).array() += dy_column;
    // With g = gain * dy: dx = inverse_std * (g - mean(g) - x̂ * mean(g * x̂)).
    const float mean_scaled = (gain_column * dy_column).sum() * inverse_features;
    const float mean_scaled_times_normalized = (gain_column * dy_column * normalized_column).sum() * inverse_features;
    dx.col(j).array() = inverse_std(0, j) * (gain_column * dy_column - mean_scaled -
                                             normalized_column * mean_scaled_times_normalized);
  }
}

void relu_forward(MatrixRef y, const ConstMatrixRef& x) {
  assert(y.rows() == x.rows() && y.cols() == x.cols());
  y = x.cwiseMax(0.0f);
}

void relu_backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& y) {
  assert(dx.rows() == dy.rows() && dx.cols() == dy.cols() && y.rows() == dy.rows() && y.cols() == dy.cols());
  dx = (y.array() > 0.0f).select(dy, 0.0f);
}

void sigmoid_forward(MatrixRef y, const ConstMatrixRef& x) {
  assert(y.rows() == x.rows() && y.cols() == x.cols());
  // exp(-x) overflows to +inf for very negative x, which still gives 0.
  y.array() = (1.0f + (-x.array()).exp()).inverse();
}

void sigmoid_backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& y) {
  assert(dx.rows() == dy.rows() && dx.cols() == dy.cols() && y.rows() == dy.rows() && y.cols() == dy.cols());
  dx.array() = dy.array() * y.array() * (1.0f - y.array());
}

void Dropout::sample_mask(MatrixRef mask, Rng& rng) const {
  assert(probability >= 0.0f && probability < 1.0f);
  const float keep_scale = 1.0f / (1.0f - probability);
  for (Eigen::Index j = 0; j < mask.cols(); ++j) {
    for (Eigen::Index i = 0; i < mask.rows(); ++i) {
      mask(i, j) = rng.uniform_float() >= probability ? keep_scale : 0.0f;
    }
  }
}

void Dropout::forward(MatrixRef y, MatrixRef mask, const ConstMatrixRef& x, Rng& rng) const {
  assert(y.rows() == x.rows() && y.cols() == x.cols() && mask.rows() == x.rows() && mask.cols() == x.cols());
  if (!training || probability == 0.0f) {
    mask.setOnes();
    y = x;
    return;
  }
  sample_mask(mask, rng);
  dropout_apply(y, x, mask);
}

void dropout_in_place(MatrixRef y, float probability, Rng& rng) {
  assert(probability >= 0.0f && probability < 1.0f);
  if (probability == 0.0f) return;
  const float keep_scale = 1.0f / (1.0f - probability);
  const auto threshold = static_cast<uint32_t>(std::lround(static_cast<double>(probability) * 65536.0));
  constexpr Eigen::Index kBlock = 256;  // uniforms drawn per pass, on the stack (prediction never allocates)
  uint16_t uniforms[kBlock];
  for (Eigen::Index j = 0; j < y.cols(); ++j) {
    float* column = y.col(j).data();
    for (Eigen::Index start = 0; start < y.rows(); start += kBlock) {
      const Eigen::Index m = std::min(kBlock, y.rows() - start);
      for (Eigen::Index i = 0; i < m; i += 4) {
        const uint64_t bits = rng.next_u64();
        for (int k = 0; k < 4; ++k) uniforms[i + k] = static_cast<uint16_t>(bits >> (16 * k));
      }
      for (Eigen::Index i = 0; i < m; ++i) column[start + i] *= uniforms[i] >= threshold ? keep_scale : 0.0f;
    }
  }
}

void dropout_apply(MatrixRef y, const ConstMatrixRef& x, const ConstMatrixRef& mask) {
  assert(y.rows() == x.rows() && y.cols() == x.cols() && mask.rows() == x.rows() && mask.cols() == x.cols());
  y.array() = x.array() * mask.array();
}

void dropout_backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& mask) {
  assert(dx.rows() == dy.rows() && dx.cols() == dy.cols() && mask.rows() == dy.rows() && mask.cols() == dy.cols());
  dx.array() = dy.array() * mask.array();
}

}  // namespace slgp::nn
