// Training of the latent action VAE (paper §6.2, Appendix D): reconstruction
// MSE of the normalised state delta plus kl_weight · KL(q(z | s, s') || N(0, I)),
// Adam, shuffled mini-batches; and the world-model metrics of Appendix E:
// one-step held-out error and the open-loop H-step rollout error from encoded
// latents. The epoch loop itself is training_loop.h. Each batch is split into
// gradient shards (data_parallel.h), so the trained model is the same at any
// thread count.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/models/training_loop.h"
#include "slgp/engine/models/world_model.h"
#include "slgp/engine/nn/adam.h"
#include "slgp/engine/nn/data_parallel.h"

namespace slgp::models {

inline constexpr const char* kWorldModelTrainingKind = "world_model_training";

struct WorldModelTrainConfig {
  int epochs = 100;              // maximum epochs
  int batch = 256;               // mini-batch size
  double learning_rate = 1e-3;   // Adam step size
  float kl_weight = 1e-3f;       // weight of the KL term (the paper's β)
  int patience = 20;             // early stopping on validation loss
  uint64_t seed = 0;             // initialisation, shuffling, reparameterisation noise
  int threads = 1;               // workers for the gradient shards (data_parallel.h); not in the results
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
  // One shard's forward and backward on its replicas; returns its loss times its columns.
  double train_shard(int shard, int n, uint64_t batch_seed, int64_t batch_start);

  // Per shard: the batch columns and what backward needs (shard columns at most).
  struct Shard {
    nn::Matrix input;          // (8, b)
    nn::Matrix noise;          // (latent, b)
    nn::Matrix latent_std;     // (latent, b)
    nn::Matrix decoder_input;  // (4 + latent, b)
    nn::Matrix grad_prediction, grad_decoder_input, grad_mean, grad_logvar, grad_encoded;
  };

  WorldModel& model_;
  TransitionView data_;
  WorldModelTrainConfig config_;
  std::string best_path_, state_path_;
  nlohmann::json provenance_;
  nn::Adam adam_;
  WorkerPool pool_;
  nn::ShardReplicas replicas_;  // network 0: encoder, 1: decoder
  std::vector<Shard> shards_;
  nn::Matrix inputs_;         // (8, count): normalised [s; s' - s] of every transition
  std::vector<int64_t> order_;
  struct ValidationBuffers {       // one per worker of pool_
    nn::Matrix decoder_input;       // (4 + latent, B)
    nn::Matrix encoder_output, decoder_output;
  };
  std::vector<ValidationBuffers> validation_;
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
