// An MLP on [state input; z]: the common shape of the safety classifier
// c(s, z) and the action decoder π(s, z). Holds the network, the state input
// it was trained with (features and normaliser, state_input.h) and inference
// buffers. Not thread-safe.
#pragma once

#include <string>

#include <nlohmann/json_fwd.hpp>

#include "slgp/engine/models/state_input.h"
#include "slgp/engine/nn/mlp.h"

namespace slgp::models {

class StateLatentNetwork {
 public:
  StateLatentNetwork() = default;
  // `hidden` units in each of 2 hidden layers (3 Linear layers) with LayerNorm.
  StateLatentNetwork(int latent, int hidden, int output, StateInput state_input);

  int latent() const { return latent_; }
  int output() const { return net_.config().output; }
  nn::Mlp& net() { return net_; }
  const StateInput& state_input() const { return state_input_; }
  int input_dim() const { return state_input_.dim() + latent_; }
  // The map the network reads (map-general features need one).
  void bind(const maze::Maze& maze) { state_input_.bind(maze); }

  // x (input_dim, n) = [state input of s; z].
  void make_input(nn::MatrixRef x, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z) const;
  // Raw network output y (output, n) for states s (4, n) and latents z (latent, n).
  void forward(nn::MatrixRef y, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z);

  // Checkpoint of `kind` with tensors "net.*", "state_norm.*" and
  // metadata["network"] plus `extra_metadata`.
  void save_file(const std::string& path, const std::string& kind, const nlohmann::json& extra_metadata) const;
  void save(nn::Checkpoint& checkpoint) const;
  // Loads weights and normaliser into this network (shapes must match; the
  // parameters keep their addresses).
  void load(const nn::Checkpoint& checkpoint);
  // A network shaped as saved in the checkpoint, then loaded.
  static StateLatentNetwork from_checkpoint(const nn::Checkpoint& checkpoint);

 private:
  int latent_ = 0;
  nn::Mlp net_;
  StateInput state_input_;
  nn::Matrix input_;  // (input_dim, chunk)
};

}  // namespace slgp::models
