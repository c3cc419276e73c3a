// Shared by the planner tests: untrained models of the right shapes, for
// planners whose rollout never calls them (synthetic planners, the simulator
// oracle and the reference) and that need them only to size their buffers.
#pragma once

#include "slgp/engine/planner/episode.h"
#include "slgp/engine/planner/planning_models.h"

namespace slgp::planner::test {

inline PlanningModels tiny_models() {
  PlanningModels m;
  m.world_model = models::WorldModel({.hidden = 8, .latent = 2, .dropout = 0.0f, .features = {}});
  const models::StateInput input;  // the absolute state, not normalised
  m.classifier = models::SafetyClassifier(models::StateLatentNetwork(2, 8, 1, input));
  m.action_decoder = models::ActionDecoder(models::StateLatentNetwork(2, 8, 2, input));
  return m;
}

// An episode from rest at (x, y) to the goal (goal_x, goal_y).
inline EpisodeSpec episode_from(float x, float y, float goal_x, float goal_y) {
  EpisodeSpec spec;
  spec.start = {x, y, 0.0f, 0.0f};
  spec.goal_x = goal_x;
  spec.goal_y = goal_y;
  return spec;
}

}  // namespace slgp::planner::test
