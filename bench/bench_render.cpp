// Benchmarks of the off-screen renderer on whatever EGL platform opens here
// (llvmpipe on machines without a GPU): context creation, and the issue's
// figure — 1024x768 with 10,000 line segments and 200 labels — rendered and
// written to PNG. Stages are also timed apart (scene + tessellation, GL render
// and read-back, PNG encoding) to show where the time goes. llvmpipe rasterises
// on its own threads, so the figures are wall-clock times (UseRealTime); the
// "Time" column is milliseconds per iteration.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>

#include "slgp/render/demo_figures.h"
#include "slgp/render/gl_renderer.h"
#include "slgp/render/tessellate.h"

namespace {

namespace render = slgp::render;

std::shared_ptr<const render::Font> font() {
  static const std::shared_ptr<const render::Font> loaded = render::Font::load_default();
  return loaded;
}

// Skips the benchmark (with the reason) when no EGL display opens.
std::unique_ptr<render::Renderer> open_renderer(benchmark::State& state) {
  try {
    return std::make_unique<render::Renderer>();
  } catch (const render::DisplayUnavailable& e) {
    state.SkipWithError(e.what());
    return nullptr;
  }
}

void BM_ContextCreation(benchmark::State& state) {
  for (auto _ : state) {
    auto renderer = open_renderer(state);
    if (!renderer) return;
    benchmark::DoNotOptimize(renderer.get());
  }
}
BENCHMARK(BM_ContextCreation)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(10);

// The figure, rendered and written, after context creation.
void BM_Figure10kSegments200LabelsToPng(benchmark::State& state) {
  auto renderer = open_renderer(state);
  if (!renderer) return;
  const render::Scene scene = render::stress_figure(font(), 10000, 200, 1024, 768);
  const std::string path = (std::filesystem::temp_directory_path() / "slgp_bench_render.png").string();
  renderer->render_png(scene, path);  // warm-up: atlas baking and framebuffer allocation
  for (auto _ : state) renderer->render_png(scene, path);
  state.SetLabel(renderer->info().gl_renderer + ", " + std::to_string(renderer->info().samples) + "x MSAA");
  std::filesystem::remove(path);
}
BENCHMARK(BM_Figure10kSegments200LabelsToPng)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

// The same, including building the scene from data each time.
void BM_Figure10kSegments200LabelsBuildRenderPng(benchmark::State& state) {
  auto renderer = open_renderer(state);
  if (!renderer) return;
  const std::string path = (std::filesystem::temp_directory_path() / "slgp_bench_render.png").string();
  for (auto _ : state) renderer->render_png(render::stress_figure(font(), 10000, 200, 1024, 768), path);
  std::filesystem::remove(path);
}
BENCHMARK(BM_Figure10kSegments200LabelsBuildRenderPng)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

// Stages of that figure.
void BM_StageTessellate(benchmark::State& state) {
  const render::Scene scene = render::stress_figure(font(), 10000, 200, 1024, 768);
  const render::GlyphAtlas atlas(font(), render::text_sizes(scene));
  render::Mesh mesh;
  for (auto _ : state) {
    render::tessellate_scene(scene, &atlas, mesh);
    benchmark::DoNotOptimize(mesh.indices.data());
  }
  state.counters["triangles"] = static_cast<double>(mesh.indices.size() / 3);
}
BENCHMARK(BM_StageTessellate)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StageRenderAndReadBack(benchmark::State& state) {
  auto renderer = open_renderer(state);
  if (!renderer) return;
  const render::Scene scene = render::stress_figure(font(), 10000, 200, 1024, 768);
  renderer->render(scene);
  for (auto _ : state) benchmark::DoNotOptimize(renderer->render(scene).rgba.data());
}
BENCHMARK(BM_StageRenderAndReadBack)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

void BM_StageEncodePng(benchmark::State& state) {
  auto renderer = open_renderer(state);
  if (!renderer) return;
  const render::Image image = renderer->render(render::stress_figure(font(), 10000, 200, 1024, 768));
  size_t bytes = 0;
  for (auto _ : state) bytes = render::encode_png(image).size();
  state.counters["KiB"] = static_cast<double>(bytes) / 1024.0;
}
BENCHMARK(BM_StageEncodePng)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_StageWritePng(benchmark::State& state) {
  auto renderer = open_renderer(state);
  if (!renderer) return;
  const render::Image image = renderer->render(render::stress_figure(font(), 10000, 200, 1024, 768));
  const std::string path = (std::filesystem::temp_directory_path() / "slgp_bench_write.png").string();
  for (auto _ : state) render::write_png(image, path);  // encode, then temporary file, fsync, rename
  std::filesystem::remove(path);
}
BENCHMARK(BM_StageWritePng)->Unit(benchmark::kMillisecond)->UseRealTime();

// A typical figure from the demo (the maze with 120 rollouts), rendered and written.
void BM_MazeFigureToPng(benchmark::State& state) {
  auto renderer = open_renderer(state);
  if (!renderer) return;
  render::FigureOptions options;
  options.style.font = font();
  const render::Scene scene = render::maze_figure(render::demo_maze_data(), options);
  const std::string path = (std::filesystem::temp_directory_path() / "slgp_bench_maze.png").string();
  renderer->render_png(scene, path);
  for (auto _ : state) renderer->render_png(scene, path);
  std::filesystem::remove(path);
}
BENCHMARK(BM_MazeFigureToPng)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
