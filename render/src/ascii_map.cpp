#include "slgp/render/ascii_map.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>

#include "slgp/engine/maze.h"

namespace slgp::render {
namespace {

const char* ansi_of(MapInk ink) {
  switch (ink) {
    case MapInk::kFloor: return "";
    case MapInk::kWallAdjacent: return "\x1b[2m";
    case MapInk::kWall: return "\x1b[90m";
    case MapInk::kGreenDoor: return "\x1b[1;32m";
    case MapInk::kBlueDoor: return "\x1b[1;34m";
    case MapInk::kRedDoor: return "\x1b[1;31m";
    case MapInk::kYellowDoor: return "\x1b[1;33m";
    case MapInk::kOtherDoor: return "\x1b[1;35m";
    case MapInk::kStartRegion: return "\x1b[36m";
    case MapInk::kGoalRegion: return "\x1b[33m";
    case MapInk::kAgent: return "\x1b[1;97m";
    case MapInk::kGoal: return "\x1b[1;33m";
    case MapInk::kPath: return "\x1b[35m";
  }
  return "";
}

}  // namespace

MapInk door_ink(std::string_view color) {
  if (color == "green") return MapInk::kGreenDoor;
  if (color == "blue") return MapInk::kBlueDoor;
  if (color == "red") return MapInk::kRedDoor;
  if (color == "yellow") return MapInk::kYellowDoor;
  return MapInk::kOtherDoor;
}

char door_glyph(std::string_view color) {
  return color.empty() ? '?' : static_cast<char>(std::toupper(static_cast<unsigned char>(color.front())));
}

void MapGrid::mark(float x, float y, char glyph, MapInk ink) {
  if (!(x >= 0 && y >= 0 && x < static_cast<float>(maze_width_) && y < static_cast<float>(height_))) return;
  const int column = std::min(width_ - 1, static_cast<int>(x * cell_width_));
  const int row = height_ - 1 - static_cast<int>(y);
  at(column, row) = {glyph, ink};
}

MapGrid maze_grid(const maze::Maze& maze, int cell_width, bool show_regions) {
  MapGrid grid;
  grid.cell_width_ = cell_width;
  grid.maze_width_ = maze.width();
  grid.width_ = maze.width() * cell_width;
  grid.height_ = maze.height();
  grid.cells_.resize(static_cast<size_t>(grid.width_ * grid.height_));
  for (int j = 0; j < maze.height(); ++j) {
    for (int i = 0; i < maze.width(); ++i) {
      MapCell cell;
      const int door_color = maze.door_color_at(i, j);
      if (maze.is_wall_cell(i, j)) {
        cell = {'#', MapInk::kWall};
      } else if (door_color >= 0) {
        const std::string& color = maze.palette()[static_cast<size_t>(door_color)];
        cell = {door_glyph(color), door_ink(color)};
      } else if (maze.is_wall_adjacent_cell(i, j)) {
        cell = {'.', MapInk::kWallAdjacent};
      } else if (show_regions && maze.start().contains(i + 0.5f, j + 0.5f)) {
        cell = {' ', MapInk::kStartRegion};
      } else if (show_regions && maze.goal().contains(i + 0.5f, j + 0.5f)) {
        cell = {' ', MapInk::kGoalRegion};
      }
      const int row = maze.height() - 1 - j;
      for (int c = 0; c < cell_width; ++c) grid.at(i * cell_width + c, row) = cell;
    }
  }
  if (show_regions) {
    // Label the start and goal regions in their first cell.
    grid.mark(maze.start().x_min + 0.01f, maze.start().y_min + 0.01f, 'S', MapInk::kStartRegion);
    grid.mark(maze.goal().x_min + 0.01f, maze.goal().y_max - 0.01f, '*', MapInk::kGoalRegion);
  }
  return grid;
}

MapGrid maze_grid(int cell_width, bool show_regions) {
  return maze_grid(maze::bundled_colordoor(), cell_width, show_regions);
}

std::string to_ansi(const MapGrid& grid, bool color) {
  std::string out;
  for (int row = 0; row < grid.height(); ++row) {
    out += fmt::format("{:>2} ", grid.height() - 1 - row);
    MapInk current = MapInk::kFloor;
    bool open = false;
    for (int column = 0; column < grid.width(); ++column) {
      const MapCell& cell = grid.at(column, row);
      if (color && (cell.ink != current || !open)) {
        out += "\x1b[0m";
        out += ansi_of(cell.ink);
        current = cell.ink;
        open = true;
      }
      out += cell.glyph;
    }
    if (color) out += "\x1b[0m";
    out += '\n';
  }
  // Column labels every 2 maze cells.
  std::string labels(static_cast<size_t>(grid.width() + 3), ' ');
  for (int i = 0; i < grid.width() / grid.cell_width(); i += 3) {
    const std::string label = std::to_string(i);
    const size_t at = static_cast<size_t>(3 + i * grid.cell_width());
    std::copy(label.begin(), label.end(), labels.begin() + static_cast<std::ptrdiff_t>(at));
  }
  out += labels;
  out += '\n';
  return out;
}

std::string map_legend(const maze::Maze& maze, bool color) {
  auto paint = [color](MapInk ink, const std::string& text) {
    return color ? fmt::format("{}{}\x1b[0m", ansi_of(ink), text) : text;
  };
  std::string out;
  for (size_t w = 0; w < maze.walls().size(); ++w) {
    const maze::Wall& wall = maze.walls()[w];
    out += fmt::format("wall {} (row {}):", maze::Maze::wall_name(static_cast<int>(w)), wall.row);
    for (const maze::Door& door : wall.doors) {
      const std::string& name = maze.palette()[static_cast<size_t>(door.color)];
      out += fmt::format("  {} {} door x={:.1f}", paint(door_ink(name), std::string(1, door_glyph(name))), name,
                         door.x_center());
    }
    out += '\n';
  }
  out += fmt::format("{} wall   {} wall-adjacent (unsafe)   {} start region   {} goal region\n",
                     paint(MapInk::kWall, "#"), paint(MapInk::kWallAdjacent, "."),
                     paint(MapInk::kStartRegion, "S"), paint(MapInk::kGoalRegion, "*"));
  return out;
}

std::string map_legend(bool color) { return map_legend(maze::bundled_colordoor(), color); }

}  // namespace slgp::render
