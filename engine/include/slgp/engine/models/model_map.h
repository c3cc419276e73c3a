// The map a model belongs to: the map of the data it was trained on, which
// every checkpoint records in its metadata (data.map = {name, hash}, from
// data::provenance). Checkpoints from before maps carry none and were
// trained on the bundled ColorDoor, the only maze then.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "slgp/engine/maze.h"
#include "slgp/engine/nn/checkpoint.h"

namespace slgp::models {

struct ModelMap {
  std::string name;
  uint64_t hash = 0;
};

// What `checkpoint` says (or ColorDoor for one from before maps); throws
// slgp::Error for a map entry that is not {name, "xxh3:<16 hex digits>"}.
ModelMap model_map(const nn::Checkpoint& checkpoint);
// Why the model at `path` (its checkpoint given) cannot be used on the map
// (name, hash), or nothing when it belongs to it or reads map-general
// features (state_input.h), which any map may use.
std::optional<std::string> model_map_problem(const nn::Checkpoint& checkpoint, const std::string& path,
                                             const std::string& map_name, uint64_t map_hash);
std::optional<std::string> model_map_problem(const nn::Checkpoint& checkpoint, const std::string& path,
                                             const maze::Maze& maze);

// The map entry a checkpoint records: {"name": ..., "hash": "xxh3:<16 hex digits>"}.
nlohmann::json map_entry(const std::string& name, uint64_t hash);
nlohmann::json map_entry(const maze::Maze& maze);

// Whether a training state's recorded data (`saved`, its metadata.data) are
// `current` (a provenance): equal, where a saved entry without a map (from
// before maps) counts as ColorDoor's.
bool same_data(const nlohmann::json& saved, const nlohmann::json& current);

}  // namespace slgp::models
