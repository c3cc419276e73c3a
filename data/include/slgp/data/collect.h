// Random-policy data collection on a maze (the bundled ColorDoor unless
// given one; the dataset records which): episodes reset at
// uniformly random free positions (anywhere in the maze, doors included) with
// uniformly random velocities up to top speed, then follow temporally
// correlated random actions (a clipped AR(1) process). Episode e draws only
// from Rng::stream(seed, e), so the data are the same at any thread count.
#pragma once

#include <vector>

#include "slgp/data/dataset.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/progress.h"

namespace slgp::data {

Dataset collect(const maze::Maze& maze, const CollectConfig& config, const ProgressFn& progress = {},
                const CancelToken* cancel = nullptr);
// Data over many maps (issue 31: models that read any map): config.transitions
// shared evenly among `maps` (the first get one more where it does not
// divide), map k collected as collect() with a seed drawn from
// Rng::stream(config.seed, k); each map's validation episodes are its last.
// The dataset records every map's text. Throws slgp::Error for no maps, or
// fewer transitions than two episodes a map.
Dataset collect_many(const std::vector<maze::Maze>& maps, const CollectConfig& config, const ProgressFn& progress = {},
                     const CancelToken* cancel = nullptr);
// On the bundled ColorDoor.
Dataset collect(const CollectConfig& config, const ProgressFn& progress = {}, const CancelToken* cancel = nullptr);

}  // namespace slgp::data
