// Episode films (see episode_animation.h): pictures of planning calls, the
// frames drawn from them, and the GIF written frame by frame.
#include "explorer/episode_animation.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <tuple>

#include <fmt/format.h>

#include "explorer/command_text.h"
#include "slgp/engine/error.h"
#include "slgp/engine/rng.h"
#include "slgp/render/figures.h"
#include "slgp/render/font.h"
#include "slgp/render/gif.h"
#include "slgp/render/gl_renderer.h"

namespace slgp::explorer {
namespace {

constexpr int kStateRows = 4;  // x, y, vx, vy per predicted step in IterationReport::rollouts

std::vector<render::Point> rollout_path(const planner::IterationReport& r, Eigen::Index sample) {
  std::vector<render::Point> line;
  const Eigen::Index steps = r.rollouts.rows() / kStateRows;
  line.reserve(static_cast<size_t>(steps));
  for (Eigen::Index t = 0; t < steps; ++t) {
    line.push_back({r.rollouts(kStateRows * t, sample), r.rollouts(kStateRows * t + 1, sample)});
  }
  return line;
}

// Frames rendered for the palette (first, quartiles, last): enough to meet
// every ink of the figure, few enough to cost little.
std::vector<int> palette_frame_indices(int frames) {
  std::vector<int> indices;
  for (int q = 0; q <= 4; ++q) {
    const int i = static_cast<int>(static_cast<int64_t>(frames - 1) * q / 4);
    if (indices.empty() || indices.back() != i) indices.push_back(i);
  }
  return indices;
}

}  // namespace

std::vector<render::Point> elite_mean_path(const planner::IterationReport& r) {
  std::vector<render::Point> mean;
  const Eigen::Index steps = r.rollouts.rows() / kStateRows;
  int count = 0;
  mean.assign(static_cast<size_t>(steps), render::Point{0, 0});
  for (int i : r.elite_indices) {
    if (i < 0 || i >= r.rollouts.cols()) continue;
    ++count;
    for (Eigen::Index t = 0; t < steps; ++t) {
      mean[static_cast<size_t>(t)].x += r.rollouts(kStateRows * t, i);
      mean[static_cast<size_t>(t)].y += r.rollouts(kStateRows * t + 1, i);
    }
  }
  if (count == 0) return {};
  for (auto& p : mean) p = {p.x / static_cast<float>(count), p.y / static_cast<float>(count)};
  return mean;
}

FramePicture picture_of(const planner::IterationReport& r, const planner::Plan* plan) {
  FramePicture picture;
  const Eigen::Index columns = std::min<Eigen::Index>(r.samples, r.rollouts.cols());
  std::vector<bool> elite(static_cast<size_t>(std::max<Eigen::Index>(0, columns)), false);
  for (int i : r.elite_indices) {
    if (i >= 0 && i < columns) elite[static_cast<size_t>(i)] = true;
  }
  for (Eigen::Index i = 0; i < columns; ++i) {
    if (elite[static_cast<size_t>(i)]) {
      picture.elites.push_back(rollout_path(r, i));
    } else if (static_cast<int>(picture.samples.size()) < kMaxPictureSamples) {
      picture.samples.push_back(rollout_path(r, i));
    }
  }
  picture.elite_mean = elite_mean_path(r);
  if (plan && plan->valid) {
    for (Eigen::Index t = 0; t < plan->states.cols(); ++t) picture.plan.push_back({plan->states(0, t), plan->states(1, t)});
    picture.min_safety = plan->min_safety;
  }
  picture.safe_mass = r.safe_mass;
  picture.fell_back = r.fell_back;
  return picture;
}

EpisodeFilm film_episode(const planner::Planner& prototype, const planner::EpisodeSpec& spec, uint64_t seed,
                         int index, int max_steps, std::string title, planner::EpisodeResult* result,
                         const CancelToken* cancel) {
  std::unique_ptr<planner::Planner> planner = prototype.clone();
  Rng rng = Rng::stream(seed, static_cast<uint64_t>(index));
  EpisodeFilm film;
  film.maze = &prototype.maze();
  film.title = std::move(title);
  film.start = {spec.start.x, spec.start.y};
  film.goal = {spec.goal_x, spec.goal_y};
  auto keep = [&](const planner::Planner& p, const planner::ExecutedStep& step) {
    film.steps.push_back(std::make_shared<const FramePicture>(picture_of(p.last_report(), step.plan)));
    return true;
  };
  planner::EpisodeResult r = planner::run_episode(*planner, spec, rng, max_steps, keep, cancel);
  for (const maze::State& s : r.path) film.path.push_back({s.x, s.y});
  if (result) *result = std::move(r);
  return film;
}

void parse_animation_size(const std::string& text, AnimationOptions& options) {
  const auto size = parse_width_by_height(text);
  if (!size) throw Error(fmt::format("an animation size is WIDTHxHEIGHT, e.g. 640x480 (got '{}')", text));
  std::tie(options.width, options.height) = *size;
  check_animation_options(options);
}

void check_animation_options(const AnimationOptions& o) {
  if (o.width < 160 || o.width > 2048 || o.height < 160 || o.height > 2048) {
    throw Error(fmt::format("an animation is 160..2048 pixels on each side (got {}x{})", o.width, o.height));
  }
  if (o.fps < 1 || o.fps > 50) throw Error(fmt::format("an animation's frame rate is 1..50 fps (got {})", o.fps));
  if (o.max_frames < 1) throw Error("an animation needs at least one frame");
}

render::Scene film_frame(const EpisodeFilm& film, int frame, const AnimationOptions& options) {
  if (frame < 0 || frame >= film.frames()) {
    throw Error(fmt::format("frame {} of an animation of {} frames", frame, film.frames()));
  }
  render::MazeFigureData data;
  data.maze = film.maze;
  data.title = film.title;
  data.start = film.start;
  data.goal = film.goal;
  data.agent = film.path[static_cast<size_t>(frame)];
  data.show_regions = true;
  data.executed_path.assign(film.path.begin(), film.path.begin() + frame + 1);
  const int steps = film.frames() - 1;
  std::string caption = fmt::format("step {}/{}", frame, steps);
  if (frame < static_cast<int>(film.steps.size()) && film.steps[static_cast<size_t>(frame)]) {
    const FramePicture& p = *film.steps[static_cast<size_t>(frame)];
    data.samples = p.samples;
    data.elites = p.elites;
    data.best_plan = p.plan;
    data.elite_mean = p.elite_mean;
    caption += fmt::format("   safe mass {:.3f}   min c {:.3f}{}", p.safe_mass, p.min_safety,
                           p.fell_back ? "   FALLBACK" : "");
  } else if (frame == steps) {
    caption += "   (end)";
  }
  data.caption = caption;
  render::FigureOptions figure;
  static const std::shared_ptr<const render::Font> font = render::Font::load_default();  // once, not per frame
  figure.style.font = font;
  figure.width = options.width;
  figure.height = options.height;
  // A small figure keeps its text readable: the style's sizes scale with the height.
  const float scale = std::clamp(static_cast<float>(options.height) / render::kMazeFigureHeight, 0.6f, 1.5f);
  figure.style.title_size *= scale;
  figure.style.label_size *= scale;
  figure.style.tick_size *= scale;
  figure.style.legend_size *= scale;
  figure.style.padding *= scale;
  return render::maze_figure(data, figure);
}

AnimationExport::AnimationExport(render::Renderer& renderer, EpisodeFilm film, std::string path,
                                 const AnimationOptions& options)
    : renderer_(renderer), film_(std::move(film)), path_(std::move(path)), options_(options),
      started_(std::chrono::steady_clock::now()) {
  check_animation_options(options_);
  if (film_.frames() < 1) throw Error("nothing to animate: the episode has no state yet");
  if (film_.frames() > options_.max_frames) {
    throw Error(fmt::format("the episode has {} frames, more than an animation holds ({})", film_.frames(),
                            options_.max_frames));
  }
  std::vector<const render::Image*> palette_frames;
  for (int i : palette_frame_indices(film_.frames())) {
    kept_.emplace(i, renderer_.render(film_frame(film_, i, options_)));
    palette_frames.push_back(&kept_.at(i));
  }
  render::GifOptions gif;
  gif.delay_cs = std::max(1, 100 / options_.fps);
  writer_ = std::make_unique<render::GifWriter>(path_, options_.width, options_.height, palette_frames, gif);
}

AnimationExport::~AnimationExport() = default;

void AnimationExport::write_next_frame() {
  if (done()) return;
  if (auto it = kept_.find(next_); it != kept_.end()) {
    writer_->add_frame(it->second);
    kept_.erase(it);
  } else {
    writer_->add_frame(renderer_.render(film_frame(film_, next_, options_)));
  }
  ++next_;
}

AnimationResult AnimationExport::finish() {
  if (!done()) throw Error(fmt::format("the animation {} is not complete ({} of {} frames)", path_, next_, frames()));
  writer_->finish();
  AnimationResult result;
  result.frames = frames();
  result.bytes = writer_->bytes_written();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  return result;
}

AnimationResult write_animation(render::Renderer& renderer, const EpisodeFilm& film, const std::string& path,
                                const AnimationOptions& options, const ProgressFn& progress,
                                const CancelToken* cancel) {
  AnimationExport animation(renderer, film, path, options);
  while (!animation.done()) {
    if (cancel && cancel->cancelled()) {
      throw Cancelled(fmt::format("animation stopped at frame {}: {} not written", animation.frames_written(), path));
    }
    animation.write_next_frame();
    if (progress) progress(animation.frames_written(), animation.frames());
  }
  return animation.finish();
}

}  // namespace slgp::explorer
