#include "model_options.h"

#include <filesystem>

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
    return "";  // no bundled calibration: the paper's τ
  }
}

planner::PlanningModels ModelOptions::load() const {
  return planner::load_planning_models(wm_dir(), clf_dir(), calib_dir());
}

}  // namespace slgp::app
