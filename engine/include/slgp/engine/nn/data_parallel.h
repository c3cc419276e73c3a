// Data-parallel training steps whose result does not depend on the thread
// count. A batch is cut into kGradientShards fixed column ranges; shard k runs
// forward and backward on its own replica of the networks (its own
// activations and gradients, its own random stream), and the shard gradients
// are summed in shard order into the master networks, which the optimiser
// then steps. One thread or four, the same shards are summed in the same order.
#pragma once

#include <vector>

#include "slgp/engine/nn/mlp.h"
#include "slgp/engine/parallel.h"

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
  // replicas' gradients in shard order (parameters spread over `pool`).
  void reduce(WorkerPool& pool);

 private:
  std::vector<Mlp*> masters_;
  std::vector<std::vector<Mlp>> replicas_;            // [shard][network]
  std::vector<Parameter*> master_parameters_;
  std::vector<std::vector<Parameter*>> replica_parameters_;  // [shard], in master order
};

}  // namespace slgp::nn
