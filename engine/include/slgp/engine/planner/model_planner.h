// What every planner of the registry holds besides its algorithm: its name,
// its parameter table, the models it plans with (and so their map), the
// iteration count of the current planning call, the best plan and the last
// iteration's report — and the Planner accessors over them, written once.
#pragma once

#include <string>
#include <utility>

#include "slgp/engine/planner/planner.h"

namespace slgp::planner {

class ModelPlanner : public Planner {
 public:
  const std::string& name() const override { return name_; }
  ParamTable& params() override { return table_; }
  int iterations_done() const override { return iteration_; }
  const Plan& best() const override { return best_; }
  const IterationReport& last_report() const override { return report_; }
  const maze::Maze& maze() const override { return models_.maze; }
  const PlanningModels& models() const { return models_; }

 protected:
  ModelPlanner(std::string name, PlanningModels models) : name_(std::move(name)), models_(std::move(models)) {}
  // A copy has no table: the parameter table points at the fields of the
  // planner that built it, so each planner builds its own.
  ModelPlanner(const ModelPlanner& other) : Planner(), name_(other.name_), models_(other.models_) {}
  ModelPlanner& operator=(const ModelPlanner&) = delete;

  std::string name_;
  ParamTable table_;
  PlanningModels models_;
  int iteration_ = 0;
  Plan best_;
  IterationReport report_;
};

}  // namespace slgp::planner
