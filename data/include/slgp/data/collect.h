// Random-policy data collection on a maze (the bundled ColorDoor unless
// given one; the dataset records which): episodes reset at
// uniformly random free positions (anywhere in the maze, doors included) with
// uniformly random velocities up to top speed, then follow temporally
// correlated random actions (a clipped AR(1) process). Episode e draws only
// from Rng::stream(seed, e), so the data are the same at any thread count.
#pragma once

#include "slgp/data/dataset.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/progress.h"

namespace slgp::data {

Dataset collect(const maze::Maze& maze, const CollectConfig& config, const ProgressFn& progress = {},
                const CancelToken* cancel = nullptr);
// On the bundled ColorDoor.
Dataset collect(const CollectConfig& config, const ProgressFn& progress = {}, const CancelToken* cancel = nullptr);

}  // namespace slgp::data
