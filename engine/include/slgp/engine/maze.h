// A maze read from a map file (docs/MAPS.md): a grid of unit cells with a
// wall border, rooms separated by horizontal walls, each wall with doors of
// named colours, start and goal regions, and the physics constants. Every
// malformed map is refused with the line and what to change. The maze is
// also the simulator (SPEC §2): the point-mass step with axis-by-axis
// collision resolution, the safety label, regions, routes and the route
// tracker, on this map's cells and constants. ColorDoor is
// assets/maps/colordoor.map, compiled in as bundled_colordoor(); colordoor.h
// is its fixed-layout view for the modules not yet moved onto Maze.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace slgp::maze {

inline constexpr int kFormatVersion = 1;

struct Physics {
  float dt = 0.1f;
  float damping = 0.95f;
  float action_gain = 0.1f;
  float radius = 0.2f;          // the agent's disc
  float success_radius = 1.0f;  // ‖p − goal‖ below this ends an episode
  int max_steps = 800;
};

// An axis-aligned region [x_min, x_max) × [y_min, y_max) in cell units.
struct Region {
  float x_min = 0, x_max = 0, y_min = 0, y_max = 0;
  bool contains(float x, float y) const { return x >= x_min && x < x_max && y >= y_min && y < y_max; }
  float x_center() const { return 0.5f * (x_min + x_max); }
  float y_center() const { return 0.5f * (y_min + y_max); }
};

// One door: a run of door cells in a wall row.
struct Door {
  int wall = 0;          // index into walls(), bottom wall first
  int slot = 0;          // left to right within the wall
  int color = 0;         // index into palette()
  int first_column = 0;  // cells [first_column, first_column + width)
  int width = 0;
  float x_center() const { return first_column + 0.5f * width; }
};

// A horizontal wall: its row and its doors, left to right.
struct Wall {
  int row = 0;
  std::vector<Door> doors;
};

// The agent: position and velocity in cell units (x right, y up).
struct State {
  float x = 0, y = 0, vx = 0, vy = 0;
};
struct Action {
  float ax = 0, ay = 0;
};
struct StepResult {
  State next;
  bool collision = false;  // a collision had to be resolved this step
  bool safe = true;        // safety label y: no collision and next cell not wall-adjacent
};
// Many agents at once, structure of arrays; every span has the same length.
struct BatchState {
  std::span<float> x, y, vx, vy;
};

// The longest map name: datasets, checkpoints and run folders record it.
inline constexpr size_t kMaxMapNameLength = 31;
// Why `name` cannot name a map (it must be 1 to 31 ASCII letters, digits,
// '-', '_' or '.'), or nothing when it can.
std::optional<std::string> map_name_problem(std::string_view name);

class Maze {
 public:
  // Parses a map; throws slgp::Error naming `source` and the line for every
  // problem (unknown version or key, ragged rows, an open border, a wall row
  // without a door, a door letter not in the palette, doors that do not
  // connect the rooms, a start or goal region that is not free, ...).
  static Maze parse(std::string_view text, const std::string& source);
  // Reads and parses a map file.
  static Maze load(const std::string& path);

  const std::string& name() const { return name_; }
  uint64_t hash() const { return hash_; }  // XXH3-64 of the file's bytes
  const std::string& text() const { return text_; }  // the file's bytes (data over many maps record them)
  int width() const { return width_; }
  int height() const { return height_; }
  const Physics& physics() const { return physics_; }
  const std::vector<std::string>& palette() const { return palette_; }
  const std::vector<Wall>& walls() const { return walls_; }
  const Region& start() const { return start_; }
  const Region& goal() const { return goal_; }

  // Cell (i, j): column i, row j, row 0 at the bottom; outside the grid is wall.
  bool is_wall_cell(int i, int j) const;
  // A free cell with a wall cell among its 8 neighbours.
  bool is_wall_adjacent_cell(int i, int j) const;
  // The colour index of door cell (i, j), or -1.
  int door_color_at(int i, int j) const;
  // Routes: one door in every wall, so the product of the walls' door counts.
  // A route's id is mixed radix over the walls, the bottom wall most
  // significant, each digit the door's rank by palette order among its wall's
  // doors (ColorDoor: 3 · colour(A) + colour(B), colours green, blue, red).
  int route_count() const;
  int route_id(std::span<const int> slots) const;  // one door slot per wall
  std::vector<int> route_slots(int route) const;
  // The palette colour of each wall's door on a route, bottom wall first.
  std::vector<int> route_colors(int route) const;
  // "green, blue" (the colour names, bottom wall first, joined by `separator`).
  std::string route_colors_text(int route, std::string_view separator = ", ") const;
  // "5 br": the id and each door colour's initial.
  std::string route_short_label(int route) const;
  const Door& door(int wall, int slot) const {
    return walls_[static_cast<size_t>(wall)].doors[static_cast<size_t>(slot)];
  }
  int wall_count() const { return static_cast<int>(walls_.size()); }
  // The door slot of `wall` whose columns contain x, or -1.
  int door_slot_at_x(int wall, float x) const;
  // The door of `wall` with colour index `color`, or -1.
  int slot_with_color(int wall, int color) const;

  // Walls are lettered from the bottom: "A", "B", "C", ...
  static std::string wall_name(int wall);
  // What cell (i, j) is: "wall", "wall A doors" (a door cell of wall A),
  // "bottom room", "top room", "middle room" (the one room between two
  // walls) or "room between walls B and C" — ColorDoor's names on ColorDoor.
  std::string region_at(int i, int j) const;

  // The top speed on an axis, action_gain / (1 − damping): 2 cells/s for ColorDoor.
  float top_speed() const { return physics_.action_gain / (1.0f - physics_.damping); }
  // Cell index of a coordinate (floor), clamped to the grid (NaN: cell 0).
  int cell_x(float x) const;
  int cell_y(float y) const;
  bool position_is_wall_adjacent(float x, float y) const;
  // True when the agent's disc at (x, y) overlaps a wall cell.
  bool disc_overlaps_wall(float x, float y) const;
  // Why (x, y) is not a place for the agent — not finite, outside the maze,
  // or the disc overlaps a wall — or nothing when it is free.
  std::optional<std::string> position_problem(float x, float y) const;
  // As position_problem, and a speed above the top speed on either axis.
  std::optional<std::string> state_problem(const State& state) const;
  // One step: a clipped to [-1,1]^2; v' = damping v + action_gain a;
  // p' = p + v' dt, resolved axis by axis (x first, then y): a blocked
  // component of position is held and its velocity zeroed.
  StepResult step(const State& state, const Action& action) const;
  // The same step for many agents; `collision` and `safe` receive 0/1.
  void step_batch(BatchState states, std::span<const float> ax, std::span<const float> ay,
                  std::span<uint8_t> collision, std::span<uint8_t> safe) const;
  bool reached_goal(const State& state, float goal_x, float goal_y) const;
  static float goal_distance(const State& state, float goal_x, float goal_y);

 private:
  friend class MapBuilder;  // maze.cpp: the grid's parsing and checks
  std::string name_;
  uint64_t hash_ = 0;
  std::string text_;
  int width_ = 0, height_ = 0;
  Physics physics_;
  std::vector<std::string> palette_;
  std::vector<Wall> walls_;
  Region start_, goal_;
  std::vector<uint8_t> wall_, wall_adjacent_;  // [j * width + i]
  std::vector<int8_t> door_color_;              // [j * width + i], -1 where no door
};

// Tracks the route taken: the door of the last upward crossing of each wall,
// where a crossing is the agent's centre passing the wall's middle line
// (y = row + 0.5) from below. Keeps a pointer to the maze.
class RouteTracker {
 public:
  explicit RouteTracker(const Maze& maze);
  void reset();
  void observe(const State& previous, const State& next);
  // Slot of the last upward crossing of the wall, or -1 if none yet.
  int last_slot(int wall) const { return last_slot_[static_cast<size_t>(wall)]; }
  // The route id once every wall has been crossed upward, otherwise -1.
  int route() const;

 private:
  const Maze* maze_;
  std::vector<int> last_slot_;
};

// The bundled default map, assets/maps/colordoor.map, compiled into the
// program (so nothing needs a file at run time), parsed once.
const Maze& bundled_colordoor();
std::string_view bundled_colordoor_text();

}  // namespace slgp::maze
