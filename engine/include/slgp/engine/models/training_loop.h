// The epoch loop shared by every trained model: train an epoch, validate,
// keep the best weights, stop early after `patience` epochs without
// improvement, save a resumable state after each epoch, and stop cleanly when
// cancelled (the best checkpoint so far is kept). The model-specific work
// lives behind the Trainable interface.
#pragma once

#include <functional>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/progress.h"

namespace slgp::models {

struct EpochRecord {
  int epoch = 0;  // 1-based
  double train_loss = 0;
  double validation_loss = 0;
  double seconds = 0;
  double samples_per_second = 0;
  bool improved = false;
};

struct TrainingHistory {
  std::vector<EpochRecord> epochs;
  int best_epoch = 0;  // 0: none yet
  double best_validation_loss = std::numeric_limits<double>::infinity();
  int epochs_since_best = 0;
  bool stopped_early = false;
  bool interrupted = false;
  double training_seconds = 0;

  int completed_epochs() const { return static_cast<int>(epochs.size()); }
};
nlohmann::json to_json(const TrainingHistory& history);
TrainingHistory history_from_json(const nlohmann::json& json);

class Trainable {
 public:
  virtual ~Trainable() = default;
  // One pass over the training data (epoch is 1-based; it seeds the shuffle).
  // Returns the mean training loss. `progress` receives samples done/total;
  // throws Cancelled when `cancel` is set mid-epoch.
  virtual double train_epoch(int epoch, const ProgressFn& progress, const CancelToken* cancel) = 0;
  virtual double validation_loss() = 0;
  virtual int64_t train_samples() const = 0;
  // Called when the validation loss improves: publish the current weights.
  virtual void save_best(const TrainingHistory& history) = 0;
  // Called after every epoch: a state from which training can resume.
  virtual void save_state(const TrainingHistory& history) = 0;
};

struct TrainingLoopConfig {
  int max_epochs = 100;  // epochs in all, counting those done before a resume
  int patience = 20;     // epochs without validation improvement before stopping
};

using EpochFn = std::function<void(const EpochRecord&, const TrainingHistory&)>;

// Runs epochs from history.completed_epochs() + 1. Returns the final history;
// on cancellation it returns with `interrupted` set (the partial epoch is
// discarded, earlier saves stand).
TrainingHistory run_training(Trainable& model, TrainingHistory history, const TrainingLoopConfig& config,
                             const EpochFn& on_epoch, const ProgressFn& batch_progress,
                             const CancelToken* cancel);

}  // namespace slgp::models
