#include "slgp/engine/models/train_world_model.h"

#include "slgp/engine/models/model_map.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/nn/checkpoint.h"
#include "slgp/engine/nn/losses.h"

namespace slgp::models {

nlohmann::json to_json(const WorldModelTrainConfig& c) {
  return {{"epochs", c.epochs},         {"batch", c.batch},         {"learning_rate", c.learning_rate},
          {"kl_weight", c.kl_weight},   {"patience", c.patience},   {"seed", c.seed}};
}

namespace {

void validate(const WorldModelTrainConfig& c, const TransitionView& data) {
  if (c.epochs <= 0) throw Error(fmt::format("--epochs must be positive (got {})", c.epochs));
  if (c.batch <= 0) throw Error(fmt::format("--batch must be positive (got {})", c.batch));
  if (!(c.learning_rate > 0)) throw Error(fmt::format("--lr must be positive (got {})", c.learning_rate));
  if (!(c.kl_weight >= 0)) throw Error(fmt::format("--kl-weight must be >= 0 (got {})", c.kl_weight));
  if (c.patience <= 0) throw Error(fmt::format("--patience must be positive (got {})", c.patience));
  if (data.train_count <= 0 || data.validation_count() <= 0) {
    throw Error(fmt::format("the dataset needs training and validation transitions (has {} and {})",
                            data.train_count, data.validation_count()));
  }
}

}  // namespace

WorldModelTrainer::WorldModelTrainer(WorldModel& model, const TransitionView& data,
                                     const WorldModelTrainConfig& config, std::string best_path,
                                     std::string state_path, nlohmann::json provenance)
    : model_(model),
      data_(data),
      config_(config),
      best_path_(std::move(best_path)),
      state_path_(std::move(state_path)),
      provenance_(std::move(provenance)),
      adam_(model.parameters(), nn::AdamConfig{.learning_rate = config.learning_rate}),
      pool_(std::clamp(config.threads, 1, nn::kGradientShards)) {
  validate(config, data);
  const int latent = model.latent();
  const int b = config.batch;
  const int input = model.state_input().dim();
  inputs_.resize(input + kStateDim, data.count);
  inputs_.topRows(input) = model_.state_input().make_for(data, 0, data.count);
  inputs_.bottomRows(kStateDim) = data.next_states() - data.states();
  model_.delta_normalizer().normalize(inputs_.bottomRows(kStateDim), inputs_.bottomRows(kStateDim));
  model_.encoder().reserve(b);
  model_.decoder().reserve(b);
  model_.reserve(b);
  replicas_ = nn::ShardReplicas({&model_.encoder(), &model_.decoder()}, b);
  const int sb = b / nn::kGradientShards + 1;
  shards_.resize(nn::kGradientShards);
  for (Shard& s : shards_) {
    s.input.resize(input + kStateDim, sb);
    s.noise.resize(latent, sb);
    s.latent_std.resize(latent, sb);
    s.decoder_input.resize(input + latent, sb);
    s.grad_prediction.resize(kStateDim, sb);
    s.grad_decoder_input.resize(input + latent, sb);
    s.grad_mean.resize(latent, sb);
    s.grad_logvar.resize(latent, sb);
    s.grad_encoded.resize(2 * latent, sb);
  }
  validation_.resize(static_cast<size_t>(pool_.size()));
  for (ValidationBuffers& v : validation_) {
    v.decoder_input.resize(input + latent, b);
    v.encoder_output.resize(2 * latent, b);
    v.decoder_output.resize(kStateDim, b);
  }
}

double WorldModelTrainer::train_shard(int shard, int n, uint64_t batch_seed, int64_t batch_start) {
  const nn::ColumnRange cols = nn::shard_columns(n, shard);
  if (cols.count == 0) return 0.0;
  const int m = cols.count;
  const int latent = model_.latent();
  const float beta = config_.kl_weight;
  // Each shard's loss is its mean over m columns; weighting by m / n makes the
  // summed gradients those of the mean over the whole batch.
  const float weight = static_cast<float>(m) / static_cast<float>(n);
  Shard& s = shards_[static_cast<size_t>(shard)];
  replicas_.pull(shard);
  nn::Mlp& encoder = replicas_.replica(shard, 0);
  nn::Mlp& decoder = replicas_.replica(shard, 1);
  Rng rng = Rng::stream(batch_seed, static_cast<uint64_t>(shard));

  const int input = model_.state_input().dim();
  auto x = s.input.leftCols(m);  // (input + 4, m): state input, normalised delta
  for (int k = 0; k < m; ++k) x.col(k) = inputs_.col(order_[static_cast<size_t>(batch_start + cols.begin + k)]);
  nn::ConstMatrixRef encoded = encoder.forward(x, &rng);  // (2 latent, m)
  const auto mean = encoded.topRows(latent);
  const auto logvar = encoded.bottomRows(latent);

  auto noise = s.noise.leftCols(m);
  for (Eigen::Index c = 0; c < m; ++c)
    for (int r = 0; r < latent; ++r) noise(r, c) = rng.normal();
  auto latent_std = s.latent_std.leftCols(m);
  latent_std = (0.5f * logvar.array()).exp();
  auto decoder_input = s.decoder_input.leftCols(m);
  decoder_input.topRows(input) = x.topRows(input);
  decoder_input.bottomRows(latent) = mean + latent_std.cwiseProduct(noise);

  nn::ConstMatrixRef prediction = decoder.forward(decoder_input, &rng);  // (4, m)
  auto grad_prediction = s.grad_prediction.leftCols(m);
  const float reconstruction = nn::mse_loss(grad_prediction, prediction, x.bottomRows(kStateDim));
  auto grad_mean = s.grad_mean.leftCols(m);
  auto grad_logvar = s.grad_logvar.leftCols(m);
  const float kl = nn::gaussian_kl_loss(grad_mean, grad_logvar, mean, logvar);
  grad_prediction *= weight;
  grad_mean *= weight;
  grad_logvar *= weight;

  auto grad_decoder_input = s.grad_decoder_input.leftCols(m);
  decoder.backward(grad_decoder_input, grad_prediction);
  const auto grad_z = grad_decoder_input.bottomRows(latent);
  auto grad_encoded = s.grad_encoded.leftCols(m);
  grad_encoded.topRows(latent) = grad_z + beta * grad_mean;
  grad_encoded.bottomRows(latent) =
      (grad_z.array() * noise.array() * latent_std.array() * 0.5f + beta * grad_logvar.array()).matrix();
  encoder.backward(grad_encoded);
  return (static_cast<double>(reconstruction) + beta * static_cast<double>(kl)) * m;
}

double WorldModelTrainer::train_epoch(int epoch, const ProgressFn& progress, const CancelToken* cancel) {
  model_.encoder().set_training(true);
  model_.decoder().set_training(true);
  Rng rng = Rng::stream(config_.seed, static_cast<uint64_t>(epoch));
  return nn::data_parallel_epoch(
      data_.train_count, config_.batch, rng, order_, pool_, replicas_, adam_,
      [&](int shard, int n, uint64_t batch_seed, int64_t start) { return train_shard(shard, n, batch_seed, start); },
      progress, cancel);
}

double WorldModelTrainer::validation_loss() {
  const int latent = model_.latent();
  const int input = model_.state_input().dim();
  const int64_t begin = data_.train_count, end = data_.count;
  const int64_t batches = (end - begin + config_.batch - 1) / config_.batch;
  // Batch k's sums on whichever worker is free, each worker with its own
  // replica of the networks and buffers; the sums then added in batch order,
  // so the loss is the same at any thread count.
  std::vector<double> reconstruction(static_cast<size_t>(batches)), kl(static_cast<size_t>(batches));
  for (int worker = 0; worker < pool_.size(); ++worker) replicas_.pull(worker);
  pool_.run(batches, [&](int64_t batch, int worker) {
    const int64_t start = begin + batch * config_.batch;
    const int n = static_cast<int>(std::min<int64_t>(config_.batch, end - start));
    ValidationBuffers& buffers = validation_[static_cast<size_t>(worker)];
    const auto x = inputs_.middleCols(start, n);
    auto encoded = buffers.encoder_output.leftCols(n);
    replicas_.replica(worker, 0).predict(encoded, x);
    auto decoder_input = buffers.decoder_input.leftCols(n);
    decoder_input.topRows(input) = x.topRows(input);
    decoder_input.bottomRows(latent) = encoded.topRows(latent);
    auto prediction = buffers.decoder_output.leftCols(n);
    replicas_.replica(worker, 1).predict(prediction, decoder_input);
    reconstruction[static_cast<size_t>(batch)] = (prediction - x.bottomRows(kStateDim)).cwiseAbs2().cast<double>().sum();
    const auto mean = encoded.topRows(latent).array();
    const auto logvar = encoded.bottomRows(latent).array();
    kl[static_cast<size_t>(batch)] = (-0.5f * (1.0f + logvar - mean.square() - logvar.exp())).cast<double>().sum();
    return true;
  });
  double reconstruction_sum = 0, kl_sum = 0;
  for (size_t k = 0; k < reconstruction.size(); ++k) {
    reconstruction_sum += reconstruction[k];
    kl_sum += kl[k];
  }
  const double count = static_cast<double>(end - begin);
  return reconstruction_sum / (count * kStateDim) + config_.kl_weight * kl_sum / count;
}

void WorldModelTrainer::save_best(const TrainingHistory& history) {
  if (best_path_.empty()) return;
  nlohmann::json metadata = {{"training", to_json(config_)},
                             {"best_epoch", history.best_epoch},
                             {"best_validation_loss", history.best_validation_loss},
                             {"data", provenance_}};
  model_.save_file(best_path_, metadata);
}

void WorldModelTrainer::save_state(const TrainingHistory& history) {
  if (state_path_.empty()) return;
  nn::Checkpoint checkpoint;
  checkpoint.kind = kWorldModelTrainingKind;
  checkpoint.metadata = {{"training", to_json(config_)}, {"history", to_json(history)}, {"data", provenance_}};
  model_.save(checkpoint);
  adam_.save(checkpoint, "adam");
  nn::save_checkpoint(state_path_, checkpoint);
}

TrainingHistory WorldModelTrainer::resume(const std::string& state_path) {
  const nn::Checkpoint checkpoint = nn::load_checkpoint(state_path, kWorldModelTrainingKind, "slgp train-wm");
  WorldModelConfig saved;
  from_json(checkpoint.metadata.at("world_model"), saved);
  if (!(saved == model_.config())) {
    checkpoint.fail("its world model has another configuration (hidden/latent/dropout) than requested; "
                    "drop --resume to start afresh");
  }
  if (!same_data(checkpoint.metadata.value("data", nlohmann::json()), provenance_)) {
    checkpoint.fail("it was trained on another dataset; drop --resume to start afresh");
  }
  model_.load(checkpoint);
  adam_.load(checkpoint, "adam");
  return history_from_json(checkpoint.metadata.at("history"));
}

nlohmann::json to_json(const WorldModelMetrics& m) {
  return {{"one_step_mse", m.one_step_mse},
          {"one_step_rmse", m.one_step_rmse},
          {"one_step_mse_per_dim", {{"x", m.one_step_mse_per_dim[0]},
                                    {"y", m.one_step_mse_per_dim[1]},
                                    {"vx", m.one_step_mse_per_dim[2]},
                                    {"vy", m.one_step_mse_per_dim[3]}}},
          {"rollout_horizon", m.horizon},
          {"rollout_windows", m.rollout_windows},
          {"rollout_mse", m.rollout_mse},
          {"rollout_position_error", m.rollout_position_error}};
}

std::vector<int64_t> validation_windows(const TransitionView& data, int horizon) {
  std::vector<int64_t> starts;
  int64_t t = data.train_count;
  while (t + horizon <= data.count) {
    // Transitions t .. t + horizon - 1 must share an episode.
    if (data.episode[t] == data.episode[t + horizon - 1]) {
      starts.push_back(t);
      t += horizon;
      continue;
    }
    const uint32_t episode = data.episode[t];
    while (t < data.count && data.episode[t] == episode) ++t;
  }
  return starts;
}

WorldModelMetrics evaluate_world_model(WorldModel& model, const TransitionView& data, int horizon) {
  WorldModelMetrics m;
  m.horizon = horizon;
  const std::vector<int64_t> windows = validation_windows(data, horizon);
  m.rollout_windows = static_cast<int>(windows.size());
  // Sums over the validation split, each part on its own map; then means.
  Eigen::Array4d squared = Eigen::Array4d::Zero();
  std::vector<double> rollout_squared(windows.empty() ? 0 : static_cast<size_t>(horizon), 0.0);
  std::vector<double> rollout_position(rollout_squared.size(), 0.0);
  for_each_map_range(data, data.train_count, data.count, [&](int64_t begin, int64_t end, const maze::Maze* maze) {
    if (maze != nullptr) model.bind(*maze);
    const Eigen::Index n = end - begin;
    const auto s = data.states().middleCols(begin, n);
    const auto s_next = data.next_states().middleCols(begin, n);
    nn::Matrix z(model.latent(), n), predicted(kStateDim, n);
    model.encode_mean(z, s, s_next);
    model.predict_next(predicted, s, z);
    squared += (predicted - s_next).cast<double>().array().square().rowwise().sum();

    // The windows that start in this part (a window lies in one episode, so on one map).
    std::vector<int64_t> here;
    for (const int64_t w : windows) {
      if (w >= begin && w < end) here.push_back(w);
    }
    if (here.empty()) return;
    const auto w = static_cast<Eigen::Index>(here.size());
    nn::Matrix state(kStateDim, w), next(kStateDim, w), recorded(kStateDim, w), recorded_next(kStateDim, w),
        latent(model.latent(), w);
    for (Eigen::Index k = 0; k < w; ++k) state.col(k) = data.states().col(here[k]);
    for (int step = 0; step < horizon; ++step) {
      for (Eigen::Index k = 0; k < w; ++k) {
        recorded.col(k) = data.states().col(here[k] + step);
        recorded_next.col(k) = data.next_states().col(here[k] + step);
      }
      model.encode_mean(latent, recorded, recorded_next);
      model.predict_next(next, state, latent);
      state = next;
      const Eigen::ArrayXXd diff = (state - recorded_next).cast<double>().array();
      rollout_squared[static_cast<size_t>(step)] += diff.square().sum();
      rollout_position[static_cast<size_t>(step)] += diff.topRows(2).square().colwise().sum().sqrt().sum();
    }
  });
  const double n = static_cast<double>(data.count - data.train_count);
  m.one_step_mse = squared.sum() / (n * kStateDim);
  m.one_step_rmse = std::sqrt(m.one_step_mse);
  for (int d = 0; d < kStateDim; ++d) m.one_step_mse_per_dim[d] = squared[d] / n;
  for (size_t step = 0; step < rollout_squared.size(); ++step) {
    m.rollout_mse.push_back(rollout_squared[step] / (static_cast<double>(windows.size()) * kStateDim));
    m.rollout_position_error.push_back(rollout_position[step] / static_cast<double>(windows.size()));
  }
  return m;
}

}  // namespace slgp::models
