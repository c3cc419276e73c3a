#include "model_options.h"

#include <filesystem>

#include <fmt/format.h>

#include "map_option.h"
#include "run_folder.h"
#include "slgp/render/assets.h"

namespace slgp::app {
namespace {

// The bundled folder models/NAME, located through one file it must contain.
std::string bundled(const std::string& name, const std::string& file) {
  return render::find_asset("models/" + name + "/" + file).parent_path().string();
}

}  // namespace

void ModelOptions::add_to(CLI::App* command) {
  command->add_option("--run", run, "Run folder with wm/, clf/ and calib/ (default: the bundled models)");
  command->add_option("--wm", wm, "World-model folder (overrides --run)");
  command->add_option("--clf", clf, "Classifier folder (overrides --run)");
  command->add_option("--calib", calib, "Calibration folder with threshold.json (overrides --run)");
  add_map_option(command, map);
  command->add_flag("--uncalibrated", uncalibrated,
                    "Plan at the paper's tau = 0.407 without a calibration of these models (every output says so)");
}

std::string ModelOptions::wm_dir() const {
  if (!wm.empty()) return wm;
  if (!run.empty()) return RunFolder{run}.world_model();
  return bundled("wm", "world_model.ckpt");
}

std::string ModelOptions::clf_dir() const {
  if (!clf.empty()) return clf;
  if (!run.empty()) return RunFolder{run}.classifier();
  return bundled("clf", "safety_classifier.ckpt");
}

std::string ModelOptions::calib_dir() const {
  if (!calib.empty()) return calib;
  if (!run.empty()) return RunFolder{run}.calibration();
  try {
    return bundled("calib", "threshold.json");
  } catch (const std::exception&) {
    return "";  // no bundled calibration: an error unless --uncalibrated
  }
}

maze::Maze ModelOptions::maze() const { return load_map(map); }

planner::PlanningModels ModelOptions::load(planner::CalibrationUse use) const {
  if (uncalibrated) use = planner::CalibrationUse::kUncalibrated;
  return planner::load_planning_models(wm_dir(), clf_dir(), calib_dir(), use, maze());
}

std::string threshold_line(const planner::PlanningModels& models) {
  if (!models.calibrated) return fmt::format("warning: {}", models.threshold_source);
  return fmt::format("τ = {} ({})", models.threshold, models.threshold_source);
}

void add_threshold_fields(nlohmann::ordered_json& j, const planner::PlanningModels& models) {
  j["threshold"] = models.threshold;
  j["threshold_source"] = models.threshold_source;
  j["calibrated"] = models.calibrated;
  if (models.paper_threshold) {
    j["paper_threshold"] = *models.paper_threshold;  // the τ of the paper's presets
    j["paper_threshold_source"] = models.paper_threshold_source;
  }
}

}  // namespace slgp::app
