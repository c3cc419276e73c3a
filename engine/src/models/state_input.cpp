#include "slgp/engine/models/state_input.h"

#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/error.h"

namespace slgp::models {

StateInput::StateInput(const FeatureConfig& features)
    : config_(features),
      norm_{nn::Matrix::Zero(feature_count(features), 1), nn::Matrix::Ones(feature_count(features), 1)} {
  check_feature_config(config_);
}

void StateInput::set_normalizer(Normalizer normalizer) {
  if (normalizer.dim() != dim()) {
    throw Error(fmt::format("a state normaliser of {} features for an input of {}", normalizer.dim(), dim()));
  }
  norm_ = std::move(normalizer);
}

void StateInput::bind(const maze::Maze& maze) {
  if (map_general()) bound_.emplace(config_, maze);
}

void StateInput::raw(nn::MatrixRef f, const nn::ConstMatrixRef& s, const StateFeatures* features) const {
  if (!map_general()) {
    f = s;
    return;
  }
  if (features == nullptr) {
    throw Error(fmt::format("a network reading {} features was used with no map bound to it",
                            feature_kind_name(config_.kind)));
  }
  features->compute(s, f);
}

void StateInput::make(nn::MatrixRef x, const nn::ConstMatrixRef& s) const {
  if (!map_general()) {
    norm_.normalize(x, s);  // the absolute state: exactly the per-map models' input
    return;
  }
  raw(x, s, bound_ ? &*bound_ : nullptr);
  norm_.normalize(x, x);
}

nn::Matrix StateInput::raw_for(const TransitionView& data, int64_t begin, int64_t end) const {
  nn::Matrix f(dim(), end - begin);
  if (!map_general()) {
    f = data.states().middleCols(begin, end - begin);
    return f;
  }
  if (data.maps.empty()) {
    throw Error(fmt::format("{} features need the map of every transition, and these data record none; "
                            "re-collect them with this build of `slgp collect`",
                            feature_kind_name(config_.kind)));
  }
  std::map<const maze::Maze*, StateFeatures> tables;
  for_each_map_range(data, begin, end, [&](int64_t b, int64_t e, const maze::Maze* maze) {
    auto it = tables.find(maze);
    if (it == tables.end()) it = tables.emplace(maze, StateFeatures(config_, *maze)).first;
    raw(f.middleCols(b - begin, e - b), data.states().middleCols(b, e - b), &it->second);
  });
  return f;
}

nn::Matrix StateInput::make_for(const TransitionView& data, int64_t begin, int64_t end) const {
  nn::Matrix x = raw_for(data, begin, end);
  norm_.normalize(x, x);
  return x;
}

void StateInput::fit(const TransitionView& data) {
  if (!map_general()) {
    norm_ = Normalizer::fit(data.states().leftCols(data.train_count));
    return;
  }
  norm_ = Normalizer::fit(raw_for(data, 0, data.train_count));
}

void StateInput::save(nn::Checkpoint& checkpoint, const std::string& name) const { norm_.save(checkpoint, name); }

void StateInput::load(const nn::Checkpoint& checkpoint, const std::string& name) {
  norm_ = Normalizer::load(checkpoint, name, dim());
}

bool StateInput::same_as(const StateInput& other) const {
  return config_ == other.config_ && norm_.mean == other.norm_.mean && norm_.std == other.norm_.std;
}

FeatureConfig checkpoint_features(const nn::Checkpoint& checkpoint) {
  const nlohmann::json& m = checkpoint.metadata;
  for (const char* owner : {"world_model", "network"}) {
    if (m.is_object() && m.contains(owner) && m[owner].is_object() && m[owner].contains("features")) {
      try {
        return feature_config_from_json(m[owner]["features"]);
      } catch (const Error& e) {
        checkpoint.fail(e.what());
      }
    }
  }
  return {};
}

}  // namespace slgp::models
