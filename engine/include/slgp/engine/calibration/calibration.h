// Planner-induced calibration of τ and the safety bounds (paper §5.2, §6.6,
// Table 1, Theorem 5.5, Corollaries 5.6–5.7; SPEC §5), as library code the
// `slgp calibrate` command drives:
//   - rounds: collect planner data at τ_{k−1}, choose τ_k by fixed-sequence
//     testing on the calibration episodes, until τ is stable;
//   - the report: FSR on random-policy and on held-out planner data with
//     Clopper–Pearson bounds, their ratio, ε_wm, L_c, the Theorem 5.5 bound,
//     trajectory-level rates measured directly, and selective-risk curves;
//   - its JSON rendering (the caller writes the files; app/calibration_markdown.h the Markdown).
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/calibration/lipschitz.h"
#include "slgp/engine/calibration/planner_data.h"
#include "slgp/engine/calibration/selective_risk.h"
#include "slgp/engine/models/train_world_model.h"
#include "slgp/engine/paper_numbers.h"
#include "slgp/engine/models/transitions.h"
#include "slgp/engine/planner/threshold_file.h"

namespace slgp::calibration {

struct CalibrationConfig {
  double target_fsr = paper::kTargetFsr;  // β: the per-step FSR_plan to certify
  double confidence = 0.95;       // 1 − γ of the fixed-sequence test and of every Clopper–Pearson bound
  double grid_step = 0.001;       // spacing of the descending τ grid 1 − step, …, step
  double holdout_fraction = 0.5;  // share of each round's episodes kept out of the choice of τ
  int max_rounds = 5;             // collection rounds at most
  double tolerance = 0.01;        // τ is stable when a round moves it by at most this
};
nlohmann::ordered_json to_json(const CalibrationConfig& config);

struct RoundRecord {
  int round = 0;                  // 1-based
  double collected_at = 0;        // τ the planner ran with
  int64_t steps = 0, calibration_steps = 0, holdout_steps = 0;
  int episodes = 0;
  FixedSequenceResult selection;  // on this round's calibration episodes
  bool self_certified = false;    // the selection certified collected_at itself
  double seconds = 0;
};

struct RoundsResult {
  std::vector<RoundRecord> rounds;
  bool planner_reads_threshold = true;  // false: the planner's data do not depend on τ (soft elites)
  bool certified = false;   // τ* passed the test on data of the planner running at τ* (or ignoring τ)
  bool converged = false;   // the round that gave τ* re-chose it within tolerance
  double threshold = 0;     // τ*, the calibrated threshold (when !certified: the τ final_steps ran at)
  // The round whose data the report uses: its planner ran at τ* (or ignores
  // τ), so its held-out episodes describe the deployed planner.
  int final_round = 0;
  std::string note;         // one sentence on how τ* and the reported data relate
  PlannerSteps final_steps; // that round's scored steps (calibration and holdout episodes)
};

// Collects scored planner steps at `threshold` for round `round` (1-based);
// each round must use fresh random seeds.
using Collector = std::function<PlannerSteps(double threshold, int round)>;

// Round k collects at τ_{k−1} (τ_0 = initial_threshold) and chooses τ_k by
// fixed-sequence testing on its calibration episodes. When the planner does
// not read τ one round is the fixed point: τ* = τ_1. Otherwise a round is
// *self-certified* when its own calibration episodes certify the τ it ran at
// (τ_{k−1} is a certified grid point), and the rounds stop at the first
// self-certified round with τ_{k−1} − τ_k ≤ tolerance: τ* = τ_{k−1}, so τ* is
// certified on data of the planner running at τ*, and that round's held-out
// episodes are fresh data from it. Without convergence after max_rounds (or
// when a round certifies nothing) τ* falls back to the last self-certified
// round's τ; with none, nothing is certified. `on_round` is called after
// every round.
RoundsResult calibrate_rounds(const Collector& collect, double initial_threshold, bool planner_reads_threshold,
                              const CalibrationConfig& config,
                              const std::function<void(const RoundRecord&)>& on_round = {});

// Random-policy pairs of the validation split: z = encoder mean of
// q(z | s, s'), c(s, z), the label.
struct ScoredTransitions {
  int latent = 2;
  std::vector<float> state;   // (4, n)
  std::vector<float> latent_action;  // (latent, n)
  std::vector<float> score;   // (n)
  std::vector<uint8_t> safe;  // (n)
  int64_t size() const { return static_cast<int64_t>(safe.size()); }
};
ScoredTransitions score_random_policy(models::WorldModel& world_model, models::SafetyClassifier& classifier,
                                      const models::TransitionView& data);

// Corollary 5.6: the per-step target (δ − H·L_c·ε_wm) / H, infeasible when H·L_c·ε_wm ≥ δ.
struct Corollary56 {
  double delta = 0;
  int horizon = 0;
  double lipschitz = 0, epsilon = 0;
  double model_term = 0;   // H·L_c·ε_wm
  bool feasible = false;
  double target_fsr = 0;   // (δ − model_term) / H when feasible
  std::string message;
};
Corollary56 corollary_5_6(double delta, int horizon, double lipschitz, double epsilon);

// Theorem 5.5 (with Corollary 5.7's β̄): H·β̄ + H·L_c·ε_wm for one choice of ε_wm.
struct BoundTerms {
  std::string epsilon_name;
  double epsilon = 0, lipschitz = 0, beta = 0;
  int horizon = 0;
  double fsr_term = 0, model_term = 0, total = 0;
};
BoundTerms theorem_5_5(const std::string& epsilon_name, int horizon, double beta, double lipschitz, double epsilon);

// A rate measured directly with its Clopper–Pearson bounds.
struct MeasuredRate {
  int64_t trials = 0, events = 0;
  double rate = 0;       // events / trials (0 when there are no trials)
  double upper = 1;      // one-sided upper bound at the confidence
  Interval interval;     // two-sided interval at the confidence
};
MeasuredRate measured_rate(int64_t events, int64_t trials, double confidence);
nlohmann::ordered_json to_json(const RiskPoint& point);

struct WorldModelError {
  int horizon = 0;
  double one_step_rmse = 0;         // sqrt(MSE averaged over the 4 dims): the paper's ε_wm ≈ 0.065
  double one_step = 0;              // sqrt(Σ_dims MSE): RMS Euclidean one-step error (state units)
  double horizon_step = 0;          // RMS Euclidean error after H open-loop steps (validation windows)
  double horizon_position = 0;      // mean ‖p̂ − p‖ after H open-loop steps
  double planner_one_step = 0;      // RMS of ‖ŝ_1 − s_{t+1}‖ on held-out planner steps (incl. the action decoder)
  double planner_one_step_median = 0, planner_one_step_q95 = 0;
  double planner_open_loop = 0;     // RMS over held-out accepted plans of max_t ‖ŝ_t − s*_t‖ (open loop)
  double planner_open_loop_q95 = 0; // its 95th percentile
};

struct CalibrationReport {
  std::string method;
  nlohmann::ordered_json scope;  // what τ is certified over
  nlohmann::ordered_json planner_params;
  CalibrationConfig config;
  CollectionConfig collection;
  std::optional<Corollary56> corollary;  // with --delta
  double target_fsr = 0;
  int horizon = 0;

  RoundsResult rounds;  // final_steps emptied
  double threshold = 0;
  bool certified = false;

  // Table 1 at τ*: held-out planner data, the calibration split, random-policy data.
  RiskPoint planner, planner_calibration, random;
  double fsr_ratio = 0;  // random / planner FSR (0 when the planner FSR is 0)
  // The same at the paper's τ = 0.407.
  RiskPoint planner_at_paper, random_at_paper;
  double fsr_ratio_at_paper = 0;

  WorldModelError world_model;
  GradientNormSummary lipschitz_random, lipschitz_planner;
  GradientNormSummary lipschitz_random_position, lipschitz_planner_position;
  double lipschitz = 0;  // L_c used in the bounds: the max over both data sets
  std::vector<BoundTerms> bounds;

  // Trajectory level, measured on held-out episodes.
  WindowCounts windows;
  MeasuredRate window_rate;          // P[any unsafe step | all H executed steps accepted]
  MeasuredRate window_rate_all;      // P[any unsafe step] over every window
  bool has_open_loop = false;
  MeasuredRate open_loop_accepted;   // P[plan unsafe when executed open loop | min_t c(ŝ_t, z_t) ≥ τ*]
  MeasuredRate open_loop_all;        // the same over every plan

  std::vector<double> curve_thresholds;
  std::vector<RiskPoint> planner_curve, random_curve;

  int64_t holdout_episodes = 0;
  double holdout_success_rate = 0, holdout_mean_steps = 0;
  int64_t random_samples = 0;
};

struct ReportInputs {
  std::string method;
  nlohmann::ordered_json planner_params;
  CalibrationConfig config;
  CollectionConfig collection;
  std::optional<Corollary56> corollary;
  int horizon = 30;
  const ScoredTransitions* random = nullptr;
  const models::WorldModelMetrics* world_model = nullptr;
  const models::SafetyClassifier* classifier = nullptr;
  GradientNormSummary lipschitz_random, lipschitz_random_position;  // precomputed on `random`
  // The maps the planner steps were collected on (data over many maps; null: the classifier's bound map).
  const std::vector<maze::Maze>* maps = nullptr;
  nlohmann::ordered_json scope;  // what τ is certified over (planner/threshold_file.h: map_scope, generated_maps_scope)
};

// Everything above from the rounds' result (whose final_steps it moves out).
CalibrationReport build_report(RoundsResult rounds, const ReportInputs& inputs);

// The thresholds of the selective-risk table: 0.01, 0.02, …, 0.99, 0.995, 0.999.
std::vector<double> curve_thresholds();

nlohmann::ordered_json to_json(const CalibrationReport& report);
// The file `load_planning_models` reads (planner/threshold_file.h): {"version": 2,
// "threshold": τ*, …, "models": the hashes of the checkpoints τ* was certified with}.
nlohmann::ordered_json threshold_json(const CalibrationReport& report, const planner::ModelHashes& models);

}  // namespace slgp::calibration
