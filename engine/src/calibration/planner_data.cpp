#include "slgp/engine/calibration/planner_data.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <chrono>
#include <cmath>
#include <exception>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/parallel.h"

namespace slgp::calibration {
namespace {

// One episode's steps, in the layout of PlannerSteps.
struct EpisodeBuffer {
  PlannerSteps steps;
  bool success = false;
  bool done = false;
};

float distance4(const Eigen::Ref<const Eigen::Vector4f>& a, const maze::State& b) {
  const Eigen::Vector4f d = a - Eigen::Vector4f(b.x, b.y, b.vx, b.vy);
  return d.norm();
}

void append_state(std::vector<float>& out, const maze::State& s) { out.insert(out.end(), {s.x, s.y, s.vx, s.vy}); }

// Appends the steps of `from` (and its episode records) to `to`.
void append(PlannerSteps& to, const PlannerSteps& from) {
  auto cat = [](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); };
  cat(to.state, from.state);
  cat(to.latent_action, from.latent_action);
  cat(to.next_state, from.next_state);
  cat(to.action, from.action);
  cat(to.score, from.score);
  cat(to.plan_min_safety, from.plan_min_safety);
  cat(to.safe, from.safe);
  cat(to.collision, from.collision);
  cat(to.episode, from.episode);
  cat(to.step, from.step);
  cat(to.map, from.map);
  cat(to.one_step_error, from.one_step_error);
  cat(to.open_loop_unsafe, from.open_loop_unsafe);
  cat(to.open_loop_error, from.open_loop_error);
  cat(to.episode_index, from.episode_index);
  cat(to.episode_success, from.episode_success);
  cat(to.episode_steps, from.episode_steps);
}

}  // namespace

PlannerSteps collect_planner_steps(const planner::Planner& prototype, const planner::PlanningModels& models,
                                   const CollectionConfig& config, const ProgressFn& progress,
                                   const CancelToken* cancel) {
  return collect_planner_steps(std::vector<const planner::Planner*>{&prototype}, models, config, progress, cancel);
}

PlannerSteps collect_planner_steps(const std::vector<const planner::Planner*>& prototypes,
                                   const planner::PlanningModels& models, const CollectionConfig& config,
                                   const ProgressFn& progress, const CancelToken* cancel) {
  if (prototypes.empty()) throw Error("calibration needs at least one map to plan on");
  const auto maps = static_cast<int64_t>(prototypes.size());
  if (maps > 65535) throw Error(fmt::format("calibration on {} maps: at most 65,535", maps));
  if (config.samples < 1) throw Error(fmt::format("calibration samples must be positive (got {})", config.samples));
  if (config.max_steps < 0) throw Error(fmt::format("max steps must be positive (got {})", config.max_steps));
  const auto start_time = std::chrono::steady_clock::now();
  const int latent = models.world_model.latent();
  // Every episode executes at least one step, so `samples` episodes always suffice.
  const int64_t episodes = std::min<int64_t>(config.samples, 1 << 30);
  std::vector<std::vector<planner::EpisodeSpec>> specs(static_cast<size_t>(maps));
  for (int64_t k = 0; k < maps; ++k) {
    const uint64_t seed = maps == 1 ? config.seed : Rng::stream(config.seed, static_cast<uint64_t>(k)).next_u64();
    specs[static_cast<size_t>(k)] = planner::random_goal_episodes(
        static_cast<int>((episodes + maps - 1 - k) / maps), seed, prototypes[static_cast<size_t>(k)]->maze());
  }
  std::vector<EpisodeBuffer> buffers(static_cast<size_t>(episodes));
  std::atomic<int64_t> executed{0}, completed_steps{0};
  const int workers = resolve_thread_count(config.threads);
  // A clone of each map's prototype per worker, made when the worker first plans on that map.
  std::vector<std::vector<std::unique_ptr<planner::Planner>>> planners(static_cast<size_t>(workers));
  for (auto& per_map : planners) per_map.resize(static_cast<size_t>(maps));
  std::vector<models::ActionDecoder> decoders(static_cast<size_t>(workers), models.action_decoder);

  // Episodes are started in order until the finished ones hold `samples` steps.
  parallel_for(episodes, workers, [&](int64_t item, int worker) {
    if (completed_steps.load() >= config.samples) return false;
    const auto e = static_cast<size_t>(item);
    const auto map = static_cast<size_t>(item % maps);
    const planner::Planner& prototype = *prototypes[map];
    const int max_steps = config.max_steps > 0 ? config.max_steps : prototype.maze().physics().max_steps;
    auto& planner = planners[static_cast<size_t>(worker)][map];
    if (!planner) planner = prototype.clone();
    models::ActionDecoder& decoder = decoders[static_cast<size_t>(worker)];
    decoder.network().bind(prototype.maze());
    nn::Matrix action(2, 1);
    EpisodeBuffer& buffer = buffers[e];
    PlannerSteps& out = buffer.steps;
    Rng rng = Rng::stream(config.seed, e);
    auto on_step = [&](const planner::Planner&, const planner::ExecutedStep& ex) {
      const planner::Plan& plan = *ex.plan;
      if (!plan.valid || !plan.latent || plan.controls.rows() != latent || plan.controls.cols() < 1) {
        throw Error("calibration needs a latent-action planner whose best plan holds latent actions "
                    "(cem, cem_safety, rce or slgp)");
      }
      const int h = static_cast<int>(plan.controls.cols());
      out.horizon = h;
      append_state(out.state, ex.state);
      for (int k = 0; k < latent; ++k) out.latent_action.push_back(plan.controls(k, 0));
      append_state(out.next_state, ex.result.next);
      out.action.insert(out.action.end(), {ex.action.ax, ex.action.ay});
      out.plan_min_safety.push_back(plan.min_safety);
      out.safe.push_back(ex.result.safe ? 1 : 0);
      out.collision.push_back(ex.result.collision ? 1 : 0);
      out.episode.push_back(static_cast<uint32_t>(e));
      out.step.push_back(static_cast<uint32_t>(ex.step));
      if (maps > 1) out.map.push_back(static_cast<uint16_t>(map));
      const bool has_states = plan.states.cols() == h + 1 && plan.states.rows() == 4;
      out.one_step_error.push_back(has_states ? distance4(plan.states.col(1), ex.result.next) : 0.0f);
      if (config.open_loop_check) {
        maze::State s = ex.state;
        bool unsafe = false;
        float worst = 0.0f;
        for (int t = 0; t < h; ++t) {
          decoder.act(action, Eigen::Vector4f(s.x, s.y, s.vx, s.vy), plan.controls.col(t));
          const maze::StepResult r = prototype.maze().step(s, {action(0, 0), action(1, 0)});
          unsafe = unsafe || !r.safe;
          if (has_states) worst = std::max(worst, distance4(plan.states.col(t + 1), r.next));
          s = r.next;
        }
        out.open_loop_unsafe.push_back(unsafe ? 1 : 0);
        out.open_loop_error.push_back(worst);
      }
      const int64_t done = ++executed;
      if (worker == 0 && progress) progress(std::min(done, config.samples), config.samples);
      return true;
    };
    const planner::EpisodeResult result =
        planner::run_episode(*planner, specs[map][static_cast<size_t>(item / maps)], rng, max_steps, on_step, cancel);
    buffer.success = result.success;
    buffer.done = true;
    completed_steps += result.steps;
    return true;
  });

  // Keep the shortest prefix of episodes with at least `samples` steps. The
  // launched episodes are a prefix and all finished, so this prefix is the
  // same whatever the thread count.
  PlannerSteps steps;
  steps.latent = latent;
  int64_t kept = 0;
  for (size_t e = 0; e < buffers.size() && kept < config.samples; ++e) {
    EpisodeBuffer& b = buffers[e];
    assert(b.done);
    b.steps.episode_index.push_back(static_cast<uint32_t>(e));
    b.steps.episode_success.push_back(b.success ? 1 : 0);
    b.steps.episode_steps.push_back(static_cast<int>(b.steps.size()));
    if (b.steps.horizon > 0) steps.horizon = b.steps.horizon;
    append(steps, b.steps);
    kept += b.steps.size();
  }
  steps.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  if (progress) progress(config.samples, config.samples);
  return steps;
}

void for_each_map_run(const PlannerSteps& steps, const std::function<void(int64_t, int64_t, int)>& fn) {
  const int64_t n = steps.size();
  if (steps.map.empty()) {
    if (n > 0) fn(0, n, 0);
    return;
  }
  for (int64_t begin = 0; begin < n;) {
    int64_t end = begin + 1;
    while (end < n && steps.map[static_cast<size_t>(end)] == steps.map[static_cast<size_t>(begin)]) ++end;
    fn(begin, end, steps.map[static_cast<size_t>(begin)]);
    begin = end;
  }
}

void score_steps(PlannerSteps& steps, models::SafetyClassifier& classifier, const std::vector<maze::Maze>* maps) {
  const auto n = static_cast<Eigen::Index>(steps.size());
  steps.score.assign(static_cast<size_t>(n), 0.0f);
  if (n == 0) return;
  const Eigen::Map<const nn::Matrix> s(steps.state.data(), 4, n);
  const Eigen::Map<const nn::Matrix> z(steps.latent_action.data(), steps.latent, n);
  Eigen::Map<nn::Matrix> p(steps.score.data(), 1, n);
  for_each_map_run(steps, [&](int64_t begin, int64_t end, int map) {
    if (maps != nullptr) {
      if (map >= static_cast<int>(maps->size())) throw Error("the steps name a map that was not given");
      classifier.network().bind((*maps)[static_cast<size_t>(map)]);
    }
    const Eigen::Index m = end - begin;
    classifier.probability_safe(p.middleCols(begin, m), s.middleCols(begin, m), z.middleCols(begin, m));
  });
}

PlannerSteps select_episodes(const PlannerSteps& steps, const std::function<bool(uint32_t)>& keep) {
  PlannerSteps out;
  out.latent = steps.latent;
  out.horizon = steps.horizon;
  out.threshold = steps.threshold;
  out.seconds = steps.seconds;
  const size_t n = steps.safe.size();
  // Copies step i's block of `width` values when the array is filled (size n · width).
  auto take = [n](auto& to, const auto& from, size_t i, size_t width) {
    if (from.size() == n * width) to.insert(to.end(), from.begin() + i * width, from.begin() + (i + 1) * width);
  };
  for (size_t i = 0; i < n; ++i) {
    if (!keep(steps.episode[i])) continue;
    take(out.state, steps.state, i, 4);
    take(out.latent_action, steps.latent_action, i, static_cast<size_t>(steps.latent));
    take(out.next_state, steps.next_state, i, 4);
    take(out.action, steps.action, i, 2);
    take(out.score, steps.score, i, 1);
    take(out.plan_min_safety, steps.plan_min_safety, i, 1);
    take(out.safe, steps.safe, i, 1);
    take(out.collision, steps.collision, i, 1);
    take(out.episode, steps.episode, i, 1);
    take(out.step, steps.step, i, 1);
    take(out.map, steps.map, i, 1);
    take(out.one_step_error, steps.one_step_error, i, 1);
    take(out.open_loop_unsafe, steps.open_loop_unsafe, i, 1);
    take(out.open_loop_error, steps.open_loop_error, i, 1);
  }
  for (size_t k = 0; k < steps.episode_index.size(); ++k) {
    if (!keep(steps.episode_index[k])) continue;
    out.episode_index.push_back(steps.episode_index[k]);
    out.episode_success.push_back(steps.episode_success[k]);
    out.episode_steps.push_back(steps.episode_steps[k]);
  }
  return out;
}

bool is_holdout_episode(uint32_t episode, double fraction) {
  const double e = static_cast<double>(episode);
  return std::floor((e + 1.0) * fraction) > std::floor(e * fraction);
}

WindowCounts trajectory_windows(const PlannerSteps& steps, int horizon, double threshold) {
  WindowCounts w;
  w.horizon = horizon;
  if (horizon < 1 || steps.score.size() != steps.safe.size()) return w;
  const float t = static_cast<float>(threshold);
  const int64_t n = steps.size();
  int64_t i = 0;
  while (i < n) {
    int64_t end = i;  // one past the episode's last step
    while (end < n && steps.episode[static_cast<size_t>(end)] == steps.episode[static_cast<size_t>(i)]) ++end;
    for (int64_t start = i; start + horizon <= end; start += horizon) {
      bool accepted = true, unsafe = false;
      for (int64_t k = start; k < start + horizon; ++k) {
        accepted = accepted && steps.score[static_cast<size_t>(k)] >= t;
        unsafe = unsafe || !steps.safe[static_cast<size_t>(k)];
      }
      ++w.windows;
      w.unsafe += unsafe;
      if (accepted) {
        ++w.accepted;
        w.unsafe_accepted += unsafe;
      }
    }
    i = end;
  }
  return w;
}

}  // namespace slgp::calibration
