// Training throughput: one epoch of the world model (encoder + decoder, batch
// 256) and of the safety classifier over 1M random-policy transitions, at 1
// and 2 threads (the argument: gradient-shard workers, data_parallel.h), with
// the achieved GFLOP/s (3 × the forward FLOPs of the Linear layers per
// sample, as in bench_mlp) so it can be read against the GEMM figure. Wall
// time (UseRealTime), since the point of the threads is the wall time; the
// 1-thread row is the reference for the 2-thread one in the same run.
#include <benchmark/benchmark.h>

#include "slgp/data/collect.h"
#include "slgp/data/dataset.h"
#include "slgp/engine/models/safety_classifier.h"
#include "slgp/engine/models/supervised_trainer.h"
#include "slgp/engine/models/train_world_model.h"

namespace {

using namespace slgp;

const data::Dataset& dataset() {
  static const data::Dataset d = [] {
    data::CollectConfig c;
    c.transitions = 1'000'000;
    return data::collect(c);
  }();
  return d;
}

void BM_WorldModelEpoch1M(benchmark::State& state) {
  const models::TransitionView view = data::view(dataset());
  models::WorldModel model(models::WorldModelConfig{});
  Rng rng(0);
  model.init(rng);
  model.fit_normalizers(view);
  models::WorldModelTrainer trainer(model, view, models::WorldModelTrainConfig{.threads = static_cast<int>(state.range(0))},
                                    "", "");
  int epoch = 0;
  for (auto _ : state) benchmark::DoNotOptimize(trainer.train_epoch(++epoch, nullptr, nullptr));
  const double flops_per_sample =
      3.0 * static_cast<double>(model.encoder().flops_per_sample() + model.decoder().flops_per_sample());
  const double samples = static_cast<double>(state.iterations() * view.train_count);
  state.counters["samples/s"] = benchmark::Counter(samples, benchmark::Counter::kIsRate);
  state.counters["GFLOP/s"] = benchmark::Counter(samples * flops_per_sample * 1e-9, benchmark::Counter::kIsRate);
  // Seconds per 1M training samples (an epoch here is the 900k training split).
  state.counters["s_per_1M_samples"] = benchmark::Counter(samples / 1e6, benchmark::Counter::kIsRate |
                                                                              benchmark::Counter::kInvert);
}
BENCHMARK(BM_WorldModelEpoch1M)->Unit(benchmark::kSecond)->Iterations(2)->Arg(1)->Arg(2)->UseRealTime();

void BM_ClassifierEpoch1M(benchmark::State& state) {
  const models::TransitionView view = data::view(dataset());
  nn::Mlp net({.input = 6, .hidden = 128, .output = 1});
  Rng rng(0);
  net.init(rng);
  const Eigen::Index n = view.train_count;
  nn::Matrix inputs = nn::Matrix::Random(6, n), targets(1, n);
  for (Eigen::Index i = 0; i < n; ++i) targets(0, i) = view.safe[i];
  models::SupervisedTrainer trainer(net, models::SupervisedLoss::kWeightedBce,
                                    {.threads = static_cast<int>(state.range(0))}, inputs, targets,
                                    inputs.leftCols(1000), targets.leftCols(1000), nullptr, nullptr);
  int epoch = 0;
  for (auto _ : state) benchmark::DoNotOptimize(trainer.train_epoch(++epoch, nullptr, nullptr));
  const double samples = static_cast<double>(state.iterations() * n);
  state.counters["samples/s"] = benchmark::Counter(samples, benchmark::Counter::kIsRate);
  state.counters["GFLOP/s"] = benchmark::Counter(samples * 3.0 * net.flops_per_sample() * 1e-9,
                                                 benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ClassifierEpoch1M)->Unit(benchmark::kSecond)->Iterations(2)->Arg(1)->Arg(2)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
