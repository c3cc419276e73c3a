// A cost-to-go over the maze for a goal and a choice of doors (docs/PLANNER.md):
// the shortest travel distance to the goal through the chosen doors only, on
// a grid of nodes finer than the cells (Dijkstra, 8-connected), with travel
// near a wall made dearer (a clearance "inflation" from the wall geometry, as
// in robot costmaps) so the field's valleys run down door centres, not along
// walls, and travel through wall-adjacent cells dearer still (`unsafe_weight`),
// so it runs through fully safe corridors where the map has them. It is what `slgp`'s terminal cost reads instead of the paper's
// squared distance to y*, which has a local minimum under every wall segment.
// The field knows only the map (walls, doors, goal); safety still comes from
// the learned classifier. `choose_route` picks the doors of the shortest such
// route when no instruction names them.
#pragma once

#include <cstdint>
#include <vector>

#include "slgp/engine/maze.h"

namespace slgp::planner {

// The door slot (left to right) to pass at each wall, bottom to top; kAnyDoor
// leaves the wall's doors all open (a wall a one-door instruction leaves free).
inline constexpr int kAnyDoor = -1;
using DoorChoice = std::vector<int>;

struct FieldParams {
  int resolution = 4;             // nodes per cell along each axis
  float clearance = 1.0f;         // cells: distance from a wall below which travel costs more
  float clearance_weight = 3.0f;  // extra cost per cell travelled at zero clearance (linear to 0 at `clearance`)
  // Extra cost per cell travelled in a wall-adjacent cell (an unsafe step's
  // cell). Route choice then prefers a fully safe corridor, and where a route
  // has none the field falls along the path with the fewest unsafe cells. It
  // must exceed what the plan's safety term charges for crossing a cell
  // (c_w = 3 an unsafe step, 5 to 15 steps a cell at the planner's pace), or
  // waiting beside an unavoidable unsafe stretch costs less than crossing it
  // and the planner freezes: measured on a map whose doors are all two cells
  // wide, 15 and 30 freeze, 60 crosses in half the episodes, 100 in all
  // (docs/PLANNER.md).
  float unsafe_weight = 100.0f;
};

class RouteField {
 public:
  // `doors` has one entry per wall.
  RouteField(const maze::Maze& maze, float goal_x, float goal_y, DoorChoice doors, const FieldParams& params = {});

  // Cost-to-go at (x, y) in cells of (inflated) travel; bilinear between nodes,
  // clamped to the grid. Inside walls and closed doors it is large but finite.
  float operator()(float x, float y) const;

  float goal_x() const { return goal_x_; }
  float goal_y() const { return goal_y_; }
  const DoorChoice& doors() const { return doors_; }
  const FieldParams& params() const { return params_; }
  bool matches(const maze::Maze& maze, float goal_x, float goal_y, const DoorChoice& doors,
               const FieldParams& params) const;

 private:
  uint64_t maze_hash_;  // the map the field was made for
  float outside_;       // the value at a non-finite position: more than any travel through the maze
  float goal_x_, goal_y_;
  DoorChoice doors_;
  FieldParams params_;
  int columns_, rows_;        // nodes along x and along y
  std::vector<float> value_;  // rows_ × columns_, row-major by y
};

// The doors of the route whose field value at (x, y) is smallest (ties: the
// lower slots). A wall already crossed (the agent is above it) keeps kAnyDoor.
// Every route of the maze is tried (one field each).
DoorChoice choose_route(const maze::Maze& maze, float x, float y, float goal_x, float goal_y,
                        const FieldParams& params = {});

// Door slots named by lateral targets (door-crossing x per wall, NaN: any door):
// the door whose centre is nearest each target.
// One target per wall.
DoorChoice doors_from_targets(const maze::Maze& maze, const std::vector<float>& lateral_targets);

}  // namespace slgp::planner
