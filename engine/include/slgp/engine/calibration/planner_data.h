// Planner-induced calibration data (paper Definition 5.4): MPC episodes run
// with a planner at a given τ, recording every executed step — the state s_t,
// the executed latent z_t (the first control of the best plan), the
// simulator's safety label, the plan's predicted safety — and an open-loop
// check of the whole plan (its H latents executed through the action decoder
// in the simulator, without replanning). Episodes run on a thread pool;
// episode e draws only from Rng::stream(seed, e) and the kept episodes are a
// prefix in index order, so the data do not depend on the thread count.
// Classifier scores are filled in afterwards in one batch (score_steps).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "slgp/engine/planner/episode.h"
#include "slgp/engine/planner/planning_models.h"
#include "slgp/engine/progress.h"

namespace slgp::calibration {

struct CollectionConfig {
  int64_t samples = 40'000;     // executed steps to collect (whole episodes: at least this many)
  int max_steps = 0;            // step limit per episode; 0: the planner's map's
  uint64_t seed = 0;            // starts, goals and planner noise
  int threads = 1;              // worker threads; the data do not depend on it
  bool open_loop_check = true;  // execute every plan open loop to check it as a whole trajectory
};

// Executed steps, column i of every (d, n) array is step i; episodes are
// contiguous and in increasing index order.
struct PlannerSteps {
  int latent = 2;
  int horizon = 0;                    // H of the plans
  double threshold = 0;               // τ the planner ran with
  std::vector<float> state;           // (4, n) s_t
  std::vector<float> latent_action;   // (latent, n) executed z_t
  std::vector<float> next_state;      // (4, n) s_{t+1} from the simulator
  std::vector<float> action;          // (2, n) the executed simulator action a_t = π(s_t, z_t)
  std::vector<float> score;           // (n) c(s_t, z_t); filled by score_steps
  std::vector<float> plan_min_safety; // (n) min_t c(ŝ_t, z_t) of the plan (Definition 5.3's acceptance)
  std::vector<uint8_t> safe;          // (n) the simulator's label of the executed step (1 = safe)
  std::vector<uint8_t> collision;     // (n)
  std::vector<uint32_t> episode;      // (n) episode index
  std::vector<uint32_t> step;         // (n) 1-based step within the episode
  std::vector<uint16_t> map;          // (n) the step's map among those collected on; empty: one map
  std::vector<float> one_step_error;  // (n) ‖ŝ_1 − s_{t+1}‖₂ over the 4 state dims (world model + action decoder)
  // Open-loop check (empty when disabled): the plan's H latents executed from s_t.
  std::vector<uint8_t> open_loop_unsafe;  // (n) any of the H steps unsafe
  std::vector<float> open_loop_error;     // (n) max_t ‖ŝ_t − s*_t‖₂ along the plan
  // Per kept episode.
  std::vector<uint32_t> episode_index;
  std::vector<uint8_t> episode_success;
  std::vector<int> episode_steps;
  double seconds = 0;

  int64_t size() const { return static_cast<int64_t>(safe.size()); }
  bool has_open_loop() const { return !open_loop_unsafe.empty(); }
};

// Runs episodes from planner::random_goal_episodes(…, config.seed) with clones
// of `prototype` until at least config.samples steps are executed, and keeps
// the shortest prefix of episodes reaching that count. `models` supplies the
// action decoder for the open-loop check. `progress` counts executed steps.
PlannerSteps collect_planner_steps(const planner::Planner& prototype, const planner::PlanningModels& models,
                                   const CollectionConfig& config, const ProgressFn& progress = {},
                                   const CancelToken* cancel = nullptr);

// The same over many maps (calibration across maps, issue 31): episode e runs
// on map e mod M with a clone of prototypes[e mod M] (each built on its map's
// models), the k-th episode of a map from planner::random_goal_episodes on
// that map with a seed drawn from Rng::stream(config.seed, map); every step
// records its map. One prototype is exactly the call above.
PlannerSteps collect_planner_steps(const std::vector<const planner::Planner*>& prototypes,
                                   const planner::PlanningModels& models, const CollectionConfig& config,
                                   const ProgressFn& progress = {}, const CancelToken* cancel = nullptr);

// Calls fn(begin, end, map) for each run of consecutive steps on one map (map 0 when steps record none).
void for_each_map_run(const PlannerSteps& steps, const std::function<void(int64_t, int64_t, int)>& fn);

// score[i] = c(state_i, latent_action_i) with the given classifier (in
// chunks); with `maps` (those the steps were collected on), each step's
// features on its own map.
void score_steps(PlannerSteps& steps, models::SafetyClassifier& classifier,
                 const std::vector<maze::Maze>* maps = nullptr);

// The steps (and episodes) whose episode index satisfies `keep`, in order,
// with every per-step array that is filled.
PlannerSteps select_episodes(const PlannerSteps& steps, const std::function<bool(uint32_t episode)>& keep);

// Whether episode e is held out for the reported bounds: an even interleaving
// that holds out `fraction` of the episodes (0.5: every odd episode).
bool is_holdout_episode(uint32_t episode, double fraction);

// Non-overlapping windows of H consecutive executed steps inside each episode
// (steps 1..H, H+1..2H, …; a shorter tail is dropped): a window is accepted
// when every one of its steps has c(s_t, z_t) ≥ τ and unsafe when any of its
// steps has label 0.
struct WindowCounts {
  int horizon = 0;
  int64_t windows = 0, accepted = 0, unsafe_accepted = 0, unsafe = 0;
};
WindowCounts trajectory_windows(const PlannerSteps& steps, int horizon, double threshold);

}  // namespace slgp::calibration
