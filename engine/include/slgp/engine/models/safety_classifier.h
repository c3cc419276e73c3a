// The latent safety classifier c(s, z) = σ(MLP([s; z])) of the paper (§4.2):
// trained on latents re-encoded through the world model's encoder
// (z = mean of q(z | s_t, s_{t+1})) with the simulator's safety labels and
// class weighting; plus its held-out metrics (accuracy, AUC, error rates at a
// threshold, reliability table). Calibration of the threshold τ on planner
// data is a later module.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/models/state_latent_network.h"
#include "slgp/engine/models/training_loop.h"
#include "slgp/engine/models/transitions.h"
#include "slgp/engine/models/world_model.h"

namespace slgp::models {

inline constexpr const char* kSafetyClassifierKind = "safety_classifier";
inline constexpr const char* kSafetyClassifierTrainingKind = "safety_classifier_training";

class SafetyClassifier {
 public:
  SafetyClassifier() = default;
  explicit SafetyClassifier(StateLatentNetwork network) : network_(std::move(network)) {}

  // p (1, n) = c(s, z), the predicted probability that the step is safe.
  void probability_safe(nn::MatrixRef p, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z);
  StateLatentNetwork& network() { return network_; }
  const StateLatentNetwork& network() const { return network_; }
  int latent() const { return network_.latent(); }

  void save_file(const std::string& path, const nlohmann::json& extra_metadata) const;
  static SafetyClassifier load_file(const std::string& path);

 private:
  StateLatentNetwork network_;
};

struct ClassifierTrainConfig {
  int epochs = 50;              // maximum epochs
  int batch = 256;              // mini-batch size
  double learning_rate = 1e-3;  // Adam step size
  int patience = 15;            // early stopping on validation loss
  int hidden = 128;             // hidden units per layer (3 Linear layers, LayerNorm, ReLU)
  bool class_weighting = true;  // weight classes by n / (2 n_class) ("balanced")
  uint64_t seed = 0;            // initialisation and shuffling
  int threads = 1;              // workers for the gradient shards; the result does not depend on it
};
nlohmann::json to_json(const ClassifierTrainConfig& config);

struct ReliabilityBin {
  double lower = 0, upper = 0;  // predicted-probability range [lower, upper)
  int64_t count = 0;
  double mean_predicted = 0;    // mean c in the bin
  double observed_safe = 0;     // fraction of safe labels in the bin
};

struct ClassifierMetrics {
  int64_t samples = 0, safe = 0, unsafe = 0;
  double threshold = 0.5;
  double accuracy = 0;
  double auc = 0;
  double false_safe_rate = 0;     // P[c ≥ t | unsafe]: unsafe steps accepted
  double false_unsafe_rate = 0;   // P[c < t | safe]: safe steps rejected
  double accepted_unsafe_rate = 0;  // P[unsafe | c ≥ t]: the paper's FSR (Definition 5.4)
  double acceptance_rate = 0;     // P[c ≥ t]
  double brier = 0;
  double expected_calibration_error = 0;
  std::vector<ReliabilityBin> reliability;
};
nlohmann::json to_json(const ClassifierMetrics& metrics);

// Metrics of predicted probabilities against 0/1 labels (1 = safe).
ClassifierMetrics classifier_metrics(const std::vector<float>& probability_safe, const std::vector<uint8_t>& safe,
                                     double threshold = 0.5, int bins = 10);

// Area under the ROC curve (probability that a random safe sample scores
// above a random unsafe one; ties count half).
double roc_auc(const std::vector<float>& score, const std::vector<uint8_t>& label);

struct ClassifierTrainingResult {
  TrainingHistory history;
  ClassifierMetrics validation;  // of the best weights, on the validation split
  double weight_safe = 1, weight_unsafe = 1;
};

// Trains c(s, z) on `data` re-encoded through `world_model`; writes the best
// classifier to `best_path` and a resumable state to `state_path` after every
// epoch. With `resume`, continues from `state_path`.
ClassifierTrainingResult train_safety_classifier(WorldModel& world_model, const TransitionView& data,
                                                 const ClassifierTrainConfig& config, const std::string& best_path,
                                                 const std::string& state_path, bool resume,
                                                 const nlohmann::json& provenance, const EpochFn& on_epoch,
                                                 const ProgressFn& batch_progress, const CancelToken* cancel);

}  // namespace slgp::models
