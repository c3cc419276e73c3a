// The action decoder a = π(s, z) that executes latent actions in the
// simulator (SPEC §3): an MLP on [s; z] trained with MSE on a small labelled
// subset of the transitions (1% by default), z re-encoded through the world
// model's encoder. Its metrics: the held-out action error, and the
// closed-loop error of executing π(s, z) in the simulator for latents encoded
// from recorded transitions.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/models/state_latent_network.h"
#include "slgp/engine/models/training_loop.h"
#include "slgp/engine/models/transitions.h"
#include "slgp/engine/models/world_model.h"

namespace slgp::models {

inline constexpr const char* kActionDecoderKind = "action_decoder";
inline constexpr const char* kActionDecoderTrainingKind = "action_decoder_training";
inline constexpr int kActionDim = 2;

class ActionDecoder {
 public:
  ActionDecoder() = default;
  explicit ActionDecoder(StateLatentNetwork network) : network_(std::move(network)) {}

  // a (2, n) = clip(π(s, z), -1, 1).
  void act(nn::MatrixRef a, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z);
  StateLatentNetwork& network() { return network_; }
  const StateLatentNetwork& network() const { return network_; }
  int latent() const { return network_.latent(); }

  void save_file(const std::string& path, const nlohmann::json& extra_metadata) const;
  static ActionDecoder load_file(const std::string& path);

 private:
  StateLatentNetwork network_;
};

struct ActionDecoderTrainConfig {
  double labelled_fraction = 0.01;  // share of transitions whose actions are used
  int epochs = 100;
  int batch = 256;
  double learning_rate = 1e-3;
  int patience = 20;
  int hidden = 128;
  uint64_t seed = 0;  // subset choice, initialisation, shuffling
  int threads = 1;    // workers for the gradient shards; the result does not depend on it
};
nlohmann::json to_json(const ActionDecoderTrainConfig& config);

struct ActionDecoderMetrics {
  int64_t labelled_train = 0, labelled_validation = 0;
  double action_rmse = 0;      // on the whole validation split, per action component
  double action_mae = 0;
  int horizon = 0, windows = 0;
  std::vector<double> closed_loop_position_error;  // [k-1]: mean ‖p_sim − p_recorded‖ after k steps
  std::vector<double> closed_loop_mse;             // [k-1]: state MSE after k steps
};
nlohmann::json to_json(const ActionDecoderMetrics& metrics);

struct ActionDecoderTrainingResult {
  TrainingHistory history;
  ActionDecoderMetrics metrics;
};

// Trains π(s, z); writes the best decoder to `best_path`. Training is short
// (thousands of samples), so it is not resumable.
ActionDecoderTrainingResult train_action_decoder(WorldModel& world_model, const TransitionView& data,
                                                 const ActionDecoderTrainConfig& config,
                                                 const std::string& best_path, const nlohmann::json& provenance,
                                                 const EpochFn& on_epoch, const CancelToken* cancel,
                                                 int horizon = 30);

ActionDecoderMetrics evaluate_action_decoder(ActionDecoder& decoder, WorldModel& world_model,
                                             const TransitionView& data, int horizon = 30);

}  // namespace slgp::models
