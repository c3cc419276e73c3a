// Demonstration trajectories for the route prototypes (paper §4.1): a
// scripted waypoint controller drives the maze's simulator from a random
// start through each route's doors, one per wall (waypoints jittered in the
// room centres below and above each door, actions noisy); a trajectory's
// position signature is the x of its last upward crossing of each wall (the
// RouteTracker rule: the centre passing the wall's middle line, x
// interpolated); a route's centroid c^r is the mean signature of its
// demonstrations. Ground-truth simulator only; no learned model.
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "slgp/engine/maze.h"
#include "slgp/engine/nn/tensor.h"

namespace slgp::language {

struct DemonstrationConfig {
  int per_route = 20;            // demonstrations per route
  float waypoint_jitter = 0.5f;  // uniform ± jitter of each waypoint's x (cells), inside the door
  float action_noise = 0.15f;    // std of Gaussian noise added to each action before clipping
  int max_steps = 2000;          // per demonstration
};
nlohmann::json to_json(const DemonstrationConfig& config);

struct Demonstration {
  int route = 0;                     // the route the controller was told to take
  int route_taken = -1;          // the route the RouteTracker saw
  std::vector<float> signature;  // x at the last upward crossing of each wall, bottom first (NaN: none)
  int steps = 0;
  std::vector<maze::State> path;
};

// The position signature of a path: x at the last upward crossing of each
// wall's middle line (NaN when the wall was never crossed upward).
std::vector<float> position_signature(const std::vector<maze::State>& path, const maze::Maze& maze);

// per_route demonstrations of every route of the maze; demonstration k draws from Rng::stream(seed, k).
std::vector<Demonstration> make_demonstrations(const DemonstrationConfig& config, uint64_t seed,
                                               const maze::Maze& maze);

struct Prototypes {
  nn::Matrix centroids;    // (walls, routes): column r = c^r, mean signature of route r
  nn::Matrix spread;       // (walls, routes): standard deviation of the signatures per route
  std::vector<int> count;  // demonstrations used per route
  int discarded = 0;       // demonstrations whose route taken differs from the intended one
};
// Throws slgp::Error when a route has no usable demonstration.
Prototypes route_prototypes(const std::vector<Demonstration>& demonstrations, const maze::Maze& maze);
nlohmann::json to_json(const Prototypes& prototypes, const maze::Maze& maze);

}  // namespace slgp::language
