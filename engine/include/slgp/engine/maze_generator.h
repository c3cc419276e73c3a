// Random valid maps (issue 30; `slgp maps generate`): 1–4 horizontal walls,
// 2–4 doors a wall of widths 2–4 with colours drawn from a list of colour
// words, pillars in the rooms, 13–31 cells a side. Map `index` of a seed
// draws from Rng::stream(seed, index), so one map never depends on how many
// others were made. Every map is checked by Maze::parse; a draw it refuses,
// or whose pillars would take away a route's fully safe corridor
// (maze_corridors.h), is drawn again from the same stream. Each wall keeps
// at least one door of width 3 or more, so every map has a route an agent
// can take without touching a wall-adjacent cell; doors of width 2 (whose
// cells are all wall-adjacent) give routes that cannot.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "slgp/engine/maze.h"

namespace slgp::maze {

struct GeneratorConfig {
  int min_walls = 1, max_walls = 4;
  int min_doors = 2, max_doors = 4;            // per wall
  int min_door_width = 2, max_door_width = 4;  // cells
  int min_size = 13, max_size = 31;            // cells per side, border included
  float pillar_density = 1.0f;  // mean pillars per 40 room cells (0: none); each map draws its own count
};

// Why the config cannot make maps (a bound out of order or outside what a map
// can hold), or nothing.
std::optional<std::string> generator_config_problem(const GeneratorConfig& config);

// The colour words a generated palette draws from (distinct initials, each a
// colour the lexicon, the renderer and the terminal can show).
const std::vector<std::string>& generator_colors();

struct GeneratedMap {
  std::string name;  // "gen-SEED-INDEX"
  std::string text;  // the map file
  Maze maze;         // the text, parsed
  int attempts = 1;  // draws until a valid one
};

// Map `index` of `seed`; throws slgp::Error for a config with a problem.
GeneratedMap generate_map(const GeneratorConfig& config, uint64_t seed, int index);

}  // namespace slgp::maze
