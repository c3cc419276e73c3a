// Shared helpers for the neural-net tests: seeded random matrices, a
// central-difference gradient checker and the tolerances the tests use.
#pragma once

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "slgp/engine/nn/tensor.h"
#include "slgp/engine/rng.h"

namespace slgp::nn::testing {

// Central-difference step relative to max(1, |value|): sqrt(float epsilon)
// (3.5e-4) scaled by 3, because the functions under test run in float and their
// rounding noise, divided by 2h, dominates the O(h^2) truncation error.
inline constexpr double kFiniteDifferenceStep = 3.0 * 3.4526698e-4;
// |analytic - numeric| <= kGradientAbsoluteTolerance + kGradientRelativeTolerance * max(|analytic|, |numeric|).
inline constexpr double kGradientAbsoluteTolerance = 5e-4;
inline constexpr double kGradientRelativeTolerance = 2e-3;
// One-sided differences farther apart than this (absolute + relative to the
// central difference) mean a kink inside the step; curvature alone gives
// about h |f''|.
inline constexpr double kKinkAbsoluteGap = 2e-3;
inline constexpr double kKinkRelativeGap = 1e-2;
// For forward values worked out by hand.
inline constexpr float kForwardTolerance = 1e-5f;
// Inputs of ReLU gradient checks stay this far from the kink at 0.
inline constexpr float kReluKinkMargin = 0.05f;

inline Matrix random_matrix(Eigen::Index rows, Eigen::Index cols, Rng& rng, float scale = 1.0f) {
  Matrix result(rows, cols);
  for (Eigen::Index i = 0; i < result.size(); ++i) result.data()[i] = scale * rng.normal();
  return result;
}

// Weighted sum of `output` with `probe` in double: a scalar whose gradient
// with respect to `output` is `probe`, so `probe` is the dy to backpropagate.
inline double probe_loss(const ConstMatrixRef& output, const Matrix& probe) {
  double sum = 0.0;
  for (Eigen::Index j = 0; j < output.cols(); ++j) {
    for (Eigen::Index i = 0; i < output.rows(); ++i) sum += static_cast<double>(probe(i, j)) * output(i, j);
  }
  return sum;
}

// d loss / d values by central differences, perturbing each element of
// `values` in place (and restoring it). An element whose forward and backward
// one-sided differences disagree by more than the kink gap has a
// kink (a ReLU switching) inside its step; its central difference means
// nothing there, so it is returned as NaN and the comparison skips it.
inline Matrix numeric_gradient(const std::function<double()>& loss, Matrix& values) {
  Matrix gradient(values.rows(), values.cols());
  const double loss_here = loss();
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    const float original = values.data()[i];
    const float step = static_cast<float>(kFiniteDifferenceStep * std::max(1.0, std::abs(double{original})));
    const float plus = original + step;
    const float minus = original - step;
    values.data()[i] = plus;
    const double loss_plus = loss();
    values.data()[i] = minus;
    const double loss_minus = loss();
    values.data()[i] = original;
    // The float steps actually taken, not the requested ones.
    const double forward_difference = (loss_plus - loss_here) / (double{plus} - original);
    const double backward_difference = (loss_here - loss_minus) / (double{original} - minus);
    const double central_difference = (loss_plus - loss_minus) / (double{plus} - minus);
    const double allowed_gap = kKinkAbsoluteGap + kKinkRelativeGap * std::abs(central_difference);
    gradient.data()[i] = std::abs(forward_difference - backward_difference) > allowed_gap
                             ? std::numeric_limits<float>::quiet_NaN()
                             : static_cast<float>(central_difference);
  }
  return gradient;
}

// Compares element by element, skipping the NaN (kink) elements of `numeric`;
// at most half of the elements (or one) may be skipped. (One ReLU input near
// 0 in the first layer of an Mlp with LayerNorm moves with every first-layer
// weight, so whole tensors can have several skipped elements.)
inline void expect_gradients_match(const Matrix& analytic, const Matrix& numeric, const std::string& what) {
  ASSERT_EQ(analytic.rows(), numeric.rows()) << what;
  ASSERT_EQ(analytic.cols(), numeric.cols()) << what;
  int mismatches = 0;
  int skipped = 0;
  double numeric_norm_squared = 0.0;
  for (Eigen::Index i = 0; i < analytic.size(); ++i) {
    const double a = analytic.data()[i];
    const double n = numeric.data()[i];
    if (std::isnan(n)) {
      ++skipped;
      continue;
    }
    numeric_norm_squared += n * n;
    const double allowed = kGradientAbsoluteTolerance + kGradientRelativeTolerance * std::max(std::abs(a), std::abs(n));
    if (!(std::abs(a - n) <= allowed) && ++mismatches <= 5) {
      ADD_FAILURE() << what << " element " << i << ": analytic " << a << ", numeric " << n;
    }
  }
  EXPECT_EQ(mismatches, 0) << what << ": " << mismatches << " of " << analytic.size() << " elements differ";
  EXPECT_LE(skipped, std::max<Eigen::Index>(1, analytic.size() / 2))
      << what << ": too many elements near a kink to check";
  EXPECT_LT(skipped, analytic.size()) << what << ": no element could be checked";
  // Guard against a check that passes because everything is zero.
  EXPECT_GT(numeric_norm_squared, 0.0) << what << ": numeric gradient is all zero";
}

}  // namespace slgp::nn::testing
