// Benchmarks of the simulator and of random-policy data collection: single
// steps, the batched step, and 1M transitions collected and written on one core.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <vector>

#include "slgp/data/collect.h"
#include "slgp/data/dataset.h"
#include "slgp/engine/colordoor.h"
#include "slgp/engine/rng.h"

namespace {

namespace cd = slgp::colordoor;

void BM_SimulatorStep(benchmark::State& state) {
  cd::State s{9.5f, 3.5f, 0.5f, 0.5f};
  slgp::Rng rng(1);
  std::vector<cd::Action> actions(1024);
  for (auto& a : actions) a = {rng.uniform(-1, 1), rng.uniform(-1, 1)};
  size_t k = 0;
  for (auto _ : state) {
    const cd::StepResult r = cd::step(s, actions[k++ & 1023]);
    s = r.next;
    benchmark::DoNotOptimize(r);
  }
  state.counters["steps/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatorStep);

void BM_SimulatorStepBatch(benchmark::State& state) {
  const auto n = static_cast<size_t>(state.range(0));
  std::vector<float> x(n, 9.5f), y(n, 9.5f), vx(n, 0.0f), vy(n, 0.0f), ax(n), ay(n);
  std::vector<uint8_t> collision(n), safe(n);
  slgp::Rng rng(2);
  for (size_t k = 0; k < n; ++k) {
    x[k] = rng.uniform(2, 17);
    ax[k] = rng.uniform(-1, 1);
    ay[k] = rng.uniform(-1, 1);
  }
  for (auto _ : state) {
    cd::step_batch({x, y, vx, vy}, ax, ay, collision, safe);
    benchmark::ClobberMemory();
  }
  state.counters["steps/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * n), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulatorStepBatch)->Arg(200)->Arg(4096);

// The figure: 1M transitions collected and written, one thread.
void BM_Collect1MAndWrite(benchmark::State& state) {
  slgp::data::CollectConfig config;
  config.transitions = 1'000'000;
  config.threads = static_cast<int>(state.range(0));
  const std::string path = (std::filesystem::temp_directory_path() / "slgp_bench_collect.bin").string();
  for (auto _ : state) {
    const slgp::data::Dataset d = slgp::data::collect(config);
    slgp::data::save_dataset(path, d);
  }
  std::filesystem::remove(path);
  state.counters["transitions/s"] =
      benchmark::Counter(static_cast<double>(state.iterations() * config.transitions), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Collect1MAndWrite)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Collect1MOnly(benchmark::State& state) {
  slgp::data::CollectConfig config;
  config.transitions = 1'000'000;
  for (auto _ : state) benchmark::DoNotOptimize(slgp::data::collect(config));
}
BENCHMARK(BM_Collect1MOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
