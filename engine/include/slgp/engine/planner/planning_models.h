// The learned models a planner uses, bundled by value so each thread can own
// a copy: the world model (and its MC-dropout variant for RCE), the safety
// classifier, the action decoder that executes latent actions, and the
// safety threshold τ, read from a calibration certified for exactly these
// checkpoints (threshold_file.h), or the paper's 0.407 when the caller asks
// for it and every output says so.
#pragma once

#include "slgp/engine/maze.h"

#include <optional>
#include <string>

#include "slgp/engine/models/action_decoder.h"
#include "slgp/engine/models/safety_classifier.h"
#include "slgp/engine/models/world_model.h"
#include "slgp/engine/paper_numbers.h"
#include "slgp/engine/planner/threshold_file.h"

namespace slgp::planner {

// The paper's τ (paper_numbers.h) as the planner's float.
inline constexpr float kPaperThreshold = static_cast<float>(paper::kThreshold);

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
  bool calibrated = false;  // `threshold` came from a calibration of these models
  std::string threshold_scope;  // calibrated: what τ was certified over (threshold_file.h), e.g. "certified on the map 'x'"
  ModelHashes hashes;       // of the checkpoints loaded
  std::string description;  // where the models came from
  std::string label;        // what the models are, for outputs ("bundled colordoor models (assets/models)"); the caller's
  // The map the models are planned on: the one per-map models were trained on
  // (load_planning_models checks it), or any map for map-general models.
  maze::Maze maze = maze::bundled_colordoor();

  // Plans on `map` from now on: sets `maze` and binds every network to it.
  void bind(const maze::Maze& map);
  // Whether the networks read map-general features (the same weights on any map).
  bool map_general() const { return world_model.state_input().map_general(); }
};

// The calibration folder does not fit the models (missing, of other models,
// damaged): the models themselves loaded. Its message says how to fix it.
class CalibrationError : public Error {
 public:
  explicit CalibrationError(const std::string& message) : Error(message) {}
};

// How a command uses the calibration folder.
enum class CalibrationUse {
  kRequired,       // calib_dir/threshold.json must exist and be certified for these models (planning commands)
  kIfPresent,      // as kRequired, but no threshold.json means the paper's τ, marked uncalibrated (the pipeline
                   // when a profile certifies none)
  kStartingPoint,  // τ only as a starting point: missing or for other models, the paper's (calibrate, dagger)
  kUncalibrated,   // never read: the paper's τ, marked uncalibrated (--uncalibrated)
};

// The threshold_source of an uncalibrated load; outputs print it.
std::string uncalibrated_source();

// Loads wm_dir/world_model.ckpt, wm_dir/action_decoder.ckpt,
// wm_dir/world_model_dropout.ckpt (if present), clf_dir/safety_classifier.ckpt
// and τ from calib_dir/threshold.json as `use` says (the paper objective's from
// calib_dir/paper/threshold.json when it exists). A calibration for other
// checkpoints is refused unless `use` is kStartingPoint. Models trained on
// another map than `maze` are refused (models/model_map.h); map-general models
// are bound to it. Errors name the
// file and the command that fixes it.
PlanningModels load_planning_models(const std::string& wm_dir, const std::string& clf_dir,
                                    const std::string& calib_dir, CalibrationUse use = CalibrationUse::kRequired,
                                    const maze::Maze& maze = maze::bundled_colordoor());

// For the simulator planners (reference, mpc_oracle), which plan with the
// true dynamics and labels: no learned model, no threshold, the given map.
// Any other method built on these refuses to plan (make_planner).
PlanningModels simulator_planning_models(const maze::Maze& maze);
inline constexpr const char* kSimulatorModelsDescription = "no learned models (simulator planners)";

}  // namespace slgp::planner
