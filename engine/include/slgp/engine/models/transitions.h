// A read-only view of transition data as the models see it: column-major
// (features, n) maps over the dataset's memory, the train/validation split,
// safety labels, episode ids and the map of every transition. The data
// library builds one from a Dataset; engine code never depends on the file
// format.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "slgp/engine/maze.h"
#include "slgp/engine/nn/tensor.h"

namespace slgp::models {

using ConstMap = Eigen::Map<const nn::Matrix>;

// Transitions [begin, end) were collected on `maze` (owned by the caller).
struct MapRange {
  int64_t begin = 0, end = 0;
  const maze::Maze* maze = nullptr;
};

struct TransitionView {
  const float* state = nullptr;       // (4, count)
  const float* next_state = nullptr;  // (4, count)
  const float* action = nullptr;      // (2, count)
  const uint8_t* safe = nullptr;      // (count) safety label, 1 = safe
  const uint32_t* episode = nullptr;  // (count) episode index
  int64_t count = 0;
  int64_t train_count = 0;  // [0, train_count) train, the rest validation
  // The map of every transition, in order, covering [0, count); empty when
  // the caller does not know them (then only models that read the absolute
  // state can train on the data).
  std::vector<MapRange> maps;

  int64_t validation_count() const { return count - train_count; }
  ConstMap states() const { return {state, 4, count}; }
  ConstMap next_states() const { return {next_state, 4, count}; }
  ConstMap actions() const { return {action, 2, count}; }
};

// Calls fn(begin, end, maze) for each part of [begin, end) on one map, in
// order; maze is null where the view records no maps.
template <typename Fn>
void for_each_map_range(const TransitionView& data, int64_t begin, int64_t end, const Fn& fn) {
  if (data.maps.empty()) {
    if (begin < end) fn(begin, end, static_cast<const maze::Maze*>(nullptr));
    return;
  }
  for (const MapRange& r : data.maps) {
    const int64_t b = std::max(begin, r.begin), e = std::min(end, r.end);
    if (b < e) fn(b, e, r.maze);
  }
}

}  // namespace slgp::models
