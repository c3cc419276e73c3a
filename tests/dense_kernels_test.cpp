// The dense-layer kernels (nn/dense_kernels.h): every instruction set this CPU
// runs gives the generic kernels' bits on shapes that reach every path (whole
// and masked row vectors, narrow tiles, the small-output path with and
// without a tail, one too large to transpose, LayerNorm with and without
// ReLU); the generic kernels follow the order the header documents (an
// independent scalar version here); all agree with a double-precision
// reference; a chain equals its layers one by one, a column does not depend
// on its neighbours, and Mlp::predict agrees with the training forward.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "slgp/engine/error.h"
#include "slgp/engine/nn/cpu_features.h"
#include "slgp/engine/nn/dense_kernels.h"
#include "slgp/engine/nn/dense_kernels_bf16.h"
#include "slgp/engine/nn/mlp.h"
#include "slgp/engine/rng.h"

namespace slgp::nn {
namespace {

constexpr double kReferenceTolerance = 2e-5;  // relative to the column's scale, float against double

struct Shape {
  int inputs, outputs, n;
  bool norm, relu;
};

std::string describe(const Shape& s) {
  return std::to_string(s.inputs) + "->" + std::to_string(s.outputs) + " n=" + std::to_string(s.n) +
         (s.norm ? " norm" : "") + (s.relu ? " relu" : "");
}

// Shapes that reach each path of each instruction set.
const std::vector<Shape> kShapes = {
    {6, 128, 200, true, true},   // the planner's first layer: AVX-512's 8 × 3 whole-column tiles, a narrow one
    {128, 128, 61, true, true},  // the hidden layer
    {128, 4, 37, false, false},  // the decoder's last layer: small outputs, whole 16s of inputs
    {128, 1, 9, false, false},   // the classifier's last layer
    {7, 20, 13, false, true},    // 16 rows and a masked 4, ReLU without LayerNorm
    {33, 100, 50, true, false},  // 64 + 32 rows + a masked 4; LayerNorm without ReLU, a tail of 4 rows
    {3, 15, 9, false, true},     // small outputs, fewer than 16 inputs
    {300, 3, 10, false, false},  // small outputs with an input tail of 12
    {17, 16, 1, true, true},     // one column
    {20, 64, 25, true, false},   // 64 rows with LayerNorm: AVX-512's 4 × 6 whole-column tiles and a narrow one
    {9000, 2, 3, false, false},  // too large to transpose on the stack
};

struct Layer {
  std::vector<float> weight, bias, gain, norm_bias;
  DenseLayerView view;
};

Layer random_layer(const Shape& s, Rng& rng) {
  Layer layer;
  layer.weight.resize(static_cast<size_t>(s.inputs) * s.outputs);
  for (float& w : layer.weight) w = rng.uniform(-1.0f, 1.0f) / std::sqrt(static_cast<float>(s.inputs));
  layer.bias.resize(s.outputs);
  for (float& b : layer.bias) b = rng.uniform(-0.5f, 0.5f);
  if (s.norm) {
    layer.gain.resize(s.outputs);
    layer.norm_bias.resize(s.outputs);
    for (float& g : layer.gain) g = rng.uniform(0.5f, 1.5f);
    for (float& b : layer.norm_bias) b = rng.uniform(-0.2f, 0.2f);
  }
  layer.view = {layer.weight.data(), layer.bias.data(), s.norm ? layer.gain.data() : nullptr,
                s.norm ? layer.norm_bias.data() : nullptr, s.inputs, s.outputs, s.relu};
  return layer;
}

std::vector<float> random_input(int rows, int cols, int64_t stride, Rng& rng) {
  std::vector<float> x(static_cast<size_t>(stride) * cols, 1e30f);  // padding rows must not be read
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) x[j * stride + i] = rng.normal() + 0.5f;
  }
  return x;
}

// The order dense_kernels.h documents, written out in scalar code.
float lane_sum(const float* values, int n, float (*term)(float, float, float), float shift) {
  float lanes[16] = {};
  const int whole = n / 16 * 16;
  for (int i = 0; i < whole; ++i) lanes[i % 16] = term(values[i], shift, lanes[i % 16]);
  for (int width = 8; width >= 1; width /= 2) {
    for (int l = 0; l < width; ++l) lanes[l] += lanes[l + width];
  }
  float total = lanes[0];
  for (int i = whole; i < n; ++i) total = term(values[i], shift, total);
  return total;
}

std::vector<float> documented_order(const Layer& layer, const std::vector<float>& x, int64_t stride, int n) {
  const DenseLayerView& v = layer.view;
  std::vector<float> y(static_cast<size_t>(v.outputs) * n);
  for (int j = 0; j < n; ++j) {
    const float* column = x.data() + j * stride;
    float* out = y.data() + static_cast<size_t>(j) * v.outputs;
    for (int r = 0; r < v.outputs; ++r) {
      float total = 0.0f;
      if (v.outputs >= 16) {
        for (int k = 0; k < v.inputs; ++k) total = std::fma(v.weight[static_cast<size_t>(k) * v.outputs + r], column[k], total);
      } else {
        float lanes[16] = {};
        const int whole = v.inputs / 16 * 16;
        for (int k = 0; k < whole; ++k) {
          lanes[k % 16] = std::fma(v.weight[static_cast<size_t>(k) * v.outputs + r], column[k], lanes[k % 16]);
        }
        for (int width = 8; width >= 1; width /= 2) {
          for (int l = 0; l < width; ++l) lanes[l] += lanes[l + width];
        }
        total = lanes[0];
        for (int k = whole; k < v.inputs; ++k) total = std::fma(v.weight[static_cast<size_t>(k) * v.outputs + r], column[k], total);
      }
      out[r] = total + v.bias[r];
      if (v.norm_gain == nullptr && v.relu) out[r] = out[r] > 0.0f ? out[r] : 0.0f;
    }
    if (v.norm_gain == nullptr) continue;
    const int m = v.outputs;
    const float mean = lane_sum(out, m, [](float value, float, float acc) { return acc + value; }, 0.0f) / m;
    const float squares =
        lane_sum(out, m, [](float value, float mu, float acc) { return std::fma(value - mu, value - mu, acc); }, mean);
    const float inverse_std = 1.0f / std::sqrt(squares / m + 1e-5f);
    for (int r = 0; r < m; ++r) {
      const float value = std::fma(v.norm_gain[r], (out[r] - mean) * inverse_std, v.norm_bias[r]);
      out[r] = v.relu ? (value > 0.0f ? value : 0.0f) : value;
    }
  }
  return y;
}

std::vector<float> run(KernelIsa isa, const Layer& layer, const std::vector<float>& x, int64_t stride, int n) {
  std::vector<float> y(static_cast<size_t>(layer.view.outputs) * n, -7.0f);
  dense_forward(isa, {y.data(), layer.view.outputs}, {x.data(), stride}, n, layer.view);
  return y;
}

TEST(DenseKernels, EveryInstructionSetGivesTheDocumentedOrdersBits) {
  Rng rng(3);
  for (const Shape& shape : kShapes) {
    const Layer layer = random_layer(shape, rng);
    const int64_t stride = shape.inputs + 3;  // a block of a taller matrix
    const std::vector<float> x = random_input(shape.inputs, shape.n, stride, rng);
    const std::vector<float> expected = documented_order(layer, x, stride, shape.n);
    for (KernelIsa isa : supported_kernel_isas()) {
      const std::vector<float> y = run(isa, layer, x, stride, shape.n);
      int differing = 0;
      for (size_t i = 0; i < y.size(); ++i) differing += y[i] != expected[i] ? 1 : 0;
      EXPECT_EQ(differing, 0) << describe(shape) << " on " << kernel_isa_name(isa);
    }
  }
}

TEST(DenseKernels, AgreeWithADoublePrecisionReference) {
  Rng rng(5);
  for (const Shape& shape : kShapes) {
    const Layer layer = random_layer(shape, rng);
    const DenseLayerView& v = layer.view;
    const std::vector<float> x = random_input(shape.inputs, shape.n, shape.inputs, rng);
    const std::vector<float> y = run(kernel_isa(), layer, x, shape.inputs, shape.n);
    for (int j = 0; j < shape.n; ++j) {
      std::vector<double> out(v.outputs);
      for (int r = 0; r < v.outputs; ++r) {
        double total = v.bias[r];
        for (int k = 0; k < v.inputs; ++k) total += double{v.weight[static_cast<size_t>(k) * v.outputs + r]} * x[j * shape.inputs + k];
        out[r] = total;
      }
      if (v.norm_gain != nullptr) {
        double mean = 0, variance = 0;
        for (double value : out) mean += value / v.outputs;
        for (double value : out) variance += (value - mean) * (value - mean) / v.outputs;
        for (int r = 0; r < v.outputs; ++r) out[r] = v.norm_gain[r] * (out[r] - mean) / std::sqrt(variance + 1e-5) + v.norm_bias[r];
      }
      double scale = 1.0;
      for (double value : out) scale = std::max(scale, std::abs(value));
      for (int r = 0; r < v.outputs; ++r) {
        const double expected = v.relu ? std::max(out[r], 0.0) : out[r];
        ASSERT_NEAR(y[static_cast<size_t>(j) * v.outputs + r], expected, kReferenceTolerance * scale * std::sqrt(v.inputs))
            << describe(shape) << " column " << j << " row " << r;
      }
    }
  }
}

TEST(DenseKernels, AChainIsItsLayersOneByOneAndAColumnIsItsOwn) {
  Rng rng(9);
  const std::vector<Shape> chain_shapes = {{6, 128, 0, true, true}, {128, 128, 0, true, true}, {128, 4, 0, false, false}};
  std::vector<Layer> layers;
  std::vector<DenseLayerView> views;
  for (const Shape& s : chain_shapes) layers.push_back(random_layer(s, rng));
  for (const Layer& l : layers) views.push_back(l.view);
  for (const int n : {1, 47, 48, 49, 200}) {
    const std::vector<float> x = random_input(6, n, 6, rng);
    for (KernelIsa isa : supported_kernel_isas()) {
      std::vector<float> scratch(static_cast<size_t>(dense_chain_scratch(views)));
      std::vector<float> y(4 * static_cast<size_t>(n));
      dense_chain_forward(isa, {y.data(), 4}, {x.data(), 6}, n, views, scratch.data());
      std::vector<float> h0 = run(isa, layers[0], x, 6, n), h1 = run(isa, layers[1], h0, 128, n);
      EXPECT_EQ(y, run(isa, layers[2], h1, 128, n)) << "n=" << n << " on " << kernel_isa_name(isa);
      // The last column alone gives the same bits as within the batch.
      const std::vector<float> last(x.end() - 6, x.end());
      std::vector<float> alone(4);
      dense_chain_forward(isa, {alone.data(), 4}, {last.data(), 6}, 1, views, scratch.data());
      EXPECT_EQ(alone, std::vector<float>(y.end() - 4, y.end())) << "n=" << n;
    }
  }
}

TEST(DenseKernels, MlpPredictAgreesWithTheTrainingForward) {
  for (const bool layer_norm : {true, false}) {
    Mlp mlp(MlpConfig{.input = 6, .hidden = 96, .output = 4, .hidden_layers = 2, .layer_norm = layer_norm});
    Rng rng(13);
    mlp.init(rng);
    mlp.reserve(64);
    mlp.set_training(false);
    Matrix x(6, 150);
    for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.normal();
    Matrix predicted(4, 150);
    mlp.predict(predicted, x);
    for (Eigen::Index start = 0; start < 150; start += 64) {
      const Eigen::Index n = std::min<Eigen::Index>(64, 150 - start);
      const Matrix forward = mlp.forward(x.middleCols(start, n));
      EXPECT_TRUE(predicted.middleCols(start, n).isApprox(forward, 1e-5f)) << "layer_norm " << layer_norm;
    }
  }
}

// Mostly-zero inputs (the aligner's hashed features) through the sparse
// products: the dense kernels' bits, forward and weight gradient, for whole
// and masked row vectors, zero columns and zero inputs, negative values.
TEST(DenseKernels, SparseInputProductsGiveTheDenseBits) {
  Rng rng(23);
  for (const Shape shape : {Shape{2048, 32, 70, false, false}, Shape{300, 16, 9, false, false},
                            Shape{257, 37, 30, false, false}}) {
    const Layer layer = random_layer(shape, rng);
    std::vector<float> x(static_cast<size_t>(shape.inputs) * shape.n, 0.0f);
    for (int j = 0; j < shape.n; ++j) {
      if (j % 7 == 3) continue;  // an all-zero column
      for (int t = 0; t < 25; ++t) {
        const auto k = static_cast<size_t>(rng.uniform_int(static_cast<uint64_t>(shape.inputs)));
        x[static_cast<size_t>(j) * shape.inputs + k] = rng.uniform(-2.0f, 3.0f);
      }
    }
    std::vector<float> dense(static_cast<size_t>(shape.outputs) * shape.n), sparse(dense.size(), 9.0f);
    dense_forward({dense.data(), shape.outputs}, {x.data(), shape.inputs}, shape.n, layer.view);
    sparse_input_forward({sparse.data(), shape.outputs}, {x.data(), shape.inputs}, shape.n, layer.view);
    EXPECT_EQ(sparse, dense) << describe(shape);

    std::vector<float> dy(static_cast<size_t>(shape.outputs) * shape.n);
    for (float& d : dy) d = rng.uniform(-1.0f, 1.0f);
    std::vector<float> grad_dense(static_cast<size_t>(shape.outputs) * shape.inputs);
    for (float& g : grad_dense) g = rng.uniform(-0.1f, 0.1f);  // accumulates onto what is there
    std::vector<float> grad_sparse = grad_dense;
    dense_backward_weight(grad_dense.data(), shape.outputs, shape.inputs, {dy.data(), shape.outputs},
                          {x.data(), shape.inputs}, shape.n);
    sparse_input_backward_weight(grad_sparse.data(), shape.outputs, shape.inputs, {dy.data(), shape.outputs},
                                 {x.data(), shape.inputs}, shape.n);
    EXPECT_EQ(grad_sparse, grad_dense) << describe(shape);
  }
}

// bf16 hidden layers: within bf16's rounding of FP32 (8 bits of mantissa in
// the weights and inputs), not the same numbers (the bf16 path ran), the
// same bits again for the same input and for a column alone; the thin first
// and last layers stay FP32.
TEST(DenseKernels, Bf16ChainIsWithinBf16RoundingOfFp32) {
  if (!bf16_available()) GTEST_SKIP() << "this CPU has no AVX512-BF16";
  Rng rng(21);
  for (const int hidden : {128, 100}) {
    const std::vector<Shape> shapes = {{6, hidden, 0, true, true}, {hidden, hidden, 0, true, true},
                                       {hidden, 4, 0, false, false}};
    std::vector<Layer> layers;
    std::vector<DenseLayerView> views;
    for (const Shape& shape : shapes) layers.push_back(random_layer(shape, rng));
    for (const Layer& l : layers) views.push_back(l.view);
    std::vector<std::vector<uint16_t>> packed;
    std::vector<const uint16_t*> pointers;
    for (const DenseLayerView& v : views) packed.push_back(pack_bf16(v));
    for (const auto& p : packed) pointers.push_back(p.empty() ? nullptr : p.data());
    EXPECT_EQ(pointers[0], nullptr);  // 6 inputs: FP32
    EXPECT_NE(pointers[1], nullptr);
    EXPECT_EQ(pointers[2], nullptr);  // 4 outputs: FP32
    const int n = 101;
    const std::vector<float> x = random_input(6, n, 6, rng);
    std::vector<float> scratch(static_cast<size_t>(dense_chain_scratch(views)));
    std::vector<float> fp32(4 * n), bf16(4 * n), again(4 * n), alone(4);
    dense_chain_forward({fp32.data(), 4}, {x.data(), 6}, n, views, scratch.data());
    dense_chain_forward_bf16({bf16.data(), 4}, {x.data(), 6}, n, views, pointers, scratch.data());
    dense_chain_forward_bf16({again.data(), 4}, {x.data(), 6}, n, views, pointers, scratch.data());
    dense_chain_forward_bf16({alone.data(), 4}, {x.data() + 6 * (n - 1), 6}, 1, views, pointers, scratch.data());
    float largest = 0, scale = 0;
    for (size_t i = 0; i < fp32.size(); ++i) {
      largest = std::max(largest, std::abs(fp32[i] - bf16[i]));
      scale = std::max(scale, std::abs(fp32[i]));
    }
    EXPECT_GT(largest, 0.0f) << "bf16 gave the FP32 numbers: did it run?";
    EXPECT_LT(largest, 0.03f * (1.0f + scale)) << "hidden " << hidden;
    EXPECT_EQ(bf16, again);
    EXPECT_EQ(alone, std::vector<float>(bf16.end() - 4, bf16.end()));
  }
}

TEST(CpuFeatures, UnknownOrUnsupportedKernelSetsAreRefusedWithTheChoices) {
  const char* previous = std::getenv("SLGP_KERNELS");
  const std::string saved = previous == nullptr ? "" : previous;
  setenv("SLGP_KERNELS", "avx9000", 1);
  try {
    (void)default_kernel_isa();
    ADD_FAILURE() << "an unknown kernel set was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("generic, avx2 or avx512"), std::string::npos) << error.what();
  }
  setenv("SLGP_KERNELS", "generic", 1);
  EXPECT_EQ(default_kernel_isa(), KernelIsa::generic);
  if (!cpu_features().avx512) {
    setenv("SLGP_KERNELS", "avx512", 1);
    EXPECT_THROW((void)default_kernel_isa(), Error);
    EXPECT_THROW(set_kernel_isa(KernelIsa::avx512), Error);
  }
  if (saved.empty()) {
    unsetenv("SLGP_KERNELS");
  } else {
    setenv("SLGP_KERNELS", saved.c_str(), 1);
  }
  EXPECT_EQ(supported_kernel_isas().front(), KernelIsa::generic);
  EXPECT_NE(cpu_summary().find("kernels: "), std::string::npos);
}

}  // namespace
}  // namespace slgp::nn
