// The dense-layer kernels (nn/dense_kernels.h) against the core's measured
// peak (fma_peak.h) and against Eigen doing the same layers (Linear::forward,
// then LayerNorm::forward_relu: the path prediction took before the kernels),
// for each instruction set this CPU runs. Shapes are the planner's: the hidden
// 128 × 128 layer with LayerNorm and ReLU, and the decoder's whole chain
// 6 → 128 → 128 → 4 over the 200 samples of one rollout step and the 1,024
// columns of a classifier chunk. Counters: GFLOP/s (2 · in · out per column
// and layer) and peak% (of the FP32 peak measured in this run).
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "fma_peak.h"
#include "slgp/engine/nn/cpu_features.h"
#include "slgp/engine/nn/dense_kernels.h"
#include "slgp/engine/nn/dense_kernels_bf16.h"
#include "slgp/engine/nn/layers.h"
#include "slgp/engine/rng.h"

namespace slgp::nn {
namespace {

void rate_counters(benchmark::State& state, double flops_per_iteration) {
  const double gflops = flops_per_iteration * 1e-9;
  state.counters["GFLOP/s"] = benchmark::Counter(gflops, benchmark::Counter::kIsIterationInvariantRate);
  state.counters["peak%"] =
      benchmark::Counter(gflops * 100.0 / bench::fma_peak().fp32_gflops, benchmark::Counter::kIsIterationInvariantRate);
}

void BM_FmaPeak(benchmark::State& state) {
  const bench::FmaPeak& peak = bench::fma_peak();
  for (auto _ : state) benchmark::DoNotOptimize(peak.fp32_gflops);
  state.counters["fp32_GFLOP/s"] = peak.fp32_gflops;
  state.counters["bf16_GFLOP/s"] = peak.bf16_gflops;
  state.SetLabel(std::string(peak.fp32_instruction) + "; " + cpu_summary());
}
BENCHMARK(BM_FmaPeak)->Iterations(1);

struct Network {
  std::vector<Linear> linears;
  std::vector<LayerNorm> norms;
  std::vector<DenseLayerView> views;
  double flops_per_column = 0;
};

// in → hidden (LayerNorm, ReLU) ×  hidden_layers → out, random weights.
Network make_network(int in, int hidden, int out, int hidden_layers) {
  Network net;
  Rng rng(7);
  int width = in;
  for (int l = 0; l <= hidden_layers; ++l) {
    const int outputs = l == hidden_layers ? out : hidden;
    net.linears.emplace_back(width, outputs);
    net.linears.back().init(rng);
    net.flops_per_column += 2.0 * width * outputs;
    width = outputs;
  }
  for (int l = 0; l < hidden_layers; ++l) {
    net.norms.emplace_back(hidden);
    for (Eigen::Index i = 0; i < hidden; ++i) {
      net.norms.back().gain.value(i) = rng.uniform(0.5f, 1.5f);
      net.norms.back().bias.value(i) = rng.uniform(-0.1f, 0.1f);
    }
  }
  for (int l = 0; l <= hidden_layers; ++l) {
    const bool hidden_layer = l < hidden_layers;
    net.views.push_back({net.linears[l].weight.value.data(), net.linears[l].bias.value.data(),
                         hidden_layer ? net.norms[l].gain.value.data() : nullptr,
                         hidden_layer ? net.norms[l].bias.value.data() : nullptr, net.linears[l].input(),
                         net.linears[l].output(), hidden_layer});
  }
  return net;
}

Matrix random_input(int rows, int cols) {
  Rng rng(11);
  Matrix x(rows, cols);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.normal();
  return x;
}

// One hidden layer 128 → 128 with LayerNorm and ReLU: Eigen, then each kernel set.
void BM_HiddenLayerEigen(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Network net = make_network(128, 128, 128, 1);
  const Matrix x = random_input(128, n);
  Matrix y(128, n);
  for (auto _ : state) {
    net.linears[0].forward(y, x);
    net.norms[0].forward_relu(y, y);
    benchmark::DoNotOptimize(y.data());
  }
  rate_counters(state, 2.0 * 128 * 128 * n);
}
BENCHMARK(BM_HiddenLayerEigen)->Arg(200)->Arg(1024);

void BM_HiddenLayerKernel(benchmark::State& state, KernelIsa isa) {
  const int n = static_cast<int>(state.range(0));
  Network net = make_network(128, 128, 128, 1);
  const Matrix x = random_input(128, n);
  Matrix y(128, n);
  for (auto _ : state) {
    dense_forward(isa, {y.data(), 128}, {x.data(), 128}, n, net.views[0]);
    benchmark::DoNotOptimize(y.data());
  }
  rate_counters(state, 2.0 * 128 * 128 * n);
}

// The decoder's chain 6 → 128 → 128 → 4: Eigen layer by layer, then each kernel set depth-first.
void BM_DecoderChainEigen(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  Network net = make_network(6, 128, 4, 2);
  const Matrix x = random_input(6, n);
  Matrix h0(128, n), h1(128, n), y(4, n);
  for (auto _ : state) {
    net.linears[0].forward(h0, x);
    net.norms[0].forward_relu(h0, h0);
    net.linears[1].forward(h1, h0);
    net.norms[1].forward_relu(h1, h1);
    net.linears[2].forward(y, h1);
    benchmark::DoNotOptimize(y.data());
  }
  rate_counters(state, net.flops_per_column * n);
}
BENCHMARK(BM_DecoderChainEigen)->Arg(200)->Arg(1024);

void BM_DecoderChainKernel(benchmark::State& state, KernelIsa isa) {
  const int n = static_cast<int>(state.range(0));
  Network net = make_network(6, 128, 4, 2);
  const Matrix x = random_input(6, n);
  Matrix y(4, n);
  std::vector<float> scratch(static_cast<size_t>(dense_chain_scratch(net.views)));
  for (auto _ : state) {
    dense_chain_forward(isa, {y.data(), 4}, {x.data(), 6}, n, net.views, scratch.data());
    benchmark::DoNotOptimize(y.data());
  }
  rate_counters(state, net.flops_per_column * n);
}

// The decoder's chain with its hidden layer in bf16 (AVX512-BF16 only).
void BM_DecoderChainBf16(benchmark::State& state) {
  if (!bf16_available()) {
    state.SkipWithError("this CPU has no AVX512-BF16");
    return;
  }
  const int n = static_cast<int>(state.range(0));
  Network net = make_network(6, 128, 4, 2);
  std::vector<std::vector<uint16_t>> packed;
  std::vector<const uint16_t*> pointers;
  for (const DenseLayerView& v : net.views) packed.push_back(pack_bf16(v));
  for (const auto& p : packed) pointers.push_back(p.empty() ? nullptr : p.data());
  const Matrix x = random_input(6, n);
  Matrix y(4, n);
  std::vector<float> scratch(static_cast<size_t>(dense_chain_scratch(net.views)));
  for (auto _ : state) {
    dense_chain_forward_bf16({y.data(), 4}, {x.data(), 6}, n, net.views, pointers, scratch.data());
    benchmark::DoNotOptimize(y.data());
  }
  rate_counters(state, net.flops_per_column * n);
}
BENCHMARK(BM_DecoderChainBf16)->Arg(200)->Arg(1024);

// One benchmark per kernel set this CPU runs.
const bool registered = [] {
  for (KernelIsa isa : supported_kernel_isas()) {
    const std::string name(kernel_isa_name(isa));
    benchmark::RegisterBenchmark(("BM_HiddenLayerKernel/" + name).c_str(), BM_HiddenLayerKernel, isa)
        ->Arg(200)
        ->Arg(1024);
    benchmark::RegisterBenchmark(("BM_DecoderChainKernel/" + name).c_str(), BM_DecoderChainKernel, isa)
        ->Arg(200)
        ->Arg(1024);
  }
  return true;
}();

}  // namespace
}  // namespace slgp::nn

namespace slgp::nn {
namespace {

// The decoder's layers one at a time over 200 columns, with the kernels of
// this CPU: 0 the first (6 → 128, LayerNorm, ReLU), 1 the hidden (128 → 128,
// LayerNorm, ReLU), 2 the last (128 → 4), 3 the hidden layer's GEMM alone
// (+ b, no LayerNorm or ReLU): 1 minus 3 is what the LayerNorm costs.
void BM_DecoderLayer(benchmark::State& state) {
  constexpr int kN = 200;
  const int which = static_cast<int>(state.range(0));
  static const char* const kLabels[] = {"first 6->128 LN ReLU", "hidden 128->128 LN ReLU", "last 128->4",
                                        "hidden GEMM + b only"};
  Network net = make_network(6, 128, 4, 2);
  DenseLayerView view = net.views[which == 3 ? 1 : which];
  if (which == 3) view = {view.weight, view.bias, nullptr, nullptr, view.inputs, view.outputs, false};
  const Matrix x = random_input(view.inputs, kN);
  Matrix y(view.outputs, kN);
  for (auto _ : state) {
    dense_forward({y.data(), view.outputs}, {x.data(), view.inputs}, kN, view);
    benchmark::DoNotOptimize(y.data());
  }
  rate_counters(state, 2.0 * view.inputs * view.outputs * kN);
  state.SetLabel(kLabels[which]);
}
BENCHMARK(BM_DecoderLayer)->DenseRange(0, 3);

}  // namespace
}  // namespace slgp::nn

#if defined(SLGP_BENCH_LIBXSMM)
#include <libxsmm.h>

namespace slgp::nn {
namespace {

// libxsmm's JIT small-matrix GEMM (Debian's libxsmm-dev, built only when it is
// installed) on the hidden layer's product, 128 × 128 by 128 × n, in blocks
// of `block` columns (libxsmm's kernels are for small products), beta = 0:
// the GEMM alone, to set against BM_DecoderLayer/3 (ours, + b).
void BM_HiddenGemmLibxsmm(benchmark::State& state) {
  const int n = 200, block = static_cast<int>(state.range(0));
  Network net = make_network(128, 128, 128, 1);
  const Matrix x = random_input(128, n);
  Matrix y(128, n);
  const float alpha = 1.0f, beta = 0.0f;
  const libxsmm_blasint m = 128, k = 128, columns = block, tail = n % block;
  const libxsmm_smmfunction full = libxsmm_smmdispatch(m, columns, k, &m, &k, &m, &alpha, &beta, nullptr, nullptr);
  const libxsmm_smmfunction last =
      tail > 0 ? libxsmm_smmdispatch(m, tail, k, &m, &k, &m, &alpha, &beta, nullptr, nullptr) : nullptr;
  if (full == nullptr || (tail > 0 && last == nullptr)) {
    state.SkipWithError("libxsmm has no kernel for this shape");
    return;
  }
  const float* w = net.linears[0].weight.value.data();
  for (auto _ : state) {
    int j = 0;
    for (; j + block <= n; j += block) full(w, x.data() + j * 128, y.data() + j * 128);
    if (tail > 0) last(w, x.data() + j * 128, y.data() + j * 128);
    benchmark::DoNotOptimize(y.data());
  }
  rate_counters(state, 2.0 * 128 * 128 * n);
  state.SetLabel(libxsmm_get_target_arch());
}
BENCHMARK(BM_HiddenGemmLibxsmm)->Arg(8)->Arg(16)->Arg(40)->Arg(200);

}  // namespace
}  // namespace slgp::nn
#endif

BENCHMARK_MAIN();
