// `slgp match` in process: one instruction matched by a bundled aligner,
// plain (the aligner alone) and with constraints (the grammar, the set and
// the route followed, one route field per route of the set), on ColorDoor
// (9 routes) and three-walls (27). Issue 33's target: ≤ 5 ms an instruction.
#include <string>

#include <benchmark/benchmark.h>

#include "slgp/engine/language/aligner.h"
#include "slgp/engine/maze.h"
#include "slgp/render/assets.h"

namespace slgp::language {
namespace {

Aligner load(const std::string& map) {
  const maze::Maze maze = maze::Maze::load(render::find_asset("maps/" + map + ".map").string());
  const std::string path = map == "colordoor" ? "models/lang/aligner.ckpt" : "models/maps/" + map + "/lang/aligner.ckpt";
  return Aligner::load_file(render::find_asset(path).string(), maze);
}

void BM_Match(benchmark::State& state, const char* map, const char* text) {
  Aligner aligner = load(map);
  for (auto _ : state) {
    const Match m = aligner.match(text);
    benchmark::DoNotOptimize(m.routes.data());
  }
  state.SetLabel(text);
}
BENCHMARK_CAPTURE(BM_Match, ColorDoorPlain, "colordoor", "go through the red door then the green door")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Match, ColorDoorAvoid, "colordoor", "avoid the red door")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Match, ColorDoorMixed, "colordoor",
                  "avoid the red door, go through the blue door then the green door")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Match, ThreeWallsAvoid, "three-walls", "never the red door")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Match, ThreeWallsAnything, "three-walls", "any doors you like")->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace slgp::language

BENCHMARK_MAIN();
