#include "slgp/engine/colordoor.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <vector>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "slgp/engine/error.h"

namespace slgp::colordoor {
namespace {


// What this header's constants say, against the bundled map: a map edited
// away from them would leave the modules that still read the constants on a
// different maze from the simulator, so the first use refuses it.
void check_constants(const maze::Maze& m) {
  std::vector<std::string> differences;
  auto expect = [&](bool same, const std::string& what) {
    if (!same) differences.push_back(what);
  };
  expect(m.width() == kGridSize && m.height() == kGridSize, "the grid is not 19 x 19");
  expect(m.walls().size() == 2, "the map does not have two walls");
  if (m.walls().size() == 2) {
    expect(m.walls()[0].row == kWallARow && m.walls()[1].row == kWallBRow, "the walls are not in rows 6 and 12");
    for (const maze::Wall& wall : m.walls()) {
      expect(wall.doors.size() == kNumDoorsPerWall, "a wall does not have three doors");
      for (const maze::Door& door : wall.doors) {
        expect(door.width == kDoorWidth && door.slot < kNumDoorsPerWall &&
                   door.first_column == kDoorFirstColumn[static_cast<size_t>(std::min(door.slot, 2))],
               "a door is not three cells wide at columns 2, 8 or 14");
      }
    }
  }
  expect(m.palette().size() == kColors.size(), "the palette is not green, blue, red");
  for (size_t c = 0; c < std::min(m.palette().size(), kColors.size()); ++c) {
    expect(m.palette()[c] == color_name(kColors[c]), "the palette is not green, blue, red");
  }
  const maze::Physics& k = m.physics();
  expect(k.dt == kDt && k.damping == kDamping && k.action_gain == kActionGain && k.radius == kAgentRadius &&
             k.success_radius == kSuccessRadius && k.max_steps == kMaxEpisodeSteps,
         "the physics constants differ");
  auto same_box = [](const maze::Region& r, const Box& b) {
    return r.x_min == b.x_min && r.x_max == b.x_max && r.y_min == b.y_min && r.y_max == b.y_max;
  };
  expect(same_box(m.start(), kStartRegion) && same_box(m.goal(), kGoalRegion), "the start or goal region differs");
  if (!differences.empty()) {
    throw Error(fmt::format("the bundled map assets/maps/colordoor.map no longer matches ColorDoor's constants in "
                            "colordoor.h ({}); restore the map, or give a different layout its own map file",
                            fmt::join(differences, "; ")));
  }
}

// The bundled map, checked once against the constants above.
const maze::Maze& map() {
  static const maze::Maze& checked = [] -> const maze::Maze& {
    const maze::Maze& m = maze::bundled_colordoor();
    check_constants(m);
    return m;
  }();
  return checked;
}

struct Tables {
  std::array<std::array<Door, 3>, 2> doors{};

  explicit Tables(const maze::Maze& m) {
    for (int w = 0; w < 2; ++w) {
      for (const maze::Door& d : m.walls()[static_cast<size_t>(w)].doors) {
        doors[w][d.slot] = Door{static_cast<Wall>(w), static_cast<Color>(d.color), d.first_column,
                                static_cast<float>(d.first_column), static_cast<float>(d.first_column + d.width),
                                d.x_center()};
      }
    }
  }
};

const Tables& tables() {
  static const Tables instance(map());
  return instance;
}

}  // namespace

std::string_view color_name(Color color) {
  switch (color) {
    case Color::kGreen: return "green";
    case Color::kBlue: return "blue";
    case Color::kRed: return "red";
  }
  return "?";
}

std::optional<Color> parse_color(std::string_view name) {
  for (Color c : kColors) {
    if (color_name(c) == name) return c;
  }
  return std::nullopt;
}

int wall_row(Wall wall) { return wall == Wall::kA ? kWallARow : kWallBRow; }

const Door& door_at_slot(Wall wall, int slot) {
  assert(slot >= 0 && slot < 3);
  return tables().doors[static_cast<int>(wall)][slot];
}

const Door& door_with_color(Wall wall, Color color) {
  for (const Door& door : tables().doors[static_cast<int>(wall)]) {
    if (door.color == color) return door;
  }
  assert(false && "every colour has a door on every wall");
  return tables().doors[0][0];
}

int door_slot_at_x(float x) {
  return map().door_slot_at_x(0, x);  // both walls have their doors in the same columns
}

int route_id(Color door_a, Color door_b) { return 3 * static_cast<int>(door_a) + static_cast<int>(door_b); }
Color route_color_a(int route) { return static_cast<Color>(route / 3); }
Color route_color_b(int route) { return static_cast<Color>(route % 3); }

std::string route_colors_text(int route, std::string_view separator) {
  std::string text(color_name(route_color_a(route)));
  text += separator;
  text += color_name(route_color_b(route));
  return text;
}

std::string route_short_label(int route) {
  return std::to_string(route) + " " + color_name(route_color_a(route)).front() +
         color_name(route_color_b(route)).front();
}

std::string_view region_name(Region region) {
  switch (region) {
    case Region::kWall: return "wall";
    case Region::kBottomRoom: return "bottom room";
    case Region::kMiddleRoom: return "middle room";
    case Region::kTopRoom: return "top room";
    case Region::kDoorA: return "wall A doors";
    case Region::kDoorB: return "wall B doors";
  }
  return "?";
}

bool is_wall_cell(int i, int j) { return map().is_wall_cell(i, j); }

bool is_wall_adjacent_cell(int i, int j) { return map().is_wall_adjacent_cell(i, j); }

Region region_of_cell(int i, int j) {
  if (is_wall_cell(i, j)) return Region::kWall;
  if (j == kWallARow) return Region::kDoorA;
  if (j == kWallBRow) return Region::kDoorB;
  if (j < kWallARow) return Region::kBottomRoom;
  if (j < kWallBRow) return Region::kMiddleRoom;
  return Region::kTopRoom;
}

int cell_of(float coordinate) { return map().cell_x(coordinate); }

std::optional<std::string> position_problem(float x, float y) { return map().position_problem(x, y); }

std::optional<std::string> state_problem(const State& s) { return map().state_problem(s); }

bool position_is_wall_adjacent(float x, float y) { return map().position_is_wall_adjacent(x, y); }

bool disc_overlaps_wall(float x, float y) { return map().disc_overlaps_wall(x, y); }

StepResult step(const State& state, const Action& action) { return map().step(state, action); }

void step_batch(BatchState states, std::span<const float> ax, std::span<const float> ay,
                std::span<uint8_t> collision, std::span<uint8_t> safe) {
  map().step_batch(states, ax, ay, collision, safe);
}

bool reached_goal(const State& state, float goal_x, float goal_y) { return map().reached_goal(state, goal_x, goal_y); }

float goal_distance(const State& state, float goal_x, float goal_y) { return maze::Maze::goal_distance(state, goal_x, goal_y); }

std::optional<Color> RouteTracker::last_color(Wall wall) const {
  const int slot = last_slot(wall);
  if (slot < 0) return std::nullopt;
  return door_at_slot(wall, slot).color;
}

}  // namespace slgp::colordoor
