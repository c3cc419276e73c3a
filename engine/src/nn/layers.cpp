// Batch kernels for the layers in layers.h. Linear's products go to the dense
// kernels (dense_kernels.h: register tiles dispatched by instruction set, one
// summation order on every set); per-column work runs over contiguous columns, and
// LayerNorm's statistics a packet of columns at a time with Eigen's packet
// primitives (AVX2, AVX-512 or SSE, whichever the build targets).

// GCC 12 flags Eigen's AVX-512 packet code with false -Wmaybe-uninitialized
// warnings (GCC bug 105593, fixed in GCC 13).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include "slgp/engine/nn/layers.h"

#include "slgp/engine/nn/dense_kernels.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <utility>

namespace slgp::nn {
namespace {

Parameter make_parameter(const std::string& name, Eigen::Index rows, Eigen::Index cols) {
  return Parameter{name, Matrix::Zero(rows, cols), Matrix::Zero(rows, cols)};
}

// Eigen's packet of floats (AVX2: 8 lanes, AVX-512: 16); GCC warns that the
// vector type's attributes are dropped in template arguments, which is harmless.
#pragma GCC diagnostic ignored "-Wignored-attributes"
using Packet = Eigen::internal::packet_traits<float>::type;
constexpr Eigen::Index kPacket = Eigen::internal::packet_traits<float>::size;

// LayerNorm's column statistics, mean and 1 / sqrt(var + eps), in two passes
// (the mean, then the mean squared deviation, as PyTorch; not E[x²] − mean²,
// which loses the variance of a column far from zero). Each column sums its
// floats packet by packet into one accumulator, then the accumulator's lanes
// pairwise, (l0 + l1) + (l2 + l3) ..., then the n mod packet last floats in
// order. kPacket columns at a time run side by side, their lane sums taken by
// transposing the accumulators, so the additions of one column do not wait on
// one another's latency; a column left over runs alone in the same order, so
// a column's statistics never depend on its neighbours or the batch size.
struct Moments {
  float mean = 0, inverse_std = 0;
};

float pairwise_lane_sum(const Packet& packet) {
  float lanes[kPacket];
  Eigen::internal::pstoreu(lanes, packet);
  for (Eigen::Index width = kPacket; width > 1; width /= 2) {
    for (Eigen::Index i = 0; i < width / 2; ++i) lanes[i] = lanes[2 * i] + lanes[2 * i + 1];
  }
  return lanes[0];
}

// Lane c of the result is pairwise_lane_sum(block.packet[c]). (Templates, so
// that a build without vector packets never instantiates them.)
template <int kColumns>
Packet pairwise_lane_sums(Eigen::internal::PacketBlock<Packet, kColumns>& block) {
  Eigen::internal::ptranspose(block);
  for (Eigen::Index width = kPacket; width > 1; width /= 2) {
    for (Eigen::Index i = 0; i < width / 2; ++i) {
      block.packet[i] = Eigen::internal::padd(block.packet[2 * i], block.packet[2 * i + 1]);
    }
  }
  return block.packet[0];
}

float inverse_std_of(float variance) { return 1.0f / std::sqrt(variance + LayerNorm::kEpsilon); }

// inverse_std_of lane by lane, with the exact square-root instruction (IEEE
// division and square root are correctly rounded, so each lane gets the
// scalar's bits; Eigen's psqrt is an approximation under EIGEN_FAST_MATH).
Packet inverse_stds_of(const Packet& variances) {
  using namespace Eigen::internal;
  const Packet shifted = padd(variances, pset1<Packet>(LayerNorm::kEpsilon));
#if defined(EIGEN_VECTORIZE_AVX512)
  const Packet root = _mm512_sqrt_ps(shifted);
#elif defined(EIGEN_VECTORIZE_AVX)
  const Packet root = _mm256_sqrt_ps(shifted);
#elif defined(EIGEN_VECTORIZE_SSE)
  const Packet root = _mm_sqrt_ps(shifted);
#else
  float lanes[kPacket];
  pstoreu(lanes, shifted);
  for (float& lane : lanes) lane = std::sqrt(lane);
  const Packet root = ploadu<Packet>(lanes);
#endif
  return pdiv(pset1<Packet>(1.0f), root);
}

Moments column_moments(const float* x, Eigen::Index n) {
  using namespace Eigen::internal;
  const Eigen::Index packed = n / kPacket * kPacket;
  Packet sum = pset1<Packet>(0.0f);
  for (Eigen::Index i = 0; i < packed; i += kPacket) sum = padd(sum, ploadu<Packet>(x + i));
  float total = pairwise_lane_sum(sum);
  for (Eigen::Index i = packed; i < n; ++i) total += x[i];
  const float mean = total / static_cast<float>(n);

  const Packet packet_mean = pset1<Packet>(mean);
  Packet squares = pset1<Packet>(0.0f);
  for (Eigen::Index i = 0; i < packed; i += kPacket) {
    const Packet deviation = psub(ploadu<Packet>(x + i), packet_mean);
    squares = pmadd(deviation, deviation, squares);
  }
  float total_squares = pairwise_lane_sum(squares);
  for (Eigen::Index i = packed; i < n; ++i) total_squares = std::fma(x[i] - mean, x[i] - mean, total_squares);
  return {mean, inverse_std_of(total_squares / static_cast<float>(n))};
}

// The statistics of kPacket columns: columns[c] points at column c's n floats.
template <int kColumns>
void block_moments(Moments* moments, const float* const* columns, Eigen::Index n) {
  using namespace Eigen::internal;
  static_assert(kColumns == kPacket);
  const Eigen::Index packed = n / kPacket * kPacket;
  PacketBlock<Packet, kColumns> block;
  for (Packet& packet : block.packet) packet = pset1<Packet>(0.0f);
  for (Eigen::Index i = 0; i < packed; i += kPacket) {
    for (Eigen::Index c = 0; c < kPacket; ++c) block.packet[c] = padd(block.packet[c], ploadu<Packet>(columns[c] + i));
  }
  float sums[kPacket];
  pstoreu(sums, pairwise_lane_sums(block));
  for (Eigen::Index c = 0; c < kPacket; ++c) {
    for (Eigen::Index i = packed; i < n; ++i) sums[c] += columns[c][i];
    moments[c].mean = sums[c] / static_cast<float>(n);
  }

  for (Packet& packet : block.packet) packet = pset1<Packet>(0.0f);
  for (Eigen::Index i = 0; i < packed; i += kPacket) {
    for (Eigen::Index c = 0; c < kPacket; ++c) {
      const Packet deviation = psub(ploadu<Packet>(columns[c] + i), pset1<Packet>(moments[c].mean));
      block.packet[c] = pmadd(deviation, deviation, block.packet[c]);
    }
  }
  pstoreu(sums, pairwise_lane_sums(block));
  for (Eigen::Index c = 0; c < kPacket; ++c) {
    const float mean = moments[c].mean;
    for (Eigen::Index i = packed; i < n; ++i) sums[c] = std::fma(columns[c][i] - mean, columns[c][i] - mean, sums[c]);
  }
  pstoreu(sums, inverse_stds_of(pdiv(ploadu<Packet>(sums), pset1<Packet>(static_cast<float>(n)))));
  for (Eigen::Index c = 0; c < kPacket; ++c) moments[c].inverse_std = sums[c];
}

// Calls visit(j, moments) for every column j of x.
template <typename Visit>
void for_each_column_moments(const ConstMatrixRef& x, Visit&& visit) {
  const Eigen::Index n = x.rows(), columns = x.cols();
  Eigen::Index j = 0;
  if constexpr (kPacket > 1) {
    Moments moments[kPacket];
    const float* pointers[kPacket];
    for (; j + kPacket <= columns; j += kPacket) {
      for (Eigen::Index c = 0; c < kPacket; ++c) pointers[c] = x.col(j + c).data();
      block_moments<kPacket>(moments, pointers, n);
      for (Eigen::Index c = 0; c < kPacket; ++c) visit(j + c, moments[c]);
    }
  }
  for (; j < columns; ++j) visit(j, column_moments(x.col(j).data(), n));
}

// One column's output, y = gain * x̂ + bias with x̂ = (x − mean) · inverse_std,
// rectified when kRelu, keeping x̂ in `normalized` unless it is null. Element
// by element, so x, normalized and y may be one buffer. forward() and
// forward_relu() both run this, so they agree bit for bit.
template <bool kRelu>
void normalize_column(float* y, float* normalized, const float* x, const float* gain, const float* bias,
                      Eigen::Index n, float mean, float inverse_std) {
  using namespace Eigen::internal;
  const Packet packet_mean = pset1<Packet>(mean), packet_inverse_std = pset1<Packet>(inverse_std);
  const Packet zero = pset1<Packet>(0.0f);
  Eigen::Index i = 0;
  for (; i + kPacket <= n; i += kPacket) {
    const Packet x_hat = pmul(psub(ploadu<Packet>(x + i), packet_mean), packet_inverse_std);
    if (normalized != nullptr) pstoreu(normalized + i, x_hat);
    Packet out = pmadd(ploadu<Packet>(gain + i), x_hat, ploadu<Packet>(bias + i));
    if constexpr (kRelu) out = pmax(out, zero);
    pstoreu(y + i, out);
  }
  for (; i < n; ++i) {
    const float x_hat = (x[i] - mean) * inverse_std;
    if (normalized != nullptr) normalized[i] = x_hat;
    const float out = std::fma(gain[i], x_hat, bias[i]);
    y[i] = kRelu ? std::max(out, 0.0f) : out;
  }
}

}  // namespace

Linear::Linear(int input, int output, const std::string& name)
    : weight(make_parameter(name + ".weight", output, input)),
      bias(make_parameter(name + ".bias", output, 1)),
      weight_transposed_(input, output) {}

void Linear::init(Rng& rng) {
  const float bound = 1.0f / std::sqrt(static_cast<float>(input()));
  for (Eigen::Index i = 0; i < weight.value.size(); ++i) weight.value.data()[i] = rng.uniform(-bound, bound);
  for (Eigen::Index i = 0; i < bias.value.size(); ++i) bias.value.data()[i] = rng.uniform(-bound, bound);
}

// Layers with fewer outputs take the kernels' lane order (dense_kernels.h),
// which the sparse products do not follow.
constexpr int kSparseInputMinOutputs = 16;

void Linear::forward(MatrixRef y, const ConstMatrixRef& x) const {
  assert(x.rows() == input() && y.rows() == output() && y.cols() == x.cols());
  const DenseLayerView layer{weight.value.data(), bias.value.data(), nullptr, nullptr, input(), output(), false};
  if (sparse_input && output() >= kSparseInputMinOutputs) {
    return sparse_input_forward({y.data(), y.outerStride()}, {x.data(), x.outerStride()}, x.cols(), layer);
  }
  dense_forward({y.data(), y.outerStride()}, {x.data(), x.outerStride()}, x.cols(), layer);
}

void Linear::backward_parameters(const ConstMatrixRef& dy, const ConstMatrixRef& x) {
  assert(dy.rows() == output() && x.rows() == input() && dy.cols() == x.cols());
  if (sparse_input && output() >= kSparseInputMinOutputs) {
    sparse_input_backward_weight(weight.grad.data(), output(), input(), {dy.data(), dy.outerStride()},
                                 {x.data(), x.outerStride()}, dy.cols());
  } else {
    dense_backward_weight(weight.grad.data(), output(), input(), {dy.data(), dy.outerStride()},
                          {x.data(), x.outerStride()}, dy.cols());
  }
  bias.grad.col(0) += dy.rowwise().sum();
}

void Linear::backward(MatrixRef dx, const ConstMatrixRef& dy, const ConstMatrixRef& x) {
  assert(dx.rows() == input() && dx.cols() == dy.cols());
  backward_parameters(dy, x);
  if (weight_transposed_.size() != weight.value.size()) weight_transposed_.resize(input(), output());
  dense_backward_input({dx.data(), dx.outerStride()}, weight.value.data(), output(), input(),
                       {dy.data(), dy.outerStride()}, dy.cols(), weight_transposed_.data());
}

LayerNorm::LayerNorm(int features, const std::string& name)
    : gain{name + ".gain", Matrix::Ones(features, 1), Matrix::Zero(features, 1)},
      bias(make_parameter(name + ".bias", features, 1)) {}

void LayerNorm::forward(MatrixRef y, MatrixRef normalized, MatrixRef inverse_std,
                        const ConstMatrixRef& x) const {
  assert(x.rows() == features() && y.rows() == features() && normalized.rows() == features());
  assert(y.cols() == x.cols() && normalized.cols() == x.cols() && inverse_std.cols() == x.cols());
  // All statistics of a block of columns are taken before any of them is
  // written: x may be the same buffer as normalized.
  for_each_column_moments(x, [&](Eigen::Index j, const Moments& moments) {
    inverse_std(0, j) = moments.inverse_std;
    normalize_column<false>(y.col(j).data(), normalized.col(j).data(), x.col(j).data(), gain.value.data(),
                            bias.value.data(), x.rows(), moments.mean, moments.inverse_std);
  });
}

void LayerNorm::forward_relu(MatrixRef y, const ConstMatrixRef& x) const {
  assert(x.rows() == features() && y.rows() == features() && y.cols() == x.cols());
  for_each_column_moments(x, [&](Eigen::Index j, const Moments& moments) {
    normalize_column<true>(y.col(j).data(), nullptr, x.col(j).data(), gain.value.data(), bias.value.data(),
                           x.rows(), moments.mean, moments.inverse_std);
  });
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
