#include "slgp/engine/models/training_loop.h"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/json_number.h"

namespace slgp::models {

nlohmann::json to_json(const TrainingHistory& h) {
  nlohmann::json epochs = nlohmann::json::array();
  for (const EpochRecord& e : h.epochs) {
    epochs.push_back({{"epoch", e.epoch},
                      {"train_loss", e.train_loss},
                      {"validation_loss", e.validation_loss},
                      {"seconds", e.seconds},
                      {"samples_per_second", e.samples_per_second},
                      {"improved", e.improved}});
  }
  return {{"epochs", epochs},
          {"best_epoch", h.best_epoch},
          {"best_validation_loss", h.best_validation_loss},
          {"epochs_since_best", h.epochs_since_best},
          {"stopped_early", h.stopped_early},
          {"interrupted", h.interrupted},
          {"training_seconds", h.training_seconds}};
}

TrainingHistory history_from_json(const nlohmann::json& j) {
  TrainingHistory h;
  for (const auto& e : j.at("epochs")) {
    h.epochs.push_back({json_count(e.at("epoch"), "epoch"), e.at("train_loss").get<double>(),
                        e.at("validation_loss").get<double>(), e.at("seconds").get<double>(),
                        e.at("samples_per_second").get<double>(), e.at("improved").get<bool>()});
  }
  h.best_epoch = json_count(j.at("best_epoch"), "best_epoch");
  h.best_validation_loss = j.at("best_validation_loss").get<double>();
  h.epochs_since_best = json_count(j.at("epochs_since_best"), "epochs_since_best");
  h.stopped_early = j.at("stopped_early").get<bool>();
  h.training_seconds = j.at("training_seconds").get<double>();
  return h;
}

TrainingHistory run_training(Trainable& model, TrainingHistory history, const TrainingLoopConfig& config,
                             const EpochFn& on_epoch, const ProgressFn& batch_progress,
                             const CancelToken* cancel) {
  history.interrupted = false;
  while (history.completed_epochs() < config.max_epochs && !history.stopped_early) {
    const int epoch = history.completed_epochs() + 1;
    const auto start = std::chrono::steady_clock::now();
    EpochRecord record;
    record.epoch = epoch;
    try {
      record.train_loss = model.train_epoch(epoch, batch_progress, cancel);
    } catch (const Cancelled&) {
      history.interrupted = true;
      return history;
    }
    const double train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    record.validation_loss = model.validation_loss();
    if (!std::isfinite(record.train_loss) || !std::isfinite(record.validation_loss)) {
      // Nothing of this epoch is saved: the last checkpoint (if any) stays the best finite one.
      throw Error(fmt::format("training diverged at epoch {}: the {} loss is {} (non-finite numbers in the data, or "
                              "a learning rate too large: lower --lr)",
                              epoch, std::isfinite(record.train_loss) ? "validation" : "training",
                              std::isfinite(record.train_loss) ? record.validation_loss : record.train_loss));
    }
    record.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    record.samples_per_second = train_seconds > 0 ? model.train_samples() / train_seconds : 0.0;
    record.improved = record.validation_loss < history.best_validation_loss;
    history.epochs.push_back(record);
    history.training_seconds += record.seconds;
    if (record.improved) {
      history.best_validation_loss = record.validation_loss;
      history.best_epoch = epoch;
      history.epochs_since_best = 0;
      model.save_best(history);
    } else {
      ++history.epochs_since_best;
      history.stopped_early = history.epochs_since_best >= config.patience;
    }
    model.save_state(history);
    if (on_epoch) on_epoch(record, history);
    if (cancel && cancel->cancelled()) {
      history.interrupted = true;
      return history;
    }
  }
  return history;
}

}  // namespace slgp::models
