// Benchmarks of the animated-GIF writer (render/gif.h) on figure-like 640x480 frames: white, a
// light grid, axes, wall rectangles and coloured doors, anti-aliased curves (so the frames hold
// more than 256 colours) and an agent whose trace grows frame by frame, as in an episode
// animation. The frames are drawn before timing; the "Time" column is milliseconds per frame
// (palette mapping, delta rectangle, LZW and the write). The product's target: 250 frames well
// under 15 s including rendering, so at most ~10 ms per frame here.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "slgp/render/gif.h"
#include "slgp/render/image.h"

namespace {

namespace render = slgp::render;

constexpr int kWidth = 640, kHeight = 480;
constexpr int kAnimationFrames = 60;  // drawn once, then added in a cycle

void blend(render::Image& image, int x, int y, render::Rgba color, float coverage) {
  if (x < 0 || y < 0 || x >= image.width || y >= image.height || coverage <= 0) return;
  const render::Rgba under = image.at(x, y);
  const auto mix = [&](uint8_t a, uint8_t b) {
    return static_cast<uint8_t>(std::lround(a + (static_cast<float>(b) - a) * std::min(coverage, 1.0f)));
  };
  image.set(x, y, {mix(under.r, color.r), mix(under.g, color.g), mix(under.b, color.b), 255});
}

// An anti-aliased segment of width `width` (coverage from the distance to the segment).
void draw_segment(render::Image& image, float x0, float y0, float x1, float y1, float width, render::Rgba color) {
  const float half = width / 2, dx = x1 - x0, dy = y1 - y0, length2 = std::max(dx * dx + dy * dy, 1e-6f);
  const int left = static_cast<int>(std::floor(std::min(x0, x1) - half - 1));
  const int right = static_cast<int>(std::ceil(std::max(x0, x1) + half + 1));
  const int top = static_cast<int>(std::floor(std::min(y0, y1) - half - 1));
  const int bottom = static_cast<int>(std::ceil(std::max(y0, y1) + half + 1));
  for (int y = top; y <= bottom; ++y) {
    for (int x = left; x <= right; ++x) {
      const float px = x + 0.5f, py = y + 0.5f;
      const float t = std::clamp(((px - x0) * dx + (py - y0) * dy) / length2, 0.0f, 1.0f);
      const float distance = std::hypot(px - (x0 + t * dx), py - (y0 + t * dy));
      blend(image, x, y, color, half + 0.5f - distance);
    }
  }
}

void fill_rect(render::Image& image, int x0, int y0, int width, int height, render::Rgba color) {
  for (int y = y0; y < y0 + height; ++y) {
    for (int x = x0; x < x0 + width; ++x) image.set(x, y, color);
  }
}

// A point of the agent's path at time t in [0, 1].
void path_point(int curve, float t, float& x, float& y) {
  x = 60 + 520 * t;
  y = 240 + 150 * std::sin(6.0f * t + static_cast<float>(curve)) * (0.4f + 0.2f * static_cast<float>(curve));
}

render::Image figure_background() {
  render::Image image(kWidth, kHeight, render::Rgba::hex(0xFFFFFF));
  for (int x = 40; x < kWidth; x += 40) fill_rect(image, x, 20, 1, kHeight - 60, render::Rgba::hex(0xE3E3E3));
  for (int y = 20; y < kHeight - 40; y += 40) fill_rect(image, 40, y, kWidth - 60, 1, render::Rgba::hex(0xE3E3E3));
  fill_rect(image, 40, kHeight - 40, kWidth - 60, 2, render::Rgba::hex(0x222222));
  fill_rect(image, 40, 20, 2, kHeight - 60, render::Rgba::hex(0x222222));
  fill_rect(image, 200, 40, 12, 380, render::Rgba::hex(0x3B3F46));
  fill_rect(image, 420, 40, 12, 380, render::Rgba::hex(0x3B3F46));
  const render::Rgba doors[] = {render::Rgba::hex(0x2CA02C), render::Rgba::hex(0x1F77B4), render::Rgba::hex(0xD62728)};
  for (int d = 0; d < 3; ++d) {
    fill_rect(image, 200, 80 + 120 * d, 12, 50, doors[d]);
    fill_rect(image, 420, 80 + 120 * d, 12, 50, doors[2 - d]);
  }
  for (int curve = 0; curve < 3; ++curve) {  // earlier rollouts, thin and grey
    float x0 = 0, y0 = 0;
    path_point(curve, 0, x0, y0);
    for (int s = 1; s <= 80; ++s) {
      float x1 = 0, y1 = 0;
      path_point(curve, static_cast<float>(s) / 80, x1, y1);
      draw_segment(image, x0, y0, x1, y1, 1.2f, render::Rgba::hex(0x999999));
      x0 = x1, y0 = y1;
    }
  }
  return image;
}

// Frame k: the background, the agent's trace up to k, and the agent.
std::vector<render::Image> animation() {
  std::vector<render::Image> frames;
  render::Image frame = figure_background();
  float x0 = 0, y0 = 0;
  path_point(3, 0, x0, y0);
  for (int k = 0; k < kAnimationFrames; ++k) {
    float x1 = 0, y1 = 0;
    path_point(3, static_cast<float>(k) / (kAnimationFrames - 1), x1, y1);
    draw_segment(frame, x0, y0, x1, y1, 2.5f, render::Rgba::hex(0xFF7F0E));
    render::Image shown = frame;
    draw_segment(shown, x1, y1, x1, y1, 12.0f, render::Rgba::hex(0x9467BD));
    frames.push_back(std::move(shown));
    x0 = x1, y0 = y1;
  }
  return frames;
}

const std::vector<render::Image>& frames() {
  static const std::vector<render::Image> drawn = animation();
  return drawn;
}

std::vector<const render::Image*> palette_sample() {
  const auto& all = frames();
  return {&all.front(), &all[all.size() / 3], &all[2 * all.size() / 3], &all.back()};
}

std::string bench_path(const char* name) { return (std::filesystem::temp_directory_path() / name).string(); }

// Frame after frame of the episode animation (mostly small delta rectangles; every
// kAnimationFrames-th frame starts the trace again, a larger delta).
void BM_GifFrame640x480(benchmark::State& state) {
  const auto& all = frames();
  render::GifWriter writer(bench_path("slgp_bench_gif.gif"), kWidth, kHeight, palette_sample());
  size_t k = 0;
  for (auto _ : state) writer.add_frame(all[k++ % all.size()]);
  state.counters["bytes_per_frame"] = static_cast<double>(writer.bytes_written()) / writer.frames();
  state.counters["palette"] = writer.palette_size();
}  // destroyed without finish(): the temporary goes
BENCHMARK(BM_GifFrame640x480)->Unit(benchmark::kMillisecond);

// The worst case: every frame differs everywhere (two frames of different backgrounds alternate),
// so each is mapped and compressed whole.
void BM_GifFullFrame640x480(benchmark::State& state) {
  const render::Image& a = frames().back();
  render::Image b = a;
  for (size_t p = 0; p < b.rgba.size(); p += 4) {
    if (b.rgba[p] == 255 && b.rgba[p + 1] == 255 && b.rgba[p + 2] == 255) b.rgba[p] = b.rgba[p + 1] = 0xE3;
  }
  render::GifWriter writer(bench_path("slgp_bench_gif_full.gif"), kWidth, kHeight, {&a, &b});
  size_t k = 0;
  for (auto _ : state) writer.add_frame(k++ % 2 ? b : a);
  state.counters["bytes_per_frame"] = static_cast<double>(writer.bytes_written()) / writer.frames();
}
BENCHMARK(BM_GifFullFrame640x480)->Unit(benchmark::kMillisecond);

// Once per animation: the palette from four sample frames, the header, and a finished file.
void BM_GifPaletteAndOpen640x480(benchmark::State& state) {
  const auto sample = palette_sample();
  const std::string path = bench_path("slgp_bench_gif_open.gif");
  for (auto _ : state) {
    render::GifWriter writer(path, kWidth, kHeight, sample);
    writer.add_frame(*sample.front());
    writer.finish();
    state.counters["first_frame_bytes"] = static_cast<double>(writer.bytes_written());
    state.counters["palette"] = writer.palette_size();
  }
  // How close the mapped figure stays (mean and largest channel difference, 0..255).
  const render::ImageDifference difference =
      render::compare_images(render::read_gif_frames(path).at(0), *sample.front(), 0);
  state.counters["mean_error"] = difference.mean_channel_difference;
  state.counters["max_error"] = difference.max_channel_difference;
  std::filesystem::remove(path);
}
BENCHMARK(BM_GifPaletteAndOpen640x480)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
