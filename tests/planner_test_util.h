// Shared by the planner tests: untrained models of the right shapes, for
// planners whose rollout never calls them (synthetic planners, the simulator
// oracle and the reference) and that need them only to size their buffers.
#pragma once

#include "slgp/engine/planner/planning_models.h"

namespace slgp::planner::test {

inline PlanningModels tiny_models() {
  PlanningModels m;
  m.world_model = models::WorldModel({.hidden = 8, .latent = 2, .dropout = 0.0f});
  models::Normalizer norm{nn::Matrix::Zero(4, 1), nn::Matrix::Ones(4, 1)};
  m.classifier = models::SafetyClassifier(models::StateLatentNetwork(2, 8, 1, norm));
  m.action_decoder = models::ActionDecoder(models::StateLatentNetwork(2, 8, 2, norm));
  return m;
}

}  // namespace slgp::planner::test
