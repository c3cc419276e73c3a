// Throughput of the world-model-sized Mlp (8 -> 128 -> 128 -> 4, LayerNorm,
// ReLU, batch 256): forward + backward, a full training step with Adam, and
// inference for planning; beside it, a plain Eigen GEMM chain of exactly the
// same shapes (the three forward products, then dW = dy x^T and dx = W^T dy
// per layer, nothing else) as the ceiling the Mlp is measured against.
// Counters: samples = samples per second; GFLOP = 1e9 FLOP per second, where a
// forward costs Mlp::flops_per_sample() (2 * in * out per Linear) and a
// forward + backward three times that.

// GCC 12 flags Eigen's AVX-512 packet code with false -Wmaybe-uninitialized
// warnings (GCC bug 105593, fixed in GCC 13).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <benchmark/benchmark.h>

#include "slgp/engine/nn/adam.h"
#include "slgp/engine/nn/layers.h"
#include "slgp/engine/nn/losses.h"
#include "slgp/engine/nn/mlp.h"
#include "slgp/engine/rng.h"

namespace slgp::nn {
namespace {

constexpr int kBatch = 256;
const MlpConfig kWorldModelConfig{.input = 8, .hidden = 128, .output = 4, .hidden_layers = 2, .layer_norm = true};

Matrix random_matrix(Eigen::Index rows, Eigen::Index cols, Rng& rng) {
  Matrix result(rows, cols);
  for (Eigen::Index i = 0; i < result.size(); ++i) result.data()[i] = rng.normal();
  return result;
}

void set_counters(benchmark::State& state, int64_t samples_per_iteration, int64_t flops_per_iteration) {
  state.counters["samples"] =
      benchmark::Counter(static_cast<double>(samples_per_iteration), benchmark::Counter::kIsIterationInvariantRate);
  state.counters["GFLOP"] = benchmark::Counter(static_cast<double>(flops_per_iteration) * 1e-9,
                                               benchmark::Counter::kIsIterationInvariantRate);
}

Mlp make_world_model(int max_batch) {
  Mlp mlp(kWorldModelConfig);
  Rng rng(1);
  mlp.init(rng);
  mlp.reserve(max_batch);
  return mlp;
}

void BM_MlpForwardBackward(benchmark::State& state) {
  Mlp mlp = make_world_model(kBatch);
  Rng rng(2);
  const Matrix x = random_matrix(8, kBatch, rng);   // (8, 256)
  const Matrix dy = random_matrix(4, kBatch, rng);  // (4, 256)
  Matrix dx(8, kBatch);                             // (8, 256)
  for (auto _ : state) {
    benchmark::DoNotOptimize(mlp.forward(x).data());
    mlp.backward(dx, dy);
    benchmark::DoNotOptimize(dx.data());
  }
  set_counters(state, kBatch, 3 * mlp.flops_per_sample() * kBatch);
}
BENCHMARK(BM_MlpForwardBackward);

// zero_grad, forward, MSE loss, backward without the input gradient, Adam step.
// FLOPs: forward + backward less the first layer's input gradient (2 * 8 * 128).
void BM_MlpTrainStepAdam(benchmark::State& state) {
  Mlp mlp = make_world_model(kBatch);
  Adam adam(mlp.parameters());
  Rng rng(3);
  const Matrix x = random_matrix(8, kBatch, rng);       // (8, 256)
  const Matrix target = random_matrix(4, kBatch, rng);  // (4, 256)
  Matrix dy(4, kBatch);                                 // (4, 256)
  for (auto _ : state) {
    adam.zero_grad();
    const ConstMatrixRef y = mlp.forward(x);
    benchmark::DoNotOptimize(mse_loss(dy, y, target));
    mlp.backward(dy);
    adam.step();
  }
  const int64_t skipped_input_grad_flops = 2 * int64_t{kWorldModelConfig.input} * kWorldModelConfig.hidden;
  set_counters(state, kBatch, (3 * mlp.flops_per_sample() - skipped_input_grad_flops) * kBatch);
}
BENCHMARK(BM_MlpTrainStepAdam);

// Planning-style inference; the argument is the number of samples per call.
void BM_MlpPredict(benchmark::State& state) {
  const int samples = static_cast<int>(state.range(0));
  Mlp mlp = make_world_model(kBatch);
  Rng rng(4);
  const Matrix x = random_matrix(8, samples, rng);  // (8, samples)
  Matrix y(4, samples);                             // (4, samples)
  for (auto _ : state) {
    mlp.predict(y, x);
    benchmark::DoNotOptimize(y.data());
  }
  set_counters(state, samples, mlp.flops_per_sample() * samples);
}
BENCHMARK(BM_MlpPredict)->Arg(kBatch)->Arg(4096);

// The LayerNorm + ReLU inference pass in place on a (128, n) block, beside a plain copy
// of the same block (one read and one write of it: the memory floor of any
// pass over it). The argument is n: 200 is the planner's world-model step,
// 1024 a classifier chunk. Counter: bytes = bytes read per second.
void BM_LayerNormRelu(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Rng rng(5);
  LayerNorm norm(128);
  norm.gain.value = random_matrix(128, 1, rng);
  norm.bias.value = random_matrix(128, 1, rng);
  const Matrix x = random_matrix(128, n, rng);
  Matrix y = x;
  for (auto _ : state) {
    // In place, as Mlp::predict runs it (the output of ReLU is a fixed point
    // of LayerNorm + ReLU only up to rounding, so the data stays in range).
    norm.forward_relu(y, y);
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["bytes"] = benchmark::Counter(128.0 * n * sizeof(float), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_LayerNormRelu)->Arg(8)->Arg(200)->Arg(1024);

void BM_CopyBlock(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Rng rng(5);
  const Matrix x = random_matrix(128, n, rng);
  Matrix y(128, n);
  for (auto _ : state) {
    y = x;
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["bytes"] = benchmark::Counter(128.0 * n * sizeof(float), benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_CopyBlock)->Arg(200)->Arg(1024);

// The first layer on [s; z] (6 inputs, 128 outputs) on n columns: Linear::forward
// (its small-input kernel) beside the same product through Eigen's GEMM
// (`y = b; y += W x`, what Linear::forward did before; the same bits). The
// argument is n. Counter: FLOP/s of the product.
void first_layer_benchmark(benchmark::State& state, bool eigen) {
  const int n = static_cast<int>(state.range(0));
  Rng rng(7);
  Linear linear(6, 128);
  linear.init(rng);
  const Matrix x = random_matrix(6, n, rng);
  Matrix y(128, n);
  for (auto _ : state) {
    if (eigen) {
      y.colwise() = linear.bias.value.col(0);
      y.noalias() += linear.weight.value * x;
    } else {
      linear.forward(y, x);
    }
    benchmark::DoNotOptimize(y.data());
  }
  state.counters["FLOP/s"] = benchmark::Counter(2.0 * 6 * 128 * n, benchmark::Counter::kIsIterationInvariantRate);
}
void BM_FirstLayerKernel(benchmark::State& state) { first_layer_benchmark(state, false); }
void BM_FirstLayerEigenGemm(benchmark::State& state) { first_layer_benchmark(state, true); }
BENCHMARK(BM_FirstLayerKernel)->Arg(200)->Arg(1024);
BENCHMARK(BM_FirstLayerEigenGemm)->Arg(200)->Arg(1024);

// The same products as BM_MlpForwardBackward and nothing else.
void BM_GemmChainForwardBackward(benchmark::State& state) {
  Rng rng(5);
  const Matrix w1 = random_matrix(128, 8, rng);     // (128, 8)
  const Matrix w2 = random_matrix(128, 128, rng);   // (128, 128)
  const Matrix w3 = random_matrix(4, 128, rng);     // (4, 128)
  Matrix dw1 = Matrix::Zero(128, 8);                // (128, 8)
  Matrix dw2 = Matrix::Zero(128, 128);              // (128, 128)
  Matrix dw3 = Matrix::Zero(4, 128);                // (4, 128)
  const Matrix x = random_matrix(8, kBatch, rng);   // (8, 256)
  const Matrix dy = random_matrix(4, kBatch, rng);  // (4, 256)
  Matrix h1(128, kBatch), h2(128, kBatch);          // (128, 256)
  Matrix y(4, kBatch);                              // (4, 256)
  Matrix dh1(128, kBatch), dh2(128, kBatch);        // (128, 256)
  Matrix dx(8, kBatch);                             // (8, 256)
  for (auto _ : state) {
    h1.noalias() = w1 * x;
    h2.noalias() = w2 * h1;
    y.noalias() = w3 * h2;
    benchmark::DoNotOptimize(y.data());
    dw3.noalias() += dy * h2.transpose();
    dh2.noalias() = w3.transpose() * dy;
    dw2.noalias() += dh2 * h1.transpose();
    dh1.noalias() = w2.transpose() * dh2;
    dw1.noalias() += dh1 * x.transpose();
    dx.noalias() = w1.transpose() * dh1;
    benchmark::DoNotOptimize(dx.data());
    benchmark::DoNotOptimize(dw1.data());
    benchmark::DoNotOptimize(dw2.data());
    benchmark::DoNotOptimize(dw3.data());
  }
  const int64_t forward_flops = 2 * (8 * 128 + 128 * 128 + 128 * 4);
  set_counters(state, kBatch, 3 * forward_flops * kBatch);
}
BENCHMARK(BM_GemmChainForwardBackward);

// MC-dropout on a hidden layer of the world model for rce's 1,000 columns
// (N 200 x M 5, 128 units): the mask drawn element by element and applied
// (Dropout::forward, as prediction did before issue 17's first step) against
// dropout_in_place (four keeps per 64-bit draw, no mask kept), in one run.
void BM_McDropout(benchmark::State& state) {
  const bool in_place = state.range(0) == 1;
  nn::Matrix y = nn::Matrix::Ones(128, 1000), mask(128, 1000);
  const nn::Dropout dropout{0.1f, true};
  Rng rng(3);
  for (auto _ : state) {
    if (in_place) nn::dropout_in_place(y, 0.1f, rng);
    else dropout.forward(y, mask, y, rng);
    benchmark::DoNotOptimize(y.data());
    y.setOnes();
  }
  state.SetLabel(in_place ? "dropout_in_place" : "sample_mask + apply");
  state.SetItemsProcessed(state.iterations() * y.size());
}
BENCHMARK(BM_McDropout)->Arg(0)->Arg(1);

}  // namespace
}  // namespace slgp::nn

BENCHMARK_MAIN();
