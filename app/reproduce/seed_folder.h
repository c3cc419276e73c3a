// Where a reproduction keeps a seed's files: DIR/seed-S, its phase markers,
// its map (DIR/seed-S/map.map, written by the first run and checked by every
// later one; the bundled ColorDoor for a folder from before maps) and its
// ablation cells. Shared by the pipeline, the report and the figures.
#pragma once

#include <cstdint>
#include <string>

#include "slgp/engine/maze.h"

namespace slgp::app::reproduce {

std::string seed_folder(const std::string& out, uint64_t seed);  // DIR/seed-S
std::string marker_path(const std::string& seed_dir, const std::string& phase);
std::string ablation_cell_path(const std::string& seed_dir, const std::string& key);
std::string seed_map_path(const std::string& seed_dir);
maze::Maze seed_map(const std::string& seed_dir);

}  // namespace slgp::app::reproduce
