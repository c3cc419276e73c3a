// Safety-filtered CEM in the latent action space (paper §4.3, §5.1; SPEC §4)
// and its relatives, one class with a parameter struct:
//   cost J = (ŷ_H − y*)² + λ·(x̂_H − x_target)² + c_w·(1 − min_t c(ŝ_t, z_t)),
//   plus, with language targets, λ_ℓ·Σ (x̂ entering a wall's row − that wall's target)²,
//   safe set min_t c ≥ τ, elite modes soft/hard/hybrid, and the mixture
//   update with the prior N(0, I) by moment matching with a variance floor.
// Our objective (docs/PLANNER.md) switches in by parameters: the route field
// as terminal cost, c_w Σ_t γ^t (1 − c_t), the action rate, the elite mean
// executed. `cem` (c_w = 0, α = 0), `cem_safety` (α = 0), `slgp_paper`
// (α = 0.2), `slgp` (ours) and `rce` (MC-dropout world model, cost mean +
// κ·std over masks) are presets of it; the simulator oracle and the reference
// override the rollout. Buffers are allocated in begin() and reused by every
// iteration.
#pragma once

#include <string>

#include "slgp/engine/planner/model_planner.h"
#include "slgp/engine/planner/planner.h"

namespace slgp::planner {

struct CemParams {
  int samples = 200;              // N: trajectories sampled per iteration
  int elites = 20;                // K: elites refitted per iteration
  int iterations = 5;             // iterations per planning call
  int horizon = 30;               // H: steps per trajectory
  float alpha = 0.2f;     // α: weight of the prior N(0, I) in the update (0: plain CEM)
  float min_std = 0.01f;          // σ_min: floor of every standard deviation
  float safety_weight = 1.0f;     // c_w (λ_s): weight of 1 − min_t c in the cost
  float tau = kPaperThreshold;  // τ: safe set min_t c ≥ τ
  float lateral_weight = 1.0f;    // λ_x: lateral term without language
  float language_weight = 5.0f;   // λ_ℓ: lateral term with language targets
  bool stage_from_prediction = false;  // language stage of ŷ_H (SPEC §4 as written) instead of the agent's room
  EliteMode elite_mode = EliteMode::kSoft;  // soft: top-K by J; hard/hybrid: safe set first
  Precision precision = Precision::kFp32;   // bf16: the networks' hidden layers in bf16 (AVX512-BF16 only)
  int dropout_masks = 0;          // M: MC-dropout masks per sample (rce); 0 disables
  float kappa = 1.0f;  // κ: cost = mean + κ·std over masks (rce)
  float prior_std = 1.0f;         // std of the initial distribution and of the mixture prior
  bool warm_start = false;        // start from the previous plan shifted by one step
  float noise_correlation = 0.0f; // ρ: AR(1) correlation of the sampling noise across time steps;
                                  // marginals stay N(mean, std²); 0 is the paper's i.i.d. sampling
  bool exact_mixture = false;     // sample the two-component mixture itself (round(α N) samples from
                                  // the prior, the rest from the elite fit) instead of its moment-matched
                                  // Gaussian; the reported mean/std are the mixture's moments either way
  // Our objective (docs/PLANNER.md; SPEC §9); every switch is off in the paper's presets.
  bool route_cost = false;        // terminal cost w_r V(ŝ_H), V the route field (cost-to-go through the
                                  // route's doors), instead of (ŷ_H − y*)² + λ (x̂_H − x_target)²
  float route_weight = 1.0f;      // w_r: weight of the route field (cells of travel)
  float clearance_weight = 3.0f;  // the route field's extra cost per cell travelled next to a wall
  float unsafe_weight = 100.0f;   // the route field's extra cost per cell travelled in a wall-adjacent cell
  bool auto_route = false;        // without an instruction, follow the doors of the shortest route
  bool safety_sum = false;        // safety term c_w Σ_t γ^t (1 − c_t) (expected unsafe steps)
                                  // instead of c_w (1 − min_t c)
  float safety_discount = 1.0f;   // γ of the summed safety term
  float action_rate_weight = 0.0f;  // w_a Σ_t ‖z_t − z_{t−1}‖², z_{−1} the previous plan's first control
  bool execute_mean = false;      // execute the elite mean's first control, not the best sample's
  float latent_prior_weight = 0.0f;  // w_z Σ_t ‖z_t‖² / 2: −log of the VAE prior N(0, I), keeps plans
                                     // where the world model was trained
  // Never stuck (route_cost): when the route field at the agent fell by less than
  // stall_progress cells over the last stall_steps planning calls, the safety
  // weight is halved (down to 1/8), until the agent progresses again; 0 disables.
  int stall_steps = 0;
  float stall_progress = 1.0f;
  // route_cost: w_g Σ_t [the agent's disc at the predicted position t overlaps a
  // wall cell of the map]: a plan the world model walks through a door's corner
  // pays for it (0: off).
  float wall_weight = 0.0f;
};

// Moments of the mixture (1 − α)·N(elite_mean, elite_variance) + α·N(0, prior_variance)
// per coordinate: mean = (1 − α) μ̂, variance = (1 − α)(σ̂² + μ̂²) + α σ0² − mean².
struct Moments {
  double mean = 0, variance = 0;
};
Moments mixture_moments(double elite_mean, double elite_variance, double alpha, double prior_variance);

class CemPlanner : public ModelPlanner {
 public:
  CemPlanner(std::string name, const CemParams& params, PlanningModels models);

  const CemParams& cem_params() const { return params_; }
  void validate() const override;
  void begin(const PlanningProblem& problem, Rng& rng) override;
  void reset_episode() override;
  const IterationReport& iterate(Rng& rng) override;
  int iterations_per_plan() const override { return params_.iterations; }
  maze::Action first_action(const maze::State& state) override;
  std::unique_ptr<Planner> clone() const override;
  int64_t working_set_bytes() const override;
  std::optional<DoorChoice> route() const override { return route_; }

 protected:
  CemPlanner(const CemPlanner& other);
  // Predicted states of every sample: rollouts_ (4 (H + 1), N · masks),
  // min_safety_ and unsafe_sum_ (Σ_t γ^t (1 − c_t)), both (N · masks), from controls_ (d H, N).
  virtual void rollout(Rng& rng);
  virtual int control_dim() const { return models_.world_model.latent(); }
  // Whether the controls are latent actions (Plan::latent); raw actions for the oracle.
  virtual bool latent_controls() const { return true; }
  void build_table();
  void allocate();
  // The networks in the arithmetic of params_.precision; throws slgp::Error for bf16 without AVX512-BF16.
  void apply_precision();
  // The lateral target for a trajectory ending at height y (stage-aware with
  // language; the stage is the agent's room unless stage_from_prediction).
  float lateral_target(float y) const;
  // With language: Σ over the predicted upward entries into a wall's row
  // (y crossing the row's lower edge) of sample column `col` of
  // (x_entry − that wall's target)², so that a plan into another door pays
  // for it even when its end state is on target.
  double crossing_cost(Eigen::Index col, const LateralTargets& targets) const;
  // Predicted steps of sample column `col` whose disc overlaps a wall cell.
  int wall_steps(Eigen::Index col) const;
  // The doors this planning call follows (route_cost): from the instruction,
  // else chosen once per goal and episode (auto_route), else none.
  void update_route();
  // The first control to execute: the best sample's, or the elite mean's (execute_mean).
  Eigen::VectorXf executed_control() const;

  // The steps of one iteration, in order.
  void sample_controls(Rng& rng);  // controls_ from the sampling distribution (or its two components)
  void score_samples();            // report_'s costs and min c of every sample, from rollouts_
  void select_elites();            // report_.elite_indices by the elite mode
  void refit_distribution();       // mean_, std_ (and the elite component) from the elites
  void keep_best();                // best_ when this iteration found a cheaper plan
  // Whether sample a costs less than b (ties: the lower index).
  bool cheaper(int a, int b) const;
  // Σ_t ‖z_t − z_{t−1}‖² of sample i, z_{−1} the previous plan's first control when there is one.
  double action_rate(int i) const;
  // route_cost with a route: each wall's door centre (NaN: any door), for the crossing cost.
  std::optional<LateralTargets> route_door_targets() const;

  CemParams params_;
  PlanningProblem problem_;
  int masks_ = 1;  // rollouts per sample
  // Work buffers, D = control_dim · H, C = N · masks.
  nn::Matrix mean_, std_;          // (D, 1) the sampling distribution (the mixture's moments)
  nn::Matrix fit_mean_, fit_std_;  // (D, 1) the elite component alone (exact_mixture)
  nn::Matrix controls_;            // (D, N)
  std::vector<float> normal_draws_;  // D N standard normals for sample_controls
  nn::Matrix rollout_controls_;    // (D, C): controls_ repeated per mask
  nn::Matrix rollouts_;            // (4 (H + 1), C)
  nn::Matrix classifier_input_;    // (4 + latent, H C)
  nn::Matrix classifier_output_;   // (1, H C)
  std::vector<float> min_safety_;  // (C)
  std::vector<float> unsafe_sum_;  // (C)
  std::optional<RouteField> field_;         // route_cost: the current route's field
  std::optional<DoorChoice> route_;         // the doors followed, if any
  std::optional<LateralTargets> door_targets_;  // route_door_targets() of the current route
  std::optional<maze::State> route_from_;  // the state the automatic route was chosen from
  Eigen::VectorXf previous_control_;        // z_{−1} for the action-rate term (empty: none)
  std::vector<float> task_cost_;   // (N): J without the safety term
  std::vector<int> order_, safe_, unsafe_;
  // The stall rule: the field at the agent over the last planning calls of this
  // route and goal, and the factor on the safety weight it leaves.
  std::vector<float> field_history_;
  std::optional<DoorChoice> history_route_;
  float history_goal_x_ = 0, history_goal_y_ = 0;
  float safety_scale_ = 1.0f;
  void update_stall();
};

}  // namespace slgp::planner
