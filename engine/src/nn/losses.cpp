// Losses from losses.h as plain loops: they run once per batch on small
// outputs, so clarity and double accumulation matter more than vector width.
#include "slgp/engine/nn/losses.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace slgp::nn {

float mse_loss(MatrixRef grad, const ConstMatrixRef& prediction, const ConstMatrixRef& target) {
  assert(prediction.rows() == target.rows() && prediction.cols() == target.cols());
  assert(grad.rows() == prediction.rows() && grad.cols() == prediction.cols());
  const double count = static_cast<double>(prediction.size());
  const float grad_scale = static_cast<float>(2.0 / count);
  double sum = 0.0;
  for (Eigen::Index j = 0; j < prediction.cols(); ++j) {
    for (Eigen::Index i = 0; i < prediction.rows(); ++i) {
      const float error = prediction(i, j) - target(i, j);
      sum += static_cast<double>(error) * error;
      grad(i, j) = grad_scale * error;
    }
  }
  return static_cast<float>(sum / count);
}

float weighted_bce_with_logits_loss(MatrixRef grad, const ConstMatrixRef& logits, const ConstMatrixRef& target,
                                    float weight_positive, float weight_negative) {
  assert(logits.rows() == target.rows() && logits.cols() == target.cols());
  assert(grad.rows() == logits.rows() && grad.cols() == logits.cols());
  const double count = static_cast<double>(logits.size());
  const float inverse_count = static_cast<float>(1.0 / count);
  double sum = 0.0;
  for (Eigen::Index j = 0; j < logits.cols(); ++j) {
    for (Eigen::Index i = 0; i < logits.rows(); ++i) {
      const float z = logits(i, j);
      const float t = target(i, j);
      const float weight = weight_negative + t * (weight_positive - weight_negative);
      // -[t log s(z) + (1 - t) log(1 - s(z))] = max(z, 0) - z t + log(1 + exp(-|z|)).
      const float exp_minus_abs = std::exp(-std::abs(z));
      const float loss = std::max(z, 0.0f) - z * t + std::log1p(exp_minus_abs);
      const float sigmoid = z >= 0.0f ? 1.0f / (1.0f + exp_minus_abs) : exp_minus_abs / (1.0f + exp_minus_abs);
      sum += static_cast<double>(weight) * loss;
      grad(i, j) = weight * (sigmoid - t) * inverse_count;
    }
  }
  return static_cast<float>(sum / count);
}

float gaussian_kl_loss(MatrixRef grad_mean, MatrixRef grad_logvar, const ConstMatrixRef& mean,
                       const ConstMatrixRef& logvar) {
  assert(mean.rows() == logvar.rows() && mean.cols() == logvar.cols());
  assert(grad_mean.rows() == mean.rows() && grad_mean.cols() == mean.cols());
  assert(grad_logvar.rows() == mean.rows() && grad_logvar.cols() == mean.cols());
  const double batch = static_cast<double>(mean.cols());
  const float inverse_batch = static_cast<float>(1.0 / batch);
  double sum = 0.0;
  for (Eigen::Index j = 0; j < mean.cols(); ++j) {
    for (Eigen::Index i = 0; i < mean.rows(); ++i) {
      const float mu = mean(i, j);
      const float variance = std::exp(logvar(i, j));
      sum += -0.5 * (1.0 + logvar(i, j) - static_cast<double>(mu) * mu - variance);
      grad_mean(i, j) = mu * inverse_batch;
      grad_logvar(i, j) = 0.5f * (variance - 1.0f) * inverse_batch;
    }
  }
  return static_cast<float>(sum / batch);
}

}  // namespace slgp::nn
