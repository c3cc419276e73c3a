// The ColorDoor point-maze (SPEC §2): a 19×19 grid of unit cells with a border
// and two interior walls, each with three coloured doors; a point-mass disc
// with damped velocity dynamics and axis-by-axis collision resolution. This is
// the ground truth for data, safety labels and evaluation. It knows nothing of
// learned models or rendering.
//
// The layout and physics come from the bundled map (maze::bundled_colordoor(),
// assets/maps/colordoor.map): every function here asks that Maze. This header
// is the fixed-layout view of it (two walls, three doors each, the Color and
// Wall enums, the constants below) for the modules not yet moved onto Maze
// (issue 18); the first use checks that the map still agrees with the constants.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "slgp/engine/maze.h"

namespace slgp::colordoor {

inline constexpr int kGridSize = 19;
inline constexpr int kStateDim = 4;   // (x, y, vx, vy)
inline constexpr int kActionDim = 2;  // (ax, ay) in [-1, 1]^2
inline constexpr float kDt = 0.1f;
inline constexpr float kDamping = 0.95f;
inline constexpr float kActionGain = 0.1f;
inline constexpr float kTopSpeed = kActionGain / (1.0f - kDamping);  // 2 cells/s
inline constexpr float kAgentRadius = 0.2f;
inline constexpr float kSuccessRadius = 1.0f;
inline constexpr int kMaxEpisodeSteps = 800;
inline constexpr int kWallARow = 6;
inline constexpr int kWallBRow = 12;
inline constexpr int kNumDoorsPerWall = 3;
inline constexpr int kNumRoutes = 9;
inline constexpr int kDoorWidth = 3;
// First column of each door, left to right (columns {2,3,4}, {8,9,10}, {14,15,16}).
inline constexpr std::array<int, kNumDoorsPerWall> kDoorFirstColumn = {2, 8, 14};

enum class Color : uint8_t { kGreen = 0, kBlue = 1, kRed = 2 };
inline constexpr std::array<Color, 3> kColors = {Color::kGreen, Color::kBlue, Color::kRed};
std::string_view color_name(Color color);
std::optional<Color> parse_color(std::string_view name);

enum class Wall : uint8_t { kA = 0, kB = 1 };
int wall_row(Wall wall);

// A door: which wall, its colour, its column range [x_min, x_max) and centre.
struct Door {
  Wall wall;
  Color color;
  int first_column;
  float x_min, x_max, x_center;
};
// The door of `wall` with slot index 0..2 (left to right) or with a colour.
const Door& door_at_slot(Wall wall, int slot);
const Door& door_with_color(Wall wall, Color color);
// The slot (0..2) of the door whose columns contain x, or -1.
int door_slot_at_x(float x);

// Route ids 0..8 = 3·colour(A) + colour(B), colours ordered green, blue, red.
int route_id(Color door_a, Color door_b);
Color route_color_a(int route);
Color route_color_b(int route);
// A route's door colours, wall A first, joined by `separator`: "red, green"
// with ", ", "red then green" with " then " — the one place a route is named.
std::string route_colors_text(int route, std::string_view separator = ", ");
// Its id and the colours' initials, for table headers: "6 rg".
std::string route_short_label(int route);

enum class Region : uint8_t { kWall, kBottomRoom, kMiddleRoom, kTopRoom, kDoorA, kDoorB };
std::string_view region_name(Region region);

bool is_wall_cell(int i, int j);
// A free cell with a wall cell among its 8 neighbours.
bool is_wall_adjacent_cell(int i, int j);
Region region_of_cell(int i, int j);
// Cell index of a coordinate (floor), clamped to the grid (NaN: cell 0).
int cell_of(float coordinate);
bool position_is_wall_adjacent(float x, float y);
// True when a disc of kAgentRadius at (x, y) overlaps a wall cell.
bool disc_overlaps_wall(float x, float y);

using State = maze::State;

// Why (x, y) is not a place for the agent — not finite, outside the maze, or
// the disc overlaps a wall — or nothing when it is free.
std::optional<std::string> position_problem(float x, float y);
// As position_problem, and a speed above kTopSpeed on either axis (no state the
// dynamics reach moves faster).
std::optional<std::string> state_problem(const State& state);
using Action = maze::Action;
using StepResult = maze::StepResult;

// One step of the dynamics: a clipped to [-1,1]^2; v' = 0.95 v + 0.1 a;
// p' = p + v' dt, resolved axis by axis (x first, then y): a blocked component
// of position is held and its velocity zeroed, so the disc slides along walls.
StepResult step(const State& state, const Action& action);

// The same step for many agents at once, structure of arrays. Every span has
// the same length n; `collision` and `safe` receive 0/1.
using BatchState = maze::BatchState;
void step_batch(BatchState states, std::span<const float> ax, std::span<const float> ay,
                std::span<uint8_t> collision, std::span<uint8_t> safe);

// Start and goal regions: the interior (not wall-adjacent) cells of the bottom
// and top rooms: x in [2, 17), y in [2, 5) for the start, [14, 17) for the goal.
struct Box {
  float x_min, x_max, y_min, y_max;
  bool contains(float x, float y) const { return x >= x_min && x < x_max && y >= y_min && y < y_max; }
};
inline constexpr Box kStartRegion = {2.0f, 17.0f, 2.0f, 5.0f};
inline constexpr Box kGoalRegion = {2.0f, 17.0f, 14.0f, 17.0f};

bool reached_goal(const State& state, float goal_x, float goal_y);
float goal_distance(const State& state, float goal_x, float goal_y);

// Tracks the route taken: the door of the last upward crossing of each wall,
// where a crossing is the agent's centre passing the wall's middle line
// (y = row + 0.5) from below.
// (maze::RouteTracker on the bundled map, with ColorDoor's Wall and Color.)
class RouteTracker {
 public:
  RouteTracker() : tracker_(maze::bundled_colordoor()) {}
  void reset() { tracker_.reset(); }
  void observe(const State& previous, const State& next) { tracker_.observe(previous, next); }
  // Slot (0..2) of the last upward crossing of the wall, or -1 if none yet.
  int last_slot(Wall wall) const { return tracker_.last_slot(static_cast<int>(wall)); }
  std::optional<Color> last_color(Wall wall) const;
  // The route id once both walls have been crossed upward, otherwise -1.
  int route() const { return tracker_.route(); }

 private:
  maze::RouteTracker tracker_;
};

}  // namespace slgp::colordoor
