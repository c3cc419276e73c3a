// MPC episodes on the simulator and their evaluation (paper §6.1, SPEC §2):
// at each step plan from the true state, execute the first action (latent
// actions through the action decoder), repeat until success or the step
// limit. Evaluation runs many episodes on a thread pool (parallel.h); episode
// e draws only from Rng::stream(seed, e), so the numbers do not depend on the
// thread count, nor on which other episodes share the pool.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/planner/planner.h"
#include "slgp/engine/progress.h"

namespace slgp::planner {

struct EpisodeSpec {
  maze::State start;
  float goal_x = 0, goal_y = 0;
  std::optional<LateralTargets> lateral_targets;  // from an instruction, one per wall
  int instructed_route = -1;                            // -1: none
  // The aligner refused the episode's instruction or read another route: an
  // instruction-following planner has nothing to follow, so the episode counts
  // as failed (not reached, no route) without a step (language/route_episodes.h).
  bool instruction_refused = false;
};

struct EpisodeResult {
  bool success = false;
  float goal_distance = 0;      // ‖p − goal‖ at termination
  double wall_contact = 0;      // fraction of steps ending in a wall-adjacent cell
  int collisions = 0;           // collision steps
  int unsafe_steps = 0;         // steps with safety label 0
  int route = -1;               // route taken (−1: a wall not crossed upward)
  int instructed_route = -1;
  int steps = 0;
  bool instruction_refused = false;  // not run: the spec's instruction was refused
  double action_smoothness = 0; // mean ‖a_t − a_{t−1}‖
  double planning_ms_per_step = 0;
  double seconds = 0;           // wall time of the episode on its thread
  std::vector<maze::State> path;  // start, then every state reached
};

// What one executed MPC step did: the state it started from, the plan's first
// control (a latent z for latent planners), the executed action, and the
// simulator's result (next state, collision, safety label).
struct ExecutedStep {
  int step = 0;  // 1-based
  maze::State state;
  const Plan* plan = nullptr;  // the planner's best plan for this step
  maze::Action action;
  maze::StepResult result;
};

// Called after every executed step with the planner (its last report and
// best plan) and the step; return false to stop.
using StepFn = std::function<bool(const Planner&, const ExecutedStep&)>;

// The planner's maze is the simulator; max_steps < 0: the maze's step limit.
EpisodeResult run_episode(Planner& planner, const EpisodeSpec& spec, Rng& rng, int max_steps = -1,
                          const StepFn& on_step = {}, const CancelToken* cancel = nullptr);

// `count` episodes: start uniform in the maze's start region at rest, goal
// uniform in its goal region, drawn from Rng::stream(seed, i) (method-independent).
std::vector<EpisodeSpec> random_goal_episodes(int count, uint64_t seed,
                                              const maze::Maze& maze = maze::bundled_colordoor());
// Episode `index` of random_goal_episodes(·, seed, maze) alone (the Python Env's resets).
EpisodeSpec random_goal_episode(uint64_t seed, int index, const maze::Maze& maze = maze::bundled_colordoor());

// Runs every spec with a clone of `prototype` per thread. `progress` counts episodes.
std::vector<EpisodeResult> evaluate_episodes(const Planner& prototype, const std::vector<EpisodeSpec>& specs,
                                             uint64_t seed, int threads, int max_steps = -1,
                                             const ProgressFn& progress = {}, const CancelToken* cancel = nullptr);

// One planner configuration on its episodes: a method of a table, an ablation cell.
struct EpisodeJob {
  const Planner* prototype = nullptr;
  std::vector<EpisodeSpec> specs;
  uint64_t seed = 0;
};
// Called once per job, as soon as its last episode has finished (from any
// worker, one call at a time), e.g. to save the job's results.
using JobDoneFn = std::function<void(size_t job, const std::vector<EpisodeResult>& results)>;

// Every episode of every job in one pool, so no core waits on the slowest
// episode of a job while other jobs have episodes left. Episode i of a job
// gives what evaluate_episodes(*job.prototype, job.specs, job.seed, ...) gives
// for it. `progress` counts the episodes of all jobs.
std::vector<std::vector<EpisodeResult>> evaluate_episode_jobs(const std::vector<EpisodeJob>& jobs, int threads,
                                                              int max_steps = -1, const ProgressFn& progress = {},
                                                              const CancelToken* cancel = nullptr,
                                                              const JobDoneFn& on_job_done = {});

struct MeanStd {
  double mean = 0, std = 0;
};
MeanStd mean_std(const std::vector<double>& values);

struct MethodSummary {
  std::string method;
  int episodes = 0;
  double success_rate = 0;
  MeanStd goal_distance, wall_contact, collisions, steps, planning_ms_per_step, action_smoothness;
  double route_accuracy = -1;  // −1 when no episode has an instructed route
};
MethodSummary summarize(const std::string& method, const std::vector<EpisodeResult>& results);
nlohmann::json to_json(const MethodSummary& summary);
nlohmann::json to_json(const EpisodeResult& result, bool with_path);

}  // namespace slgp::planner
