#include "slgp/engine/models/world_model.h"

#include <algorithm>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"
#include "slgp/engine/nn/checkpoint.h"
#include "slgp/engine/json_number.h"

namespace slgp::models {

void to_json(nlohmann::json& j, const WorldModelConfig& c) {
  j = {{"hidden", c.hidden}, {"latent", c.latent}, {"dropout", c.dropout}};
  // Only map-general models record features: a per-map checkpoint stays as before issue 31.
  if (c.features.kind != FeatureKind::kAbsolute) j["features"] = to_json(c.features);
}

void from_json(const nlohmann::json& j, WorldModelConfig& c) {
  try {
    c.hidden = json_count(j.at("hidden"), "hidden");
    c.latent = json_count(j.at("latent"), "latent");
    c.dropout = j.at("dropout").get<float>();
    c.features = j.contains("features") ? feature_config_from_json(j.at("features")) : FeatureConfig{};
  } catch (const nlohmann::json::exception& e) {
    throw Error(fmt::format("world model config is incomplete: {}", e.what()));
  }
}

WorldModel::WorldModel(const WorldModelConfig& config) : config_(config), state_input_(config.features) {
  // Upper bounds as the CLI's (train-wm --hidden, --latent): a damaged checkpoint cannot ask for overflowing sizes.
  if (config.hidden <= 0 || config.hidden > 4096 || config.latent <= 0 || config.latent > 64 ||
      !(config.dropout >= 0.0f && config.dropout < 1.0f)) {
    throw Error(fmt::format("invalid world model config: hidden {} latent {} dropout {}", config.hidden,
                            config.latent, config.dropout));
  }
  const int input = state_input_.dim();
  encoder_ = nn::Mlp({.input = input + kStateDim, .hidden = config.hidden, .output = 2 * config.latent,
                      .hidden_layers = 2, .layer_norm = true, .dropout = config.dropout});
  decoder_ = nn::Mlp({.input = input + config.latent, .hidden = config.hidden, .output = kStateDim,
                      .hidden_layers = 2, .layer_norm = true, .dropout = config.dropout});
  delta_norm_ = {nn::Matrix::Zero(kStateDim, 1), nn::Matrix::Ones(kStateDim, 1)};
}

void WorldModel::init(Rng& rng) {
  encoder_.init(rng);
  decoder_.init(rng);
}

void WorldModel::fit_normalizers(const TransitionView& data) {
  const Eigen::Index n = data.train_count;
  state_input_.fit(data);
  const nn::Matrix delta = data.next_states().leftCols(n) - data.states().leftCols(n);
  delta_norm_ = Normalizer::fit(delta);
}

void WorldModel::reserve(int max_batch) {
  if (max_batch <= max_batch_) return;
  max_batch_ = max_batch;
  encoder_.reserve(max_batch);
  decoder_.reserve(max_batch);
  encoder_input_.resize(state_input_.dim() + kStateDim, max_batch);
  encoder_output_.resize(2 * config_.latent, max_batch);
  decoder_input_.resize(state_input_.dim() + config_.latent, max_batch);
  decoder_output_.resize(kStateDim, max_batch);
}

void WorldModel::encode_mean(nn::MatrixRef z, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& s_next) {
  if (max_batch_ == 0) reserve(256);
  for (Eigen::Index start = 0; start < s.cols(); start += max_batch_) {
    const Eigen::Index n = std::min<Eigen::Index>(max_batch_, s.cols() - start);
    auto in = encoder_input_.leftCols(n);
    state_input_.make(in.topRows(state_input_.dim()), s.middleCols(start, n));
    in.bottomRows(kStateDim) = s_next.middleCols(start, n) - s.middleCols(start, n);
    delta_norm_.normalize(in.bottomRows(kStateDim), in.bottomRows(kStateDim));
    auto out = encoder_output_.leftCols(n);
    encoder_.predict(out, in);
    z.middleCols(start, n) = out.topRows(config_.latent);
  }
}

void WorldModel::predict_next(nn::MatrixRef s_next, const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z,
                              Rng* mc_dropout_rng) {
  predict(s_next, nullptr, s, z, mc_dropout_rng);
}

void WorldModel::predict_next_from_input(nn::MatrixRef s_next, const nn::ConstMatrixRef& state_input,
                                         const nn::ConstMatrixRef& s, const nn::ConstMatrixRef& z,
                                         Rng* mc_dropout_rng) {
  predict(s_next, &state_input, s, z, mc_dropout_rng);
}

void WorldModel::predict(nn::MatrixRef s_next, const nn::ConstMatrixRef* state_input, const nn::ConstMatrixRef& s,
                         const nn::ConstMatrixRef& z, Rng* mc_dropout_rng) {
  if (max_batch_ == 0) reserve(256);
  const int input = state_input_.dim();
  for (Eigen::Index start = 0; start < s.cols(); start += max_batch_) {
    const Eigen::Index n = std::min<Eigen::Index>(max_batch_, s.cols() - start);
    auto in = decoder_input_.leftCols(n);
    if (state_input != nullptr) {
      in.topRows(input) = state_input->middleCols(start, n);
    } else {
      state_input_.make(in.topRows(input), s.middleCols(start, n));
    }
    in.bottomRows(config_.latent) = z.middleCols(start, n);
    auto out = decoder_output_.leftCols(n);
    decoder_.predict(out, in, mc_dropout_rng);
    delta_norm_.denormalize(out, out);
    s_next.middleCols(start, n) = s.middleCols(start, n) + out;
  }
}

std::vector<nn::Parameter*> WorldModel::parameters() {
  std::vector<nn::Parameter*> all = encoder_.parameters();
  for (nn::Parameter* p : decoder_.parameters()) all.push_back(p);
  return all;
}

void WorldModel::save(nn::Checkpoint& checkpoint) const {
  checkpoint.metadata["world_model"] = config_;
  encoder_.save(checkpoint, "encoder");
  decoder_.save(checkpoint, "decoder");
  state_input_.save(checkpoint, "state_norm");
  delta_norm_.save(checkpoint, "delta_norm");
}

namespace {
WorldModelConfig saved_config(const nn::Checkpoint& checkpoint) {
  if (!checkpoint.metadata.contains("world_model")) checkpoint.fail("no world model config in the metadata");
  WorldModelConfig saved;
  from_json(checkpoint.metadata.at("world_model"), saved);
  return saved;
}
}  // namespace

WorldModel WorldModel::from_checkpoint(const nn::Checkpoint& checkpoint) {
  WorldModel model(saved_config(checkpoint));
  model.load(checkpoint);
  return model;
}

void WorldModel::load(const nn::Checkpoint& checkpoint) {
  const WorldModelConfig saved = saved_config(checkpoint);
  if (!(saved == config_)) {
    checkpoint.fail(fmt::format("its world model has hidden {} latent {} dropout {} ({} features) but {} {} {} ({}) "
                                "was requested",
                                saved.hidden, saved.latent, saved.dropout, feature_kind_name(saved.features.kind),
                                config_.hidden, config_.latent, config_.dropout,
                                feature_kind_name(config_.features.kind)));
  }
  encoder_.load(checkpoint, "encoder");
  decoder_.load(checkpoint, "decoder");
  state_input_.load(checkpoint, "state_norm");
  delta_norm_ = Normalizer::load(checkpoint, "delta_norm", kStateDim);
}

void WorldModel::save_file(const std::string& path, const nlohmann::json& extra_metadata) const {
  nn::save_model_file(*this, path, kWorldModelKind, extra_metadata);
}

WorldModel WorldModel::load_file(const std::string& path) {
  const nn::Checkpoint checkpoint = nn::load_checkpoint(path, kWorldModelKind, "slgp train-wm");
  return from_checkpoint(checkpoint);
}

}  // namespace slgp::models
