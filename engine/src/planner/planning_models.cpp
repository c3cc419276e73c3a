#include "slgp/engine/planner/planning_models.h"

#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"

namespace slgp::planner {
namespace {

void require(const std::string& path, const std::string& command) {
  if (!std::filesystem::exists(path)) {
    throw Error(fmt::format("{} does not exist; create it with `{}`", path, command));
  }
}

// τ from a calibration's threshold.json, if the file exists.
std::optional<float> read_threshold(const std::string& path) {
  if (!std::filesystem::exists(path)) return std::nullopt;
  std::ifstream in(path);
  float threshold = 0;
  try {
    threshold = nlohmann::json::parse(in).at("threshold").get<float>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("{} is not a valid calibration file ({}); re-run `slgp calibrate`", path, e.what()));
  }
  if (!(threshold >= 0.0f && threshold <= 1.0f)) {
    throw Error(fmt::format("{}: threshold {} is outside [0, 1]; re-run `slgp calibrate`", path, threshold));
  }
  return threshold;
}

}  // namespace

PlanningModels load_planning_models(const std::string& wm_dir, const std::string& clf_dir,
                                    const std::string& calib_dir) {
  PlanningModels m;
  const std::string wm = wm_dir + "/world_model.ckpt";
  const std::string decoder = wm_dir + "/action_decoder.ckpt";
  const std::string dropout = wm_dir + "/world_model_dropout.ckpt";
  const std::string clf = clf_dir + "/safety_classifier.ckpt";
  require(wm, "slgp train-wm");
  require(decoder, "slgp train-wm");
  require(clf, "slgp train-clf");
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
  if (!calib_dir.empty()) {
    if (const auto tau = read_threshold(calib_dir + "/threshold.json")) {
      m.threshold = *tau;
      m.threshold_source = calib_dir + "/threshold.json";
    }
    m.paper_threshold = read_threshold(calib_dir + "/paper/threshold.json");
    if (m.paper_threshold) m.paper_threshold_source = calib_dir + "/paper/threshold.json";
  }
  m.description = fmt::format("world model {}, classifier {}", wm, clf);
  return m;
}

}  // namespace slgp::planner
