#include "slgp/engine/colordoor.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace slgp::colordoor {
namespace {

// Door colours by slot (left to right) for each wall (SPEC §2).
constexpr std::array<std::array<Color, 3>, 2> kSlotColors = {{
    {Color::kGreen, Color::kBlue, Color::kRed},  // wall A
    {Color::kRed, Color::kGreen, Color::kBlue},  // wall B
}};

struct Tables {
  std::array<std::array<bool, kGridSize>, kGridSize> wall{};           // [i][j]
  std::array<std::array<bool, kGridSize>, kGridSize> wall_adjacent{};  // [i][j]
  std::array<std::array<Door, 3>, 2> doors{};

  Tables() {
    for (int w = 0; w < 2; ++w) {
      for (int slot = 0; slot < 3; ++slot) {
        const int first = kDoorFirstColumn[slot];
        doors[w][slot] = Door{static_cast<Wall>(w), kSlotColors[w][slot], first,
                              static_cast<float>(first), static_cast<float>(first + kDoorWidth),
                              first + 0.5f * kDoorWidth};
      }
    }
    for (int i = 0; i < kGridSize; ++i) {
      for (int j = 0; j < kGridSize; ++j) {
        const bool border = i == 0 || j == 0 || i == kGridSize - 1 || j == kGridSize - 1;
        bool interior = false;
        if (j == kWallARow || j == kWallBRow) {
          interior = true;
          for (int first : kDoorFirstColumn) {
            if (i >= first && i < first + kDoorWidth) interior = false;
          }
        }
        wall[i][j] = border || interior;
      }
    }
    for (int i = 0; i < kGridSize; ++i) {
      for (int j = 0; j < kGridSize; ++j) {
        if (wall[i][j]) continue;
        bool adjacent = false;
        for (int di = -1; di <= 1; ++di) {
          for (int dj = -1; dj <= 1; ++dj) {
            const int ni = i + di, nj = j + dj;
            if (ni < 0 || nj < 0 || ni >= kGridSize || nj >= kGridSize) continue;
            adjacent = adjacent || wall[ni][nj];
          }
        }
        wall_adjacent[i][j] = adjacent;
      }
    }
  }
};

const Tables& tables() {
  static const Tables instance;
  return instance;
}

float clip_action(float a) { return std::clamp(a, -1.0f, 1.0f); }

// One axis of motion against the wall cells: returns whether the move was blocked.
inline bool blocked(float x, float y) { return disc_overlaps_wall(x, y); }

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
  for (int slot = 0; slot < 3; ++slot) {
    const float lo = static_cast<float>(kDoorFirstColumn[slot]);
    if (x >= lo && x < lo + kDoorWidth) return slot;
  }
  return -1;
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

bool is_wall_cell(int i, int j) {
  if (i < 0 || j < 0 || i >= kGridSize || j >= kGridSize) return true;
  return tables().wall[i][j];
}

bool is_wall_adjacent_cell(int i, int j) {
  if (i < 0 || j < 0 || i >= kGridSize || j >= kGridSize) return false;
  return tables().wall_adjacent[i][j];
}

Region region_of_cell(int i, int j) {
  if (is_wall_cell(i, j)) return Region::kWall;
  if (j == kWallARow) return Region::kDoorA;
  if (j == kWallBRow) return Region::kDoorB;
  if (j < kWallARow) return Region::kBottomRoom;
  if (j < kWallBRow) return Region::kMiddleRoom;
  return Region::kTopRoom;
}

int cell_of(float coordinate) {
  // Clamped as a float first: converting an out-of-range float to int is undefined.
  if (!(coordinate >= 0.0f)) return 0;
  if (coordinate >= static_cast<float>(kGridSize - 1)) return kGridSize - 1;
  return static_cast<int>(std::floor(coordinate));
}

std::optional<std::string> position_problem(float x, float y) {
  if (!std::isfinite(x) || !std::isfinite(y)) return "is not a finite position";
  const float size = static_cast<float>(kGridSize);
  if (x < 0 || x > size || y < 0 || y > size) return "is outside the maze [0, 19] x [0, 19]";
  if (disc_overlaps_wall(x, y)) return "is not free: the agent disc (radius 0.2) overlaps a wall cell";
  return std::nullopt;
}

std::optional<std::string> state_problem(const State& s) {
  if (auto problem = position_problem(s.x, s.y)) return problem;
  constexpr float kTolerance = 1e-3f;
  if (!(std::abs(s.vx) <= kTopSpeed + kTolerance) || !(std::abs(s.vy) <= kTopSpeed + kTolerance)) {
    return "moves faster than the top speed of 2 cells/s on an axis (|vx|, |vy| <= 2)";
  }
  return std::nullopt;
}

bool position_is_wall_adjacent(float x, float y) { return is_wall_adjacent_cell(cell_of(x), cell_of(y)); }

bool disc_overlaps_wall(float x, float y) {
  const Tables& t = tables();
  const int i0 = cell_of(x - kAgentRadius), i1 = cell_of(x + kAgentRadius);
  const int j0 = cell_of(y - kAgentRadius), j1 = cell_of(y + kAgentRadius);
  constexpr float r2 = kAgentRadius * kAgentRadius;
  for (int i = i0; i <= i1; ++i) {
    for (int j = j0; j <= j1; ++j) {
      if (!t.wall[i][j]) continue;
      // Distance from the centre to the closest point of the cell's square.
      const float dx = x - std::clamp(x, static_cast<float>(i), static_cast<float>(i + 1));
      const float dy = y - std::clamp(y, static_cast<float>(j), static_cast<float>(j + 1));
      if (dx * dx + dy * dy < r2) return true;
    }
  }
  return false;
}

StepResult step(const State& state, const Action& action) {
  StepResult result;
  State& next = result.next;
  next.vx = kDamping * state.vx + kActionGain * clip_action(action.ax);
  next.vy = kDamping * state.vy + kActionGain * clip_action(action.ay);
  next.x = state.x + next.vx * kDt;
  next.y = state.y;
  if (blocked(next.x, next.y)) {
    next.x = state.x;
    next.vx = 0.0f;
    result.collision = true;
  }
  next.y = state.y + next.vy * kDt;
  if (blocked(next.x, next.y)) {
    next.y = state.y;
    next.vy = 0.0f;
    result.collision = true;
  }
  result.safe = !result.collision && !position_is_wall_adjacent(next.x, next.y);
  return result;
}

void step_batch(BatchState states, std::span<const float> ax, std::span<const float> ay,
                std::span<uint8_t> collision, std::span<uint8_t> safe) {
  const size_t n = states.x.size();
  assert(states.y.size() == n && states.vx.size() == n && states.vy.size() == n);
  assert(ax.size() == n && ay.size() == n && collision.size() == n && safe.size() == n);
  for (size_t k = 0; k < n; ++k) {
    const StepResult r = step({states.x[k], states.y[k], states.vx[k], states.vy[k]}, {ax[k], ay[k]});
    states.x[k] = r.next.x;
    states.y[k] = r.next.y;
    states.vx[k] = r.next.vx;
    states.vy[k] = r.next.vy;
    collision[k] = r.collision;
    safe[k] = r.safe;
  }
}

bool reached_goal(const State& state, float goal_x, float goal_y) {
  return goal_distance(state, goal_x, goal_y) < kSuccessRadius;
}

float goal_distance(const State& state, float goal_x, float goal_y) {
  return std::hypot(state.x - goal_x, state.y - goal_y);
}

void RouteTracker::reset() { last_slot_ = {-1, -1}; }

void RouteTracker::observe(const State& previous, const State& next) {
  for (int w = 0; w < 2; ++w) {
    const float line = wall_row(static_cast<Wall>(w)) + 0.5f;
    if (previous.y < line && next.y >= line) {
      const float t = (line - previous.y) / (next.y - previous.y);
      const float x = previous.x + t * (next.x - previous.x);
      const int slot = door_slot_at_x(x);
      if (slot >= 0) last_slot_[w] = slot;
    }
  }
}

std::optional<Color> RouteTracker::last_color(Wall wall) const {
  const int slot = last_slot_[static_cast<int>(wall)];
  if (slot < 0) return std::nullopt;
  return door_at_slot(wall, slot).color;
}

int RouteTracker::route() const {
  const auto a = last_color(Wall::kA);
  const auto b = last_color(Wall::kB);
  if (!a || !b) return -1;
  return route_id(*a, *b);
}

}  // namespace slgp::colordoor
