// Training of the latent action VAE (paper §6.2, Appendix D): reconstruction
// MSE of the normalised state delta plus kl_weight · KL(q(z | s, s') || N(0, I)),
// Adam, shuffled mini-batches; and the world-model metrics of Appendix E:
// one-step held-out error and the open-loop H-step rollout error from encoded
// latents. The epoch loop itself is training_loop.h.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/models/training_loop.h"
#include "slgp/engine/models/world_model.h"
#include "slgp/engine/nn/adam.h"

namespace slgp::models {

inline constexpr const char* kWorldModelTrainingKind = "world_model_training";

struct WorldModelTrainConfig {
  int epochs = 100;              // maximum epochs
  int batch = 256;               // mini-batch size
  double learning_rate = 1e-3;   // Adam step size
  float kl_weight = 1e-3f;       // weight of the KL term (the paper's β)
  int patience = 20;             // early stopping on validation loss
  uint64_t seed = 0;             // initialisation, shuffling, reparameterisation noise
};
nlohmann::json to_json(const WorldModelTrainConfig& config);

class WorldModelTrainer : public Trainable {
 public:
  // `best_path` receives the best model (kind world_model) and `state_path`
  // the resumable training state after each epoch; empty paths save nothing.
  WorldModelTrainer(WorldModel& model, const TransitionView& data, const WorldModelTrainConfig& config,
                    std::string best_path, std::string state_path, nlohmann::json provenance = {});

  double train_epoch(int epoch, const ProgressFn& progress, const CancelToken* cancel) override;
  double validation_loss() override;
  int64_t train_samples() const override { return data_.train_count; }
  void save_best(const TrainingHistory& history) override;
  void save_state(const TrainingHistory& history) override;

  // Restores model and optimiser from a state file written by save_state();
  // throws slgp::Error when it belongs to another configuration or dataset.
  TrainingHistory resume(const std::string& state_path);
  const nlohmann::json& provenance() const { return provenance_; }

 private:
  double train_batch(int n, Rng& rng);

  WorldModel& model_;
  TransitionView data_;
  WorldModelTrainConfig config_;
  std::string best_path_, state_path_;
  nlohmann::json provenance_;
  nn::Adam adam_;
  nn::Matrix inputs_;         // (8, count): normalised [s; s' - s] of every transition
  std::vector<int64_t> order_;
  nn::Matrix batch_input_;    // (8, B)
  nn::Matrix noise_;          // (latent, B)
  nn::Matrix latent_std_;     // (latent, B)
  nn::Matrix decoder_input_;  // (4 + latent, B)
  nn::Matrix grad_prediction_, grad_decoder_input_, grad_mean_, grad_logvar_, grad_encoder_output_;
  nn::Matrix eval_encoder_output_, eval_decoder_output_;
};

struct WorldModelMetrics {
  double one_step_mse = 0;            // mean over validation transitions and the 4 state dims
  double one_step_rmse = 0;           // sqrt of one_step_mse, state units
  std::array<double, 4> one_step_mse_per_dim{};  // x, y, vx, vy
  int horizon = 0;
  int rollout_windows = 0;            // validation windows of horizon + 1 states
  std::vector<double> rollout_mse;            // [k-1]: MSE after k open-loop steps
  std::vector<double> rollout_position_error; // [k-1]: mean ‖p̂ − p‖ after k steps
};
nlohmann::json to_json(const WorldModelMetrics& metrics);

// Windows of `horizon` + 1 consecutive validation states inside one episode,
// non-overlapping, as start indices into the data.
std::vector<int64_t> validation_windows(const TransitionView& data, int horizon);

WorldModelMetrics evaluate_world_model(WorldModel& model, const TransitionView& data, int horizon = 30);

}  // namespace slgp::models
