// Fuzz target: the map reader (maze::Maze::parse, engine/maze.h). Any text is
// either refused with slgp::Error or gives a maze whose invariants hold: a
// closed border, at least one wall whose doors lie in its row, routes through
// every wall, and start and goal regions on free cells below the lowest and
// above the highest wall.
//
// Input: the text of a map file.
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_util.h"
#include "slgp/engine/maze.h"

namespace {

using namespace slgp;

void check_region(const maze::Maze& m, const maze::Region& r) {
  for (int j = static_cast<int>(std::floor(r.y_min)); j < static_cast<int>(std::ceil(r.y_max)); ++j) {
    for (int i = static_cast<int>(std::floor(r.x_min)); i < static_cast<int>(std::ceil(r.x_max)); ++i) {
      fuzz::require(!m.is_wall_cell(i, j) && m.door_color_at(i, j) < 0, "start and goal regions are free cells");
    }
  }
}

void check(std::string_view text) {
  const maze::Maze m = maze::Maze::parse(text, "fuzz.map");
  fuzz::require(m.width() >= 3 && m.height() >= 3 && m.width() <= 200 && m.height() <= 200, "the grid size is bounded");
  for (int i = 0; i < m.width(); ++i) {
    fuzz::require(m.is_wall_cell(i, 0) && m.is_wall_cell(i, m.height() - 1), "the border is closed");
  }
  for (int j = 0; j < m.height(); ++j) {
    fuzz::require(m.is_wall_cell(0, j) && m.is_wall_cell(m.width() - 1, j), "the border is closed");
  }
  fuzz::require(!m.walls().empty(), "a map has a wall");
  for (const maze::Wall& wall : m.walls()) {
    fuzz::require(!wall.doors.empty(), "every wall has a door");
    for (const maze::Door& d : wall.doors) {
      fuzz::require(d.width >= 1 && d.first_column >= 1 && d.first_column + d.width <= m.width() - 1,
                    "a door lies inside the border");
      fuzz::require(d.color >= 0 && d.color < static_cast<int>(m.palette().size()), "a door's colour is in the palette");
      for (int i = d.first_column; i < d.first_column + d.width; ++i) {
        fuzz::require(m.door_color_at(i, wall.row) == d.color, "a door's cells carry its colour");
      }
    }
  }
  fuzz::require(m.route_count() >= 1, "a map has a route");
  fuzz::require(!maze::map_name_problem(m.name()), "a map's name is one datasets and JSON can hold (finding 10)");
  check_region(m, m.start());
  check_region(m, m.goal());
  fuzz::require(m.start().y_max <= m.walls().front().row && m.goal().y_min >= m.walls().back().row + 1,
                "start below the lowest wall, goal above the highest");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* input, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(input), size);
  fuzz::expect_only_product_errors([&] { check(text); });
  return 0;
}
