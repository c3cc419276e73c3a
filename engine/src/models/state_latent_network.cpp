#include "slgp/engine/models/state_latent_network.h"

#include <algorithm>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/json_number.h"
#include "slgp/engine/models/world_model.h"
#include "slgp/engine/nn/checkpoint.h"

namespace slgp::models {
namespace {
constexpr int kChunk = 1024;
}

StateLatentNetwork::StateLatentNetwork(int latent, int hidden, int output, StateInput state_input)
    : latent_(latent),
      net_({.input = state_input.dim() + latent, .hidden = hidden, .output = output, .hidden_layers = 2,
            .layer_norm = true, .dropout = 0.0f}),
      state_input_(std::move(state_input)) {}

void StateLatentNetwork::make_input(nn::MatrixRef x, const nn::ConstMatrixRef& s,
                                    const nn::ConstMatrixRef& z) const {
  state_input_.make(x.topRows(state_input_.dim()), s);
  x.bottomRows(latent_) = z;
}

void StateLatentNetwork::forward(nn::MatrixRef y, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z) {
  if (input_.cols() < kChunk) {
    input_.resize(input_dim(), kChunk);
    net_.reserve(kChunk);
  }
  for (Eigen::Index start = 0; start < s.cols(); start += kChunk) {
    const Eigen::Index n = std::min<Eigen::Index>(kChunk, s.cols() - start);
    auto x = input_.leftCols(n);
    make_input(x, s.middleCols(start, n), z.middleCols(start, n));
    net_.predict(y.middleCols(start, n), x);
  }
}

void StateLatentNetwork::save(nn::Checkpoint& checkpoint) const {
  checkpoint.metadata["network"] = {{"latent", latent_}};
  // Only map-general networks record features: a per-map checkpoint stays as before issue 31.
  if (state_input_.map_general()) checkpoint.metadata["network"]["features"] = to_json(state_input_.features());
  net_.save(checkpoint, "net");
  state_input_.save(checkpoint, "state_norm");
}

void StateLatentNetwork::save_file(const std::string& path, const std::string& kind,
                                   const nlohmann::json& extra_metadata) const {
  nn::save_model_file(*this, path, kind, extra_metadata);
}

StateLatentNetwork StateLatentNetwork::from_checkpoint(const nn::Checkpoint& checkpoint) {
  if (!checkpoint.metadata.contains("network")) checkpoint.fail("no network description in the metadata");
  const nn::MlpConfig config = nn::Mlp::saved_config(checkpoint, "net");
  const nlohmann::json& description = checkpoint.metadata["network"];
  if (!description.is_object() || !description.contains("latent")) {
    checkpoint.fail("the network description has no latent size");
  }
  int latent = 0;
  try {
    latent = json_count(description.at("latent"), "latent");  // a float or huge number is an error, not a cast
  } catch (const Error& e) {
    checkpoint.fail(e.what());
  }
  StateInput input(checkpoint_features(checkpoint));
  if (config.input != input.dim() + latent) {
    checkpoint.fail(fmt::format("its network input ({}) does not match {} state features and its latent size {}; {}",
                                config.input, input.dim(), latent, checkpoint.retrain_hint()));
  }
  input.load(checkpoint, "state_norm");
  StateLatentNetwork network(latent, config.hidden, config.output, std::move(input));
  network.net_.load(checkpoint, "net");
  return network;
}

void StateLatentNetwork::load(const nn::Checkpoint& checkpoint) {
  if (!(checkpoint_features(checkpoint) == state_input_.features())) {
    checkpoint.fail("its network reads other state features than this one");
  }
  net_.load(checkpoint, "net");
  state_input_.load(checkpoint, "state_norm");
}

}  // namespace slgp::models
