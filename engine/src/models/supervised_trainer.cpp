#include "slgp/engine/models/supervised_trainer.h"

#include <algorithm>
#include <numeric>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/nn/losses.h"

namespace slgp::models {

SupervisedTrainer::SupervisedTrainer(nn::Mlp& net, SupervisedLoss loss, const SupervisedConfig& config,
                                     nn::Matrix train_inputs, nn::Matrix train_targets,
                                     nn::Matrix validation_inputs, nn::Matrix validation_targets,
                                     SaveFn save_best, SaveFn save_state)
    : net_(net),
      loss_kind_(loss),
      config_(config),
      train_inputs_(std::move(train_inputs)),
      train_targets_(std::move(train_targets)),
      validation_inputs_(std::move(validation_inputs)),
      validation_targets_(std::move(validation_targets)),
      save_best_(std::move(save_best)),
      save_state_(std::move(save_state)),
      adam_(net.parameters(), nn::AdamConfig{.learning_rate = config.learning_rate}),
      pool_(std::clamp(config.threads, 1, nn::kGradientShards)) {
  if (config.batch <= 0) throw Error(fmt::format("--batch must be positive (got {})", config.batch));
  if (train_inputs_.cols() == 0 || validation_inputs_.cols() == 0) {
    throw Error(fmt::format("training needs training and validation samples (has {} and {})",
                            train_inputs_.cols(), validation_inputs_.cols()));
  }
  net_.reserve(config.batch);
  replicas_ = nn::ShardReplicas({&net_}, config.batch);
  const int sb = config.batch / nn::kGradientShards + 1;
  shards_.resize(nn::kGradientShards);
  for (Shard& s : shards_) {
    s.input.resize(train_inputs_.rows(), sb);
    s.target.resize(train_targets_.rows(), sb);
    s.grad_output.resize(train_targets_.rows(), sb);
  }
  eval_output_.resize(train_targets_.rows(), validation_inputs_.cols());
}

float SupervisedTrainer::loss(nn::MatrixRef grad, const nn::ConstMatrixRef& output,
                              const nn::ConstMatrixRef& target) const {
  if (loss_kind_ == SupervisedLoss::kMse) return nn::mse_loss(grad, output, target);
  return nn::weighted_bce_with_logits_loss(grad, output, target, config_.weight_positive, config_.weight_negative);
}

double SupervisedTrainer::train_shard(int k, int n, uint64_t batch_seed, int64_t start) {
  const nn::ColumnRange cols = nn::shard_columns(n, k);
  if (cols.count == 0) return 0;
  Shard& s = shards_[static_cast<size_t>(k)];
  const int m = cols.count;
  replicas_.pull(k);
  nn::Mlp& replica = replicas_.replica(k, 0);
  for (int c = 0; c < m; ++c) {
    const int64_t i = order_[static_cast<size_t>(start + cols.begin + c)];
    s.input.col(c) = train_inputs_.col(i);
    s.target.col(c) = train_targets_.col(i);
  }
  Rng shard_rng = Rng::stream(batch_seed, static_cast<uint64_t>(k));
  nn::ConstMatrixRef output = replica.forward(s.input.leftCols(m), &shard_rng);
  auto grad = s.grad_output.leftCols(m);
  const double loss_sum = static_cast<double>(loss(grad, output, s.target.leftCols(m))) * m;
  grad *= static_cast<float>(m) / static_cast<float>(n);  // the batch mean's gradient, summed over shards
  replica.backward(grad);
  return loss_sum;
}

double SupervisedTrainer::train_epoch(int epoch, const ProgressFn& progress, const CancelToken* cancel) {
  net_.set_training(true);
  Rng rng = Rng::stream(config_.seed, static_cast<uint64_t>(epoch));
  return nn::data_parallel_epoch(
      train_inputs_.cols(), config_.batch, rng, order_, pool_, replicas_, adam_,
      [&](int shard, int n, uint64_t batch_seed, int64_t start) { return train_shard(shard, n, batch_seed, start); },
      progress, cancel);
}

double SupervisedTrainer::validation_loss() {
  // The predictions in batches on whichever worker is free, each on its own
  // replica (a column's prediction does not depend on its neighbours), then
  // the loss over all of them in one call, as on one thread.
  const int64_t n = validation_inputs_.cols();
  for (int worker = 0; worker < pool_.size(); ++worker) replicas_.pull(worker);
  pool_.run((n + config_.batch - 1) / config_.batch, [&](int64_t batch, int worker) {
    const int64_t start = batch * config_.batch;
    const int64_t columns = std::min<int64_t>(config_.batch, n - start);
    replicas_.replica(worker, 0).predict(eval_output_.middleCols(start, columns),
                                         validation_inputs_.middleCols(start, columns));
    return true;
  });
  nn::Matrix grad(eval_output_.rows(), eval_output_.cols());
  return loss(grad, eval_output_, validation_targets_);
}

TrainingHistory SupervisedTrainer::resume(const nn::Checkpoint& state) {
  adam_.load(state, "adam");
  return history_from_json(state.metadata.at("history"));
}

}  // namespace slgp::models
