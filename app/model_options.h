// Where a command finds its models: `--run DIR` (DIR/wm, DIR/clf, DIR/calib),
// explicit `--wm` / `--clf` / `--calib` folders, or, when neither is given,
// bundled models: the --map's own (render/assets.h: assets/models/ for
// ColorDoor, assets/models/maps/NAME/ for another bundled map) when it has
// them, else the map-general models (assets/models/general/, issue 31), which
// plan on any valid map; `--models map|general` forces one. With neither, a
// map is an error naming `slgp prepare`, except for the simulator planners,
// which need no learned model (load_for). Every output names the models.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "slgp/engine/planner/planning_models.h"

namespace slgp::app {

// How long `slgp prepare` takes, as measured (docs/MAPS.md); the message for a map without models quotes it.
inline constexpr const char* kPrepareTimeNote =
    "about 9 minutes on 2 cores for a map of ColorDoor's size: three-walls took 8 min 45 s, four-doors 10 min 09 s";

struct ModelOptions {
  std::string run, wm, clf, calib;
  std::string map;            // --map FILE: the maze the models belong to (default: the bundled ColorDoor)
  bool uncalibrated = false;  // --uncalibrated: plan at the paper's τ and say so
  std::string choice = "auto";  // --models: auto (the map's own, else general), map, general

  void add_to(CLI::App* command);
  // Whether the models are bundled ones (neither --run nor --wm/--clf given).
  bool bundled() const { return run.empty() && wm.empty() && clf.empty(); }
  // Whether the bundled models chosen are the general ones (the map has none of its own, or --models general).
  bool general() const;
  // The chosen bundled folder (wm/, clf/, calib/, and lang/ for a map's own);
  // throws slgp::Error saying how to make models when there are none.
  std::string bundled_root() const;
  // What the models are, for every output: "bundled four-doors models
  // (assets/models/maps/four-doors)", "run runs/x", "models in DIR".
  std::string label() const;
  // Resolved folders (the map's bundled models when nothing was given).
  std::string wm_dir() const;
  std::string clf_dir() const;
  std::string calib_dir() const;
  // The --map maze (the bundled ColorDoor without --map).
  maze::Maze maze() const;
  // `use` is the command's need; --uncalibrated turns it into kUncalibrated.
  // Models trained on another map than maze() are refused.
  planner::PlanningModels load(planner::CalibrationUse use = planner::CalibrationUse::kRequired) const;
  // As load() for a command planning with `methods`: when every one is a
  // simulator planner (reference, mpc_oracle) and no models were given, no
  // model is read, so they plan on any map at once.
  planner::PlanningModels load_for(const std::vector<std::string>& methods,
                                   planner::CalibrationUse use = planner::CalibrationUse::kRequired) const;
};

// The message for a map without models: what to run, and how long it takes.
std::string no_models_message(const maze::Maze& maze, const std::string& map_path, const std::string& why);

// The bundled models `choice` (auto: the map's own when it has them, else the
// map-general ones; map; general) picks for `maze`: their folder, and what
// every output calls them. `flag` is how the caller spells the choice in
// messages ("--models" on the command line: "--models general"; "models" in
// Python: "models='general'"); `map_path` names the map file in the message
// for a map without models (empty: FILE).
struct BundledChoice {
  std::string root;
  std::string label;
  bool general = false;  // the map-general models
};
// nullopt when the choice finds no models.
std::optional<BundledChoice> find_bundled_choice(const maze::Maze& maze, const std::string& choice,
                                                 const std::string& flag);
// As find_bundled_choice, throwing slgp::Error that says how to make models when it finds none.
BundledChoice choose_bundled_models(const maze::Maze& maze, const std::string& choice, const std::string& flag,
                                    const std::string& map_path);

// "τ = 0.001 (assets/models/calib/threshold.json)", or the uncalibrated warning.
std::string threshold_line(const planner::PlanningModels& models);
// The threshold fields every JSON output carries: threshold, threshold_source, calibrated.
void add_threshold_fields(nlohmann::ordered_json& j, const planner::PlanningModels& models);

}  // namespace slgp::app
