#include "slgp/engine/maze_corridors.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <deque>
#include <utility>

namespace slgp::maze {
namespace {

// Whether cell (i, j) may be entered on a path through the doors of `slots`.
bool passable(const Maze& maze, const std::vector<int>& slots, int i, int j) {
  if (maze.is_wall_cell(i, j)) return false;
  if (maze.door_color_at(i, j) < 0) return true;
  for (int w = 0; w < maze.wall_count(); ++w) {
    if (maze.walls()[static_cast<size_t>(w)].row != j) continue;
    const int wanted = slots[static_cast<size_t>(w)];
    return wanted < 0 || maze.door_slot_at_x(w, static_cast<float>(i) + 0.5f) == wanted;
  }
  return true;
}

}  // namespace

int fewest_unsafe_cells(const Maze& maze, const std::vector<int>& slots, float from_x, float from_y, float to_x,
                        float to_y, int* length) {
  const int width = maze.width(), height = maze.height();
  const auto index = [&](int i, int j) { return static_cast<size_t>(j) * static_cast<size_t>(width) + static_cast<size_t>(i); };
  const int si = maze.cell_x(from_x), sj = maze.cell_y(from_y), ti = maze.cell_x(to_x), tj = maze.cell_y(to_y);
  if (!passable(maze, slots, si, sj) || !passable(maze, slots, ti, tj)) return -1;
  // Cost = (unsafe cells entered, cells entered), lexicographic: a 0-1 BFS on the
  // first with a plain count as the tie-break (Dijkstra on pairs would do the same).
  std::vector<std::pair<int, int>> best(static_cast<size_t>(width) * static_cast<size_t>(height), {INT_MAX, INT_MAX});
  std::deque<std::pair<int, int>> open;
  best[index(si, sj)] = {maze.is_wall_adjacent_cell(si, sj) ? 1 : 0, 1};
  open.emplace_back(si, sj);
  constexpr int kDi[4] = {1, -1, 0, 0}, kDj[4] = {0, 0, 1, -1};
  while (!open.empty()) {
    const auto [i, j] = open.front();
    open.pop_front();
    const auto [unsafe, cells] = best[index(i, j)];
    for (int k = 0; k < 4; ++k) {
      const int ni = i + kDi[k], nj = j + kDj[k];
      if (ni < 0 || nj < 0 || ni >= width || nj >= height || !passable(maze, slots, ni, nj)) continue;
      const int extra = maze.is_wall_adjacent_cell(ni, nj) ? 1 : 0;
      const std::pair<int, int> cost{unsafe + extra, cells + 1};
      if (cost >= best[index(ni, nj)]) continue;
      best[index(ni, nj)] = cost;
      if (extra == 0) {
        open.emplace_front(ni, nj);
      } else {
        open.emplace_back(ni, nj);
      }
    }
  }
  const auto [unsafe, cells] = best[index(ti, tj)];
  if (unsafe == INT_MAX) return -1;
  if (length) *length = cells;
  return unsafe;
}

CorridorReport corridor_report(const Maze& maze) {
  CorridorReport report;
  const Region& start = maze.start();
  const Region& goal = maze.goal();
  for (int route = 0; route < maze.route_count(); ++route) {
    int length = 0;
    const int unsafe = fewest_unsafe_cells(maze, maze.route_slots(route), start.x_center(), start.y_center(),
                                           goal.x_center(), goal.y_center(), &length);
    report.unsafe_cells.push_back(unsafe);
    if (unsafe == 0) ++report.safe_routes;
    if (unsafe >= 0 && (report.fewest_unsafe < 0 || unsafe < report.fewest_unsafe)) report.fewest_unsafe = unsafe;
    report.longest_route_cells = std::max(report.longest_route_cells, length);
  }
  return report;
}

std::vector<bool> routes_with_safe_corridor(const Maze& maze) {
  const int width = maze.width(), height = maze.height();
  std::vector<bool> wall_row(static_cast<size_t>(height), false);
  for (const Wall& w : maze.walls()) wall_row[static_cast<size_t>(w.row)] = true;
  const auto safe = [&](int i, int j) {
    return i >= 0 && j >= 0 && i < width && j < height && !wall_row[static_cast<size_t>(j)] && !maze.is_wall_cell(i, j) &&
           !maze.is_wall_adjacent_cell(i, j);
  };
  // Connected components of the safe room cells (4-connected; wall rows separate rooms).
  std::vector<int> component(static_cast<size_t>(width) * static_cast<size_t>(height), -1);
  const auto at = [&](int i, int j) -> int& { return component[static_cast<size_t>(j) * static_cast<size_t>(width) + static_cast<size_t>(i)]; };
  int components = 0;
  for (int j = 0; j < height; ++j) {
    for (int i = 0; i < width; ++i) {
      if (!safe(i, j) || at(i, j) >= 0) continue;
      std::vector<std::pair<int, int>> stack{{i, j}};
      at(i, j) = components;
      while (!stack.empty()) {
        const auto [ci, cj] = stack.back();
        stack.pop_back();
        const std::pair<int, int> next[4] = {{ci + 1, cj}, {ci - 1, cj}, {ci, cj + 1}, {ci, cj - 1}};
        for (const auto& [ni, nj] : next) {
          if (safe(ni, nj) && at(ni, nj) < 0) {
            at(ni, nj) = components;
            stack.emplace_back(ni, nj);
          }
        }
      }
      ++components;
    }
  }
  // Each door: the components its safe cells touch below and above.
  struct Links {
    std::vector<int> below, above;
  };
  std::vector<std::vector<Links>> links(maze.walls().size());
  for (size_t w = 0; w < maze.walls().size(); ++w) {
    const Wall& wall = maze.walls()[w];
    for (const Door& door : wall.doors) {
      Links l;
      for (int i = door.first_column; i < door.first_column + door.width; ++i) {
        if (maze.is_wall_adjacent_cell(i, wall.row)) continue;
        if (safe(i, wall.row - 1)) l.below.push_back(at(i, wall.row - 1));
        if (safe(i, wall.row + 1)) l.above.push_back(at(i, wall.row + 1));
      }
      links[w].push_back(std::move(l));
    }
  }
  const auto region_components = [&](const Region& r) {
    std::vector<int> found;
    for (int j = static_cast<int>(std::floor(r.y_min)); j < static_cast<int>(std::ceil(r.y_max)); ++j)
      for (int i = static_cast<int>(std::floor(r.x_min)); i < static_cast<int>(std::ceil(r.x_max)); ++i)
        if (safe(i, j)) found.push_back(at(i, j));
    return found;
  };
  const std::vector<int> start = region_components(maze.start()), goal = region_components(maze.goal());
  const auto meets = [](const std::vector<int>& a, const std::vector<int>& b) {
    return std::any_of(a.begin(), a.end(), [&](int x) { return std::find(b.begin(), b.end(), x) != b.end(); });
  };
  std::vector<bool> result;
  for (int route = 0; route < maze.route_count(); ++route) {
    const std::vector<int> slots = maze.route_slots(route);
    std::vector<int> reached = start;
    bool ok = true;
    for (size_t w = 0; w < slots.size() && ok; ++w) {
      const Links& l = links[w][static_cast<size_t>(slots[w])];
      ok = meets(reached, l.below);
      reached = l.above;
    }
    result.push_back(ok && meets(reached, goal));
  }
  return result;
}

}  // namespace slgp::maze
