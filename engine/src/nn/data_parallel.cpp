#include "slgp/engine/nn/data_parallel.h"

namespace slgp::nn {

ColumnRange shard_columns(int n, int shard) {
  const int base = n / kGradientShards, extra = n % kGradientShards;
  return {shard * base + std::min(shard, extra), base + (shard < extra ? 1 : 0)};
}

ShardReplicas::ShardReplicas(const std::vector<Mlp*>& masters, int max_batch) : masters_(masters) {
  const int shard_batch = max_batch / kGradientShards + 1;
  for (Mlp* m : masters) {
    for (Parameter* p : m->parameters()) master_parameters_.push_back(p);
  }
  replicas_.resize(kGradientShards);
  replica_parameters_.resize(kGradientShards);
  for (int k = 0; k < kGradientShards; ++k) {
    auto& set = replicas_[static_cast<size_t>(k)];
    set.reserve(masters.size());
    for (Mlp* m : masters) {
      set.emplace_back(m->config());
      set.back().reserve(shard_batch);
    }
    for (Mlp& r : set) {
      for (Parameter* p : r.parameters()) replica_parameters_[static_cast<size_t>(k)].push_back(p);
    }
  }
}

void ShardReplicas::pull(int shard) {
  auto& set = replicas_[static_cast<size_t>(shard)];
  for (size_t n = 0; n < set.size(); ++n) set[n].set_training(masters_[n]->training());
  const auto& mine = replica_parameters_[static_cast<size_t>(shard)];
  for (size_t p = 0; p < mine.size(); ++p) {
    mine[p]->value = master_parameters_[p]->value;
    mine[p]->grad.setZero();
  }
}

void ShardReplicas::reduce(WorkerPool& pool) {
  pool.run(static_cast<int64_t>(master_parameters_.size()), [&](int64_t item, int) {
    const auto p = static_cast<size_t>(item);
    Matrix& sum = master_parameters_[p]->grad;
    sum = replica_parameters_[0][p]->grad;
    for (int k = 1; k < kGradientShards; ++k) sum += replica_parameters_[static_cast<size_t>(k)][p]->grad;
    return true;
  });
}

}  // namespace slgp::nn
