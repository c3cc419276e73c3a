// `slgp env`: the maze simulator from the command line — the map (ColorDoor,
// or any map file with --map), its geometry as JSON, `env step` to apply
// actions to a state, and `env check-map` to check a map file.
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli_common.h"
#include "commands.h"
#include "map_option.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/maze_corridors.h"
#include "slgp/render/ascii_map.h"

namespace slgp::app {
namespace {

using json = nlohmann::ordered_json;

json region_json(const maze::Region& r) {
  return {{"x_min", r.x_min}, {"x_max", r.x_max}, {"y_min", r.y_min}, {"y_max", r.y_max}};
}

// Rows of room k (0 at the bottom): between wall k − 1 and wall k.
std::pair<int, int> room_rows(const maze::Maze& m, size_t k) {
  const int first = k == 0 ? 1 : m.walls()[k - 1].row + 1;
  const int last = k == m.walls().size() ? m.height() - 2 : m.walls()[k].row - 1;
  return {first, last};
}

json geometry_json(const maze::Maze& m) {
  json j;
  j["map"] = m.name();
  j["hash"] = fmt::format("xxh3:{:016x}", m.hash());
  if (m.width() == m.height()) j["grid_size"] = m.width();
  j["width"] = m.width();
  j["height"] = m.height();
  j["cell"] = "cell (i, j) covers x in [i, i+1), y in [j, j+1)";
  json cells = json::array();
  for (int j_row = 0; j_row < m.height(); ++j_row) {
    for (int i = 0; i < m.width(); ++i) {
      cells.push_back({{"i", i},
                       {"j", j_row},
                       {"wall", m.is_wall_cell(i, j_row)},
                       {"wall_adjacent", m.is_wall_adjacent_cell(i, j_row)},
                       {"region", m.region_at(i, j_row)}});
    }
  }
  j["cells"] = cells;
  j["walls"] = json::array({{{"name", "border"},
                             {"cells", fmt::format("i = 0, i = {}, j = 0, j = {}", m.width() - 1, m.height() - 1)}}});
  for (size_t w = 0; w < m.walls().size(); ++w) {
    const int row = m.walls()[w].row;
    j["walls"].push_back(
        {{"name", maze::Maze::wall_name(static_cast<int>(w))}, {"row", row}, {"crossing_line_y", row + 0.5}});
  }
  for (size_t w = 0; w < m.walls().size(); ++w) {
    for (const maze::Door& door : m.walls()[w].doors) {
      j["doors"].push_back({{"wall", maze::Maze::wall_name(static_cast<int>(w))},
                            {"slot", door.slot},
                            {"color", m.palette()[static_cast<size_t>(door.color)]},
                            {"columns", {door.first_column, door.first_column + door.width - 1}},
                            {"x_min", static_cast<float>(door.first_column)},
                            {"x_max", static_cast<float>(door.first_column + door.width)},
                            {"x_center", door.x_center()}});
    }
  }
  for (size_t k = 0; k <= m.walls().size(); ++k) {
    const auto [first, last] = room_rows(m, k);
    std::string name = m.region_at(1, first);  // "bottom room": "bottom", as the rooms are listed
    if (name.ends_with(" room")) name.resize(name.size() - 5);
    json room = {{"name", name}, {"rows", {first, last}}};
    if (k == 0) room["role"] = "start";
    if (k == m.walls().size()) room["role"] = "goal";
    j["rooms"].push_back(room);
  }
  j["start_region"] = region_json(m.start());
  j["goal_region"] = region_json(m.goal());
  const maze::Physics& k = m.physics();
  j["dynamics"] = {{"dt", k.dt},
                   {"damping", k.damping},
                   {"action_gain", k.action_gain},
                   {"top_speed", m.top_speed()},
                   {"agent_radius", k.radius},
                   {"action_bounds", {-1.0, 1.0}},
                   {"update", fmt::format("v' = {:g} v + {:g} clip(a); p' = p + v' dt; collisions resolved x then y",
                                          k.damping, k.action_gain)},
                   {"success_radius", k.success_radius},
                   {"max_episode_steps", k.max_steps}};
  for (int route = 0; route < m.route_count(); ++route) {
    const std::vector<int> slots = m.route_slots(route);
    json r = {{"id", route}};
    for (size_t w = 0; w < slots.size(); ++w) {
      const maze::Door& door = m.walls()[w].doors[static_cast<size_t>(slots[w])];
      const std::string key = "door_" + std::string(1, static_cast<char>('a' + w));
      r[key] = m.palette()[static_cast<size_t>(door.color)];
      r[key + "_x"] = door.x_center();
    }
    j["routes"].push_back(r);
  }
  return j;
}

json state_json(const maze::Maze& m, int step, const maze::State& s, bool collision, bool safe) {
  return {{"step", step},
          {"x", s.x},
          {"y", s.y},
          {"vx", s.vx},
          {"vy", s.vy},
          {"collision", collision},
          {"safe", safe},
          {"cell", {m.cell_x(s.x), m.cell_y(s.y)}},
          {"region", m.region_at(m.cell_x(s.x), m.cell_y(s.y))},
          {"wall_adjacent", m.position_is_wall_adjacent(s.x, s.y)}};
}

struct StepOptions {
  std::string state, action, map;
  int repeat = 1;
  bool json = false;
};

void run_step(const StepOptions& o) {
  const auto s = parse_numbers(o.state, 4, "--state", "x,y,vx,vy");
  const auto a = parse_numbers(o.action, 2, "--action", "ax,ay");
  if (o.repeat < 1 || o.repeat > 1'000'000) {
    throw Error(fmt::format("--repeat must be between 1 and 1000000 (got {})", o.repeat));
  }
  const maze::Maze m = load_map(o.map);
  maze::State state{s[0], s[1], s[2], s[3]};
  if (const auto problem = m.state_problem(state)) throw Error(fmt::format("--state {} {}", o.state, *problem));
  const bool clipped = a[0] < -1 || a[0] > 1 || a[1] < -1 || a[1] > 1;
  const maze::Action action{a[0], a[1]};
  json states = json::array();
  states.push_back(state_json(m, 0, state, false, true));
  states.back().erase("collision");
  states.back().erase("safe");
  for (int k = 1; k <= o.repeat; ++k) {
    const maze::StepResult r = m.step(state, action);
    state = r.next;
    states.push_back(state_json(m, k, state, r.collision, r.safe));
  }
  if (o.json) {
    print_json({{"action", {std::clamp(a[0], -1.0f, 1.0f), std::clamp(a[1], -1.0f, 1.0f)}},
                {"action_clipped", clipped},
                {"states", states}});
    return;
  }
  if (clipped) fmt::print("note: the action was clipped to [-1, 1]^2\n");
  fmt::print("{:>5} {:>9} {:>9} {:>8} {:>8} {:>9} {:>5} {:>7}  {}\n", "step", "x", "y", "vx", "vy", "collision",
             "safe", "cell", "region");
  for (const json& st : states) {
    fmt::print("{:>5} {:>9.4f} {:>9.4f} {:>8.4f} {:>8.4f} {:>9} {:>5} {:>7}  {}\n", st["step"].get<int>(),
               st["x"].get<float>(), st["y"].get<float>(), st["vx"].get<float>(), st["vy"].get<float>(),
               st.contains("collision") ? (st["collision"].get<bool>() ? "yes" : "no") : "-",
               st.contains("safe") ? (st["safe"].get<bool>() ? "yes" : "NO") : "-",
               fmt::format("{},{}", st["cell"][0].get<int>(), st["cell"][1].get<int>()),
               st["region"].get<std::string>());
  }
}

// Which routes an agent can take without entering a wall-adjacent cell, and what the others cost.
std::string corridor_text(const maze::Maze& m, const maze::CorridorReport& c) {
  if (c.safe_routes == m.route_count()) return fmt::format("  safe corridors: every route has one\n");
  std::string unsafe;
  for (int r = 0; r < m.route_count(); ++r) {
    const int cells = c.unsafe_cells[static_cast<size_t>(r)];
    if (cells != 0) unsafe += fmt::format("{}{} ({}): {}", unsafe.empty() ? "" : "; ", r, m.route_colors_text(r, " then "), cells);
  }
  if (c.safe_routes == 0) {
    return fmt::format("  safe corridors: none. No route avoids the wall-adjacent cells; the planner takes the one with "
                       "the fewest ({} cells) and its wall contact cannot be 0. Wall-adjacent cells per route: {}\n",
                       c.fewest_unsafe, unsafe);
  }
  return fmt::format("  safe corridors: {} of {} routes have one (route choice prefers them); wall-adjacent cells "
                     "on the others: {}\n",
                     c.safe_routes, m.route_count(), unsafe);
}

// `slgp env check-map FILE`: a map file's checks (docs/MAPS.md) and what it describes.
void run_check_map(const std::string& path, bool as_json) {
  const maze::Maze m = maze::Maze::load(path);
  json walls = json::array();
  std::string wall_text;
  for (const maze::Wall& w : m.walls()) {
    json doors = json::array();
    std::string names;
    for (const maze::Door& d : w.doors) {
      const std::string& color = m.palette()[static_cast<size_t>(d.color)];
      doors.push_back({{"color", color}, {"first_column", d.first_column}, {"width", d.width}, {"x_center", d.x_center()}});
      names += (names.empty() ? "" : " ") + fmt::format("{}@{}", color, d.x_center());
    }
    walls.push_back({{"row", w.row}, {"doors", doors}});
    wall_text += fmt::format("  wall at row {}: {}\n", w.row, names);
  }
  const auto region = [](const maze::Region& r) {
    return json{{"x_min", r.x_min}, {"x_max", r.x_max}, {"y_min", r.y_min}, {"y_max", r.y_max}};
  };
  const maze::Physics& ph = m.physics();
  const maze::CorridorReport corridors = maze::corridor_report(m);
  const json j = {{"file", path},
                  {"name", m.name()},
                  {"hash", fmt::format("xxh3:{:016x}", m.hash())},
                  {"width", m.width()},
                  {"height", m.height()},
                  {"palette", m.palette()},
                  {"walls", walls},
                  {"routes", m.route_count()},
                  {"start", region(m.start())},
                  {"goal", region(m.goal())},
                  {"physics", {{"dt", ph.dt}, {"damping", ph.damping}, {"action_gain", ph.action_gain},
                               {"radius", ph.radius}, {"success_radius", ph.success_radius},
                               {"max_steps", ph.max_steps}}},
                  {"safe_corridors", {{"routes_with_one", corridors.safe_routes},
                                      {"fewest_unsafe_cells", corridors.fewest_unsafe},
                                      {"unsafe_cells_per_route", corridors.unsafe_cells}}}};
  if (as_json) {
    print_json(j);
    return;
  }
  fmt::print("{}: map '{}' is valid (xxh3:{:016x})\n  {} × {} cells, {} wall{}, {} routes\n{}", path, m.name(),
             m.hash(), m.width(), m.height(), m.walls().size(), m.walls().size() == 1 ? "" : "s", m.route_count(),
             wall_text);
  fmt::print("  start x [{}, {}) y [{}, {}), goal x [{}, {}) y [{}, {})\n", m.start().x_min, m.start().x_max,
             m.start().y_min, m.start().y_max, m.goal().x_min, m.goal().x_max, m.goal().y_min, m.goal().y_max);
  fmt::print("  physics: dt {}, damping {}, action gain {}, radius {}, success radius {}, at most {} steps\n", ph.dt,
             ph.damping, ph.action_gain, ph.radius, ph.success_radius, ph.max_steps);
  fmt::print("{}", corridor_text(m, corridors));
}

}  // namespace

void print_map(const maze::Maze& m) {
  const bool color = use_color();
  std::cout << render::to_ansi(render::maze_grid(m), color) << render::map_legend(m, color);
}

void print_map() { print_map(maze::bundled_colordoor()); }

void register_env_command(CLI::App& app) {
  auto* env = app.add_subcommand("env", "The maze simulator (ColorDoor or --map): print the map, its geometry, or step it");
  auto json_flag = std::make_shared<bool>(false);
  auto env_map = std::make_shared<std::string>();
  env->add_flag("--json", *json_flag, "Print the geometry as JSON instead of the map");
  add_map_option(env, *env_map);
  env->require_subcommand(0, 1);
  env->callback([env, json_flag, env_map] {
    if (!env->get_subcommands().empty()) return;
    const maze::Maze m = load_map(*env_map);
    if (*json_flag) {
      print_json(geometry_json(m));
    } else {
      print_map(m);
    }
  });

  auto opts = std::make_shared<StepOptions>();
  auto* step = env->add_subcommand("step", "Apply an action to a state N times and print every resulting state");
  step->add_option("--state", opts->state, "Start state x,y,vx,vy")->required();
  step->add_option("--action", opts->action, "Action ax,ay (clipped to [-1, 1])")->required();
  step->add_option("--repeat", opts->repeat, "How many times to apply the action")->capture_default_str();
  add_map_option(step, opts->map);
  step->add_flag("--json", opts->json, "Machine-readable output");
  step->callback([opts] { run_step(*opts); });

  auto map_file = std::make_shared<std::string>();
  auto map_json = std::make_shared<bool>(false);
  auto* check = env->add_subcommand("check-map", "Check a map file (docs/MAPS.md) and print what it describes");
  check->add_option("file", *map_file, "Map file, e.g. assets/maps/colordoor.map")->required();
  check->add_flag("--json", *map_json, "Machine-readable output");
  check->callback([map_file, map_json] { run_check_map(*map_file, *map_json); });
}

}  // namespace slgp::app
