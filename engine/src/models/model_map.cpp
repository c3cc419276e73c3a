#include "slgp/engine/models/model_map.h"

#include <charconv>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/models/state_input.h"

namespace slgp::models {

ModelMap model_map(const nn::Checkpoint& checkpoint) {
  const nlohmann::json& data = checkpoint.metadata.contains("data") ? checkpoint.metadata["data"] : nlohmann::json();
  if (!data.is_object() || !data.contains("map")) {
    const maze::Maze& colordoor = maze::bundled_colordoor();
    return {colordoor.name(), colordoor.hash()};
  }
  const nlohmann::json& map = data["map"];
  ModelMap m;
  const std::string hash = map.is_object() && map.value("hash", nlohmann::json()).is_string()
                               ? map["hash"].get<std::string>()
                               : std::string();
  const auto [end, ec] = hash.size() == 21 && hash.starts_with("xxh3:")
                             ? std::from_chars(hash.data() + 5, hash.data() + hash.size(), m.hash, 16)
                             : std::from_chars_result{hash.data(), std::errc::invalid_argument};
  if (ec != std::errc() || end != hash.data() + hash.size() || !map.value("name", nlohmann::json()).is_string()) {
    checkpoint.fail("its data.map entry is not {name, \"xxh3:<16 hex digits>\"}");
  }
  m.name = map["name"].get<std::string>();
  return m;
}

std::optional<std::string> model_map_problem(const nn::Checkpoint& checkpoint, const std::string& path,
                                             const std::string& map_name, uint64_t map_hash) {
  if (checkpoint_features(checkpoint).kind != FeatureKind::kAbsolute) return std::nullopt;  // any map
  const ModelMap m = model_map(checkpoint);
  if (m.hash == map_hash) return std::nullopt;
  return fmt::format("{} was trained on the map '{}' (xxh3:{:016x}), not on '{}' (xxh3:{:016x}): a model belongs to "
                     "the map of its data",
                     path, m.name, m.hash, map_name, map_hash);
}

std::optional<std::string> model_map_problem(const nn::Checkpoint& checkpoint, const std::string& path,
                                             const maze::Maze& maze) {
  return model_map_problem(checkpoint, path, maze.name(), maze.hash());
}

nlohmann::json map_entry(const std::string& name, uint64_t hash) {
  return {{"name", name}, {"hash", fmt::format("xxh3:{:016x}", hash)}};
}

nlohmann::json map_entry(const maze::Maze& maze) { return map_entry(maze.name(), maze.hash()); }

bool same_data(const nlohmann::json& saved, const nlohmann::json& current) {
  if (!saved.is_object() || saved.contains("map") || !current.is_object() || !current.contains("map")) {
    return saved == current;
  }
  const maze::Maze& colordoor = maze::bundled_colordoor();
  nlohmann::json with_map = saved;
  with_map["map"] = map_entry(colordoor);
  return with_map == current;
}

}  // namespace slgp::models
