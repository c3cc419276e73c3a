// Losses: values worked out by hand, PyTorch's reductions, stability at large
// logits, and central-difference checks of every gradient.
#include <cmath>

#include <gtest/gtest.h>

#include "nn_test_util.h"
#include "slgp/engine/nn/losses.h"

namespace slgp::nn {
namespace {

using testing::expect_gradients_match;
using testing::kForwardTolerance;
using testing::numeric_gradient;
using testing::random_matrix;

TEST(MseLoss, ByHand) {
  Matrix prediction(2, 2), target(2, 2), grad(2, 2);
  prediction << 1, 2, 3, 4;
  target << 0, 2, 5, 4;
  // Errors 1, 0, -2, 0: mean of squares over 4 elements = 5 / 4.
  EXPECT_NEAR(mse_loss(grad, prediction, target), 1.25f, kForwardTolerance);
  // 2 * error / 4.
  EXPECT_NEAR(grad(0, 0), 0.5f, kForwardTolerance);
  EXPECT_NEAR(grad(0, 1), 0.0f, kForwardTolerance);
  EXPECT_NEAR(grad(1, 0), -1.0f, kForwardTolerance);
  EXPECT_EQ(mse_loss(grad, target, target), 0.0f);
  EXPECT_TRUE(grad.isZero());
}

TEST(MseLoss, GradientCheck) {
  Rng rng(1);
  Matrix prediction = random_matrix(3, 4, rng);  // (3, 4)
  const Matrix target = random_matrix(3, 4, rng);
  Matrix grad(3, 4), scratch(3, 4);
  mse_loss(grad, prediction, target);
  const auto loss = [&] { return double{mse_loss(scratch, prediction, target)}; };
  expect_gradients_match(grad, numeric_gradient(loss, prediction), "MSE");
}

TEST(WeightedBceWithLogits, ByHand) {
  Matrix logits(1, 4), target(1, 4), grad(1, 4);  // (1, 4)
  logits << 0, 0, std::log(3.0f), std::log(3.0f);
  target << 1, 0, 1, 0;
  const float weight_positive = 3.0f, weight_negative = 0.5f;
  // sigmoid(0) = 1/2, sigmoid(ln 3) = 3/4. Per-sample losses:
  //   3 ln 2, 0.5 ln 2, -3 ln(3/4), -0.5 ln(1/4); the mean divides by N = 4.
  const double expected =
      (3.0 * std::log(2.0) + 0.5 * std::log(2.0) - 3.0 * std::log(0.75) - 0.5 * std::log(0.25)) / 4.0;
  EXPECT_NEAR(weighted_bce_with_logits_loss(grad, logits, target, weight_positive, weight_negative), expected,
              kForwardTolerance);
  // w (sigmoid - t) / N.
  EXPECT_NEAR(grad(0), 3.0f * (0.5f - 1.0f) / 4.0f, kForwardTolerance);
  EXPECT_NEAR(grad(1), 0.5f * 0.5f / 4.0f, kForwardTolerance);
  EXPECT_NEAR(grad(2), 3.0f * (0.75f - 1.0f) / 4.0f, kForwardTolerance);
  EXPECT_NEAR(grad(3), 0.5f * 0.75f / 4.0f, kForwardTolerance);
}

TEST(WeightedBceWithLogits, UnitWeightsAreBinaryCrossEntropy) {
  Rng rng(2);
  const Matrix logits = random_matrix(2, 5, rng, 3.0f);  // (2, 5)
  Matrix target(2, 5), grad(2, 5);
  for (Eigen::Index i = 0; i < target.size(); ++i) target.data()[i] = static_cast<float>(i % 2);
  double expected = 0.0;
  for (Eigen::Index i = 0; i < logits.size(); ++i) {
    const double p = 1.0 / (1.0 + std::exp(-double{logits.data()[i]}));
    const double t = target.data()[i];
    expected -= t * std::log(p) + (1.0 - t) * std::log(1.0 - p);
  }
  expected /= static_cast<double>(logits.size());
  EXPECT_NEAR(weighted_bce_with_logits_loss(grad, logits, target, 1.0f, 1.0f), expected, 1e-5);
}

TEST(WeightedBceWithLogits, LargeLogitsStayFinite) {
  Matrix logits(1, 4), target(1, 4), grad(1, 4);
  logits << 50, -50, 50, -50;
  target << 1, 1, 0, 0;
  const float loss = weighted_bce_with_logits_loss(grad, logits, target, 2.0f, 1.0f);
  ASSERT_TRUE(std::isfinite(loss));
  // Confidently right costs ~0; confidently wrong costs |z| times the weight.
  EXPECT_NEAR(loss, (0.0f + 2.0f * 50.0f + 1.0f * 50.0f + 0.0f) / 4.0f, 1e-4f);
  ASSERT_TRUE(grad.allFinite());
  EXPECT_NEAR(grad(0), 0.0f, 1e-12f);
  EXPECT_NEAR(grad(1), -2.0f / 4.0f, kForwardTolerance);
  EXPECT_NEAR(grad(2), 1.0f / 4.0f, kForwardTolerance);
  EXPECT_NEAR(grad(3), 0.0f, 1e-12f);
}

TEST(WeightedBceWithLogits, GradientCheck) {
  Rng rng(3);
  Matrix logits = random_matrix(1, 8, rng, 2.0f);  // (1, 8)
  Matrix target(1, 8), grad(1, 8), scratch(1, 8);
  target << 1, 0, 0, 1, 1, 0, 0.25f, 0.75f;
  weighted_bce_with_logits_loss(grad, logits, target, 4.0f, 0.5f);
  const auto loss = [&] { return double{weighted_bce_with_logits_loss(scratch, logits, target, 4.0f, 0.5f)}; };
  expect_gradients_match(grad, numeric_gradient(loss, logits), "weighted BCE");
}

TEST(GaussianKl, ZeroAtStandardNormal) {
  const Matrix zeros = Matrix::Zero(3, 4);  // (3, 4)
  Matrix grad_mean(3, 4), grad_logvar(3, 4);
  EXPECT_EQ(gaussian_kl_loss(grad_mean, grad_logvar, zeros, zeros), 0.0f);
  EXPECT_TRUE(grad_mean.isZero());
  EXPECT_TRUE(grad_logvar.isZero());
}

TEST(GaussianKl, ByHand) {
  Matrix mean(2, 2), logvar(2, 2), grad_mean(2, 2), grad_logvar(2, 2);  // (2, 2): two samples
  mean << 1, 0, 0, 0;
  logvar << 0, std::log(2.0f), 0, 0;
  // Sample 0: mean (1, 0), logvar (0, 0): 0.5 * 1^2 = 0.5.
  // Sample 1: mean (0, 0), logvar (ln 2, 0): -0.5 (1 + ln 2 - 2) = 0.5 (1 - ln 2).
  const double expected = (0.5 + 0.5 * (1.0 - std::log(2.0))) / 2.0;
  EXPECT_NEAR(gaussian_kl_loss(grad_mean, grad_logvar, mean, logvar), expected, kForwardTolerance);
  EXPECT_NEAR(grad_mean(0, 0), 1.0f / 2.0f, kForwardTolerance);
  EXPECT_NEAR(grad_logvar(0, 1), 0.5f * (2.0f - 1.0f) / 2.0f, kForwardTolerance);
}

TEST(GaussianKl, GradientCheck) {
  Rng rng(4);
  Matrix mean = random_matrix(3, 4, rng);          // (3, 4)
  Matrix logvar = random_matrix(3, 4, rng, 0.5f);  // (3, 4)
  Matrix grad_mean(3, 4), grad_logvar(3, 4), scratch_mean(3, 4), scratch_logvar(3, 4);
  gaussian_kl_loss(grad_mean, grad_logvar, mean, logvar);
  const auto loss = [&] { return double{gaussian_kl_loss(scratch_mean, scratch_logvar, mean, logvar)}; };
  expect_gradients_match(grad_mean, numeric_gradient(loss, mean), "KL wrt mean");
  expect_gradients_match(grad_logvar, numeric_gradient(loss, logvar), "KL wrt logvar");
}

}  // namespace
}  // namespace slgp::nn
