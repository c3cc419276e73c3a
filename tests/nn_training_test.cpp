// Training behaviour: Adam's update against values worked out by hand with
// PyTorch's formulas, an Mlp learning a small regression problem, and an Mlp
// learning an imbalanced classification problem with the weighted BCE.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "nn_test_util.h"
#include "slgp/engine/nn/adam.h"
#include "slgp/engine/nn/losses.h"
#include "slgp/engine/nn/mlp.h"

namespace slgp::nn {
namespace {

// Float arithmetic on values near 1.
constexpr float kAdamTolerance = 1e-6f;

TEST(Adam, TwoStepsMatchPyTorchByHand) {
  Parameter parameter{"p", Matrix(3, 1), Matrix(3, 1)};
  parameter.value << 1.0f, -2.0f, 0.5f;
  Adam adam({&parameter});
  EXPECT_EQ(adam.config().learning_rate, 1e-3);
  EXPECT_EQ(adam.config().beta1, 0.9);
  EXPECT_EQ(adam.config().beta2, 0.999);
  EXPECT_EQ(adam.config().epsilon, 1e-8);

  // Step 1: m = 0.1 g, v = 0.001 g^2, m̂ = g, v̂ = g^2, so each element moves
  // by lr * g / (|g| + eps): 1e-3 against the sign of g, nothing where g = 0.
  parameter.grad << 0.5f, -0.1f, 0.0f;
  adam.step();
  EXPECT_NEAR(parameter.value(0), 0.999f, kAdamTolerance);
  EXPECT_NEAR(parameter.value(1), -1.999f, kAdamTolerance);
  EXPECT_EQ(parameter.value(2), 0.5f);
  EXPECT_EQ(adam.state().step, 1);
  EXPECT_EQ(parameter.grad(0), 0.5f) << "step() must not zero the gradients";

  // Step 2, element 0 with g = -0.25:
  //   m = 0.9 * 0.05 + 0.1 * (-0.25) = 0.02,  v = 0.999 * 2.5e-4 + 0.001 * 0.0625 = 3.1225e-4
  //   m̂ = 0.02 / (1 - 0.9^2) = 0.105263,  v̂ = 3.1225e-4 / (1 - 0.999^2) = 0.156203
  //   p = 0.999 - 1e-3 * 0.105263 / (sqrt(0.156203) + 1e-8) = 0.998733663
  // Elements 1 and 2 the same way with g = 0.3 and g = 2.
  parameter.grad << -0.25f, 0.3f, 2.0f;
  adam.step();
  EXPECT_NEAR(parameter.value(0), 0.9987336630f, kAdamTolerance);
  EXPECT_NEAR(parameter.value(1), -1.9994941899f, kAdamTolerance);
  EXPECT_NEAR(parameter.value(2), 0.4992558632f, kAdamTolerance);
  EXPECT_EQ(adam.state().step, 2);
  EXPECT_NEAR(adam.state().first_moment[0](0), 0.02f, kAdamTolerance);
  EXPECT_NEAR(adam.state().second_moment[0](0), 3.1225e-4f, kAdamTolerance);

  adam.zero_grad();
  EXPECT_TRUE(parameter.grad.isZero());
}

TEST(Adam, LearningRateScalesTheFirstStep) {
  Parameter parameter{"p", Matrix::Zero(2, 2), Matrix::Constant(2, 2, -3.0f)};
  Adam adam({&parameter}, AdamConfig{.learning_rate = 0.05});
  adam.step();
  EXPECT_TRUE(parameter.value.isApprox(Matrix::Constant(2, 2, 0.05f)));
}

TEST(Adam, StateExportImportContinuesIdentically) {
  Parameter a{"a", Matrix::Constant(2, 1, 1.0f), Matrix::Zero(2, 1)};
  Parameter b = a;
  Adam adam_a({&a});
  for (int step = 0; step < 3; ++step) {
    a.grad << 0.1f * static_cast<float>(step + 1), -0.2f;
    adam_a.step();
  }
  b.value = a.value;
  Adam adam_b({&b});
  adam_b.set_state(adam_a.state());
  a.grad << 0.7f, 0.4f;
  b.grad = a.grad;
  adam_a.step();
  adam_b.step();
  EXPECT_EQ(a.value, b.value);
  EXPECT_THROW(adam_b.set_state(AdamState{}), std::invalid_argument);
}

// begin_step() then update(i) per parameter, in any order (data_parallel.h
// spreads them over threads), is step().
TEST(Adam, UpdatesInAnyOrderAreOneStep) {
  Parameter a1{"a", Matrix::Constant(2, 3, 1.0f), Matrix::Zero(2, 3)}, b1{"b", Matrix::Constant(4, 1, -1.0f), Matrix::Zero(4, 1)};
  Parameter a2 = a1, b2 = b1;
  Adam whole({&a1, &b1}), parts({&a2, &b2});
  for (int step = 0; step < 3; ++step) {
    a1.grad.setConstant(0.3f * static_cast<float>(step + 1));
    b1.grad.setConstant(-0.7f + static_cast<float>(step));
    a2.grad = a1.grad;
    b2.grad = b1.grad;
    whole.step();
    parts.begin_step();
    parts.update(1);
    parts.update(0);
  }
  EXPECT_EQ(a1.value, a2.value);
  EXPECT_EQ(b1.value, b2.value);
  EXPECT_NE(a1.value, Matrix::Constant(2, 3, 1.0f));
  EXPECT_EQ(parts.state().step, 3);
}

// Mini-batch training loop shared by the two problems below: shuffles with
// `rng` each epoch, gathers batches into buffers allocated once, and calls
// `loss_and_grad(grad, output, target)` for the loss gradient.
template <typename LossAndGrad>
void train(Mlp& mlp, const Matrix& inputs, const Matrix& targets, int epochs, int batch, double learning_rate,
           Rng& rng, LossAndGrad&& loss_and_grad) {
  const Eigen::Index samples = inputs.cols();
  mlp.reserve(batch);
  Adam adam(mlp.parameters(), AdamConfig{.learning_rate = learning_rate});
  std::vector<Eigen::Index> order(static_cast<size_t>(samples));
  std::iota(order.begin(), order.end(), 0);
  Matrix batch_inputs(inputs.rows(), batch);    // (input, batch)
  Matrix batch_targets(targets.rows(), batch);  // (output, batch)
  Matrix grad(targets.rows(), batch);           // (output, batch)
  for (int epoch = 0; epoch < epochs; ++epoch) {
    for (size_t i = order.size() - 1; i > 0; --i) std::swap(order[i], order[rng.uniform_int(i + 1)]);
    for (Eigen::Index start = 0; start < samples; start += batch) {
      const Eigen::Index n = std::min<Eigen::Index>(batch, samples - start);
      for (Eigen::Index j = 0; j < n; ++j) {
        batch_inputs.col(j) = inputs.col(order[static_cast<size_t>(start + j)]);
        batch_targets.col(j) = targets.col(order[static_cast<size_t>(start + j)]);
      }
      const ConstMatrixRef output = mlp.forward(batch_inputs.leftCols(n));
      loss_and_grad(grad.leftCols(n), output, batch_targets.leftCols(n));
      mlp.backward(grad.leftCols(n));
      adam.step();
      adam.zero_grad();
    }
  }
}

double variance(const Matrix& values) {
  const double mean = values.cast<double>().mean();
  return (values.cast<double>().array() - mean).square().mean();
}

TEST(Training, MlpLearnsSmoothRegression) {
  // y = sin(x1) + x2^2 on [-2, 2]^2.
  Rng rng(1);
  const auto make_data = [&rng](int samples, Matrix& inputs, Matrix& targets) {
    inputs.resize(2, samples);
    targets.resize(1, samples);
    for (int j = 0; j < samples; ++j) {
      inputs(0, j) = rng.uniform(-2.0f, 2.0f);
      inputs(1, j) = rng.uniform(-2.0f, 2.0f);
      targets(0, j) = std::sin(inputs(0, j)) + inputs(1, j) * inputs(1, j);
    }
  };
  Matrix train_inputs, train_targets, test_inputs, test_targets;
  make_data(4000, train_inputs, train_targets);
  make_data(1000, test_inputs, test_targets);

  Mlp mlp(MlpConfig{.input = 2, .hidden = 64, .output = 1, .hidden_layers = 2});
  mlp.init(rng);
  mlp.reserve(64);
  Matrix test_predictions(1, 1000), unused_grad(1, 1000);
  mlp.predict(test_predictions, test_inputs);
  const float initial_mse = mse_loss(unused_grad, test_predictions, test_targets);

  train(mlp, train_inputs, train_targets, 10, 64, 3e-3, rng,
        [](MatrixRef grad, const ConstMatrixRef& output, const ConstMatrixRef& target) {
          mse_loss(grad, output, target);
        });

  mlp.predict(test_predictions, test_inputs);
  const double test_mse = mse_loss(unused_grad, test_predictions, test_targets);
  const double target_variance = variance(test_targets);
  // Well below the 5% of the variance asked for; this seed reaches about 0.05%.
  EXPECT_LT(test_mse, 0.01 * target_variance) << "initial MSE " << initial_mse;
}

TEST(Training, WeightedBceLearnsRareClass) {
  // Label 1 inside a disc of radius 0.35 in [-1, 1]^2: about 10% positives.
  Rng rng(2);
  const auto make_data = [&rng](int samples, Matrix& inputs, Matrix& labels) {
    inputs.resize(2, samples);
    labels.resize(1, samples);
    for (int j = 0; j < samples; ++j) {
      inputs(0, j) = rng.uniform(-1.0f, 1.0f);
      inputs(1, j) = rng.uniform(-1.0f, 1.0f);
      labels(0, j) = inputs.col(j).norm() < 0.35f ? 1.0f : 0.0f;
    }
  };
  Matrix train_inputs, train_labels, test_inputs, test_labels;
  make_data(4000, train_inputs, train_labels);
  make_data(2000, test_inputs, test_labels);
  const double positives = train_labels.sum();
  ASSERT_GT(positives, 200.0);
  ASSERT_LT(positives, 600.0);
  const float weight_positive = static_cast<float>((4000.0 - positives) / positives);

  Mlp mlp(MlpConfig{.input = 2, .hidden = 32, .output = 1, .hidden_layers = 2});
  mlp.init(rng);
  train(mlp, train_inputs, train_labels, 10, 64, 3e-3, rng,
        [weight_positive](MatrixRef grad, const ConstMatrixRef& logits, const ConstMatrixRef& labels) {
          weighted_bce_with_logits_loss(grad, logits, labels, weight_positive, 1.0f);
        });

  Matrix logits(1, 2000);
  mlp.predict(logits, test_inputs);
  int true_positives = 0, positives_seen = 0, true_negatives = 0, negatives_seen = 0;
  for (int j = 0; j < 2000; ++j) {
    const bool predicted = logits(0, j) > 0.0f;
    if (test_labels(0, j) > 0.5f) {
      ++positives_seen;
      true_positives += predicted;
    } else {
      ++negatives_seen;
      true_negatives += !predicted;
    }
  }
  const double recall = static_cast<double>(true_positives) / positives_seen;
  const double specificity = static_cast<double>(true_negatives) / negatives_seen;
  EXPECT_GT(recall, 0.9);
  EXPECT_GT(specificity, 0.9);
}

}  // namespace
}  // namespace slgp::nn
