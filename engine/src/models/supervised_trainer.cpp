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

double SupervisedTrainer::train_epoch(int epoch, const ProgressFn& progress, const CancelToken* cancel) {
  net_.set_training(true);
  Rng rng = Rng::stream(config_.seed, static_cast<uint64_t>(epoch));
  const int64_t n_train = train_inputs_.cols();
  order_.resize(static_cast<size_t>(n_train));
  std::iota(order_.begin(), order_.end(), 0);
  for (int64_t i = n_train - 1; i > 0; --i) {
    std::swap(order_[static_cast<size_t>(i)], order_[rng.uniform_int(static_cast<uint64_t>(i + 1))]);
  }
  double loss_sum = 0;
  int64_t batches = 0;
  for (int64_t start = 0; start < n_train; start += config_.batch) {
    if (cancel && cancel->cancelled()) throw Cancelled("training interrupted");
    const int n = static_cast<int>(std::min<int64_t>(config_.batch, n_train - start));
    const uint64_t batch_seed = rng.next_u64();
    pool_.run(nn::kGradientShards, [&](int64_t k, int) {
      const nn::ColumnRange cols = nn::shard_columns(n, static_cast<int>(k));
      Shard& s = shards_[static_cast<size_t>(k)];
      s.loss = 0;
      if (cols.count == 0) return true;
      const int m = cols.count;
      replicas_.pull(static_cast<int>(k));
      nn::Mlp& replica = replicas_.replica(static_cast<int>(k), 0);
      for (int c = 0; c < m; ++c) {
        const int64_t i = order_[static_cast<size_t>(start + cols.begin + c)];
        s.input.col(c) = train_inputs_.col(i);
        s.target.col(c) = train_targets_.col(i);
      }
      Rng shard_rng = Rng::stream(batch_seed, static_cast<uint64_t>(k));
      nn::ConstMatrixRef output = replica.forward(s.input.leftCols(m), &shard_rng);
      auto grad = s.grad_output.leftCols(m);
      s.loss = static_cast<double>(loss(grad, output, s.target.leftCols(m))) * m;
      grad *= static_cast<float>(m) / static_cast<float>(n);  // the batch mean's gradient, summed over shards
      replica.backward(grad);
      return true;
    });
    replicas_.reduce(pool_);
    adam_.step();
    for (const Shard& s : shards_) loss_sum += s.loss;
    if (progress && (++batches % 64 == 0)) progress(start + n, n_train);
  }
  if (progress) progress(n_train, n_train);
  return loss_sum / static_cast<double>(n_train);
}

double SupervisedTrainer::validation_loss() {
  net_.predict(eval_output_, validation_inputs_);
  nn::Matrix grad(eval_output_.rows(), eval_output_.cols());
  return loss(grad, eval_output_, validation_targets_);
}

TrainingHistory SupervisedTrainer::resume(const nn::Checkpoint& state) {
  adam_.load(state, "adam");
  return history_from_json(state.metadata.at("history"));
}

}  // namespace slgp::models
