#include "model_options.h"

#include <algorithm>
#include <filesystem>

#include <fmt/format.h>

#include "map_option.h"
#include "run_folder.h"
#include "slgp/engine/error.h"
#include "slgp/engine/planner/planner.h"
#include "slgp/render/assets.h"

namespace slgp::app {
namespace {

// The bundled folder ROOT/NAME, which must contain `file`.
std::string bundled_folder(const std::string& root, const std::string& name, const std::string& file) {
  const std::filesystem::path folder = std::filesystem::path(root) / name;
  if (!std::filesystem::exists(folder / file))
    throw Error(fmt::format("the bundled models are incomplete: {} is missing; restore assets/ from the repository",
                            (folder / file).string()));
  return folder.string();
}

}  // namespace

void ModelOptions::add_to(CLI::App* command) {
  command->add_option("--run", run, "Run folder with wm/, clf/ and calib/ (default: the bundled models)");
  command->add_option("--wm", wm, "World-model folder (overrides --run)");
  command->add_option("--clf", clf, "Classifier folder (overrides --run)");
  command->add_option("--calib", calib, "Calibration folder with threshold.json (overrides --run)");
  add_map_option(command, map);
  command->add_option("--models", choice,
                      "Bundled models: auto (the map's own when it has them, else the general models, which plan on "
                      "any map), map, or general")
      ->capture_default_str()
      ->check(CLI::IsMember({"auto", "map", "general"}));
  command->add_flag("--uncalibrated", uncalibrated,
                    "Plan at the paper's tau = 0.407 without a calibration of these models (every output says so)");
}

std::string no_models_message(const maze::Maze& maze, const std::string& map_path, const std::string& why) {
  const std::string file = map_path.empty() ? "FILE" : map_path;
  return fmt::format(
      "{}. Make its own models with `slgp prepare --map {} --out runs/{}` ({}), then add `--run runs/{}/seed-0`; "
      "the simulator planners (--method reference or mpc_oracle) need no models",
      why, file, maze.name(), kPrepareTimeNote, maze.name());
}

namespace {
// "--models general" or "models='general'" (BundledChoice's flag).
std::string spelled(const std::string& flag, const std::string& value) {
  return flag.starts_with("--") ? fmt::format("{} {}", flag, value) : fmt::format("{}='{}'", flag, value);
}
}  // namespace

std::optional<BundledChoice> find_bundled_choice(const maze::Maze& maze, const std::string& choice,
                                                 const std::string& flag) {
  const render::BundledModelsLookup own = render::find_bundled_models(maze.name(), maze.hash());
  if (own.models && choice != "general") return BundledChoice{own.models->root.string(), own.models->label, false};
  if (choice == "map") return std::nullopt;
  const render::BundledModelsLookup general = render::find_general_models();
  if (!general.models) return std::nullopt;
  return BundledChoice{general.models->root.string(),
                       fmt::format("{}, on the map '{}'{}", general.models->label, maze.name(),
                                   own.models ? fmt::format(" ({})", spelled(flag, "general"))
                                              : std::string(", which has no models of its own")),
                       true};
}

BundledChoice choose_bundled_models(const maze::Maze& maze, const std::string& choice, const std::string& flag,
                                    const std::string& map_path) {
  if (std::optional<BundledChoice> found = find_bundled_choice(maze, choice, flag)) return *std::move(found);
  const render::BundledModelsLookup general = render::find_general_models();
  if (choice == "general") throw Error(general.why_not);
  const std::string why = render::find_bundled_models(maze.name(), maze.hash()).why_not;
  throw Error(no_models_message(maze, map_path,
                                choice == "map" && general.models
                                    ? fmt::format("{} (drop {} to plan with the general models)", why,
                                                  spelled(flag, "map"))
                                    : why));
}

bool ModelOptions::general() const {
  if (!bundled() || choice == "map") return false;
  if (choice == "general") return true;
  const maze::Maze m = maze();
  return !render::find_bundled_models(m.name(), m.hash()).models && render::find_general_models().models;
}

std::string ModelOptions::bundled_root() const {
  if (!bundled() && choice != "auto") {
    throw Error(fmt::format("--models {} chooses among the bundled models; drop it with --run, --wm or --clf", choice));
  }
  return choose_bundled_models(maze(), choice, "--models", map).root;
}

std::string ModelOptions::label() const {
  if (!run.empty() && wm.empty() && clf.empty()) return fmt::format("run {}", run);
  if (!bundled()) return fmt::format("models in {}", wm_dir());
  const maze::Maze m = maze();
  if (const std::optional<BundledChoice> found = find_bundled_choice(m, choice, "--models")) return found->label;
  return general() ? "no general models" : fmt::format("no models for the map '{}'", m.name());
}

std::string ModelOptions::wm_dir() const {
  if (!wm.empty()) return wm;
  if (!run.empty()) return RunFolder{run}.world_model();
  return bundled_folder(bundled_root(), "wm", "world_model.ckpt");
}

std::string ModelOptions::clf_dir() const {
  if (!clf.empty()) return clf;
  if (!run.empty()) return RunFolder{run}.classifier();
  return bundled_folder(bundled_root(), "clf", "safety_classifier.ckpt");
}

std::string ModelOptions::calib_dir() const {
  if (!calib.empty()) return calib;
  if (!run.empty()) return RunFolder{run}.calibration();
  try {
    return bundled_folder(bundled_root(), "calib", "threshold.json");
  } catch (const std::exception&) {
    return "";  // no bundled calibration: an error unless --uncalibrated
  }
}

maze::Maze ModelOptions::maze() const {
  // A run folder of the pipeline (reproduce, prepare) keeps its map: --run alone plans on it.
  if (map.empty() && !run.empty() && std::filesystem::exists(RunFolder{run}.root + "/map.map"))
    return maze::Maze::load(RunFolder{run}.root + "/map.map");
  return load_map(map);
}

planner::PlanningModels ModelOptions::load(planner::CalibrationUse use) const {
  if (uncalibrated) use = planner::CalibrationUse::kUncalibrated;
  planner::PlanningModels models = planner::load_planning_models(wm_dir(), clf_dir(), calib_dir(), use, maze());
  models.label = label();
  return models;
}

planner::PlanningModels ModelOptions::load_for(const std::vector<std::string>& methods,
                                               planner::CalibrationUse use) const {
  const bool simulator_only = !methods.empty() && std::all_of(methods.begin(), methods.end(), [](const std::string& m) {
    return planner::method_traits(m).kind == planner::MethodKind::kSimulator;
  });
  if (simulator_only && bundled() && choice == "auto") {
    const maze::Maze m = maze();
    if (!render::find_bundled_models(m.name(), m.hash()).models) return planner::simulator_planning_models(m);
  }
  return load(use);
}

std::string threshold_line(const planner::PlanningModels& models) {
  if (models.description == planner::kSimulatorModelsDescription)
    return fmt::format("models: none ({}; map '{}')", models.threshold_source, models.maze.name());
  const std::string which = models.label.empty() ? std::string() : fmt::format("models: {}; ", models.label);
  if (!models.calibrated) return fmt::format("{}warning: {}", which, models.threshold_source);
  return fmt::format("{}τ = {} ({}; {})", which, models.threshold, models.threshold_source, models.threshold_scope);
}

void add_threshold_fields(nlohmann::ordered_json& j, const planner::PlanningModels& models) {
  if (!models.label.empty()) j["models"] = models.label;
  j["map_general"] = models.map_general();
  j["threshold"] = models.threshold;
  j["threshold_source"] = models.threshold_source;
  j["calibrated"] = models.calibrated;
  if (models.calibrated) j["threshold_scope"] = models.threshold_scope;
  if (models.paper_threshold) {
    j["paper_threshold"] = *models.paper_threshold;  // the τ of the paper's presets
    j["paper_threshold_source"] = models.paper_threshold_source;
  }
}

}  // namespace slgp::app
