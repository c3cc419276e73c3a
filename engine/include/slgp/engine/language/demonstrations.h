// Demonstration trajectories for the route prototypes (paper §4.1): a
// scripted waypoint controller drives the simulator from a random start
// through each route's two doors (waypoints jittered, actions noisy); a
// trajectory's position signature is the x of its last upward crossing of
// wall A and of wall B (the RouteTracker rule: the centre passing the wall's
// middle line, x interpolated); a route's centroid c^r is the mean signature
// of its demonstrations. Ground-truth simulator only; no learned model.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "slgp/engine/colordoor.h"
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
  int route_taken = -1;              // the route the RouteTracker saw
  std::array<float, 2> signature{};  // x at the last upward crossing of wall A, of wall B (NaN: none)
  int steps = 0;
  std::vector<colordoor::State> path;
};

// The position signature of a path: x at the last upward crossing of each
// wall's middle line (NaN when the wall was never crossed upward).
std::array<float, 2> position_signature(const std::vector<colordoor::State>& path);

// per_route demonstrations of every route; demonstration k draws from Rng::stream(seed, k).
std::vector<Demonstration> make_demonstrations(const DemonstrationConfig& config, uint64_t seed);

struct Prototypes {
  nn::Matrix centroids;                            // (2, 9): column r = c^r, mean signature of route r
  nn::Matrix spread;                               // (2, 9): standard deviation of the signatures per route
  std::array<int, colordoor::kNumRoutes> count{};  // demonstrations used per route
  int discarded = 0;                               // demonstrations whose route taken differs from the intended one
};
// Throws slgp::Error when a route has no usable demonstration.
Prototypes route_prototypes(const std::vector<Demonstration>& demonstrations);
nlohmann::json to_json(const Prototypes& prototypes);

}  // namespace slgp::language
