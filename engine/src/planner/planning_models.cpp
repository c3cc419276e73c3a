#include "slgp/engine/planner/planning_models.h"

#include <filesystem>

#include <fmt/format.h>
#include "slgp/engine/error.h"
#include "slgp/engine/models/model_map.h"

namespace slgp::planner {
namespace {

void require(const std::string& path, const std::string& command) {
  if (!std::filesystem::exists(path)) {
    throw Error(fmt::format("{} does not exist; create it with `{}`", path, command));
  }
}

std::string fix_hint(const std::string& calib_dir) {
  return fmt::format("re-run `slgp calibrate` into {} for these models, or pass --uncalibrated to plan at the paper's "
                     "τ = {} (not certified for them)",
                     calib_dir, kPaperThreshold);
}

// τ of calib_dir/NAME if the file exists and belongs to `hashes`; a file for
// other models throws unless `tolerate_mismatch` (then: nothing).
std::optional<ThresholdFile> certified_threshold(const std::string& path, const std::string& calib_dir,
                                                 const ModelHashes& hashes, bool tolerate_mismatch) {
  if (!std::filesystem::exists(path)) return std::nullopt;
  ThresholdFile file;
  try {
    file = read_threshold_file(path);
  } catch (const CalibrationError&) {
    throw;
  } catch (const Error& e) {
    throw CalibrationError(e.what());
  }
  if (const auto mismatch = threshold_mismatch(file, path, hashes)) {
    if (tolerate_mismatch) return std::nullopt;
    throw CalibrationError(fmt::format("{}: {}", *mismatch, fix_hint(calib_dir)));
  }
  return file;
}

// Refuses a model trained on another map than the one planned on.
void require_map(const std::string& path, const std::string& kind, const maze::Maze& maze) {
  if (const auto problem = models::model_map_problem(nn::load_checkpoint(path, kind), path, maze)) {
    throw Error(fmt::format("{}; plan on the map it was trained on, or train models on this one", *problem));
  }
}

}  // namespace

std::string uncalibrated_source() {
  return fmt::format("uncalibrated: the paper's τ = {}, not certified for these models", kPaperThreshold);
}

PlanningModels load_planning_models(const std::string& wm_dir, const std::string& clf_dir,
                                    const std::string& calib_dir, CalibrationUse use, const maze::Maze& maze) {
  PlanningModels m;
  const std::string wm = wm_dir + "/world_model.ckpt";
  const std::string decoder = wm_dir + "/action_decoder.ckpt";
  const std::string dropout = wm_dir + "/world_model_dropout.ckpt";
  const std::string clf = clf_dir + "/safety_classifier.ckpt";
  require(wm, "slgp train-wm");
  require(decoder, "slgp train-wm");
  require(clf, "slgp train-clf");
  require_map(wm, models::kWorldModelKind, maze);
  require_map(decoder, models::kActionDecoderKind, maze);
  require_map(clf, models::kSafetyClassifierKind, maze);
  if (std::filesystem::exists(dropout)) require_map(dropout, models::kWorldModelKind, maze);
  m.world_model = models::WorldModel::load_file(wm);
  m.action_decoder = models::ActionDecoder::load_file(decoder);
  m.classifier = models::SafetyClassifier::load_file(clf);
  if (std::filesystem::exists(dropout)) m.dropout_world_model = models::WorldModel::load_file(dropout);
  if (m.classifier.latent() != m.world_model.latent() || m.action_decoder.latent() != m.world_model.latent()) {
    throw Error(fmt::format("the models in {} and {} disagree on the latent size (world model {}, classifier {}, "
                            "action decoder {}): retrain the classifier with `slgp train-clf`",
                            wm_dir, clf_dir, m.world_model.latent(), m.classifier.latent(),
                            m.action_decoder.latent()));
  }
  m.hashes = ModelHashes{file_hash(wm), file_hash(decoder), file_hash(clf)};
  m.threshold_source = uncalibrated_source();
  if (use == CalibrationUse::kUncalibrated) {
    // never read
  } else if (calib_dir.empty()) {
    if (use != CalibrationUse::kStartingPoint && use != CalibrationUse::kIfPresent) {
      throw CalibrationError(fmt::format("no calibration folder for these models: pass --calib DIR (or --run DIR), or {}",
                              fix_hint("a folder")));
    }
  } else if (!std::filesystem::is_directory(calib_dir)) {
    if (use != CalibrationUse::kStartingPoint) {
      throw CalibrationError(fmt::format("the calibration folder {} {}; {}", calib_dir,
                              std::filesystem::exists(calib_dir) ? "is not a folder" : "does not exist",
                              fix_hint(calib_dir)));
    }
  } else {
    const std::string ours = calib_dir + "/threshold.json", paper = calib_dir + "/paper/threshold.json";
    const bool tolerate = use == CalibrationUse::kStartingPoint;
    if (use == CalibrationUse::kRequired && !std::filesystem::exists(ours)) {
      throw CalibrationError(fmt::format("{} holds no threshold.json (no τ was certified there{}); {}", calib_dir,
                              std::filesystem::exists(calib_dir + "/safety_classifier.ckpt") ||
                                      std::filesystem::exists(calib_dir + "/world_model.ckpt")
                                  ? ": it is a model folder, not a calibration"
                                  : "",
                              fix_hint(calib_dir)));
    }
    if (const auto file = certified_threshold(ours, calib_dir, m.hashes, tolerate)) {
      m.threshold = file->threshold;
      m.threshold_source = ours;
      m.threshold_scope = file->scope;
      m.calibrated = true;
    }
    if (const auto file = certified_threshold(paper, calib_dir, m.hashes, tolerate)) {
      m.paper_threshold = file->threshold;
      m.paper_threshold_source = paper;
    }
  }
  const models::FeatureConfig features = m.world_model.config().features;
  if (!(m.classifier.network().state_input().features() == features) ||
      !(m.action_decoder.network().state_input().features() == features)) {
    throw Error(fmt::format("the models in {} and {} read different state features (world model {}, classifier {}, "
                            "action decoder {}): train the classifier on this world model with `slgp train-clf`",
                            wm_dir, clf_dir, models::feature_kind_name(features.kind),
                            models::feature_kind_name(m.classifier.network().state_input().features().kind),
                            models::feature_kind_name(m.action_decoder.network().state_input().features().kind)));
  }
  m.description = fmt::format("world model {}, classifier {}", wm, clf);
  m.bind(maze);
  return m;
}

void PlanningModels::bind(const maze::Maze& map) {
  maze = map;
  world_model.bind(map);
  if (dropout_world_model) dropout_world_model->bind(map);
  classifier.network().bind(map);
  action_decoder.network().bind(map);
}

PlanningModels simulator_planning_models(const maze::Maze& maze) {
  PlanningModels m;
  m.maze = maze;
  m.threshold_source = "none needed: the simulator planners use the true safety labels";
  m.description = kSimulatorModelsDescription;
  return m;
}

}  // namespace slgp::planner
