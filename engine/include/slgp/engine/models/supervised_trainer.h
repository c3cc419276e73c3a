// Mini-batch training of an Mlp on fixed (input, target) matrices with MSE or
// class-weighted BCE: the training of the safety classifier and the action
// decoder. Plugs into the epoch loop of training_loop.h; saving is delegated
// to callbacks so each model writes its own checkpoint kind. Each batch is
// split into gradient shards (data_parallel.h): the same network at any thread count.
#pragma once

#include <functional>

#include "slgp/engine/models/training_loop.h"
#include "slgp/engine/nn/adam.h"
#include "slgp/engine/nn/checkpoint.h"
#include "slgp/engine/nn/data_parallel.h"
#include "slgp/engine/nn/mlp.h"

namespace slgp::models {

enum class SupervisedLoss { kMse, kWeightedBce };

struct SupervisedConfig {
  int batch = 256;
  double learning_rate = 1e-3;
  uint64_t seed = 0;             // shuffling; epoch e draws from Rng::stream(seed, e)
  float weight_positive = 1.0f;  // BCE weight of target 1
  float weight_negative = 1.0f;  // BCE weight of target 0
  int threads = 1;               // workers for the gradient shards (data_parallel.h); not in the results
};

class SupervisedTrainer : public Trainable {
 public:
  using SaveFn = std::function<void(const TrainingHistory&, const nn::Adam&)>;

  // Inputs (d_in, n) and targets (d_out, n); the matrices are moved in.
  SupervisedTrainer(nn::Mlp& net, SupervisedLoss loss, const SupervisedConfig& config, nn::Matrix train_inputs,
                    nn::Matrix train_targets, nn::Matrix validation_inputs, nn::Matrix validation_targets,
                    SaveFn save_best, SaveFn save_state);

  double train_epoch(int epoch, const ProgressFn& progress, const CancelToken* cancel) override;
  double validation_loss() override;
  int64_t train_samples() const override { return train_inputs_.cols(); }
  void save_best(const TrainingHistory& history) override { if (save_best_) save_best_(history, adam_); }
  void save_state(const TrainingHistory& history) override { if (save_state_) save_state_(history, adam_); }

  // Restores the optimiser (the caller restores the network) and returns the history.
  TrainingHistory resume(const nn::Checkpoint& state);

 private:
  float loss(nn::MatrixRef grad, const nn::ConstMatrixRef& output, const nn::ConstMatrixRef& target) const;
  // Gradient shard k of the batch of n columns at `start` in order_: fills its replica's gradients, returns
  // its summed loss (nn::ShardLoss).
  double train_shard(int k, int n, uint64_t batch_seed, int64_t start);

  nn::Mlp& net_;
  SupervisedLoss loss_kind_;
  SupervisedConfig config_;
  nn::Matrix train_inputs_, train_targets_, validation_inputs_, validation_targets_;
  SaveFn save_best_, save_state_;
  nn::Adam adam_;
  WorkerPool pool_;
  nn::ShardReplicas replicas_;
  struct Shard {
    nn::Matrix input, target, grad_output;  // (d, shard columns)
  };
  std::vector<Shard> shards_;
  std::vector<int64_t> order_;
  nn::Matrix eval_output_;
};

}  // namespace slgp::models
