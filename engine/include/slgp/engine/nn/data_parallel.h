// Data-parallel training steps whose result does not depend on the thread
// count. A batch is cut into kGradientShards fixed column ranges; shard k runs
// forward and backward on its own replica of the networks (its own
// activations and gradients, its own random stream), and the shard gradients
// are summed in shard order into the master networks, which the optimiser
// then steps. One thread or four, the same shards are summed in the same order.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "slgp/engine/nn/adam.h"
#include "slgp/engine/nn/mlp.h"
#include "slgp/engine/parallel.h"
#include "slgp/engine/progress.h"
#include "slgp/engine/rng.h"

namespace slgp::nn {

// Shards per batch: enough for four cores; on two, each thread takes two.
inline constexpr int kGradientShards = 4;

struct ColumnRange {
  int begin = 0, count = 0;
};
// The columns of shard `shard` in a batch of n (sizes differ by at most one).
ColumnRange shard_columns(int n, int shard);

// kGradientShards replicas of a list of master networks.
class ShardReplicas {
 public:
  ShardReplicas() = default;
  // Copies of each master, reserved for batches of max_batch / kGradientShards + 1 columns.
  ShardReplicas(const std::vector<Mlp*>& masters, int max_batch);

  Mlp& replica(int shard, int network) { return replicas_[static_cast<size_t>(shard)][static_cast<size_t>(network)]; }
  // Before a shard's step: its replicas take the masters' parameters and
  // training mode, with zero gradients.
  void pull(int shard);
  // After every shard's step: each master gradient becomes the sum of the
  // replicas' gradients in shard order, and the optimiser (which must hold
  // exactly the masters' parameters) updates it, one parameter at a time
  // spread over `pool`: the same numbers as reducing all and then stepping.
  void reduce_and_step(WorkerPool& pool, Adam& optimiser);

 private:
  std::vector<Mlp*> masters_;
  std::vector<std::vector<Mlp>> replicas_;            // [shard][network]
  std::vector<Parameter*> master_parameters_;
  std::vector<std::vector<Parameter*>> replica_parameters_;  // [shard], in master order
  const Adam* indexed_ = nullptr;        // the optimiser optimiser_index_ was made for
  std::vector<size_t> optimiser_index_;  // [master parameter]: its index in that optimiser
};

// The loss of one gradient shard of a batch: fills that shard's replica
// gradients for columns `shard_columns(batch_size, shard)` of the batch that
// starts at `start` in the shuffled order, and returns its summed loss.
using ShardLoss = std::function<double(int shard, int batch_size, uint64_t batch_seed, int64_t start)>;

// One epoch of data-parallel minibatch training over `n` columns: a
// Fisher–Yates shuffle into `order` from `rng`, then per batch of at most
// `batch` columns the shards' losses (in parallel on `pool`), the replicas'
// gradients summed into the masters, and one optimiser step. Returns the
// mean loss per column; the shard sum runs in shard order, so the result does
// not depend on the thread count. Throws Cancelled when `cancel` is set.
double data_parallel_epoch(int64_t n, int batch, Rng& rng, std::vector<int64_t>& order, WorkerPool& pool,
                           ShardReplicas& replicas, Adam& optimiser, const ShardLoss& shard_loss,
                           const ProgressFn& progress, const CancelToken* cancel);

}  // namespace slgp::nn
