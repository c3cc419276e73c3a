// The planner interface (SPEC §4): explicit steps — begin(problem) sets the
// state and the targets, iterate() runs one optimisation iteration and
// returns plain data about it, best() is the best plan so far — and a
// registry of named methods. The explorer, the CLI and the evaluation know
// planners only through this file.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "slgp/engine/maze.h"
#include "slgp/engine/nn/tensor.h"
#include "slgp/engine/planner/param_table.h"
#include "slgp/engine/planner/planning_models.h"
#include "slgp/engine/planner/route_field.h"
#include "slgp/engine/progress.h"
#include "slgp/engine/rng.h"

namespace slgp::planner {

// Stage-aware lateral targets from a language instruction (SPEC §4): the x
// at which to cross each wall, bottom wall first; NaN leaves a wall's door
// free (a one-door instruction names one wall), and the lateral target is
// then the goal's x.
using LateralTargets = std::vector<float>;

struct PlanningProblem {
  maze::State state;
  float goal_x = 0, goal_y = 0;  // cells; the maze's goal region centre unless a goal is given
  // Without targets the lateral target is goal_x.
  std::optional<LateralTargets> lateral_targets;
};

// The best plan so far. `controls` are latent actions (latent, H) for
// latent-space planners, raw actions (2, H) for the simulator oracle.
struct Plan {
  bool valid = false;
  bool latent = true;
  nn::Matrix controls;  // (latent or 2, H)
  nn::Matrix states;    // (4, H + 1) predicted states, states.col(0) = the start
  float cost = 0;
  float min_safety = 1;  // min_t c(ŝ_t, z_t); 1 when the planner has no classifier
  int found_at_iteration = 0;
};

// Plain data about one iteration, for the explorer and the figures. Buffers
// are reused between iterations (no allocation once sized).
struct IterationReport {
  int iteration = 0;      // 1-based within the current planning call
  int samples = 0, elites = 0, horizon = 0, control_dim = 0;
  nn::Matrix controls;    // (control_dim * H, N): sample i is column i, step t rows [t d, t d + d)
  nn::Matrix rollouts;    // (4 * (H + 1), N): predicted states, step t rows [4 t, 4 t + 4)
  // Per sample; cost = goal + lateral + safety + smoothness (mean over masks, + κ·std for rce).
  std::vector<float> cost, goal_cost, lateral_cost, safety_cost, smoothness_cost, min_safety;
  std::vector<int> elite_indices;
  nn::Matrix mean_before, std_before, mean_after, std_after;  // (control_dim * H, 1)
  double safe_mass = 0;   // fraction of samples with min_safety ≥ τ
  int feasible = 0;       // samples in the safe set
  bool fell_back = false; // hard/hybrid: fewer than K safe samples, elites filled
  float best_cost = 0;    // best cost seen in this planning call so far
  float elite_mean_cost = 0;
  float threshold = 0;
  double milliseconds = 0;
};

class Planner {
 public:
  virtual ~Planner() = default;
  virtual const std::string& name() const = 0;
  // Editable parameters (re-clamped at each begin()).
  virtual ParamTable& params() = 0;
  // Throws slgp::Error when a parameter combination is invalid (K > N, ...).
  virtual void validate() const = 0;
  virtual void begin(const PlanningProblem& problem, Rng& rng) = 0;
  // Forgets what one planning call hands the next (the previous control, the
  // chosen route): a new episode starts from here. run_episode calls it.
  virtual void reset_episode() {}
  virtual const IterationReport& iterate(Rng& rng) = 0;
  virtual int iterations_per_plan() const = 0;
  virtual int iterations_done() const = 0;
  virtual const Plan& best() const = 0;
  virtual const IterationReport& last_report() const = 0;
  // The simulator action that executes the first step of the best plan from `state`.
  virtual maze::Action first_action(const maze::State& state) = 0;
  // The map this planner plans on (its models were trained on it).
  virtual const maze::Maze& maze() const = 0;
  // The doors the current plan follows (instructed or chosen), if the planner follows a route.
  virtual std::optional<DoorChoice> route() const { return std::nullopt; }
  // A deep copy with its own models and buffers, for another thread.
  virtual std::unique_ptr<Planner> clone() const = 0;

  // Bytes of the buffers one planning call needs at the current parameters
  // (an estimate, so a command can refuse sizes that do not fit).
  virtual int64_t working_set_bytes() const { return 0; }

  // begin() then every iteration; returns the best plan.
  const Plan& plan(const PlanningProblem& problem, Rng& rng);

  // Long iterations poll `token` and throw Cancelled when it is set
  // (run_episode sets it; clones copy it).
  void set_cancel_token(const CancelToken* token) { cancel_ = token; }

 protected:
  void throw_if_cancelled() const {
    if (cancel_ && cancel_->cancelled()) throw Cancelled("interrupted while planning");
  }

 private:
  const CancelToken* cancel_ = nullptr;
};

// What a method plans with, so callers ask a trait instead of comparing names.
enum class MethodKind {
  kRandom,     // a latent action from the prior each step (no planning)
  kLatentCem,  // CEM over latent actions with the learned models: calibratable, DAgger-able
  kSimulator,  // CEM over raw actions with the true simulator and labels (privileged)
};

// One row of the method registry (planner.cpp holds the table and each preset).
struct MethodTraits {
  const char* name;
  const char* description;
  MethodKind kind;
  bool follows_instructions;  // episodes give it an instruction's lateral targets (the *_lang methods)
  bool our_objective;         // our objective (docs/PLANNER.md): τ from calib/, the others from calib/paper/
  bool own_sizes;             // keeps its own N and H: a profile's planner settings do not apply
};

// Method names in the order of the paper's Table 2.
std::vector<std::string> method_names();
// Throws slgp::Error naming the known methods when `name` is not one.
const MethodTraits& method_traits(const std::string& name);
std::string method_description(const std::string& name);
// Whether the method follows instructions (plans with lateral targets); the
// others get the same episodes without them. False for an unknown name.
bool method_uses_language(const std::string& name);
// The τ a method starts with: a threshold belongs to the objective it was
// certified for — ours (slgp, slgp_lang) calib/threshold.json, the paper's
// methods calib/paper/threshold.json when there is one — and where it came from.
float threshold_for(const std::string& method, const PlanningModels& models);
std::string threshold_source_for(const std::string& method, const PlanningModels& models);
// Throws slgp::Error for an unknown name (listing the known ones) or when the
// method needs a model that is missing (rce without the dropout world model).
std::unique_ptr<Planner> make_planner(const std::string& name, const PlanningModels& models);

}  // namespace slgp::planner
