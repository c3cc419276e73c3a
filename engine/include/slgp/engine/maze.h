// A maze read from a map file (docs/MAPS.md): a grid of unit cells with a
// wall border, rooms separated by horizontal walls, each wall with doors of
// named colours, start and goal regions, and the physics constants. Every
// malformed map is refused with the line and what to change. ColorDoor is
// assets/maps/colordoor.map; this is the first step of issue 18 (the
// simulator and the modules above it still read colordoor.h, which the tests
// check this object reproduces cell for cell).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace slgp::maze {

inline constexpr int kFormatVersion = 1;

struct Physics {
  float dt = 0.1f;
  float damping = 0.95f;
  float action_gain = 0.1f;
  float radius = 0.2f;          // the agent's disc
  float success_radius = 1.0f;  // ‖p − goal‖ below this ends an episode
  int max_steps = 800;
};

// An axis-aligned region [x_min, x_max) × [y_min, y_max) in cell units.
struct Region {
  float x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  bool contains(float x, float y) const { return x >= x_min && x < x_max && y >= y_min && y < y_max; }
};

// One door: a run of door cells in a wall row.
struct Door {
  int wall = 0;          // index into walls(), bottom wall first
  int slot = 0;          // left to right within the wall
  int color = 0;         // index into palette()
  int first_column = 0;  // cells [first_column, first_column + width)
  int width = 0;
  float x_center() const { return first_column + 0.5f * width; }
};

// A horizontal wall: its row and its doors, left to right.
struct Wall {
  int row = 0;
  std::vector<Door> doors;
};

class Maze {
 public:
  // Parses a map; throws slgp::Error naming `source` and the line for every
  // problem (unknown version or key, ragged rows, an open border, a wall row
  // without a door, a door letter not in the palette, doors that do not
  // connect the rooms, a start or goal region that is not free, ...).
  static Maze parse(std::string_view text, const std::string& source);
  // Reads and parses a map file.
  static Maze load(const std::string& path);

  const std::string& name() const { return name_; }
  uint64_t hash() const { return hash_; }  // XXH3-64 of the file's bytes
  int width() const { return width_; }
  int height() const { return height_; }
  const Physics& physics() const { return physics_; }
  const std::vector<std::string>& palette() const { return palette_; }
  const std::vector<Wall>& walls() const { return walls_; }
  const Region& start() const { return start_; }
  const Region& goal() const { return goal_; }

  // Cell (i, j): column i, row j, row 0 at the bottom; outside the grid is wall.
  bool is_wall_cell(int i, int j) const;
  // A free cell with a wall cell among its 8 neighbours.
  bool is_wall_adjacent_cell(int i, int j) const;
  // The colour index of door cell (i, j), or -1.
  int door_color_at(int i, int j) const;
  // Routes: one door in every wall, so the product of the walls' door counts.
  int route_count() const;

 private:
  friend class MapBuilder;  // maze.cpp: the grid's parsing and checks
  std::string name_;
  uint64_t hash_ = 0;
  int width_ = 0, height_ = 0;
  Physics physics_;
  std::vector<std::string> palette_;
  std::vector<Wall> walls_;
  Region start_, goal_;
  std::vector<uint8_t> wall_, wall_adjacent_;  // [j * width + i]
  std::vector<int8_t> door_color_;              // [j * width + i], -1 where no door
};

}  // namespace slgp::maze
