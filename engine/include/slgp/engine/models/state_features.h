// What a model sees of the agent's state (issue 31). The paper's per-map
// models read the absolute state (x, y, vx, vy) of one map. Egocentric
// features describe what the agent can see instead — its velocity, where it
// is inside its cell, and how far it can go along fixed directions before
// its centre meets a wall cell (capped) — so the same weights can read any
// valid map. In a rollout they are recomputed from the map at every
// predicted state.
#pragma once

#include <memory>
#include <string>
#include <string_view>

#include <nlohmann/json_fwd.hpp>

#include "slgp/engine/maze.h"
#include "slgp/engine/nn/tensor.h"

namespace slgp::models {

enum class FeatureKind { kAbsolute, kEgocentric };

struct FeatureConfig {
  FeatureKind kind = FeatureKind::kAbsolute;
  int rays = 8;            // egocentric: directions, evenly spaced from +x counter-clockwise
  float max_range = 4.0f;  // egocentric: ray distances are capped here (cells)

  bool operator==(const FeatureConfig&) const = default;
};

// "absolute", "egocentric".
std::string_view feature_kind_name(FeatureKind kind);
// Throws slgp::Error naming the accepted kinds.
FeatureKind parse_feature_kind(std::string_view name);
nlohmann::json to_json(const FeatureConfig& config);
// Throws slgp::Error naming a bad field (rays 1–64, max_range in (0, 64]).
void check_feature_config(const FeatureConfig& config);
// Throws slgp::Error on a missing or invalid field (rays 1–64, max_range in (0, 64]).
FeatureConfig feature_config_from_json(const nlohmann::json& json);

// Features per state: 4 (absolute), or 4 + rays (egocentric: vx, vy, the
// position inside the cell minus 0.5 on each axis, then one distance a ray).
int feature_count(const FeatureConfig& config);

// The features of one configuration on one map, the map's tables built once:
// keep one for repeated calls (every predicted step of a rollout). Holds its
// own copy of the map's cells (it may outlive `maze`); copies share them.
class StateFeatures {
 public:
  // Throws slgp::Error on a bad configuration.
  StateFeatures(const FeatureConfig& config, const maze::Maze& maze);
  const FeatureConfig& config() const { return config_; }
  int count() const { return feature_count(config_); }
  // features (count, n) of states (4, n). Throws slgp::Error on mismatched shapes.
  void compute(const nn::ConstMatrixRef& states, nn::MatrixRef features) const;

 private:
  struct Tables;
  FeatureConfig config_;
  std::shared_ptr<const Tables> tables_;
};

// StateFeatures(config, maze).compute(states, features), the tables built for this call.
void compute_features(const FeatureConfig& config, const maze::Maze& maze, const nn::ConstMatrixRef& states,
                      nn::MatrixRef features);

// Distance from (x, y) along the unit direction (dx, dy) to the first wall
// cell the point enters (grid traversal, exact at cell boundaries), capped at
// max_range; 0 when (x, y) is inside a wall cell, off the grid or not finite.
float ray_distance(const maze::Maze& maze, float x, float y, float dx, float dy, float max_range);

}  // namespace slgp::models
