// What a map offers a safe agent (issue 30): for each route, the fewest
// wall-adjacent cells a path from the start region to the goal region must
// enter when it passes through that route's doors only (a 0-1 breadth-first
// search over the free cells, 4-connected: a continuous agent cannot slip
// between two cells that touch only at a corner). A route with none has a
// fully safe corridor. `slgp env check-map` reports it, the generator keeps
// obstacles from taking a route's corridor away, and the tests use it to
// build maps without one.
#pragma once

#include <vector>

#include "slgp/engine/maze.h"

namespace slgp::maze {

struct CorridorReport {
  std::vector<int> unsafe_cells;  // per route: the fewest wall-adjacent cells on the way (-1: no path)
  int safe_routes = 0;            // routes with a fully safe corridor (0 unsafe cells)
  int fewest_unsafe = -1;         // the smallest entry of unsafe_cells
  int longest_route_cells = 0;    // the most cells a shortest route path (start centre to goal centre) takes
};

CorridorReport corridor_report(const Maze& maze);

// Per route: whether a fully safe corridor joins a safe cell of the start
// region to one of the goal region. Linear in the cells plus routes × walls
// (the safe cells of each room as connected components, each door linking
// the components it touches below and above), for the generator's checks.
std::vector<bool> routes_with_safe_corridor(const Maze& maze);

// The fewest wall-adjacent cells entered by a 4-connected path through free
// cells from (from_x, from_y) to (to_x, to_y) using only the doors of `slots`
// (one slot per wall; -1 leaves a wall's doors all open); -1 when none exists.
// `length` receives the number of cells of the cheapest such path (fewest
// unsafe cells, then fewest cells) when not null.
int fewest_unsafe_cells(const Maze& maze, const std::vector<int>& slots, float from_x, float from_y, float to_x,
                        float to_y, int* length = nullptr);

}  // namespace slgp::maze
