// The baselines that are not latent CEM presets: `random` (a latent action
// drawn from the prior each step, executed through the action decoder) and
// `mpc_oracle` (CEM over raw actions with the ground-truth simulator as its
// model and its true safety labels, short horizon, greedy cost).
#pragma once

#include "slgp/engine/planner/cem_planner.h"
#include "slgp/engine/planner/model_planner.h"

namespace slgp::planner {

class RandomPlanner : public ModelPlanner {
 public:
  explicit RandomPlanner(PlanningModels models);
  RandomPlanner(const RandomPlanner& other);
  void validate() const override {}
  void begin(const PlanningProblem& problem, Rng& rng) override;
  const IterationReport& iterate(Rng& rng) override;
  int iterations_per_plan() const override { return 1; }
  maze::Action first_action(const maze::State& state) override;
  std::unique_ptr<Planner> clone() const override;

 private:
  void build_table();

  float prior_std_ = 1.0f;
  maze::State state_;
};

class OraclePlanner : public CemPlanner {
 public:
  OraclePlanner(std::string name, const CemParams& params, PlanningModels models);
  maze::Action first_action(const maze::State& state) override;
  std::unique_ptr<Planner> clone() const override;

 protected:
  OraclePlanner(const OraclePlanner& other) = default;
  void rollout(Rng& rng) override;
  int control_dim() const override { return 2; }
  bool latent_controls() const override { return false; }
};

}  // namespace slgp::planner
