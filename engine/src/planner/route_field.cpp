#include "slgp/engine/planner/route_field.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

namespace slgp::planner {
namespace {

// Travel through a wall node costs this much per cell: more than any detour
// through the maze, so the field is finite everywhere but never routes
// through a wall or a closed door.
constexpr float kBlockedCost = 1000.0f;

bool door_closed(const maze::Maze& maze, int i, int j, const DoorChoice& doors) {
  for (int w = 0; w < maze.wall_count(); ++w) {
    if (j != maze.walls()[static_cast<size_t>(w)].row || doors[static_cast<size_t>(w)] == kAnyDoor) continue;
    const int slot = maze.door_slot_at_x(w, static_cast<float>(i) + 0.5f);
    return slot >= 0 && slot != doors[static_cast<size_t>(w)];
  }
  return false;
}

// Distance from (x, y) to the nearest wall cell within `reach` cells (or `reach` + 1).
float wall_distance(const maze::Maze& maze, float x, float y, int reach) {
  const int ci = maze.cell_x(x), cj = maze.cell_y(y);
  float best = static_cast<float>(reach + 1);
  for (int i = std::max(0, ci - reach); i <= std::min(maze.width() - 1, ci + reach); ++i) {
    for (int j = std::max(0, cj - reach); j <= std::min(maze.height() - 1, cj + reach); ++j) {
      if (!maze.is_wall_cell(i, j)) continue;
      const float dx = std::max({static_cast<float>(i) - x, 0.0f, x - static_cast<float>(i + 1)});
      const float dy = std::max({static_cast<float>(j) - y, 0.0f, y - static_cast<float>(j + 1)});
      best = std::min(best, std::hypot(dx, dy));
    }
  }
  return best;
}

}  // namespace

RouteField::RouteField(const maze::Maze& maze, float goal_x, float goal_y, DoorChoice doors,
                       const FieldParams& params)
    : maze_hash_(maze.hash()),
      outside_(kBlockedCost * static_cast<float>(maze.width() + maze.height())),
      goal_x_(goal_x), goal_y_(goal_y), doors_(std::move(doors)), params_(params) {
  assert(static_cast<int>(doors_.size()) == maze.wall_count());
  const int r = std::max(1, params.resolution);
  columns_ = maze.width() * r;
  rows_ = maze.height() * r;
  const auto n = static_cast<size_t>(columns_) * static_cast<size_t>(rows_);
  const float spacing = 1.0f / static_cast<float>(r);
  const int reach = static_cast<int>(std::ceil(params.clearance)) + 1;
  // Cost per cell travelled at each node, and whether its cell is wall-adjacent.
  std::vector<float> weight(n);
  std::vector<uint8_t> unsafe(n, 0);
  for (int v = 0; v < rows_; ++v) {
    for (int u = 0; u < columns_; ++u) {
      const int i = u / r, j = v / r;
      float w = 1.0f;
      if (maze.is_wall_cell(i, j) || door_closed(maze, i, j, doors_)) {
        w = kBlockedCost;
      } else if (params.clearance > 0.0f && params.clearance_weight > 0.0f) {
        const float d = wall_distance(maze, (static_cast<float>(u) + 0.5f) * spacing,
                                      (static_cast<float>(v) + 0.5f) * spacing, reach);
        w += params.clearance_weight * std::max(0.0f, 1.0f - d / params.clearance);
      }
      weight[static_cast<size_t>(v) * columns_ + u] = w;
      unsafe[static_cast<size_t>(v) * columns_ + u] = maze.is_wall_adjacent_cell(i, j) ? 1 : 0;
    }
  }
  // Dijkstra from the nodes around the goal, seeded with their straight-line distance.
  value_.assign(n, std::numeric_limits<float>::infinity());
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
  const int gu = std::clamp(static_cast<int>(std::floor(goal_x * static_cast<float>(r) - 0.5f)), 0, columns_ - 2);
  const int gv = std::clamp(static_cast<int>(std::floor(goal_y * static_cast<float>(r) - 0.5f)), 0, rows_ - 2);
  for (int v = gv; v <= gv + 1; ++v) {
    for (int u = gu; u <= gu + 1; ++u) {
      const int g = v * columns_ + u;
      value_[static_cast<size_t>(g)] = weight[static_cast<size_t>(g)] *
                                       std::hypot((static_cast<float>(u) + 0.5f) * spacing - goal_x,
                                                  (static_cast<float>(v) + 0.5f) * spacing - goal_y);
      open.emplace(value_[static_cast<size_t>(g)], g);
    }
  }
  constexpr int kDu[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  constexpr int kDv[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  while (!open.empty()) {
    const auto [d, node] = open.top();
    open.pop();
    if (d > value_[static_cast<size_t>(node)]) continue;
    const int u = node % columns_, v = node / columns_;
    for (int k = 0; k < 8; ++k) {
      const int nu = u + kDu[k], nv = v + kDv[k];
      if (nu < 0 || nv < 0 || nu >= columns_ || nv >= rows_) continue;
      const int next = nv * columns_ + nu;
      const float length = (k < 4 ? 1.0f : std::sqrt(2.0f)) * spacing;
      // A diagonal step between two nodes whose side nodes are both blocked
      // passes through the point where two wall cells touch: no disc fits, so it
      // is no move at all. One whose side nodes are both unsafe slips through a
      // corner of two wall-adjacent cells: it counts as unsafe.
      float unsafe_share = 0.5f * static_cast<float>(unsafe[static_cast<size_t>(node)] + unsafe[static_cast<size_t>(next)]);
      if (k >= 4) {
        const size_t a = static_cast<size_t>(v) * columns_ + nu, b = static_cast<size_t>(nv) * columns_ + u;
        if (weight[a] >= kBlockedCost && weight[b] >= kBlockedCost) continue;
        unsafe_share = std::max(unsafe_share, static_cast<float>(std::min(unsafe[a], unsafe[b])));
      }
      const float step = length * (0.5f * (weight[static_cast<size_t>(node)] + weight[static_cast<size_t>(next)]) +
                                   params.unsafe_weight * unsafe_share);
      if (d + step < value_[static_cast<size_t>(next)]) {
        value_[static_cast<size_t>(next)] = d + step;
        open.emplace(d + step, next);
      }
    }
  }
}

float RouteField::operator()(float x, float y) const {
  const float r = static_cast<float>(params_.resolution);
  const float fu = std::clamp(x * r - 0.5f, 0.0f, static_cast<float>(columns_ - 1));
  const float fv = std::clamp(y * r - 0.5f, 0.0f, static_cast<float>(rows_ - 1));
  if (!std::isfinite(fu) || !std::isfinite(fv)) return outside_;
  const int u0 = std::min(static_cast<int>(fu), columns_ - 2), v0 = std::min(static_cast<int>(fv), rows_ - 2);
  const float a = fu - static_cast<float>(u0), b = fv - static_cast<float>(v0);
  const float* row0 = &value_[static_cast<size_t>(v0) * columns_ + u0];
  const float* row1 = row0 + columns_;
  return (1 - b) * ((1 - a) * row0[0] + a * row0[1]) + b * ((1 - a) * row1[0] + a * row1[1]);
}

bool RouteField::matches(const maze::Maze& maze, float goal_x, float goal_y, const DoorChoice& doors,
                         const FieldParams& params) const {
  return maze.hash() == maze_hash_ && goal_x == goal_x_ && goal_y == goal_y_ && doors == doors_ && params.resolution == params_.resolution &&
         params.clearance == params_.clearance && params.clearance_weight == params_.clearance_weight &&
         params.unsafe_weight == params_.unsafe_weight;
}

DoorChoice choose_route(const maze::Maze& maze, float x, float y, float goal_x, float goal_y,
                        const FieldParams& params) {
  // Routes by slots, odometer order (the last wall fastest), so ties keep the lower slots.
  DoorChoice slots(static_cast<size_t>(maze.wall_count()), 0);
  DoorChoice best = slots;
  float best_value = std::numeric_limits<float>::infinity();
  while (true) {
    const float value = RouteField(maze, goal_x, goal_y, slots, params)(x, y);
    if (value < best_value) {
      best_value = value;
      best = slots;
    }
    int w = maze.wall_count() - 1;
    for (; w >= 0; --w) {
      const auto k = static_cast<size_t>(w);
      if (++slots[k] < static_cast<int>(maze.walls()[k].doors.size())) break;
      slots[k] = 0;
    }
    if (w < 0) return best;
  }
}

DoorChoice doors_from_targets(const maze::Maze& maze, const std::vector<float>& lateral_targets) {
  assert(static_cast<int>(lateral_targets.size()) == maze.wall_count());
  DoorChoice doors(lateral_targets.size(), kAnyDoor);
  for (size_t w = 0; w < lateral_targets.size(); ++w) {
    const float target = lateral_targets[w];
    if (std::isnan(target)) continue;
    float nearest = std::numeric_limits<float>::infinity();
    for (const maze::Door& door : maze.walls()[w].doors) {
      const float distance = std::abs(door.x_center() - target);
      if (distance < nearest) {
        nearest = distance;
        doors[w] = door.slot;
      }
    }
  }
  return doors;
}

}  // namespace slgp::planner
