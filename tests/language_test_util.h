// What the language tests share: a small aligner training (a few epochs and
// draws, one validation and one held-out draw, seed 5) for tests that need a
// trained aligner fast.
#pragma once

#include "slgp/engine/language/aligner.h"

namespace slgp::test {

inline language::AlignerTrainConfig small_aligner_training(int epochs, int train_draws, int demonstrations_per_route) {
  language::AlignerTrainConfig train;
  train.epochs = epochs;
  train.patience = epochs;  // no early stop in so few epochs
  train.train_draws = train_draws;
  train.validation_draws = 1;
  train.heldout_draws = 1;
  train.negatives_per_kind = 2;
  train.demonstrations.per_route = demonstrations_per_route;
  train.seed = 5;
  return train;
}

}  // namespace slgp::test
