// The state as a network reads it: the features a FeatureConfig names
// (state_features.h), computed on the map the input is bound to, then
// normalised with statistics of the training data. The world model, the
// safety classifier and the action decoder each hold one, so the planner,
// calibration, evaluation and explorer call the networks on states alone and
// never ask which kind of input they read. The absolute state needs no map;
// map-general features need one bound before use.
#pragma once

#include <optional>
#include <string>

#include "slgp/engine/maze.h"
#include "slgp/engine/models/normalizer.h"
#include "slgp/engine/models/state_features.h"
#include "slgp/engine/models/transitions.h"
#include "slgp/engine/nn/checkpoint.h"
#include "slgp/engine/nn/tensor.h"

namespace slgp::models {

class StateInput {
 public:
  // The absolute state, not normalised.
  StateInput() : StateInput(FeatureConfig{}) {}
  // Throws slgp::Error on a bad configuration.
  explicit StateInput(const FeatureConfig& features);

  const FeatureConfig& features() const { return config_; }
  int dim() const { return feature_count(config_); }
  // Whether the same weights read any map: features not tied to one map's coordinates.
  bool map_general() const { return config_.kind != FeatureKind::kAbsolute; }
  const Normalizer& normalizer() const { return norm_; }
  // Throws slgp::Error when its dimension is not dim().
  void set_normalizer(Normalizer normalizer);

  // The map make() computes features on (kept as a copy of its cells; the
  // absolute state ignores it).
  void bind(const maze::Maze& maze);
  // x (dim, n) = normalised features of states s (4, n) on the bound map; x
  // may not alias s. Throws slgp::Error for map-general features with no map bound.
  void make(nn::MatrixRef x, const nn::ConstMatrixRef& s) const;
  // Normalised features (dim, end - begin) of data's states [begin, end), each on its own map.
  // Throws slgp::Error for map-general features when the data record no maps.
  nn::Matrix make_for(const TransitionView& data, int64_t begin, int64_t end) const;
  // Fits the normaliser on the features of data's training split.
  void fit(const TransitionView& data);

  // Tensors "<name>.mean", "<name>.std" (the normaliser); the configuration is the owner's metadata.
  void save(nn::Checkpoint& checkpoint, const std::string& name) const;
  void load(const nn::Checkpoint& checkpoint, const std::string& name);

  // Same features and normaliser: one computation feeds both (the planner's rollout).
  bool same_as(const StateInput& other) const;

 private:
  // Raw features of states s (4, n) on `features` (null: the absolute state).
  void raw(nn::MatrixRef f, const nn::ConstMatrixRef& s, const StateFeatures* features) const;
  nn::Matrix raw_for(const TransitionView& data, int64_t begin, int64_t end) const;

  FeatureConfig config_;
  Normalizer norm_;
  std::optional<StateFeatures> bound_;
};

// The feature configuration a checkpoint's networks read (metadata
// "world_model.features" or "network.features"; the absolute state when it
// records none, as every checkpoint from before issue 31).
FeatureConfig checkpoint_features(const nn::Checkpoint& checkpoint);

}  // namespace slgp::models
