// Layers and the Mlp: forward values worked out by hand, central-difference
// gradient checks for inputs and parameters, gradient accumulation, batches
// smaller than the reserved maximum, seeded initialisation, and a check that
// the Mlp's forward, backward and predict do not allocate once reserved.

// GCC 12 flags Eigen's AVX-512 reductions with false -Wmaybe-uninitialized
// warnings (GCC bug 105593, fixed in GCC 13).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <atomic>
#include <cmath>
#include <cstdlib>

#include <gtest/gtest.h>

#include "nn_test_util.h"
#include "slgp/engine/error.h"
#include "slgp/engine/nn/adam.h"
#include "slgp/engine/nn/cpu_features.h"
#include "slgp/engine/nn/layers.h"
#include "slgp/engine/nn/mlp.h"

// Counting malloc for the no-allocation tests: the executable's malloc
// replaces glibc's for the whole process (Eigen's aligned allocations and
// operator new both go through it) and forwards to glibc's implementation.
// AddressSanitizer replaces malloc itself, so those builds skip the tests.
#if defined(__SANITIZE_ADDRESS__)
#define SLGP_COUNT_MALLOC 0
#else
#define SLGP_COUNT_MALLOC 1
#endif

namespace {
std::atomic<bool> count_allocations{false};
std::atomic<long> allocation_count{0};
// Keeps the compiler from eliding the allocation that checks the counter.
void* volatile escaped_pointer = nullptr;
}  // namespace

#if SLGP_COUNT_MALLOC
extern "C" void* __libc_malloc(size_t size);
extern "C" void* malloc(size_t size) {
  if (count_allocations.load(std::memory_order_relaxed)) allocation_count.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
#endif

namespace slgp::nn {
namespace {

using testing::expect_gradients_match;
using testing::kForwardTolerance;
using testing::kReluKinkMargin;
using testing::numeric_gradient;
using testing::probe_loss;
using testing::random_matrix;

// Runs `work` and returns how many times it called malloc.
template <typename Work>
long count_mallocs(Work&& work) {
  allocation_count = 0;
  count_allocations = true;
  work();
  count_allocations = false;
  return allocation_count;
}

Linear make_linear(int input, int output, uint64_t seed) {
  Linear linear(input, output);
  Rng rng(seed);
  linear.init(rng);
  return linear;
}

// ---- Linear ----

// The analytic gradient of an elementwise activation (forward(y, x),
// backward(dx, dy, y)) against central differences of a random probe loss.
template <typename Forward, typename Backward>
void expect_elementwise_gradient(Matrix& x, Rng& rng, Forward forward, Backward backward, const char* what) {
  const Matrix probe = random_matrix(static_cast<int>(x.rows()), static_cast<int>(x.cols()), rng);
  Matrix y(x.rows(), x.cols());
  const auto loss = [&] {
    forward(y, x);
    return probe_loss(y, probe);
  };
  loss();
  Matrix dx(x.rows(), x.cols());
  backward(dx, probe, y);
  expect_gradients_match(dx, numeric_gradient(loss, x), what);
}

TEST(Linear, ForwardTwoByTwoByHand) {
  Linear linear(2, 2);
  linear.weight.value << 1, 2, 3, 4;
  linear.bias.value << 0.5f, -1.0f;
  Matrix x(2, 2);  // (2, 2): columns (1, -1) and (0, 2)
  x << 1, 0, -1, 2;
  Matrix y(2, 2);  // (2, 2)
  linear.forward(y, x);
  EXPECT_NEAR(y(0, 0), 1 - 2 + 0.5f, kForwardTolerance);
  EXPECT_NEAR(y(1, 0), 3 - 4 - 1.0f, kForwardTolerance);
  EXPECT_NEAR(y(0, 1), 0 + 4 + 0.5f, kForwardTolerance);
  EXPECT_NEAR(y(1, 1), 0 + 8 - 1.0f, kForwardTolerance);
}

TEST(Linear, InitIsSeededAndWithinPyTorchBound) {
  const Linear a = make_linear(16, 8, 7);
  const Linear b = make_linear(16, 8, 7);
  const Linear c = make_linear(16, 8, 8);
  EXPECT_EQ(a.weight.value, b.weight.value);
  EXPECT_EQ(a.bias.value, b.bias.value);
  EXPECT_NE(a.weight.value, c.weight.value);
  const float bound = 1.0f / std::sqrt(16.0f);
  EXPECT_LE(a.weight.value.cwiseAbs().maxCoeff(), bound);
  EXPECT_LE(a.bias.value.cwiseAbs().maxCoeff(), bound);
  // Uniform on [-bound, bound]: 128 draws should cover most of the range.
  EXPECT_GT(a.weight.value.maxCoeff(), 0.8f * bound);
  EXPECT_LT(a.weight.value.minCoeff(), -0.8f * bound);
  EXPECT_TRUE(a.weight.grad.isZero());
}

TEST(Linear, GradientCheck) {
  Rng rng(1);
  Linear linear = make_linear(3, 4, 2);
  Matrix x = random_matrix(3, 5, rng);      // (3, 5)
  const Matrix probe = random_matrix(4, 5, rng);  // (4, 5)
  Matrix y(4, 5);                           // (4, 5)
  const auto loss = [&] {
    linear.forward(y, x);
    return probe_loss(y, probe);
  };
  Matrix dx(3, 5);  // (3, 5)
  linear.backward(dx, probe, x);
  expect_gradients_match(dx, numeric_gradient(loss, x), "Linear dx");
  expect_gradients_match(linear.weight.grad, numeric_gradient(loss, linear.weight.value), "Linear dW");
  expect_gradients_match(linear.bias.grad, numeric_gradient(loss, linear.bias.value), "Linear db");
}

TEST(Linear, BackwardAccumulatesParameterGradients) {
  Rng rng(3);
  Linear linear = make_linear(3, 2, 4);
  const Matrix x = random_matrix(3, 4, rng);   // (3, 4)
  const Matrix dy = random_matrix(2, 4, rng);  // (2, 4)
  Matrix dx(3, 4);                             // (3, 4)
  linear.backward(dx, dy, x);
  const Matrix weight_grad_once = linear.weight.grad;
  const Matrix bias_grad_once = linear.bias.grad;
  linear.backward_parameters(dy, x);
  EXPECT_TRUE(linear.weight.grad.isApprox(2.0f * weight_grad_once));
  EXPECT_TRUE(linear.bias.grad.isApprox(2.0f * bias_grad_once));
  EXPECT_FALSE(weight_grad_once.isZero());
}

TEST(Linear, SmallerBatchThroughLeftCols) {
  Rng rng(5);
  const Linear linear = make_linear(3, 4, 6);
  const Matrix x = random_matrix(3, 8, rng);  // (3, 8)
  Matrix y_full(4, 8);                        // (4, 8)
  linear.forward(y_full, x);
  Matrix buffer = Matrix::Constant(4, 8, 42.0f);  // (4, 8)
  linear.forward(buffer.leftCols(3), x.leftCols(3));
  EXPECT_TRUE(buffer.leftCols(3).isApprox(y_full.leftCols(3)));
  EXPECT_TRUE((buffer.rightCols(5).array() == 42.0f).all()) << "columns past the batch were written";
}

// Layers with few inputs take their own kernel; every shape gives Eigen's
// GEMM bits (y = b, then y += W x): the kernel's (1 to 7 inputs, outputs in
// whole register blocks) and the others, which stay with Eigen; batches of 3 to
// 300 columns (one column: within a few ulp of Eigen's matrix-vector product),
// blocks of a larger matrix as input and output.
// Linear's forward and backward run the dense kernels (dense_kernels.h): within
// rounding of Eigen's products, the same bits on every kernel set, and blocks
// of taller matrices read and written in place (the rows around them untouched).
TEST(Linear, ProductsMatchEigenAndEveryKernelSetGivesTheSameBits) {
  Rng rng(17);
  const KernelIsa chosen = kernel_isa();
  for (const int inputs : {1, 5, 6, 12, 128}) {
    for (const int outputs : {1, 7, 16, 32, 131}) {
      for (const int n : {1, 3, 200}) {
        Linear linear(inputs, outputs);
        linear.init(rng);
        Matrix x_big = random_matrix(inputs + 3, n + 2, rng), dy_big = random_matrix(outputs + 2, n, rng);
        const auto x = x_big.block(1, 1, inputs, n);
        const auto dy = dy_big.middleRows(1, outputs);
        std::vector<Matrix> results;
        for (KernelIsa isa : supported_kernel_isas()) {
          set_kernel_isa(isa);
          Matrix y_big = Matrix::Constant(outputs + 2, n, 7.0f), dx_big = Matrix::Constant(inputs + 2, n, 7.0f);
          linear.weight.grad.setConstant(0.5f);
          linear.bias.grad.setZero();
          linear.forward(y_big.middleRows(1, outputs), x);
          linear.backward(dx_big.middleRows(1, inputs), dy, x);
          EXPECT_TRUE((y_big.row(0).array() == 7.0f).all() && (y_big.row(outputs + 1).array() == 7.0f).all());
          EXPECT_TRUE((dx_big.row(0).array() == 7.0f).all() && (dx_big.row(inputs + 1).array() == 7.0f).all());
          for (const Matrix& m : {Matrix(y_big.middleRows(1, outputs)), Matrix(dx_big.middleRows(1, inputs)),
                                  linear.weight.grad, linear.bias.grad}) {
            results.push_back(m);
          }
        }
        set_kernel_isa(chosen);
        const std::string shape = std::to_string(inputs) + " inputs, " + std::to_string(outputs) + " outputs, " +
                                  std::to_string(n) + " columns";
        for (size_t r = 4; r < results.size(); ++r) EXPECT_EQ(results[r], results[r % 4]) << shape;
        const Matrix expected_y = (linear.weight.value * x).colwise() + linear.bias.value.col(0);
        const Matrix expected_dx = linear.weight.value.transpose() * dy;
        const Matrix expected_dw = Matrix::Constant(outputs, inputs, 0.5f) + dy * x.transpose();
        const auto near = [&](const Matrix& got, const Matrix& expected, int depth) {
          const float scale = 1.0f + expected.cwiseAbs().maxCoeff();
          return (got - expected).cwiseAbs().maxCoeff() <= 2e-6f * scale * std::sqrt(static_cast<float>(depth));
        };
        EXPECT_TRUE(near(results[0], expected_y, inputs)) << shape;
        EXPECT_TRUE(near(results[1], expected_dx, outputs)) << shape;
        EXPECT_TRUE(near(results[2], expected_dw, n)) << shape;
        EXPECT_TRUE(near(results[3], dy.rowwise().sum(), n)) << shape;
      }
    }
  }
}

// ---- LayerNorm ----

TEST(LayerNorm, ForwardOfOneTwoThree) {
  LayerNorm norm(3);
  Matrix x(3, 1);  // (3, 1)
  x << 1, 2, 3;
  Matrix y(3, 1), normalized(3, 1), inverse_std(1, 1);
  norm.forward(y, normalized, inverse_std, x);
  // mean 2, biased variance 2/3: x̂ = (x - 2) / sqrt(2/3 + 1e-5).
  const float expected = 1.0f / std::sqrt(2.0f / 3.0f + 1e-5f);
  EXPECT_NEAR(y(0), -expected, kForwardTolerance);
  EXPECT_NEAR(y(1), 0.0f, kForwardTolerance);
  EXPECT_NEAR(y(2), expected, kForwardTolerance);
  EXPECT_NEAR(expected, 1.2247357f, kForwardTolerance);
  EXPECT_NEAR(inverse_std(0), expected, kForwardTolerance);

  norm.gain.value << 2, 1, 1;
  norm.bias.value << 0, 0, 1;
  norm.forward(y, normalized, inverse_std, x);
  EXPECT_NEAR(y(0), -2.0f * expected, kForwardTolerance);
  EXPECT_NEAR(y(2), expected + 1.0f, kForwardTolerance);
}

TEST(LayerNorm, StartsAsIdentityAffine) {
  const LayerNorm norm(4);
  EXPECT_TRUE((norm.gain.value.array() == 1.0f).all());
  EXPECT_TRUE(norm.bias.value.isZero());
}

TEST(LayerNorm, GradientCheck) {
  Rng rng(7);
  LayerNorm norm(5);
  norm.gain.value = random_matrix(5, 1, rng);
  norm.bias.value = random_matrix(5, 1, rng);
  Matrix x = random_matrix(5, 4, rng, 2.0f);      // (5, 4)
  const Matrix probe = random_matrix(5, 4, rng);  // (5, 4)
  Matrix y(5, 4), normalized(5, 4), inverse_std(1, 4);
  const auto loss = [&] {
    norm.forward(y, normalized, inverse_std, x);
    return probe_loss(y, probe);
  };
  loss();
  Matrix dx(5, 4);  // (5, 4)
  norm.backward(dx, probe, normalized, inverse_std);
  expect_gradients_match(dx, numeric_gradient(loss, x), "LayerNorm dx");
  expect_gradients_match(norm.gain.grad, numeric_gradient(loss, norm.gain.value), "LayerNorm dgain");
  expect_gradients_match(norm.bias.grad, numeric_gradient(loss, norm.bias.value), "LayerNorm dbias");
}

TEST(LayerNorm, InPlaceMatchesSeparateBuffers) {
  Rng rng(8);
  LayerNorm norm(6);
  norm.gain.value = random_matrix(6, 1, rng);
  const Matrix x = random_matrix(6, 3, rng);   // (6, 3)
  const Matrix dy = random_matrix(6, 3, rng);  // (6, 3)
  Matrix y(6, 3), normalized(6, 3), inverse_std(1, 3), dx(6, 3);
  norm.forward(y, normalized, inverse_std, x);
  norm.backward(dx, dy, normalized, inverse_std);

  Matrix shared = x;  // (6, 3): input, then x̂
  Matrix y_in_place(6, 3);
  norm.forward(y_in_place, shared, inverse_std, shared);
  Matrix grad = dy;  // (6, 3): dy, then dx
  norm.backward(grad, grad, shared, inverse_std);
  EXPECT_TRUE(y_in_place.isApprox(y));
  EXPECT_TRUE(grad.isApprox(dx));
}

// A LayerNorm with random gain and bias.
LayerNorm random_layer_norm(int features, Rng& rng) {
  LayerNorm norm(features);
  norm.gain.value = random_matrix(features, 1, rng);
  norm.bias.value = random_matrix(features, 1, rng);
  return norm;
}

// The fused inference pass gives bit for bit what forward() then ReLU give,
// in place too, at the planner's width (training and planning agree).
TEST(LayerNorm, FusedInferenceEqualsForwardThenRelu) {
  Rng rng(9);
  for (const int features : {6, 128, 131}) {
    const LayerNorm norm = random_layer_norm(features, rng);
    const Matrix x = random_matrix(features, 37, rng, 3.0f);
    Matrix y(features, 37), normalized(features, 37), inverse_std(1, 37);
    norm.forward(y, normalized, inverse_std, x);
    relu_forward(y, y);
    Matrix fused(features, 37);
    norm.forward_relu(fused, x);
    EXPECT_EQ(fused, y) << features << " features";
    Matrix in_place = x;
    norm.forward_relu(in_place, in_place);
    EXPECT_EQ(in_place, y) << features << " features, in place";
    EXPECT_GT((y.array() == 0.0f).count(), 0);  // the ReLU did cut something
  }
}

// Columns are normalised a packet of columns at a time, a column left over on
// its own: the same numbers either way, so a column's output never depends on
// its neighbours or on the batch size; and within float rounding of a
// double-precision two-pass reference, also for columns far from zero.
TEST(LayerNorm, ColumnsDoNotDependOnTheBatchAndMatchADoubleReference) {
  Rng rng(11);
  for (const int features : {5, 128, 131}) {
    const LayerNorm norm = random_layer_norm(features, rng);
    Matrix x = random_matrix(features, 37, rng, 3.0f);
    x.col(3).array() += 1000.0f;  // a large mean: E[x²] − mean² would lose the variance
    Matrix batch(features, 37);
    norm.forward_relu(batch, x);
    for (Eigen::Index j = 0; j < x.cols(); ++j) {
      Matrix alone(features, 1);
      norm.forward_relu(alone, x.col(j));
      ASSERT_EQ(alone.col(0), batch.col(j)) << features << " features, column " << j;
      const Eigen::ArrayXd column = x.col(j).cast<double>().array();
      const double mean = column.mean();
      const double inverse_std = 1.0 / std::sqrt((column - mean).square().mean() + LayerNorm::kEpsilon);
      const Eigen::ArrayXd expected =
          (norm.gain.value.col(0).cast<double>().array() * ((column - mean) * inverse_std) +
           norm.bias.value.col(0).cast<double>().array())
              .max(0.0);
      EXPECT_LT((expected - batch.col(j).cast<double>().array()).abs().maxCoeff(), 2e-4)
          << features << " features, column " << j;
    }
  }
}

TEST(LayerNorm, BackwardAccumulatesParameterGradients) {
  Rng rng(9);
  LayerNorm norm(4);
  const Matrix x = random_matrix(4, 3, rng);   // (4, 3)
  const Matrix dy = random_matrix(4, 3, rng);  // (4, 3)
  Matrix y(4, 3), normalized(4, 3), inverse_std(1, 3), dx(4, 3);
  norm.forward(y, normalized, inverse_std, x);
  norm.backward(dx, dy, normalized, inverse_std);
  const Matrix gain_grad_once = norm.gain.grad;
  norm.backward(dx, dy, normalized, inverse_std);
  EXPECT_TRUE(norm.gain.grad.isApprox(2.0f * gain_grad_once));
  EXPECT_FALSE(gain_grad_once.isZero());
}

// ---- ReLU, Sigmoid, Dropout ----

TEST(Relu, ForwardByHand) {
  Matrix x(4, 1);  // (4, 1)
  x << -1.0f, 0.5f, 0.0f, 3.0f;
  Matrix y(4, 1);
  relu_forward(y, x);
  EXPECT_EQ(y(0), 0.0f);
  EXPECT_EQ(y(1), 0.5f);
  EXPECT_EQ(y(2), 0.0f);
  EXPECT_EQ(y(3), 3.0f);
}

TEST(Relu, GradientCheckAwayFromKink) {
  Rng rng(10);
  Matrix x = random_matrix(4, 6, rng);  // (4, 6)
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    float& value = x.data()[i];
    if (std::abs(value) < kReluKinkMargin) value = value < 0 ? -kReluKinkMargin : kReluKinkMargin;
  }
  expect_elementwise_gradient(x, rng, relu_forward, relu_backward, "ReLU dx");
}

TEST(Sigmoid, ForwardByHand) {
  Matrix x(5, 1);  // (5, 1)
  x << 0.0f, std::log(3.0f), -std::log(3.0f), 100.0f, -100.0f;
  Matrix y(5, 1);
  sigmoid_forward(y, x);
  EXPECT_NEAR(y(0), 0.5f, kForwardTolerance);
  EXPECT_NEAR(y(1), 0.75f, kForwardTolerance);
  EXPECT_NEAR(y(2), 0.25f, kForwardTolerance);
  EXPECT_EQ(y(3), 1.0f);
  EXPECT_EQ(y(4), 0.0f);
}

TEST(Sigmoid, GradientCheck) {
  Rng rng(11);
  Matrix x = random_matrix(3, 5, rng, 2.0f);  // (3, 5)
  expect_elementwise_gradient(x, rng, sigmoid_forward, sigmoid_backward, "Sigmoid dx");
}

TEST(Dropout, FixedMaskForwardAndGradientCheck) {
  Rng rng(12);
  Matrix mask(2, 3);  // (2, 3): p = 0.5, so kept elements are scaled by 2
  mask << 0, 2, 2, 2, 0, 0;
  Matrix x = random_matrix(2, 3, rng);            // (2, 3)
  const Matrix probe = random_matrix(2, 3, rng);  // (2, 3)
  Matrix y(2, 3);
  dropout_apply(y, x, mask);
  EXPECT_EQ(y(0, 0), 0.0f);
  EXPECT_EQ(y(0, 1), 2.0f * x(0, 1));
  EXPECT_EQ(y(1, 0), 2.0f * x(1, 0));
  const auto loss = [&] {
    dropout_apply(y, x, mask);
    return probe_loss(y, probe);
  };
  Matrix dx(2, 3);
  dropout_backward(dx, probe, mask);
  expect_gradients_match(dx, numeric_gradient(loss, x), "Dropout dx");
}

// MC-dropout at prediction: keeps are Bernoulli(1 - p) to within 2^-17, kept
// elements are scaled by 1 / (1 - p), every column draws its own, a seed gives
// the same keeps again, and p = 0 is the identity.
TEST(Dropout, InPlaceKeepsOneMinusPAndScales) {
  const float p = 0.1f;
  Matrix y = Matrix::Ones(128, 2000);
  Rng rng(11);
  dropout_in_place(y, p, rng);
  int64_t kept = 0;
  for (Eigen::Index i = 0; i < y.size(); ++i) {
    const float v = y.data()[i];
    ASSERT_TRUE(v == 0.0f || std::abs(v - 1.0f / (1.0f - p)) < 1e-6f) << v;
    kept += v != 0.0f;
  }
  // 256,000 Bernoulli(0.9) draws: mean 230,400, std 152; 5 std either side.
  EXPECT_NEAR(static_cast<double>(kept), 0.9 * y.size(), 5 * std::sqrt(0.09 * y.size()));
  EXPECT_FALSE(y.col(0).isApprox(y.col(1))) << "columns draw their own keeps";
  Matrix again = Matrix::Ones(128, 2000);
  Rng same(11);
  dropout_in_place(again, p, same);
  EXPECT_TRUE(again == y);
  Matrix identity = Matrix::Constant(5, 3, 2.0f);
  dropout_in_place(identity, 0.0f, rng);
  EXPECT_TRUE((identity.array() == 2.0f).all());
  // An odd row count (not a multiple of the four keeps per draw) works too.
  Matrix odd = Matrix::Ones(7, 3000);
  dropout_in_place(odd, 0.5f, rng);
  const double kept_half = static_cast<double>((odd.array() != 0.0f).count());
  EXPECT_NEAR(kept_half, 0.5 * odd.size(), 5 * std::sqrt(0.25 * odd.size()));
}

TEST(Dropout, MasksAreSeededAndKeepOneMinusP) {
  const Dropout dropout{0.25f, true};
  Matrix mask_a(100, 1000), mask_b(100, 1000), mask_c(100, 1000);
  Rng rng_a(13), rng_b(13), rng_c(14);
  dropout.sample_mask(mask_a, rng_a);
  dropout.sample_mask(mask_b, rng_b);
  dropout.sample_mask(mask_c, rng_c);
  EXPECT_EQ(mask_a, mask_b);
  EXPECT_NE(mask_a, mask_c);
  const float keep_scale = 1.0f / 0.75f;
  EXPECT_TRUE((mask_a.array() == 0.0f || mask_a.array() == keep_scale).all());
  const double kept_fraction = (mask_a.array() > 0.0f).cast<double>().mean();
  EXPECT_NEAR(kept_fraction, 0.75, 0.01);
  // Inverted dropout preserves the mean.
  EXPECT_NEAR(mask_a.cast<double>().mean(), 1.0, 0.01);
}

TEST(Dropout, EvaluationModeIsIdentity) {
  Rng rng(15);
  const Dropout dropout{0.5f, false};
  const Matrix x = random_matrix(3, 4, rng);  // (3, 4)
  Matrix y(3, 4), mask(3, 4);
  dropout.forward(y, mask, x, rng);
  EXPECT_EQ(y, x);
  EXPECT_TRUE((mask.array() == 1.0f).all());
}

// ---- Mlp ----

MlpConfig small_config() { return MlpConfig{.input = 3, .hidden = 6, .output = 2, .hidden_layers = 2}; }

Mlp make_mlp(const MlpConfig& config, uint64_t seed, int max_batch) {
  Mlp mlp(config);
  Rng rng(seed);
  mlp.init(rng);
  mlp.reserve(max_batch);
  return mlp;
}

// small_config() with dropout after the hidden layers.
Mlp dropout_mlp(float dropout, uint64_t seed, int max_batch) {
  MlpConfig config = small_config();
  config.dropout = dropout;
  return make_mlp(config, seed, max_batch);
}

// Checks the input gradient and every parameter gradient of `mlp` on a batch
// of 4. With dropout, every forward redraws the same masks from `dropout_seed`.
void check_mlp_gradients(Mlp& mlp, const std::string& what, uint64_t dropout_seed = 0) {
  Rng rng(16);
  Matrix x = random_matrix(mlp.config().input, 4, rng);             // (input, 4)
  const Matrix probe = random_matrix(mlp.config().output, 4, rng);  // (output, 4)
  const auto loss = [&] {
    Rng dropout_rng(dropout_seed);
    return probe_loss(mlp.forward(x, &dropout_rng), probe);
  };
  loss();
  mlp.zero_grad();
  Matrix dx(mlp.config().input, 4);  // (input, 4)
  mlp.backward(dx, probe);
  expect_gradients_match(dx, numeric_gradient(loss, x), what + " dx");
  for (Parameter* parameter : mlp.parameters()) {
    expect_gradients_match(parameter->grad, numeric_gradient(loss, parameter->value), what + " " + parameter->name);
  }
}

TEST(Mlp, GradientCheckWithLayerNorm) {
  Mlp mlp = make_mlp(small_config(), 17, 4);
  check_mlp_gradients(mlp, "Mlp");
}

TEST(Mlp, GradientCheckWithoutLayerNorm) {
  MlpConfig config = small_config();
  config.layer_norm = false;
  Mlp mlp = make_mlp(config, 18, 4);
  check_mlp_gradients(mlp, "Mlp without LayerNorm");
}

TEST(Mlp, GradientCheckWithDropout) {
  MlpConfig config = small_config();
  config.hidden = 10;
  config.dropout = 0.3f;
  Mlp mlp = make_mlp(config, 19, 4);
  check_mlp_gradients(mlp, "Mlp with dropout", 20);
}

TEST(Mlp, GradientCheckSingleLinear) {
  MlpConfig config = small_config();
  config.hidden_layers = 0;
  Mlp mlp = make_mlp(config, 21, 4);
  EXPECT_EQ(mlp.parameters().size(), 2u);
  check_mlp_gradients(mlp, "Mlp with no hidden layer");
}

TEST(Mlp, ForwardMatchesCompositionOfLayers) {
  Mlp mlp = dropout_mlp(0.2f, 22, 5);
  Rng rng(23);
  const Matrix x = random_matrix(3, 5, rng);  // (3, 5)
  Rng dropout_rng(24);
  const Matrix y = mlp.forward(x, &dropout_rng);  // (2, 5)

  const std::vector<Parameter*> parameters = mlp.parameters();  // linear0..2 (w, b), norm0..1 (gain, bias)
  const auto linear_layer = [&](int index) {
    Linear linear;
    linear.weight.value = parameters[2 * index]->value;
    linear.bias.value = parameters[2 * index + 1]->value;
    return linear;
  };
  const auto norm_layer = [&](int index) {
    LayerNorm norm;
    norm.gain.value = parameters[6 + 2 * index]->value;
    norm.bias.value = parameters[6 + 2 * index + 1]->value;
    return norm;
  };
  Rng expected_rng(24);
  const Dropout dropout{0.2f, true};
  Matrix h = x;  // (features, 5)
  for (int layer = 0; layer < 2; ++layer) {
    Matrix pre(6, 5), normalized(6, 5), inverse_std(1, 5), out(6, 5), mask(6, 5);
    linear_layer(layer).forward(pre, h);
    norm_layer(layer).forward(out, normalized, inverse_std, pre);
    relu_forward(out, out);
    dropout.forward(out, mask, out, expected_rng);
    h = out;
  }
  Matrix expected(2, 5);
  linear_layer(2).forward(expected, h);
  EXPECT_TRUE(y.isApprox(expected, 1e-5f)) << y << "\n\n" << expected;
}

TEST(Mlp, SameSeedSameInit) {
  Mlp a = make_mlp(small_config(), 25, 1);
  Mlp b = make_mlp(small_config(), 25, 1);
  Mlp c = make_mlp(small_config(), 26, 1);
  const std::vector<Parameter*> pa = a.parameters(), pb = b.parameters(), pc = c.parameters();
  bool any_difference = false;
  for (size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i]->value, pb[i]->value) << pa[i]->name;
    any_difference |= pa[i]->value != pc[i]->value;
  }
  EXPECT_TRUE(any_difference);
}

TEST(Mlp, BackwardAccumulatesParameterGradients) {
  Mlp mlp = make_mlp(small_config(), 27, 4);
  Rng rng(28);
  const Matrix x = random_matrix(3, 4, rng);   // (3, 4)
  const Matrix dy = random_matrix(2, 4, rng);  // (2, 4)
  mlp.forward(x);
  mlp.backward(dy);
  std::vector<Matrix> once;
  for (Parameter* parameter : mlp.parameters()) once.push_back(parameter->grad);
  mlp.backward(dy);
  const std::vector<Parameter*> parameters = mlp.parameters();
  for (size_t i = 0; i < parameters.size(); ++i) {
    EXPECT_TRUE(parameters[i]->grad.isApprox(2.0f * once[i])) << parameters[i]->name;
  }
  mlp.zero_grad();
  for (Parameter* parameter : parameters) EXPECT_TRUE(parameter->grad.isZero()) << parameter->name;
}

TEST(Mlp, SmallerBatchMatchesFullBatchColumns) {
  Mlp mlp = make_mlp(small_config(), 29, 16);
  Rng rng(30);
  const Matrix x = random_matrix(3, 16, rng);   // (3, 16)
  const Matrix dy = random_matrix(2, 16, rng);  // (2, 16)
  const Matrix y_full = mlp.forward(x);         // (2, 16)
  const Matrix y_small = mlp.forward(x.leftCols(5));
  ASSERT_EQ(y_small.cols(), 5);
  EXPECT_TRUE(y_small.isApprox(y_full.leftCols(5)));

  // The gradient of a 5-sample batch equals that of the full batch with the
  // other columns of dy set to zero.
  mlp.zero_grad();
  mlp.backward(dy.leftCols(5));
  std::vector<Matrix> small_grads;
  for (Parameter* parameter : mlp.parameters()) small_grads.push_back(parameter->grad);
  Matrix dy_padded = Matrix::Zero(2, 16);  // (2, 16)
  dy_padded.leftCols(5) = dy.leftCols(5);
  mlp.forward(x);
  mlp.zero_grad();
  mlp.backward(dy_padded);
  const std::vector<Parameter*> parameters = mlp.parameters();
  for (size_t i = 0; i < parameters.size(); ++i) {
    EXPECT_TRUE(parameters[i]->grad.isApprox(small_grads[i], 1e-5f)) << parameters[i]->name;
  }
}

TEST(Mlp, PredictMatchesForwardForAnyBatchSize) {
  Mlp mlp = make_mlp(small_config(), 31, 4);
  Rng rng(32);
  const Matrix x = random_matrix(3, 11, rng);  // (3, 11): three chunks of at most 4
  Matrix predicted(2, 11);                     // (2, 11)
  mlp.predict(predicted, x);
  for (int start = 0; start < 11; start += 4) {
    const int n = std::min(4, 11 - start);
    const Matrix expected = mlp.forward(x.middleCols(start, n));
    EXPECT_TRUE(predicted.middleCols(start, n).isApprox(expected)) << "chunk at " << start;
  }
}

TEST(Mlp, PredictDoesNotDisturbPendingBackward) {
  Mlp mlp = make_mlp(small_config(), 33, 4);
  Mlp reference = mlp;
  Rng rng(34);
  const Matrix x = random_matrix(3, 4, rng);   // (3, 4)
  const Matrix dy = random_matrix(2, 4, rng);  // (2, 4)
  mlp.forward(x);
  reference.forward(x);
  Matrix other_y(2, 4);
  mlp.predict(other_y, random_matrix(3, 4, rng));
  mlp.backward(dy);
  reference.backward(dy);
  EXPECT_EQ(mlp.parameters()[0]->grad, reference.parameters()[0]->grad);
}

TEST(Mlp, McDropoutPredictIsSeeded) {
  Mlp mlp = dropout_mlp(0.5f, 35, 8);
  Rng rng(36);
  const Matrix x = random_matrix(3, 8, rng);  // (3, 8)
  Matrix y_a(2, 8), y_b(2, 8), y_c(2, 8), y_plain(2, 8), y_plain_again(2, 8);
  Rng mask_rng_a(37), mask_rng_b(37), mask_rng_c(38);
  mlp.predict(y_a, x, &mask_rng_a);
  mlp.predict(y_b, x, &mask_rng_b);
  mlp.predict(y_c, x, &mask_rng_c);
  mlp.predict(y_plain, x);
  mlp.predict(y_plain_again, x);
  EXPECT_EQ(y_a, y_b);
  EXPECT_NE(y_a, y_c);
  EXPECT_NE(y_a, y_plain);
  EXPECT_EQ(y_plain, y_plain_again);
  mlp.set_training(false);
  EXPECT_TRUE(mlp.forward(x).isApprox(y_plain));
}

TEST(Mlp, ActiveDropoutNeedsAnRng) {
  Mlp mlp = dropout_mlp(0.1f, 39, 2);
  const Matrix x = Matrix::Zero(3, 2);
  EXPECT_THROW(mlp.forward(x), std::invalid_argument);
  mlp.set_training(false);
  EXPECT_NO_THROW(mlp.forward(x));
}

TEST(Mlp, RejectsBadBatchesAndConfigs) {
  Mlp mlp = make_mlp(small_config(), 40, 4);
  EXPECT_THROW(mlp.forward(Matrix::Zero(3, 5)), std::invalid_argument);
  EXPECT_THROW(mlp.forward(Matrix::Zero(2, 4)), std::invalid_argument);
  mlp.forward(Matrix::Zero(3, 4));
  EXPECT_THROW(mlp.backward(Matrix::Zero(2, 3)), std::invalid_argument);
  EXPECT_THROW(Mlp(MlpConfig{.input = 0, .output = 1}), Error);
  EXPECT_THROW(Mlp(MlpConfig{.input = 1, .output = 1, .dropout = 1.0f}), Error);
}

TEST(Mlp, WorldModelSizeCounts) {
  const Mlp mlp(MlpConfig{.input = 8, .hidden = 128, .output = 4});
  // Linear: 8*128+128, 128*128+128, 128*4+4; LayerNorm: 2 * (128 + 128).
  EXPECT_EQ(mlp.num_parameters(), 1152 + 16512 + 516 + 512);
  EXPECT_EQ(mlp.flops_per_sample(), 2 * (8 * 128 + 128 * 128 + 128 * 4));
}

TEST(Mlp, ForwardBackwardPredictAndAdamDoNotAllocate) {
  if (!SLGP_COUNT_MALLOC) GTEST_SKIP() << "malloc cannot be counted under AddressSanitizer";
  MlpConfig config{.input = 8, .hidden = 128, .output = 4, .dropout = 0.1f};
  Mlp mlp = make_mlp(config, 41, 256);
  Adam adam(mlp.parameters());
  Rng rng(42);
  const Matrix x = random_matrix(8, 256, rng);   // (8, 256)
  const Matrix dy = random_matrix(4, 256, rng);  // (4, 256)
  Matrix dx(8, 256);                             // (8, 256)
  Matrix y(4, 1000);                             // (4, 1000)
  const Matrix x_many = random_matrix(8, 1000, rng);  // (8, 1000)
  const long allocations = count_mallocs([&] {
    for (const int n : {256, 100, 1}) {
      mlp.forward(x.leftCols(n), &rng);
      mlp.backward(dx.leftCols(n), dy.leftCols(n));
      mlp.backward(dy.leftCols(n));
      adam.step();
      adam.zero_grad();
    }
    mlp.predict(y, x_many, &rng);
    mlp.predict(y, x_many);
  });
  EXPECT_EQ(allocations, 0);
  // The counter itself works.
  EXPECT_GT(count_mallocs([] {
              Matrix scratch(64, 64);
              escaped_pointer = scratch.data();
            }),
            0);
}

}  // namespace
}  // namespace slgp::nn
