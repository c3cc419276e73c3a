// `slgp env`: the ColorDoor simulator from the command line — the map, its
// geometry as JSON, and `env step` to apply actions to a state.
#include <iostream>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "cli_common.h"
#include "commands.h"
#include "slgp/engine/colordoor.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"
#include "slgp/render/ascii_map.h"

namespace slgp::app {
namespace {

namespace cd = colordoor;
using json = nlohmann::ordered_json;

json box_json(const cd::Box& box) {
  return {{"x_min", box.x_min}, {"x_max", box.x_max}, {"y_min", box.y_min}, {"y_max", box.y_max}};
}

json geometry_json() {
  json j;
  j["grid_size"] = cd::kGridSize;
  j["cell"] = "cell (i, j) covers x in [i, i+1), y in [j, j+1)";
  json cells = json::array();
  for (int j_row = 0; j_row < cd::kGridSize; ++j_row) {
    for (int i = 0; i < cd::kGridSize; ++i) {
      cells.push_back({{"i", i},
                       {"j", j_row},
                       {"wall", cd::is_wall_cell(i, j_row)},
                       {"wall_adjacent", cd::is_wall_adjacent_cell(i, j_row)},
                       {"region", cd::region_name(cd::region_of_cell(i, j_row))}});
    }
  }
  j["cells"] = cells;
  j["walls"] = {
      {{"name", "border"}, {"cells", "i = 0, i = 18, j = 0, j = 18"}},
      {{"name", "A"}, {"row", cd::kWallARow}, {"crossing_line_y", cd::kWallARow + 0.5}},
      {{"name", "B"}, {"row", cd::kWallBRow}, {"crossing_line_y", cd::kWallBRow + 0.5}},
  };
  for (cd::Wall wall : {cd::Wall::kA, cd::Wall::kB}) {
    for (int slot = 0; slot < 3; ++slot) {
      const cd::Door& door = cd::door_at_slot(wall, slot);
      j["doors"].push_back({{"wall", wall == cd::Wall::kA ? "A" : "B"},
                            {"slot", slot},
                            {"color", cd::color_name(door.color)},
                            {"columns", {door.first_column, door.first_column + cd::kDoorWidth - 1}},
                            {"x_min", door.x_min},
                            {"x_max", door.x_max},
                            {"x_center", door.x_center}});
    }
  }
  j["rooms"] = {
      {{"name", "bottom"}, {"rows", {1, 5}}, {"role", "start"}},
      {{"name", "middle"}, {"rows", {7, 11}}},
      {{"name", "top"}, {"rows", {13, 17}}, {"role", "goal"}},
  };
  j["start_region"] = box_json(cd::kStartRegion);
  j["goal_region"] = box_json(cd::kGoalRegion);
  j["dynamics"] = {{"dt", cd::kDt},
                   {"damping", cd::kDamping},
                   {"action_gain", cd::kActionGain},
                   {"top_speed", cd::kTopSpeed},
                   {"agent_radius", cd::kAgentRadius},
                   {"action_bounds", {-1.0, 1.0}},
                   {"update", "v' = 0.95 v + 0.1 clip(a); p' = p + v' dt; collisions resolved x then y"},
                   {"success_radius", cd::kSuccessRadius},
                   {"max_episode_steps", cd::kMaxEpisodeSteps}};
  for (int route = 0; route < cd::kNumRoutes; ++route) {
    const cd::Color a = cd::route_color_a(route), b = cd::route_color_b(route);
    j["routes"].push_back({{"id", route},
                           {"door_a", cd::color_name(a)},
                           {"door_b", cd::color_name(b)},
                           {"door_a_x", cd::door_with_color(cd::Wall::kA, a).x_center},
                           {"door_b_x", cd::door_with_color(cd::Wall::kB, b).x_center}});
  }
  return j;
}

json state_json(int step, const cd::State& s, bool collision, bool safe) {
  return {{"step", step},
          {"x", s.x},
          {"y", s.y},
          {"vx", s.vx},
          {"vy", s.vy},
          {"collision", collision},
          {"safe", safe},
          {"cell", {cd::cell_of(s.x), cd::cell_of(s.y)}},
          {"region", cd::region_name(cd::region_of_cell(cd::cell_of(s.x), cd::cell_of(s.y)))},
          {"wall_adjacent", cd::position_is_wall_adjacent(s.x, s.y)}};
}

struct StepOptions {
  std::string state, action;
  int repeat = 1;
  bool json = false;
};

void run_step(const StepOptions& o) {
  const auto s = parse_numbers(o.state, 4, "--state", "x,y,vx,vy");
  const auto a = parse_numbers(o.action, 2, "--action", "ax,ay");
  if (o.repeat < 1 || o.repeat > 1'000'000) {
    throw Error(fmt::format("--repeat must be between 1 and 1000000 (got {})", o.repeat));
  }
  cd::State state{s[0], s[1], s[2], s[3]};
  if (const auto problem = cd::state_problem(state)) throw Error(fmt::format("--state {} {}", o.state, *problem));
  const bool clipped = a[0] < -1 || a[0] > 1 || a[1] < -1 || a[1] > 1;
  const cd::Action action{a[0], a[1]};
  json states = json::array();
  states.push_back(state_json(0, state, false, true));
  states.back().erase("collision");
  states.back().erase("safe");
  for (int k = 1; k <= o.repeat; ++k) {
    const cd::StepResult r = cd::step(state, action);
    state = r.next;
    states.push_back(state_json(k, state, r.collision, r.safe));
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
                               {"max_steps", ph.max_steps}}}};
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
}

}  // namespace

void print_map() {
  const bool color = use_color();
  std::cout << render::to_ansi(render::maze_grid(), color) << render::map_legend(color);
}

void register_env_command(CLI::App& app) {
  auto* env = app.add_subcommand("env", "The ColorDoor simulator: print the map, its geometry, or step it");
  auto json_flag = std::make_shared<bool>(false);
  env->add_flag("--json", *json_flag, "Print the geometry as JSON instead of the map");
  env->require_subcommand(0, 1);
  env->callback([env, json_flag] {
    if (!env->get_subcommands().empty()) return;
    if (*json_flag) {
      print_json(geometry_json());
    } else {
      print_map();
    }
  });

  auto opts = std::make_shared<StepOptions>();
  auto* step = env->add_subcommand("step", "Apply an action to a state N times and print every resulting state");
  step->add_option("--state", opts->state, "Start state x,y,vx,vy")->required();
  step->add_option("--action", opts->action, "Action ax,ay (clipped to [-1, 1])")->required();
  step->add_option("--repeat", opts->repeat, "How many times to apply the action")->capture_default_str();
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
