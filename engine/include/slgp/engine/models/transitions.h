// A read-only view of transition data as the models see it: column-major
// (features, n) maps over the dataset's memory, the train/validation split,
// safety labels and episode ids. The data library builds one from a Dataset;
// engine code never depends on the file format.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "slgp/engine/nn/tensor.h"

namespace slgp::models {

using ConstMap = Eigen::Map<const nn::Matrix>;

struct TransitionView {
  const float* state = nullptr;       // (4, count)
  const float* next_state = nullptr;  // (4, count)
  const float* action = nullptr;      // (2, count)
  const uint8_t* safe = nullptr;      // (count) safety label, 1 = safe
  const uint32_t* episode = nullptr;  // (count) episode index
  int64_t count = 0;
  int64_t train_count = 0;  // [0, train_count) train, the rest validation

  int64_t validation_count() const { return count - train_count; }
  ConstMap states() const { return {state, 4, count}; }
  ConstMap next_states() const { return {next_state, 4, count}; }
  ConstMap actions() const { return {action, 2, count}; }
};

}  // namespace slgp::models
