// Where a command finds its models: `--run DIR` (DIR/wm, DIR/clf, DIR/calib),
// explicit `--wm` / `--clf` / `--calib` folders, or the bundled models in
// assets/models/ (same layout) when neither is given.
#pragma once

#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "slgp/engine/planner/planning_models.h"

namespace slgp::app {

struct ModelOptions {
  std::string run, wm, clf, calib;
  std::string map;            // --map FILE: the maze the models belong to (default: the bundled ColorDoor)
  bool uncalibrated = false;  // --uncalibrated: plan at the paper's τ and say so

  void add_to(CLI::App* command);
  // Resolved folders (bundled assets when nothing was given).
  std::string wm_dir() const;
  std::string clf_dir() const;
  std::string calib_dir() const;
  // The --map maze (the bundled ColorDoor without --map).
  maze::Maze maze() const;
  // `use` is the command's need; --uncalibrated turns it into kUncalibrated.
  // Models trained on another map than maze() are refused.
  planner::PlanningModels load(planner::CalibrationUse use = planner::CalibrationUse::kRequired) const;
};

// "τ = 0.001 (assets/models/calib/threshold.json)", or the uncalibrated warning.
std::string threshold_line(const planner::PlanningModels& models);
// The threshold fields every JSON output carries: threshold, threshold_source, calibrated.
void add_threshold_fields(nlohmann::ordered_json& j, const planner::PlanningModels& models);

}  // namespace slgp::app
