// Summary statistics of a dataset for `slgp data info`: counts, label
// fractions, and how well each room and door is covered.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/data/dataset.h"
#include "slgp/engine/maze.h"

namespace slgp::data {

struct RegionCoverage {
  std::string name;         // "bottom room", "wall A doors", ...
  int64_t transitions = 0;  // transitions whose state lies in the region
  int cells_visited = 0;    // distinct free cells of the region visited
  int cells_total = 0;      // free cells in the region
};

struct DoorCoverage {
  std::string wall;          // "A", "B", ... from the bottom
  std::string color;
  float x_center = 0;
  int64_t transitions = 0;   // transitions whose state lies in the door's cells
  int64_t crossings_up = 0;  // upward crossings of the wall through this door
  int64_t crossings_down = 0;
};

struct DatasetInfo {
  int64_t count = 0, train_count = 0, validation_count = 0, episode_count = 0;
  double unsafe_fraction = 0, collision_fraction = 0, wall_adjacent_fraction = 0;
  double mean_speed = 0, max_speed = 0;
  std::vector<RegionCoverage> regions;
  std::vector<DoorCoverage> doors;
};

DatasetInfo summarize(const Dataset& dataset, const maze::Maze& maze);
DatasetInfo summarize(const Dataset& dataset);  // on the bundled ColorDoor
nlohmann::ordered_json to_json(const DatasetInfo& info, const CollectConfig& config);

}  // namespace slgp::data
