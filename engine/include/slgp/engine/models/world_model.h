// The latent action world model of the paper (§3.1, §6.2): a VAE whose encoder
// q(z | s_t, s_{t+1}) infers a latent action z ∈ R^latent from a transition
// and whose decoder p(s_{t+1} | s_t, z) predicts the next state. Both are
// 3-Linear-layer MLPs (128 hidden, LayerNorm, ReLU). Inputs are normalised;
// the encoder sees (s_t, s_{t+1} − s_t) and the decoder predicts the
// normalised state delta. The state enters through a StateInput (the
// absolute state of one map, as the paper's, or map-general features). This file holds the model and its inference; the
// training loop is in train_world_model.h. Not thread-safe: give each thread
// its own copy.
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

#include "slgp/engine/models/normalizer.h"
#include "slgp/engine/models/state_input.h"
#include "slgp/engine/models/transitions.h"
#include "slgp/engine/nn/mlp.h"
#include "slgp/engine/rng.h"

namespace slgp::models {

inline constexpr int kStateDim = 4;
inline constexpr const char* kWorldModelKind = "world_model";

struct WorldModelConfig {
  int hidden = 128;      // width of every hidden layer of encoder and decoder
  int latent = 2;        // dimension of the latent action z
  float dropout = 0.0f;  // dropout after each hidden ReLU; > 0 for the MC-dropout variant (RCE)
  FeatureConfig features;  // what the networks read of the state (absolute: the paper's per-map models)

  bool operator==(const WorldModelConfig&) const = default;
};
void to_json(nlohmann::json& json, const WorldModelConfig& config);
void from_json(const nlohmann::json& json, WorldModelConfig& config);

class WorldModel {
 public:
  WorldModel() = default;
  explicit WorldModel(const WorldModelConfig& config);

  const WorldModelConfig& config() const { return config_; }
  int latent() const { return config_.latent; }
  void init(Rng& rng);
  // Fits the state-input and delta normalisers on the training split.
  void fit_normalizers(const TransitionView& data);
  // The map the model predicts on (map-general features need one; the absolute state ignores it).
  void bind(const maze::Maze& maze) { state_input_.bind(maze); }
  // Buffers for inference batches of up to max_batch columns.
  void reserve(int max_batch);

  // z (latent, n) = mean of q(z | s, s_next); s, s_next (4, n).
  void encode_mean(nn::MatrixRef z, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& s_next);
  // s_next (4, n) = s + predicted delta for latent actions z (latent, n).
  // With `mc_dropout_rng` (and dropout > 0) the decoder draws fresh dropout
  // masks: one MC-dropout sample of the dynamics.
  void predict_next(nn::MatrixRef s_next, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z,
                    Rng* mc_dropout_rng = nullptr);
  // The same with the state input of s (state_input().make(x, s), dim × n)
  // already computed: a rollout that feeds it to the classifier too computes
  // the features of each predicted state once.
  void predict_next_from_input(nn::MatrixRef s_next, const nn::ConstMatrixRef& state_input,
                               const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z,
                               Rng* mc_dropout_rng = nullptr);

  nn::Mlp& encoder() { return encoder_; }
  nn::Mlp& decoder() { return decoder_; }
  const StateInput& state_input() const { return state_input_; }
  const Normalizer& delta_normalizer() const { return delta_norm_; }
  std::vector<nn::Parameter*> parameters();

  // Stores both networks and the normalisers (tensors "encoder.*", "decoder.*",
  // "state_norm.*", "delta_norm.*"; metadata["world_model"] = config).
  void save(nn::Checkpoint& checkpoint) const;
  // Loads weights and normalisers into this model, whose config must match
  // the saved one; parameters keep their addresses (an optimiser holding them
  // stays valid).
  void load(const nn::Checkpoint& checkpoint);
  // A model built from the config saved in the checkpoint, then loaded.
  static WorldModel from_checkpoint(const nn::Checkpoint& checkpoint);
  void save_file(const std::string& path, const nlohmann::json& extra_metadata) const;
  static WorldModel load_file(const std::string& path);

 private:
  void predict(nn::MatrixRef s_next, const nn::ConstMatrixRef* state_input, const nn::ConstMatrixRef& s,
               const nn::ConstMatrixRef& z, Rng* mc_dropout_rng);

  WorldModelConfig config_;
  nn::Mlp encoder_, decoder_;
  StateInput state_input_;
  Normalizer delta_norm_;
  int max_batch_ = 0;
  nn::Matrix encoder_input_;   // (input + 4, B)
  nn::Matrix encoder_output_;  // (2 latent, B)
  nn::Matrix decoder_input_;   // (input + latent, B)
  nn::Matrix decoder_output_;  // (4, B)
};

}  // namespace slgp::models
