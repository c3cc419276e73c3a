#include "slgp/engine/nn/data_parallel.h"

#include <algorithm>
#include <array>
#include <numeric>
#include <stdexcept>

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

void ShardReplicas::reduce_and_step(WorkerPool& pool, Adam& optimiser) {
  if (indexed_ != &optimiser) {
    const std::vector<Parameter*>& optimised = optimiser.parameters();
    if (optimised.size() != master_parameters_.size()) {
      throw std::logic_error("ShardReplicas::reduce_and_step: the optimiser holds other parameters than the masters");
    }
    optimiser_index_.clear();
    for (const Parameter* p : master_parameters_) {
      const auto found = std::find(optimised.begin(), optimised.end(), p);
      if (found == optimised.end()) {
        throw std::logic_error("ShardReplicas::reduce_and_step: a master parameter is not in the optimiser");
      }
      optimiser_index_.push_back(static_cast<size_t>(found - optimised.begin()));
    }
    indexed_ = &optimiser;
  }
  optimiser.begin_step();
  pool.run(static_cast<int64_t>(master_parameters_.size()), [&](int64_t item, int) {
    const auto p = static_cast<size_t>(item);
    Matrix& sum = master_parameters_[p]->grad;
    sum = replica_parameters_[0][p]->grad;
    for (int k = 1; k < kGradientShards; ++k) sum += replica_parameters_[static_cast<size_t>(k)][p]->grad;
    optimiser.update(optimiser_index_[p]);
    return true;
  });
}

double data_parallel_epoch(int64_t n, int batch, Rng& rng, std::vector<int64_t>& order, WorkerPool& pool,
                           ShardReplicas& replicas, Adam& optimiser, const ShardLoss& shard_loss,
                           const ProgressFn& progress, const CancelToken* cancel) {
  order.resize(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  for (int64_t i = n - 1; i > 0; --i) {
    std::swap(order[static_cast<size_t>(i)], order[rng.uniform_int(static_cast<uint64_t>(i + 1))]);
  }
  std::array<double, kGradientShards> losses{};
  double loss_sum = 0;
  int64_t batches = 0;
  for (int64_t start = 0; start < n; start += batch) {
    if (cancel && cancel->cancelled()) throw Cancelled("training interrupted");
    const int size = static_cast<int>(std::min<int64_t>(batch, n - start));
    const uint64_t batch_seed = rng.next_u64();
    pool.run(kGradientShards, [&](int64_t shard, int) {
      losses[static_cast<size_t>(shard)] = shard_loss(static_cast<int>(shard), size, batch_seed, start);
      return true;
    });
    replicas.reduce_and_step(pool, optimiser);
    for (double l : losses) loss_sum += l;
    if (progress && (++batches % 64 == 0)) progress(start + size, n);
  }
  if (progress) progress(n, n);
  return loss_sum / static_cast<double>(n);
}

}  // namespace slgp::nn
