// The simulator on a Maze (maze.h, SPEC §2): physics, safety labels, routes
// and the route tracker, reading the map's cells and constants only.
#include <algorithm>
#include <cassert>
#include <cmath>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"

namespace slgp::maze {
namespace {

int clamped_cell(float coordinate, int size) {
  // Clamped as a float first: converting an out-of-range float to int is undefined.
  if (!(coordinate >= 0.0f)) return 0;
  if (coordinate >= static_cast<float>(size - 1)) return size - 1;
  return static_cast<int>(std::floor(coordinate));
}

float clip_action(float a) { return std::clamp(a, -1.0f, 1.0f); }

// The door's rank by palette order among its wall's doors: the route digit.
int color_rank(const Wall& wall, const Door& door) {
  return static_cast<int>(
      std::count_if(wall.doors.begin(), wall.doors.end(), [&](const Door& d) { return d.color < door.color; }));
}

}  // namespace

int Maze::route_id(std::span<const int> slots) const {
  assert(slots.size() == walls_.size());
  int id = 0;
  for (size_t w = 0; w < walls_.size(); ++w) {
    const Wall& wall = walls_[w];
    assert(slots[w] >= 0 && slots[w] < static_cast<int>(wall.doors.size()));
    id = id * static_cast<int>(wall.doors.size()) + color_rank(wall, wall.doors[static_cast<size_t>(slots[w])]);
  }
  return id;
}

std::vector<int> Maze::route_colors(int route) const {
  std::vector<int> colors = route_slots(route);
  for (size_t w = 0; w < colors.size(); ++w) colors[w] = door(static_cast<int>(w), colors[w]).color;
  return colors;
}

std::string Maze::route_colors_text(int route, std::string_view separator) const {
  std::string text;
  for (const int color : route_colors(route)) {
    if (!text.empty()) text += separator;
    text += palette_[static_cast<size_t>(color)];
  }
  return text;
}

std::string Maze::route_short_label(int route) const {
  std::string label = std::to_string(route) + " ";
  for (const int color : route_colors(route)) label += palette_[static_cast<size_t>(color)].front();
  return label;
}

std::vector<int> Maze::route_slots(int route) const {
  assert(route >= 0 && route < route_count());
  std::vector<int> slots(walls_.size(), -1);
  for (size_t k = walls_.size(); k-- > 0;) {
    const Wall& wall = walls_[k];
    const int doors = static_cast<int>(wall.doors.size());
    const int rank = route % doors;
    route /= doors;
    for (const Door& door : wall.doors) {
      if (color_rank(wall, door) == rank) slots[k] = door.slot;
    }
  }
  return slots;
}

int Maze::door_slot_at_x(int wall, float x) const {
  for (const Door& door : walls_[static_cast<size_t>(wall)].doors) {
    const float lo = static_cast<float>(door.first_column);
    if (x >= lo && x < lo + static_cast<float>(door.width)) return door.slot;
  }
  return -1;
}

int Maze::slot_with_color(int wall, int color) const {
  for (const Door& door : walls_[static_cast<size_t>(wall)].doors) {
    if (door.color == color) return door.slot;
  }
  return -1;
}

std::string Maze::wall_name(int wall) { return std::string(1, static_cast<char>('A' + wall)); }

std::string Maze::region_at(int i, int j) const {
  if (is_wall_cell(i, j)) return "wall";
  const int walls = static_cast<int>(walls_.size());
  int below = 0;  // walls below row j
  for (int w = 0; w < walls; ++w) {
    if (walls_[static_cast<size_t>(w)].row == j) return fmt::format("wall {} doors", wall_name(w));
    if (walls_[static_cast<size_t>(w)].row < j) below = w + 1;
  }
  if (below == 0) return "bottom room";
  if (below == walls) return "top room";
  if (walls == 2) return "middle room";
  return fmt::format("room between walls {} and {}", wall_name(below - 1), wall_name(below));
}

int Maze::cell_x(float x) const { return clamped_cell(x, width_); }
int Maze::cell_y(float y) const { return clamped_cell(y, height_); }

bool Maze::position_is_wall_adjacent(float x, float y) const { return is_wall_adjacent_cell(cell_x(x), cell_y(y)); }

bool Maze::disc_overlaps_wall(float x, float y) const {
  const float radius = physics_.radius;
  const int i0 = cell_x(x - radius), i1 = cell_x(x + radius);
  const int j0 = cell_y(y - radius), j1 = cell_y(y + radius);
  const float r2 = radius * radius;
  for (int i = i0; i <= i1; ++i) {
    for (int j = j0; j <= j1; ++j) {
      if (wall_[static_cast<size_t>(j * width_ + i)] == 0) continue;
      // Distance from the centre to the closest point of the cell's square.
      const float dx = x - std::clamp(x, static_cast<float>(i), static_cast<float>(i + 1));
      const float dy = y - std::clamp(y, static_cast<float>(j), static_cast<float>(j + 1));
      if (dx * dx + dy * dy < r2) return true;
    }
  }
  return false;
}

std::optional<std::string> Maze::position_problem(float x, float y) const {
  if (!std::isfinite(x) || !std::isfinite(y)) return "is not a finite position";
  if (x < 0 || x > static_cast<float>(width_) || y < 0 || y > static_cast<float>(height_)) {
    return fmt::format("is outside the maze [0, {}] x [0, {}]", width_, height_);
  }
  if (disc_overlaps_wall(x, y)) {
    return fmt::format("is not free: the agent disc (radius {:g}) overlaps a wall cell", physics_.radius);
  }
  return std::nullopt;
}

std::optional<std::string> Maze::state_problem(const State& s) const {
  if (auto problem = position_problem(s.x, s.y)) return problem;
  constexpr float kTolerance = 1e-3f;
  const float top = top_speed();
  if (!(std::abs(s.vx) <= top + kTolerance) || !(std::abs(s.vy) <= top + kTolerance)) {
    return fmt::format("moves faster than the top speed of {:g} cells/s on an axis (|vx|, |vy| <= {:g})", top, top);
  }
  return std::nullopt;
}

StepResult Maze::step(const State& state, const Action& action) const {
  const Physics& k = physics_;
  StepResult result;
  State& next = result.next;
  next.vx = k.damping * state.vx + k.action_gain * clip_action(action.ax);
  next.vy = k.damping * state.vy + k.action_gain * clip_action(action.ay);
  next.x = state.x + next.vx * k.dt;
  next.y = state.y;
  if (disc_overlaps_wall(next.x, next.y)) {
    next.x = state.x;
    next.vx = 0.0f;
    result.collision = true;
  }
  next.y = state.y + next.vy * k.dt;
  if (disc_overlaps_wall(next.x, next.y)) {
    next.y = state.y;
    next.vy = 0.0f;
    result.collision = true;
  }
  result.safe = !result.collision && !position_is_wall_adjacent(next.x, next.y);
  return result;
}

void Maze::step_batch(BatchState states, std::span<const float> ax, std::span<const float> ay,
                      std::span<uint8_t> collision, std::span<uint8_t> safe) const {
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

bool Maze::reached_goal(const State& state, float goal_x, float goal_y) const {
  return goal_distance(state, goal_x, goal_y) < physics_.success_radius;
}

float Maze::goal_distance(const State& state, float goal_x, float goal_y) {
  return std::hypot(state.x - goal_x, state.y - goal_y);
}

RouteTracker::RouteTracker(const Maze& maze) : maze_(&maze), last_slot_(maze.walls().size(), -1) {}

void RouteTracker::reset() { std::fill(last_slot_.begin(), last_slot_.end(), -1); }

void RouteTracker::observe(const State& previous, const State& next) {
  for (size_t w = 0; w < last_slot_.size(); ++w) {
    const float line = static_cast<float>(maze_->walls()[w].row) + 0.5f;
    if (previous.y < line && next.y >= line) {
      const float t = (line - previous.y) / (next.y - previous.y);
      const float x = previous.x + t * (next.x - previous.x);
      const int slot = maze_->door_slot_at_x(static_cast<int>(w), x);
      if (slot >= 0) last_slot_[w] = slot;
    }
  }
}

int RouteTracker::route() const {
  if (std::find(last_slot_.begin(), last_slot_.end(), -1) != last_slot_.end()) return -1;
  return maze_->route_id(last_slot_);
}

const Maze& bundled_colordoor() {
  static const Maze maze = Maze::parse(bundled_colordoor_text(), "assets/maps/colordoor.map (bundled)");
  return maze;
}

}  // namespace slgp::maze
