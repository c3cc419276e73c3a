// The random-policy transition dataset (SPEC §3) and its versioned binary file.
// Transitions are stored episode by episode; the last episodes form the
// validation split. Actions are kept for the action decoder and for tests; the
// world model never reads them.
//
// File layout, version 2 (little-endian):
//   "SLGPDATA" magic (8 bytes), u32 version, u32 state_dim, u32 action_dim,
//   u64 count, u64 train_count, u64 episode_count, u64 seed,
//   u32 episode_length, f32 action_correlation, f32 action_scale,
//   u64 map hash (XXH3-64 of the map file), char[32] map name (zero-padded),
//   then arrays: state f32[count][state_dim], action f32[count][action_dim],
//   next_state f32[count][state_dim], safe u8[count], collision u8[count],
//   episode u32[count], and finally u64 XXH3 checksum of every byte before it.
// Version 3 (data over many maps, issue 31) adds after the map name a map
// table: u32 map_count, then per map u64 hash, char[32] name,
// u64 train_transitions, u64 validation_transitions, u32 text_bytes and the
// map file's text; the header's map is then the set's (name "maps-N", hash
// over the maps' hashes). Transitions are stored as every map's training part
// in table order, then every map's validation part. A dataset of one map is
// still written as version 2.
// Version 1 files (no map fields) are read as collected on the bundled
// ColorDoor, which was the only maze then.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/maze.h"
#include "slgp/engine/models/transitions.h"

namespace slgp::data {

inline constexpr char kDatasetMagic[8] = {'S', 'L', 'G', 'P', 'D', 'A', 'T', 'A'};
inline constexpr uint32_t kDatasetVersion = 3;

// How the random-policy data was collected (stored in the header).
struct CollectConfig {
  int64_t transitions = 1'000'000;   // total transitions to collect
  uint64_t seed = 0;                 // seed of every random draw
  int episode_length = 100;          // steps between resets
  float action_correlation = 0.9f;   // AR(1) coefficient of the random actions
  float action_scale = 1.0f;         // stationary std of the actions before clipping
  float validation_fraction = 0.1f;  // share of episodes (the last ones) held out
  int threads = 1;                   // worker threads; the data do not depend on it
};

// The maze a dataset (and every model trained on it) belongs to.
struct MapId {
  std::string name;
  uint64_t hash = 0;  // maze::Maze::hash(): XXH3-64 of the map file's bytes
  bool operator==(const MapId&) const = default;
};
std::string describe(const MapId& map);  // "'colordoor' (xxh3:…)"
MapId bundled_map_id();                  // the bundled ColorDoor's

// One map of data over many maps: its file's text (so the data carry every
// map a model needs to compute its features) and its share of each split.
struct DatasetMap {
  MapId id;
  std::string text;
  int64_t train = 0, validation = 0;  // transitions
};

struct Dataset {
  CollectConfig config;
  MapId map = bundled_map_id();  // collect() and load_dataset() set it; over many maps, the set's
  std::vector<DatasetMap> maps;  // data over many maps: each map in storage order; empty: all on `map`
  int64_t train_count = 0;          // transitions [0, train_count) are training data
  int64_t episode_count = 0;
  std::vector<float> state;         // (count, 4) row by row: x, y, vx, vy
  std::vector<float> action;        // (count, 2): ax, ay after clipping
  std::vector<float> next_state;    // (count, 4)
  std::vector<uint8_t> safe;        // safety label y (1 = safe)
  std::vector<uint8_t> collision;   // 1 when the step resolved a collision
  std::vector<uint32_t> episode;    // episode index of each transition

  int64_t size() const { return static_cast<int64_t>(safe.size()); }
  int64_t validation_count() const { return size() - train_count; }
  bool many_maps() const { return !maps.empty(); }
  void resize(int64_t count);
};

// The set's identity for data over `maps`: name "maps-N", XXH3 over the maps' hashes in order.
MapId map_set_id(const std::vector<DatasetMap>& maps);

// Writes atomically (temporary file + rename): an interrupted write never
// leaves a partial file under `path`.
void save_dataset(const std::string& path, const Dataset& dataset);
// Throws slgp::Error naming the problem: missing file, wrong magic, other
// version, unexpected dimensions, truncation, trailing bytes, bad checksum.
Dataset load_dataset(const std::string& path);

// The models' view of a dataset (no copy; valid while `dataset` lives),
// recording no maps: for models on the absolute state.
models::TransitionView view(const Dataset& dataset);
// The same with every transition on `maze` (the dataset's one map).
models::TransitionView view(const Dataset& dataset, const maze::Maze& maze);
// The maps of data over many maps, parsed from their texts (empty for data of one map).
std::vector<maze::Maze> dataset_mazes(const Dataset& dataset);
// The view of data over many maps, `mazes` = dataset_mazes(dataset) (valid while both live).
models::TransitionView view(const Dataset& dataset, const std::vector<maze::Maze>& mazes);
// What identifies a dataset in model checkpoints: counts, seed, collection
// parameters, its map and a checksum of the data, so a resume on other data
// is refused and a model knows its map.
nlohmann::json provenance(const Dataset& dataset);

}  // namespace slgp::data
