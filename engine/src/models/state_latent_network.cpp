#include "slgp/engine/models/state_latent_network.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "slgp/engine/json_number.h"
#include "slgp/engine/models/world_model.h"
#include "slgp/engine/nn/checkpoint.h"

namespace slgp::models {
namespace {
constexpr int kChunk = 1024;
}

StateLatentNetwork::StateLatentNetwork(int latent, int hidden, int output, Normalizer state_normalizer)
    : latent_(latent),
      net_({.input = kStateDim + latent, .hidden = hidden, .output = output, .hidden_layers = 2,
            .layer_norm = true, .dropout = 0.0f}),
      state_norm_(std::move(state_normalizer)) {}

void StateLatentNetwork::make_input(nn::MatrixRef x, const nn::ConstMatrixRef& s,
                                    const nn::ConstMatrixRef& z) const {
  state_norm_.normalize(x.topRows(kStateDim), s);
  x.bottomRows(latent_) = z;
}

void StateLatentNetwork::forward(nn::MatrixRef y, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z) {
  if (input_.cols() < kChunk) {
    input_.resize(kStateDim + latent_, kChunk);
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
  net_.save(checkpoint, "net");
  state_norm_.save(checkpoint, "state_norm");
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
  if (config.input != kStateDim + latent) {
    checkpoint.fail("its network input does not match a 4-dimensional state and its latent size; " +
                    checkpoint.retrain_hint());
  }
  StateLatentNetwork network(latent, config.hidden, config.output, Normalizer::load(checkpoint, "state_norm", kStateDim));
  network.net_.load(checkpoint, "net");
  return network;
}

void StateLatentNetwork::load(const nn::Checkpoint& checkpoint) {
  net_.load(checkpoint, "net");
  state_norm_ = Normalizer::load(checkpoint, "state_norm", kStateDim);
}

}  // namespace slgp::models
