#include "slgp/engine/planner/episode.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>

#include "slgp/engine/parallel.h"

namespace slgp::planner {

EpisodeResult run_episode(Planner& planner, const EpisodeSpec& spec, Rng& rng, int max_steps, const StepFn& on_step,
                          const CancelToken* cancel) {
  EpisodeResult result;
  result.instructed_route = spec.instructed_route;
  const maze::Maze& maze = planner.maze();
  if (max_steps < 0) max_steps = maze.physics().max_steps;
  maze::State state = spec.start;
  result.path.push_back(state);
  if (spec.instruction_refused) {
    result.instruction_refused = true;
    result.goal_distance = maze::Maze::goal_distance(state, spec.goal_x, spec.goal_y);
    return result;
  }
  planner.reset_episode();
  planner.set_cancel_token(cancel);
  maze::RouteTracker tracker(maze);
  PlanningProblem problem{state, spec.goal_x, spec.goal_y, spec.lateral_targets};
  double planning_ms = 0, smoothness = 0;
  int wall_adjacent_steps = 0;
  maze::Action previous{0, 0};
  while (result.steps < max_steps && !maze.reached_goal(state, spec.goal_x, spec.goal_y)) {
    if (cancel && cancel->cancelled()) throw Cancelled("episode interrupted");
    problem.state = state;
    const auto start = std::chrono::steady_clock::now();
    planner.plan(problem, rng);
    const maze::Action action = planner.first_action(state);
    planning_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const maze::StepResult r = maze.step(state, action);
    const ExecutedStep executed{result.steps + 1, state, &planner.best(), action, r};
    tracker.observe(state, r.next);
    if (result.steps > 0) smoothness += std::hypot(action.ax - previous.ax, action.ay - previous.ay);
    previous = action;
    state = r.next;
    ++result.steps;
    result.collisions += r.collision;
    result.unsafe_steps += !r.safe;
    wall_adjacent_steps += maze.position_is_wall_adjacent(state.x, state.y);
    result.path.push_back(state);
    if (on_step && !on_step(planner, executed)) break;
  }
  result.success = maze.reached_goal(state, spec.goal_x, spec.goal_y);
  result.goal_distance = maze::Maze::goal_distance(state, spec.goal_x, spec.goal_y);
  result.route = tracker.route();
  if (result.steps > 0) {
    result.wall_contact = static_cast<double>(wall_adjacent_steps) / result.steps;
    result.planning_ms_per_step = planning_ms / result.steps;
  }
  if (result.steps > 1) result.action_smoothness = smoothness / (result.steps - 1);
  return result;
}

EpisodeSpec random_goal_episode(uint64_t seed, int index, const maze::Maze& maze) {
  Rng rng = Rng::stream(seed ^ 0x5EEDE915ull, static_cast<uint64_t>(index));
  EpisodeSpec s;
  const maze::Region& start = maze.start();
  const maze::Region& goal = maze.goal();
  s.start = {rng.uniform(start.x_min, start.x_max), rng.uniform(start.y_min, start.y_max), 0.0f, 0.0f};
  s.goal_x = rng.uniform(goal.x_min, goal.x_max);
  s.goal_y = rng.uniform(goal.y_min, goal.y_max);
  return s;
}

std::vector<EpisodeSpec> random_goal_episodes(int count, uint64_t seed, const maze::Maze& maze) {
  std::vector<EpisodeSpec> specs;
  for (int i = 0; i < count; ++i) specs.push_back(random_goal_episode(seed, i, maze));
  return specs;
}

std::vector<EpisodeResult> evaluate_episodes(const Planner& prototype, const std::vector<EpisodeSpec>& specs,
                                             uint64_t seed, int threads, int max_steps, const ProgressFn& progress,
                                             const CancelToken* cancel) {
  std::vector<EpisodeJob> jobs(1);
  jobs[0] = {&prototype, specs, seed};
  return std::move(evaluate_episode_jobs(jobs, threads, max_steps, progress, cancel)[0]);
}

std::vector<std::vector<EpisodeResult>> evaluate_episode_jobs(const std::vector<EpisodeJob>& jobs, int threads,
                                                              int max_steps, const ProgressFn& progress,
                                                              const CancelToken* cancel,
                                                              const JobDoneFn& on_job_done) {
  std::vector<std::vector<EpisodeResult>> results(jobs.size());
  std::vector<std::pair<size_t, size_t>> items;  // (job, episode), jobs in order
  for (size_t j = 0; j < jobs.size(); ++j) {
    results[j].resize(jobs[j].specs.size());
    for (size_t i = 0; i < jobs[j].specs.size(); ++i) items.emplace_back(j, i);
  }
  const int64_t total = static_cast<int64_t>(items.size());
  const int workers = static_cast<int>(std::clamp<int64_t>(resolve_thread_count(threads), 1, std::max<int64_t>(1, total)));
  // A clone of each job's planner per worker, made when the worker first needs it.
  std::vector<std::vector<std::unique_ptr<Planner>>> clones(static_cast<size_t>(workers));
  for (auto& c : clones) c.resize(jobs.size());
  std::vector<size_t> remaining(jobs.size());
  for (size_t j = 0; j < jobs.size(); ++j) remaining[j] = jobs[j].specs.size();
  std::mutex done_mutex;
  int64_t done = 0;
  parallel_for(total, workers, [&](int64_t item, int worker) {
    const auto [j, i] = items[static_cast<size_t>(item)];
    std::unique_ptr<Planner>& planner = clones[static_cast<size_t>(worker)][j];
    if (!planner) planner = jobs[j].prototype->clone();
    Rng rng = Rng::stream(jobs[j].seed, i);
    const auto start = std::chrono::steady_clock::now();
    results[j][i] = run_episode(*planner, jobs[j].specs[i], rng, max_steps, {}, cancel);
    results[j][i].seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::lock_guard lock(done_mutex);
    ++done;
    if (--remaining[j] == 0 && on_job_done) on_job_done(j, results[j]);
    if (progress) progress(done, total);
    return true;
  });
  if (progress) progress(total, total);
  return results;
}

MeanStd mean_std(const std::vector<double>& values) {
  MeanStd m;
  if (values.empty()) return m;
  double sum = 0;
  for (double v : values) sum += v;
  m.mean = sum / static_cast<double>(values.size());
  double sq = 0;
  for (double v : values) sq += (v - m.mean) * (v - m.mean);
  m.std = values.size() > 1 ? std::sqrt(sq / static_cast<double>(values.size() - 1)) : 0.0;
  return m;
}

MethodSummary summarize(const std::string& method, const std::vector<EpisodeResult>& results) {
  MethodSummary s;
  s.method = method;
  s.episodes = static_cast<int>(results.size());
  std::vector<double> goal, wall, collisions, steps, ms, smooth;
  int successes = 0, instructed = 0, correct = 0;
  for (const EpisodeResult& r : results) {
    successes += r.success;
    goal.push_back(r.goal_distance);
    wall.push_back(r.wall_contact);
    collisions.push_back(r.collisions);
    steps.push_back(r.steps);
    ms.push_back(r.planning_ms_per_step);
    smooth.push_back(r.action_smoothness);
    if (r.instructed_route >= 0) {
      ++instructed;
      correct += r.route == r.instructed_route;
    }
  }
  s.success_rate = results.empty() ? 0.0 : static_cast<double>(successes) / static_cast<double>(results.size());
  s.goal_distance = mean_std(goal);
  s.wall_contact = mean_std(wall);
  s.collisions = mean_std(collisions);
  s.steps = mean_std(steps);
  s.planning_ms_per_step = mean_std(ms);
  s.action_smoothness = mean_std(smooth);
  if (instructed > 0) s.route_accuracy = static_cast<double>(correct) / instructed;
  return s;
}

nlohmann::json to_json(const MethodSummary& s) {
  auto ms = [](const MeanStd& m) { return nlohmann::json{{"mean", m.mean}, {"std", m.std}}; };
  nlohmann::json j = {{"method", s.method},
                      {"episodes", s.episodes},
                      {"success_rate", s.success_rate},
                      {"goal_distance", ms(s.goal_distance)},
                      {"wall_contact", ms(s.wall_contact)},
                      {"collisions", ms(s.collisions)},
                      {"steps", ms(s.steps)},
                      {"planning_ms_per_step", ms(s.planning_ms_per_step)},
                      {"action_smoothness", ms(s.action_smoothness)}};
  j["route_accuracy"] = s.route_accuracy >= 0 ? nlohmann::json(s.route_accuracy) : nlohmann::json(nullptr);
  return j;
}

nlohmann::json to_json(const EpisodeResult& r, bool with_path) {
  nlohmann::json j = {{"success", r.success},
                      {"goal_distance", r.goal_distance},
                      {"wall_contact", r.wall_contact},
                      {"collisions", r.collisions},
                      {"unsafe_steps", r.unsafe_steps},
                      {"route", r.route},
                      {"instructed_route", r.instructed_route},
                      {"steps", r.steps},
                      {"instruction_refused", r.instruction_refused},
                      {"action_smoothness", r.action_smoothness},
                      {"planning_ms_per_step", r.planning_ms_per_step}};
  if (with_path) {
    nlohmann::json path = nlohmann::json::array();
    for (const auto& s : r.path) path.push_back({s.x, s.y});
    j["path"] = path;
  }
  return j;
}

}  // namespace slgp::planner
