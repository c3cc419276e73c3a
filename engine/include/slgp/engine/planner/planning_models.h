// The learned models a planner uses, bundled by value so each thread can own
// a copy: the world model (and its MC-dropout variant for RCE), the safety
// classifier, the action decoder that executes latent actions, and the
// safety threshold τ (the paper's 0.407 until a calibration exists).
#pragma once

#include <optional>
#include <string>

#include "slgp/engine/models/action_decoder.h"
#include "slgp/engine/models/safety_classifier.h"
#include "slgp/engine/models/world_model.h"

namespace slgp::planner {

inline constexpr float kPaperThreshold = 0.407f;

struct PlanningModels {
  models::WorldModel world_model;
  std::optional<models::WorldModel> dropout_world_model;  // for rce
  models::SafetyClassifier classifier;
  models::ActionDecoder action_decoder;
  float threshold = kPaperThreshold;  // τ of the safe set min_t c ≥ τ, certified for our objective (slgp)
  std::string threshold_source = "paper default";
  // τ certified for the paper's objective (slgp_paper; calib/paper/threshold.json), which the
  // presets of the paper's methods use; none: they use `threshold`.
  std::optional<float> paper_threshold;
  std::string paper_threshold_source;
  std::string description;  // where the models came from
};

// Loads wm_dir/world_model.ckpt, wm_dir/action_decoder.ckpt,
// wm_dir/world_model_dropout.ckpt (if present), clf_dir/safety_classifier.ckpt
// and, if calib_dir/threshold.json exists, τ from it (and the paper objective's
// from calib_dir/paper/threshold.json). Errors name the missing file and the
// command that makes it.
PlanningModels load_planning_models(const std::string& wm_dir, const std::string& clf_dir,
                                    const std::string& calib_dir);

}  // namespace slgp::planner
