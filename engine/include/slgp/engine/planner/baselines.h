// The baselines that are not latent CEM presets: `random` (a latent action
// drawn from the prior each step, executed through the action decoder) and
// `mpc_oracle` (CEM over raw actions with the ground-truth simulator as its
// model and its true safety labels, short horizon, greedy cost).
#pragma once

#include "slgp/engine/planner/cem_planner.h"

namespace slgp::planner {

class RandomPlanner : public Planner {
 public:
  explicit RandomPlanner(PlanningModels models);
  const std::string& name() const override { return name_; }
  ParamTable& params() override { return table_; }
  void validate() const override {}
  void begin(const PlanningProblem& problem, Rng& rng) override;
  const IterationReport& iterate(Rng& rng) override;
  int iterations_per_plan() const override { return 1; }
  int iterations_done() const override { return iteration_; }
  const Plan& best() const override { return best_; }
  const IterationReport& last_report() const override { return report_; }
  maze::Action first_action(const maze::State& state) override;
  const maze::Maze& maze() const override { return models_.maze; }
  std::unique_ptr<Planner> clone() const override;

 private:
  std::string name_ = "random";
  float prior_std_ = 1.0f;
  ParamTable table_;
  PlanningModels models_;
  maze::State state_;
  int iteration_ = 0;
  Plan best_;
  IterationReport report_;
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
