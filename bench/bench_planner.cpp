// One CEM iteration at the paper's size (N = 200, K = 20, H = 30; decoder and
// classifier with 128 hidden units) on one core, next to a GEMM-only kernel
// doing the same matrix products (the same FLOPs, no LayerNorm, ReLU,
// sampling or bookkeeping), and MPC steps per second of a whole episode for
// the paper's objective and ours.
// Models are randomly initialised: speed does not depend on the weights.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "fma_peak.h"
#include "slgp/engine/models/state_features.h"
#include "slgp/engine/nn/dense_kernels.h"
#include "slgp/engine/nn/dense_kernels_bf16.h"
#include "slgp/engine/planner/cem_planner.h"
#include "slgp/engine/planner/episode.h"
#include "slgp/engine/planner/planning_models.h"
#include "slgp/render/assets.h"

namespace {

using namespace slgp;

planner::PlanningModels random_models() {
  planner::PlanningModels m;
  m.world_model = models::WorldModel(models::WorldModelConfig{});
  Rng rng(1);
  m.world_model.init(rng);
  const models::StateInput input;  // the absolute state, not normalised
  models::StateLatentNetwork clf(2, 128, 1, input);
  clf.net().init(rng);
  m.classifier = models::SafetyClassifier(clf);
  models::StateLatentNetwork decoder(2, 128, 2, input);
  decoder.net().init(rng);
  m.action_decoder = models::ActionDecoder(decoder);
  // rce's MC-dropout world model (p = 0.1, as `slgp train-wm --dropout 0.1`).
  m.dropout_world_model = models::WorldModel(models::WorldModelConfig{.dropout = 0.1f, .features = {}});
  m.dropout_world_model->init(rng);
  return m;
}

// Forward FLOPs of one iteration: H decoder passes and H classifier passes over N columns.
double iteration_flops(const planner::PlanningModels& m, int n, int h) {
  auto& models = const_cast<planner::PlanningModels&>(m);
  return static_cast<double>(h) * n *
         static_cast<double>(models.world_model.decoder().flops_per_sample() +
                             models.classifier.network().net().flops_per_sample());
}

// GFLOP/s and peak% (of the FP32 peak measured in this run, bench/fma_peak.h).
void rate_counters(benchmark::State& state, double flops_per_iteration) {
  const double rate = static_cast<double>(state.iterations()) * flops_per_iteration;
  state.counters["GFLOP/s"] = benchmark::Counter(rate * 1e-9, benchmark::Counter::kIsRate);
  state.counters["peak%"] = benchmark::Counter(rate * 1e-7 / bench::fma_peak().fp32_gflops, benchmark::Counter::kIsRate);
}

// CEM iterations of the slgp objective with `params` from a fixed start,
// a new plan whenever one is done.
void run_cem_iterations(benchmark::State& state, const planner::CemParams& params) {
  const planner::PlanningModels models = random_models();
  planner::CemPlanner planner("slgp", params, models);
  Rng rng(2);
  const planner::PlanningProblem problem{{9.5f, 3.0f, 0.0f, 0.0f}, 9.5f, 15.5f, std::nullopt};
  planner.begin(problem, rng);
  for (auto _ : state) {
    if (planner.iterations_done() == planner.iterations_per_plan()) planner.begin(problem, rng);
    benchmark::DoNotOptimize(planner.iterate(rng).best_cost);
  }
  rate_counters(state, iteration_flops(models, 200, 30));
}

void BM_CemIteration(benchmark::State& state) { run_cem_iterations(state, planner::CemParams{}); }
BENCHMARK(BM_CemIteration)->Unit(benchmark::kMillisecond);

// The same iteration with precision=bf16 (the hidden layers in bf16; AVX512-BF16 only).
void BM_CemIterationBf16(benchmark::State& state) {
  if (!nn::bf16_available()) {
    state.SkipWithError("this CPU has no AVX512-BF16");
    return;
  }
  planner::CemParams params;
  params.precision = planner::Precision::kBf16;
  run_cem_iterations(state, params);
}
BENCHMARK(BM_CemIterationBf16)->Unit(benchmark::kMillisecond);

// The same products, nothing else (no LayerNorm, ReLU, sampling, costs or
// bookkeeping): per step the decoder chain on 200 columns, and the classifier
// chain on all 30 · 200 columns — through our dense kernels with their
// epilogue reduced to + b (BM_GemmOnlyIteration, the reference of issue 32's
// ≤ 1.05×) or through Eigen's GEMM (BM_EigenGemmOnlyIteration, the reference
// of the issues before it).
struct GemmOnlyNetworks {
  static constexpr int kN = 200, kH = 30, kHidden = 128;
  nn::Matrix d1, d2, d3, c1, c2, c3, db1, db2, db3, cb1, cb2, cb3;
  GemmOnlyNetworks() {
    Rng rng(3);
    auto random = [&](int r, int c) {
      nn::Matrix m(r, c);
      for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = rng.uniform(-0.1f, 0.1f);
      return m;
    };
    d1 = random(kHidden, 6), d2 = random(kHidden, kHidden), d3 = random(4, kHidden);
    c1 = random(kHidden, 6), c2 = random(kHidden, kHidden), c3 = random(1, kHidden);
    db1 = random(kHidden, 1), db2 = random(kHidden, 1), db3 = random(4, 1);
    cb1 = random(kHidden, 1), cb2 = random(kHidden, 1), cb3 = random(1, 1);
  }
  static double flops() {
    return 2.0 * kH * kN * (2.0 * (6 * kHidden + kHidden * kHidden) + 4 * kHidden + 1 * kHidden);
  }
};

void BM_GemmOnlyIteration(benchmark::State& state) {
  using G = GemmOnlyNetworks;
  const G g;
  const auto view = [](const nn::Matrix& w, const nn::Matrix& b) {
    return nn::DenseLayerView{w.data(), b.data(), nullptr, nullptr, static_cast<int>(w.cols()),
                              static_cast<int>(w.rows()), false};
  };
  const std::vector<nn::DenseLayerView> decoder = {view(g.d1, g.db1), view(g.d2, g.db2), view(g.d3, g.db3)};
  const std::vector<nn::DenseLayerView> classifier = {view(g.c1, g.cb1), view(g.c2, g.cb2), view(g.c3, g.cb3)};
  std::vector<float> scratch(static_cast<size_t>(nn::dense_chain_scratch(decoder)));
  Rng rng(4);
  nn::Matrix x(6, G::kN * G::kH), y(4, G::kN * G::kH);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.uniform(-1.0f, 1.0f);
  for (auto _ : state) {
    for (int t = 0; t < G::kH; ++t) {
      nn::dense_chain_forward({y.data(), 4}, {x.data(), 6}, G::kN, decoder, scratch.data());
    }
    nn::dense_chain_forward({y.data(), 1}, {x.data(), 6}, G::kN * G::kH, classifier, scratch.data());
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  rate_counters(state, G::flops());
}
BENCHMARK(BM_GemmOnlyIteration)->Unit(benchmark::kMillisecond);

void BM_EigenGemmOnlyIteration(benchmark::State& state) {
  using G = GemmOnlyNetworks;
  constexpr int kN = G::kN, kH = G::kH, kHidden = G::kHidden, kChunk = 1024;
  const G g;
  Rng rng(4);
  nn::Matrix x(6, kChunk), h1(kHidden, kChunk), h2(kHidden, kChunk), y(4, kChunk);
  for (Eigen::Index i = 0; i < x.size(); ++i) x.data()[i] = rng.uniform(-1.0f, 1.0f);
  for (auto _ : state) {
    for (int t = 0; t < kH; ++t) {
      h1.leftCols(kN).noalias() = g.d1 * x.leftCols(kN);
      h2.leftCols(kN).noalias() = g.d2 * h1.leftCols(kN);
      y.leftCols(kN).noalias() = g.d3 * h2.leftCols(kN);
    }
    for (int start = 0; start < kN * kH; start += kChunk) {
      const int n = std::min(kChunk, kN * kH - start);
      h1.leftCols(n).noalias() = g.c1 * x.leftCols(n);
      h2.leftCols(n).noalias() = g.c2 * h1.leftCols(n);
      y.topRows(1).leftCols(n).noalias() = g.c3 * h2.leftCols(n);
    }
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  rate_counters(state, G::flops());
}
BENCHMARK(BM_EigenGemmOnlyIteration)->Unit(benchmark::kMillisecond);

// The core's measured FP32 and bf16 peak, in this run (bench/fma_peak.h).
void BM_FmaPeak(benchmark::State& state) {
  const bench::FmaPeak& peak = bench::fma_peak();
  for (auto _ : state) benchmark::DoNotOptimize(peak.fp32_gflops);
  state.counters["fp32_GFLOP/s"] = peak.fp32_gflops;
  state.counters["bf16_GFLOP/s"] = peak.bf16_gflops;
  state.SetLabel(std::string(peak.fp32_instruction) + "; " + nn::cpu_summary());
}
BENCHMARK(BM_FmaPeak)->Iterations(1);

// Egocentric features (issue 31) of one iteration's predicted states, N · H =
// 200 · 30, on ColorDoor: what a map-general model adds to every CEM
// iteration before its networks run (compare with BM_CemIteration's time).
void BM_EgocentricFeaturesOfAnIteration(benchmark::State& state) {
  const models::FeatureConfig config{models::FeatureKind::kEgocentric, static_cast<int>(state.range(0)), 4.0f};
  const int n = 200 * 30;
  nn::Matrix states(4, n), features(models::feature_count(config), n);
  Rng rng(3);
  for (int c = 0; c < n; ++c) {  // spread over the three rooms, inside free cells
    states(0, c) = 1.3f + 16.4f * static_cast<float>(rng.uniform());
    states(1, c) = 1.3f + 16.4f * static_cast<float>(rng.uniform());
    states(2, c) = states(3, c) = 0.5f;
  }
  const models::StateFeatures egocentric(config, maze::bundled_colordoor());  // the map's tables, once
  for (auto _ : state) {
    egocentric.compute(states, features);
    benchmark::DoNotOptimize(features.data());
  }
  state.counters["states/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * n, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_EgocentricFeaturesOfAnIteration)->Arg(8)->Arg(16)->Unit(benchmark::kMillisecond);

// MPC steps per second: 5 iterations a step, 100 steps of an episode, for a
// preset of the registry: the paper's objective (slgp_paper) and ours (slgp:
// route field, summed safety, action rate, exact mixture) in the same run.
void BM_MpcSteps(benchmark::State& state, const char* method) {
  const planner::PlanningModels models = random_models();
  const std::unique_ptr<planner::Planner> made = planner::make_planner(method, models);
  planner::Planner& planner = *made;
  planner::EpisodeSpec spec;
  spec.start = {9.5f, 3.0f, 0.0f, 0.0f};
  spec.goal_x = 9.5f;
  spec.goal_y = 15.5f;
  int64_t steps = 0;
  for (auto _ : state) {
    Rng rng(4);
    steps += planner::run_episode(planner, spec, rng, 100).steps;
  }
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_MpcSteps, slgp_paper, "slgp_paper")->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_MpcSteps, slgp, "slgp")->Unit(benchmark::kMillisecond)->Iterations(2);

// One planning call (an MPC step's 5 iterations) from the start, per preset:
// rce runs M = 5 MC-dropout masks per sample, so its ratio to slgp is the
// figure of issue 17 (target <= 6x).
void BM_PlanCall(benchmark::State& state, const char* method) {
  const planner::PlanningModels models = random_models();
  const std::unique_ptr<planner::Planner> planner = planner::make_planner(method, models);
  const planner::PlanningProblem problem{{9.5f, 3.0f, 0.0f, 0.0f}, 9.5f, 15.5f, std::nullopt};
  Rng rng(5);
  for (auto _ : state) benchmark::DoNotOptimize(planner->plan(problem, rng).cost);
}
BENCHMARK_CAPTURE(BM_PlanCall, slgp_paper, "slgp_paper")->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK_CAPTURE(BM_PlanCall, slgp, "slgp")->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK_CAPTURE(BM_PlanCall, rce, "rce")->Unit(benchmark::kMillisecond)->MinTime(2.0);

// An MPC step of `slgp` on ColorDoor with trained, bundled models: its own
// (the absolute state) and the map-general ones (egocentric features
// recomputed at every predicted state), the same episode from the same
// start (issue 31's target: general ≤ 1.5× per-map). Random weights would
// not do here: the features' cost depends on where the predicted states are.
void BM_MpcStepTrained(benchmark::State& state, const char* which) {
  const bool general = std::string(which) == "general";
  planner::PlanningModels models;
  try {
    const std::filesystem::path root = general ? render::find_general_models().models.value().root
                                               : render::find_bundled_models("colordoor", maze::bundled_colordoor().hash())
                                                     .models.value()
                                                     .root;
    models = planner::load_planning_models((root / "wm").string(), (root / "clf").string(), (root / "calib").string(),
                                           planner::CalibrationUse::kRequired, maze::bundled_colordoor());
  } catch (const std::exception& e) {
    state.SkipWithError(fmt::format("no bundled {} models: {}", which, e.what()).c_str());
    return;
  }
  const std::unique_ptr<planner::Planner> planner = planner::make_planner("slgp", models);
  planner::EpisodeSpec spec;
  spec.start = {9.5f, 3.0f, 0.0f, 0.0f};
  spec.goal_x = 9.5f;
  spec.goal_y = 15.5f;
  int64_t steps = 0;
  for (auto _ : state) {
    Rng rng(4);
    steps += planner::run_episode(*planner, spec, rng, 60).steps;
  }
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_MpcStepTrained, per_map, "per_map")->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_MpcStepTrained, general, "general")->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace

BENCHMARK_MAIN();
