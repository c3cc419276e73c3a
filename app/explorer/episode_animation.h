// Episodes as moving pictures: what the planner saw at each executed MPC step
// (its samples, elites, best plan and elite mean, safe mass and min c), kept
// as plain points, and the GIF made from them through the EGL renderer and
// giflib — one frame per step, one palette per animation. The explorer's
// `export animation` and `slgp evaluate --animate` both film episodes here.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "slgp/engine/maze.h"
#include "slgp/engine/planner/episode.h"
#include "slgp/engine/planner/planner.h"
#include "slgp/engine/progress.h"
#include "slgp/render/geometry.h"
#include "slgp/render/image.h"
#include "slgp/render/scene.h"

namespace slgp::render {
class Renderer;
class GifWriter;
}

namespace slgp::explorer {

// What one planning call ended with, as the figures draw it (maze coordinates).
struct FramePicture {
  std::vector<std::vector<render::Point>> samples, elites;  // predicted (x, y) per step of each sample
  std::vector<render::Point> plan;                          // the best plan's predicted states
  std::vector<render::Point> elite_mean;                    // the elites' mean predicted state per step
  double safe_mass = 0;                                     // of the call's last iteration
  float min_safety = 1;                                     // min_t c of the best plan
  bool fell_back = false;
};
// At most this many non-elite samples are kept per step (every elite is).
inline constexpr int kMaxPictureSamples = 200;

// The picture of a planner's last iteration and best plan (plan may be null).
FramePicture picture_of(const planner::IterationReport& report, const planner::Plan* plan);
// The mean over the elites of the predicted (x, y) at each step of the horizon.
std::vector<render::Point> elite_mean_path(const planner::IterationReport& report);

// One episode to film: path[0] is the start, path[k] the state after step k;
// steps[k] is what the planner saw when it planned from path[k] (steps may be
// shorter than path − 1 when pictures were not kept, e.g. a loaded session).
struct EpisodeFilm {
  const maze::Maze* maze = nullptr;
  std::string title;
  render::Point start, goal;
  std::vector<render::Point> path;
  std::vector<std::shared_ptr<const FramePicture>> steps;
  int frames() const { return static_cast<int>(path.size()); }
};

// Runs episode `index` of an evaluation again (a fresh clone of `prototype`,
// Rng::stream(seed, index): the same episode evaluate_episodes ran) and keeps
// what the planner saw at every step. `result` receives the episode's result.
EpisodeFilm film_episode(const planner::Planner& prototype, const planner::EpisodeSpec& spec, uint64_t seed,
                         int index, int max_steps, std::string title, planner::EpisodeResult* result = nullptr,
                         const CancelToken* cancel = nullptr);

struct AnimationOptions {
  int fps = 10;                     // frames per second, 1..50 (GIF delays are in 1/100 s)
  int width = 640, height = 480;    // pixels, 160..2048 each
  int max_frames = 2000;            // longer episodes are refused, not cut
};
// Parses "640x480"; throws slgp::Error naming the bounds.
void parse_animation_size(const std::string& text, AnimationOptions& options);
void check_animation_options(const AnimationOptions& options);

// Frame `frame` (0 .. frames() − 1) of the film: the path so far, the agent,
// and that step's samples, elites, plan and elite mean, captioned with the
// step, safe mass and min c.
render::Scene film_frame(const EpisodeFilm& film, int frame, const AnimationOptions& options);

struct AnimationResult {
  int frames = 0;
  size_t bytes = 0;
  double seconds = 0;
};
// An animation written a frame at a time (the TUI renders one frame per loop,
// so a key can stop it): the constructor renders the palette frames and opens
// the GIF; a destroyed export that did not finish leaves no file.
class AnimationExport {
 public:
  AnimationExport(render::Renderer& renderer, EpisodeFilm film, std::string path, const AnimationOptions& options);
  ~AnimationExport();
  AnimationExport(const AnimationExport&) = delete;
  AnimationExport& operator=(const AnimationExport&) = delete;
  bool done() const { return next_ >= film_.frames(); }
  int frames_written() const { return next_; }
  int frames() const { return film_.frames(); }
  const std::string& path() const { return path_; }
  const AnimationOptions& options() const { return options_; }
  void write_next_frame();
  // After done(): the trailer, the rename, the figures.
  AnimationResult finish();

 private:
  render::Renderer& renderer_;
  EpisodeFilm film_;
  std::string path_;
  AnimationOptions options_;
  std::map<int, render::Image> kept_;  // the palette frames, rendered once
  std::unique_ptr<render::GifWriter> writer_;
  int next_ = 0;
  std::chrono::steady_clock::time_point started_;
};

// Renders every frame and writes the GIF atomically (nothing under `path`
// unless every frame was written). `progress` counts frames; a set `cancel`
// stops it with slgp::Cancelled and no file.
AnimationResult write_animation(render::Renderer& renderer, const EpisodeFilm& film, const std::string& path,
                                const AnimationOptions& options, const ProgressFn& progress = {},
                                const CancelToken* cancel = nullptr);

}  // namespace slgp::explorer
