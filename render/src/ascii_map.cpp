#include "slgp/render/ascii_map.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include <fmt/format.h>

#include "slgp/engine/colordoor.h"

namespace slgp::render {
namespace {

namespace cd = colordoor;

const char* ansi_of(MapInk ink) {
  switch (ink) {
    case MapInk::kFloor: return "";
    case MapInk::kWallAdjacent: return "\x1b[2m";
    case MapInk::kWall: return "\x1b[90m";
    case MapInk::kGreenDoor: return "\x1b[1;32m";
    case MapInk::kBlueDoor: return "\x1b[1;34m";
    case MapInk::kRedDoor: return "\x1b[1;31m";
    case MapInk::kStartRegion: return "\x1b[36m";
    case MapInk::kGoalRegion: return "\x1b[33m";
    case MapInk::kAgent: return "\x1b[1;97m";
    case MapInk::kGoal: return "\x1b[1;33m";
    case MapInk::kPath: return "\x1b[35m";
  }
  return "";
}

MapInk door_ink(cd::Color color) {
  switch (color) {
    case cd::Color::kGreen: return MapInk::kGreenDoor;
    case cd::Color::kBlue: return MapInk::kBlueDoor;
    case cd::Color::kRed: return MapInk::kRedDoor;
  }
  return MapInk::kFloor;
}

char door_glyph(cd::Color color) { return static_cast<char>(std::toupper(cd::color_name(color)[0])); }

}  // namespace

void MapGrid::mark(float x, float y, char glyph, MapInk ink) {
  if (!(x >= 0 && y >= 0 && x < cd::kGridSize && y < cd::kGridSize)) return;
  const int column = std::min(width_ - 1, static_cast<int>(x * cell_width_));
  const int row = cd::kGridSize - 1 - static_cast<int>(y);
  at(column, row) = {glyph, ink};
}

MapGrid maze_grid(int cell_width, bool show_regions) {
  MapGrid grid;
  grid.cell_width_ = cell_width;
  grid.width_ = cd::kGridSize * cell_width;
  grid.height_ = cd::kGridSize;
  grid.cells_.resize(static_cast<size_t>(grid.width_ * grid.height_));
  for (int j = 0; j < cd::kGridSize; ++j) {
    for (int i = 0; i < cd::kGridSize; ++i) {
      MapCell cell;
      const cd::Region region = cd::region_of_cell(i, j);
      if (region == cd::Region::kWall) {
        cell = {'#', MapInk::kWall};
      } else if (region == cd::Region::kDoorA || region == cd::Region::kDoorB) {
        const auto wall = region == cd::Region::kDoorA ? cd::Wall::kA : cd::Wall::kB;
        const cd::Color color = cd::door_at_slot(wall, cd::door_slot_at_x(i + 0.5f)).color;
        cell = {door_glyph(color), door_ink(color)};
      } else if (cd::is_wall_adjacent_cell(i, j)) {
        cell = {'.', MapInk::kWallAdjacent};
      } else if (show_regions && cd::kStartRegion.contains(i + 0.5f, j + 0.5f)) {
        cell = {' ', MapInk::kStartRegion};
      } else if (show_regions && cd::kGoalRegion.contains(i + 0.5f, j + 0.5f)) {
        cell = {' ', MapInk::kGoalRegion};
      }
      const int row = cd::kGridSize - 1 - j;
      for (int c = 0; c < cell_width; ++c) grid.at(i * cell_width + c, row) = cell;
    }
  }
  if (show_regions) {
    // Label the start and goal regions in their first cell.
    grid.mark(cd::kStartRegion.x_min + 0.01f, cd::kStartRegion.y_min + 0.01f, 'S', MapInk::kStartRegion);
    grid.mark(cd::kGoalRegion.x_min + 0.01f, cd::kGoalRegion.y_max - 0.01f, '*', MapInk::kGoalRegion);
  }
  return grid;
}

std::string to_ansi(const MapGrid& grid, bool color) {
  std::string out;
  for (int row = 0; row < grid.height(); ++row) {
    out += fmt::format("{:>2} ", cd::kGridSize - 1 - row);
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
  for (int i = 0; i < cd::kGridSize; i += 3) {
    const std::string label = std::to_string(i);
    const size_t at = static_cast<size_t>(3 + i * grid.cell_width());
    std::copy(label.begin(), label.end(), labels.begin() + static_cast<std::ptrdiff_t>(at));
  }
  out += labels;
  out += '\n';
  return out;
}

std::string map_legend(bool color) {
  auto paint = [color](MapInk ink, const std::string& text) {
    return color ? fmt::format("{}{}\x1b[0m", ansi_of(ink), text) : text;
  };
  std::string out;
  for (cd::Wall wall : {cd::Wall::kA, cd::Wall::kB}) {
    out += fmt::format("wall {} (row {}):", wall == cd::Wall::kA ? 'A' : 'B', cd::wall_row(wall));
    for (int slot = 0; slot < 3; ++slot) {
      const cd::Door& door = cd::door_at_slot(wall, slot);
      out += fmt::format("  {} {} door x={:.1f}", paint(door_ink(door.color), std::string(1, door_glyph(door.color))),
                         cd::color_name(door.color), door.x_center);
    }
    out += '\n';
  }
  out += fmt::format("{} wall   {} wall-adjacent (unsafe)   {} start region   {} goal region\n",
                     paint(MapInk::kWall, "#"), paint(MapInk::kWallAdjacent, "."),
                     paint(MapInk::kStartRegion, "S"), paint(MapInk::kGoalRegion, "*"));
  return out;
}

}  // namespace slgp::render
