// A text rendering of a maze (any map; ColorDoor by default): a grid of
// character cells, each with a glyph and an ink (what it depicts), built from
// the simulator's geometry.
// The ANSI formatter below prints it for `slgp env`; the explorer's TUI maps
// the same inks to ncurses colours. Door glyphs are the colour's initial, so
// the map reads without colours too.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "slgp/engine/maze.h"

namespace slgp::render {

enum class MapInk : uint8_t {
  kFloor,         // free, not wall-adjacent
  kWallAdjacent,  // free but wall-adjacent: a step ending here is unsafe
  kWall,
  kGreenDoor,
  kBlueDoor,
  kRedDoor,
  kYellowDoor,
  kOtherDoor,  // a palette colour without an ink of its own (the glyph names it)
  kStartRegion,
  kGoalRegion,
  kAgent,
  kGoal,
  kPath,
};

struct MapCell {
  char glyph = ' ';
  MapInk ink = MapInk::kFloor;
};

// Row 0 is the top of the maze (y = height − 1); each maze cell spans
// `cell_width` character columns (2 keeps the aspect close to square on most
// terminals).
class MapGrid {
 public:
  int width() const { return width_; }
  int height() const { return height_; }
  int cell_width() const { return cell_width_; }
  MapCell& at(int column, int row) { return cells_[row * width_ + column]; }
  const MapCell& at(int column, int row) const { return cells_[row * width_ + column]; }
  // Marks the character cell under maze point (x, y); points outside are ignored.
  void mark(float x, float y, char glyph, MapInk ink);

 private:
  friend MapGrid maze_grid(const maze::Maze& maze, int cell_width, bool show_regions);
  int width_ = 0, height_ = 0, cell_width_ = 1;
  int maze_width_ = 0;  // cells; the maze's height is height_
  std::vector<MapCell> cells_;
};

// A door of the palette colour named `color`: its ink (kOtherDoor for a
// colour without an ink of its own) and its glyph, the colour's initial in upper case.
MapInk door_ink(std::string_view color);
char door_glyph(std::string_view color);

MapGrid maze_grid(const maze::Maze& maze, int cell_width = 2, bool show_regions = true);
// The bundled ColorDoor map.
MapGrid maze_grid(int cell_width = 2, bool show_regions = true);

// The grid as text lines with row (y) labels on the left and column (x)
// labels below; ANSI colours when `color` is set.
std::string to_ansi(const MapGrid& grid, bool color);
// One line per wall listing its doors, and one for the other glyphs.
std::string map_legend(const maze::Maze& maze, bool color);
std::string map_legend(bool color);  // the bundled ColorDoor map

}  // namespace slgp::render
