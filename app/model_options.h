// Where a command finds its models: `--run DIR` (DIR/wm, DIR/clf, DIR/calib),
// explicit `--wm` / `--clf` / `--calib` folders, or the bundled models in
// assets/models/ (same layout) when neither is given.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

#include "slgp/engine/planner/planning_models.h"

namespace slgp::app {

struct ModelOptions {
  std::string run, wm, clf, calib;

  void add_to(CLI::App* command);
  // Resolved folders (bundled assets when nothing was given).
  std::string wm_dir() const;
  std::string clf_dir() const;
  std::string calib_dir() const;
  planner::PlanningModels load() const;
};

}  // namespace slgp::app
