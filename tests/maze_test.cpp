// Map files (engine/maze.h, docs/MAPS.md): the bundled ColorDoor map
// reproduces the compiled-in layout of colordoor.h cell for cell, and every
// malformed map is refused with its line and the reason.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/colordoor.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/models/model_map.h"
#include "slgp/render/assets.h"
#include "test_util.h"

namespace slgp::maze {
namespace {

namespace cd = colordoor;

Maze colordoor_from_file() { return Maze::load(render::find_asset("maps/colordoor.map").string()); }

TEST(Maze, TheBundledColorDoorMapIsTheCompiledInLayout) {
  const Maze m = colordoor_from_file();
  EXPECT_EQ(m.name(), "colordoor");
  ASSERT_EQ(m.width(), cd::kGridSize);
  ASSERT_EQ(m.height(), cd::kGridSize);
  for (int j = -1; j <= cd::kGridSize; ++j) {
    for (int i = -1; i <= cd::kGridSize; ++i) {
      EXPECT_EQ(m.is_wall_cell(i, j), cd::is_wall_cell(i, j)) << i << "," << j;
      EXPECT_EQ(m.is_wall_adjacent_cell(i, j), cd::is_wall_adjacent_cell(i, j)) << i << "," << j;
    }
  }
  ASSERT_EQ(m.palette().size(), cd::kColors.size());
  for (cd::Color c : cd::kColors) EXPECT_EQ(m.palette()[static_cast<size_t>(c)], cd::color_name(c));
  ASSERT_EQ(m.walls().size(), 2u);
  for (cd::Wall w : {cd::Wall::kA, cd::Wall::kB}) {
    const Wall& wall = m.walls()[static_cast<size_t>(w)];
    EXPECT_EQ(wall.row, cd::wall_row(w));
    ASSERT_EQ(wall.doors.size(), static_cast<size_t>(cd::kNumDoorsPerWall));
    for (int slot = 0; slot < cd::kNumDoorsPerWall; ++slot) {
      const cd::Door& expected = cd::door_at_slot(w, slot);
      const Door& door = wall.doors[static_cast<size_t>(slot)];
      EXPECT_EQ(door.color, static_cast<int>(expected.color));
      EXPECT_EQ(door.first_column, expected.first_column);
      EXPECT_EQ(door.width, cd::kDoorWidth);
      EXPECT_FLOAT_EQ(door.x_center(), expected.x_center);
    }
  }
  EXPECT_EQ(m.route_count(), cd::kNumRoutes);
  EXPECT_FLOAT_EQ(m.physics().dt, cd::kDt);
  EXPECT_FLOAT_EQ(m.physics().damping, cd::kDamping);
  EXPECT_FLOAT_EQ(m.physics().action_gain, cd::kActionGain);
  EXPECT_FLOAT_EQ(m.physics().radius, cd::kAgentRadius);
  EXPECT_FLOAT_EQ(m.physics().success_radius, cd::kSuccessRadius);
  EXPECT_EQ(m.physics().max_steps, cd::kMaxEpisodeSteps);
  for (const auto& [region, expected] : {std::pair{m.start(), cd::kStartRegion}, std::pair{m.goal(), cd::kGoalRegion}}) {
    EXPECT_FLOAT_EQ(region.x_min, expected.x_min);
    EXPECT_FLOAT_EQ(region.x_max, expected.x_max);
    EXPECT_FLOAT_EQ(region.y_min, expected.y_min);
    EXPECT_FLOAT_EQ(region.y_max, expected.y_max);
  }
}

// A small valid map: 7 × 7, one wall at row 3 with a red and a blue door.
std::string small_map(const std::string& grid, const std::string& extra = "") {
  return "slgp-map 1\nname small\npalette red blue\n" + extra + "start 1 6 1 2\ngoal 1 6 5 6\ngrid\n" + grid;
}
const std::string kSmallGrid =
    "#######\n"
    "#.....#\n"
    "#.....#\n"
    "#r###b#\n"
    "#.....#\n"
    "#.....#\n"
    "#######\n";

TEST(Maze, ASmallMapParsesWithItsWallAndDoors) {
  const Maze m = Maze::parse(small_map(kSmallGrid), "small.map");
  ASSERT_EQ(m.walls().size(), 1u);
  EXPECT_EQ(m.walls()[0].row, 3);
  ASSERT_EQ(m.walls()[0].doors.size(), 2u);
  EXPECT_EQ(m.walls()[0].doors[0].color, 0);
  EXPECT_EQ(m.walls()[0].doors[1].first_column, 5);
  EXPECT_EQ(m.route_count(), 2);
  EXPECT_EQ(m.door_color_at(1, 3), 0);
  EXPECT_EQ(m.door_color_at(2, 3), -1);
  EXPECT_NE(Maze::parse(small_map(kSmallGrid), "a").hash(), Maze::parse(small_map(kSmallGrid, "# x\n"), "a").hash());
}

void expect_refused(const std::string& text, const std::string& message) {
  try {
    Maze::parse(text, "bad.map");
    ADD_FAILURE() << "accepted a map that should be refused for: " << message;
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("bad.map", 0), 0u) << "names the file: " << e.what();
  }
}

TEST(Maze, AnyWhitespaceLineInTheHeaderIsBlank) {
  // Found by the map fuzzer: a header line of only a vertical tab has no words
  // (and was read as a line with one).
  EXPECT_NO_THROW(Maze::parse("slgp-map 1\n\v\n \f \n" + small_map(kSmallGrid).substr(11), "ws.map"));
  EXPECT_NO_THROW(Maze::parse(small_map(kSmallGrid).replace(small_map(kSmallGrid).find("grid"), 4, "grid \t"), "ws.map"));
}

TEST(Maze, EveryMalformedMapIsRefusedWithTheReason) {
  expect_refused("slgp-map 2\n", "first line must be 'slgp-map 1'");
  expect_refused("name x\n", "first line must be 'slgp-map 1'");
  expect_refused(small_map("#######\n#.....#\n#...#\n#r###b#\n#.....#\n#.....#\n#######\n"), "every row needs the same width");
  expect_refused(small_map("#######\n#.....#\n#.....#\n#######\n#.....#\n#.....#\n#######\n"), "has no door");
  expect_refused(small_map("#######\n#.....#\n#.....#\n#g###b#\n#.....#\n#.....#\n#######\n"), "'g' is neither");
  expect_refused(small_map("#######\n#.....#\n......#\n#r###b#\n#.....#\n#.....#\n#######\n"), "on the border");
  expect_refused(small_map("#######\n#.....#\n#.....#\n#r##rb#\n#.....#\n#.....#\n#######\n"), "two red doors");
  expect_refused(small_map("#######\n#.....#\n##....#\n#r###b#\n##....#\n#.....#\n#######\n"),
                 "no route can pass it");
  expect_refused(small_map("#######\n#.....#\n#r###b#\n#r###b#\n#.....#\n#.....#\n#######\n"), "two wall rows touch");
  expect_refused(small_map("#######\n#.....#\n#.....#\n#.r..b#\n#.....#\n#.....#\n#######\n"), "doors belong to wall rows");
  expect_refused(small_map(kSmallGrid, "physics dt 0\n"), "physics dt must be in (0, 1]");
  expect_refused(small_map(kSmallGrid, "physics gravity 9.8\n"), "unknown physics constant 'gravity'");
  expect_refused(small_map(kSmallGrid, "physics radius nan\n"), "finite decimal number");
  expect_refused("slgp-map 1\nname a\npalette red blue\ngoal 1 6 5 6\ngrid\n" + kSmallGrid, "a 'start' and a 'goal'");
  expect_refused("slgp-map 1\nname a\npalette red blue\nstart 1 6 4 5\ngoal 1 6 5 6\ngrid\n" + kSmallGrid,
                 "must lie below the lowest wall");
  expect_refused("slgp-map 1\nname a\npalette red blue\nstart 1 6 1 2\ngoal 1 7 5 6\ngrid\n" + kSmallGrid,
                 "covers the wall or door cell (6, 5)");
  expect_refused("slgp-map 1\nname a\npalette red rose\n", "start with the same letter");
  expect_refused("slgp-map 1\nname a\npalette red blue\nstart 1 6 1 2\ngoal 1 6 5 6\n", "no 'grid' line");
  expect_refused(small_map(kSmallGrid, "teleport 3\n"), "unknown line 'teleport'");
  expect_refused(small_map("#######\n#.....#\n#######\n#r###b#\n#.....#\n#.....#\n#######\n"), "has no door");
  // The name is what datasets, checkpoints and run folders record (and JSON prints).
  expect_refused("slgp-map 1\nname two words\n", "'name' takes one word");
  expect_refused("slgp-map 1\nname caf\xc3\xa9\n", "ASCII letters, digits");
  expect_refused("slgp-map 1\nname bad\x95\n", "ASCII letters, digits");
  expect_refused("slgp-map 1\nname " + std::string(32, 'm') + "\n", "at most 31 characters (this one has 32)");
  EXPECT_NO_THROW(Maze::parse(small_map(kSmallGrid).replace(small_map(kSmallGrid).find("name small"), 10,
                                                            "name " + std::string(31, 'm')), "ok"));
}

TEST(Maze, RoomsMayHoldObstaclesButMustStayConnected) {
  EXPECT_NO_THROW(Maze::parse(small_map("#######\n#.....#\n#..#..#\n#r###b#\n#...#.#\n#.....#\n#######\n"), "ok"));
  expect_refused(small_map("#######\n#.#.#.#\n#..#..#\n#r###b#\n#.....#\n#.....#\n#######\n"),
                 "1 of the 19 free cells cannot be reached");
}

TEST(Maze, AMissingFileSaysWhere) {
  try {
    Maze::load("/nonexistent/x.map");
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("assets/maps/"), std::string::npos) << e.what();
  }
}

TEST(Maze, CheckMapCommandPrintsTheMapOrTheProblem) {
  const std::string bundled = render::find_asset("maps/colordoor.map").string();
  const test::CommandResult ok = test::run_slgp("env check-map '" + bundled + "' --json");
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  const nlohmann::json j = nlohmann::json::parse(ok.output);
  EXPECT_EQ(j["routes"], 9);
  EXPECT_EQ(j["walls"].size(), 2u);
  EXPECT_EQ(j["walls"][1]["doors"][0]["color"], "red");
  test::TempDir dir;
  std::ofstream(dir.file("bad.map")) << small_map("#######\n#.....#\n#.....#\n#######\n#.....#\n#.....#\n#######\n");
  test::expect_command({"env check-map '" + dir.file("bad.map") + "'", 1, "bad.map:10: this wall row has no door"});
  test::expect_command({"env check-map /nonexistent.map", 1, "cannot read the map"});
}

// The simulator's map is compiled in from the file, byte for byte.
TEST(Maze, TheCompiledInMapIsTheFile) {
  const Maze file = colordoor_from_file();
  EXPECT_EQ(bundled_colordoor().hash(), file.hash());
  std::ifstream in(render::find_asset("maps/colordoor.map"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bundled_colordoor_text(), bytes);
}

Maze bundled_map(const std::string& name) { return Maze::load(render::find_asset("maps/" + name + ".map").string()); }

// Route ids: ColorDoor's 3 · colour(A) + colour(B) from the map, and on every
// bundled map one id per door combination, there and back.
TEST(Maze, RouteIdsAreMixedRadixOverTheWallsDoorColours) {
  const Maze& colordoor = bundled_colordoor();
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      const std::vector<int> slots = {a, b};
      EXPECT_EQ(colordoor.route_id(slots),
                cd::route_id(cd::door_at_slot(cd::Wall::kA, a).color, cd::door_at_slot(cd::Wall::kB, b).color));
    }
  }
  for (const auto& [name, routes] : {std::pair{"colordoor", 9}, {"three-walls", 27}, {"four-doors", 16}}) {
    const Maze m = bundled_map(name);
    ASSERT_EQ(m.route_count(), routes) << name;
    std::vector<bool> seen(static_cast<size_t>(routes), false);
    for (int route = 0; route < routes; ++route) {
      const std::vector<int> slots = m.route_slots(route);
      ASSERT_EQ(slots.size(), m.walls().size());
      EXPECT_EQ(m.route_id(slots), route) << name;
      for (int slot : slots) EXPECT_GE(slot, 0) << name;
      seen[static_cast<size_t>(route)] = true;
    }
    EXPECT_EQ(std::count(seen.begin(), seen.end(), true), routes);
  }
}

// A velocity-tracking controller through waypoints: below each door, through
// it, then to the goal's centre. Returns the route the tracker saw, or -1.
struct Walk {
  int route = -1;
  int collisions = 0;
  bool reached = false;
};
Walk walk_route(const Maze& m, int route) {
  const std::vector<int> slots = m.route_slots(route);
  std::vector<std::pair<float, float>> waypoints;
  for (size_t w = 0; w < slots.size(); ++w) {
    const float x = m.walls()[w].doors[static_cast<size_t>(slots[w])].x_center();
    const float row = static_cast<float>(m.walls()[w].row);
    waypoints.push_back({x, row - 1.5f});
    waypoints.push_back({x, row + 2.0f});
  }
  const float goal_x = 0.5f * (m.goal().x_min + m.goal().x_max), goal_y = 0.5f * (m.goal().y_min + m.goal().y_max);
  waypoints.push_back({goal_x, goal_y});
  State s{0.5f * (m.start().x_min + m.start().x_max), 0.5f * (m.start().y_min + m.start().y_max), 0, 0};
  RouteTracker tracker(m);
  Walk walk;
  size_t next = 0;
  for (int step = 0; step < m.physics().max_steps && !walk.reached; ++step) {
    const auto [tx, ty] = waypoints[next];
    const float vx = std::clamp(2.0f * (tx - s.x), -1.5f, 1.5f), vy = std::clamp(2.0f * (ty - s.y), -1.5f, 1.5f);
    const Action a{(vx - m.physics().damping * s.vx) / m.physics().action_gain,
                   (vy - m.physics().damping * s.vy) / m.physics().action_gain};
    const StepResult r = m.step(s, a);
    tracker.observe(s, r.next);
    walk.collisions += r.collision;
    s = r.next;
    if (next + 1 < waypoints.size() && std::hypot(s.x - tx, s.y - ty) < 0.3f) ++next;
    walk.reached = next + 1 == waypoints.size() && m.reached_goal(s, goal_x, goal_y);
  }
  walk.route = tracker.route();
  return walk;
}

// A three-wall route end to end through the simulator and the route tracker:
// every one of the 27 routes (and the 16 of four-doors) walks to the goal
// without touching a wall and is recognised as the route it took.
TEST(Maze, EveryRouteOfTheBundledMapsWalksToTheGoalAndIsTracked) {
  for (const std::string name : {"three-walls", "four-doors"}) {
    const Maze m = bundled_map(name);
    for (int route = 0; route < m.route_count(); ++route) {
      const Walk walk = walk_route(m, route);
      EXPECT_TRUE(walk.reached) << name << " route " << route;
      EXPECT_EQ(walk.route, route) << name;
      EXPECT_EQ(walk.collisions, 0) << name << " route " << route;
    }
  }
  // The tracker waits for every wall: two of three crossings are no route.
  const Maze m = bundled_map("three-walls");
  RouteTracker tracker(m);
  tracker.observe({9.5f, 4.0f, 0, 0}, {9.5f, 6.0f, 0, 0});   // wall A, middle door
  tracker.observe({9.5f, 9.0f, 0, 0}, {9.5f, 11.0f, 0, 0});  // wall B, middle door
  EXPECT_EQ(tracker.last_slot(0), 1);
  EXPECT_EQ(tracker.last_slot(2), -1);
  EXPECT_EQ(tracker.route(), -1);
}

// The simulator's names and messages follow the map.
TEST(Maze, RegionsAndProblemsFollowTheMap) {
  const Maze m = bundled_map("three-walls");
  EXPECT_EQ(m.region_at(5, 2), "bottom room");
  EXPECT_EQ(m.region_at(5, 7), "room between walls A and B");
  EXPECT_EQ(m.region_at(9, 10), "wall B doors");
  EXPECT_EQ(m.region_at(5, 18), "top room");
  EXPECT_EQ(m.region_at(0, 3), "wall");
  EXPECT_EQ(bundled_colordoor().region_at(5, 9), "middle room");
  EXPECT_NE(m.position_problem(30.0f, 3.0f).value_or("").find("[0, 19] x [0, 21]"), std::string::npos);
  EXPECT_FALSE(m.position_problem(9.5f, 3.0f));
}

TEST(Maze, EnvPrintsAndStepsAnyMap) {
  const std::string three = render::find_asset("maps/three-walls.map").string();
  const std::string four = render::find_asset("maps/four-doors.map").string();
  test::expect_commands({{"env --map '" + three + "'", 0, "GGGGGG######BBBBBB######RRRRRR"},
                         {"env --map '" + three + "'", 0, "wall C (row 15)"},
                         {"env --map '" + four + "'", 0, "YYYYYY####RRRRRR####GGGGGG####BBBBBB"},
                         {"env --map '" + four + "' --json", 0, "\"door_b\": \"yellow\""},
                         {"env step --map '" + three + "' --state 9.5,3,0,0 --action 0,1 --repeat 30", 0,
                          "room between walls A and B"},
                         {"env --map /nonexistent.map", 1, "cannot read the map"},
                         {"env step --map /nonexistent.map --state 9.5,3,0,0 --action 0,0", 1, "cannot read the map"},
                         {"collect --transitions 100 --map /nonexistent.map --out /nonexistent/d.bin", 1,
                          "cannot read the map"}});
  // A malformed map is refused by every command that takes one, with its line.
  test::TempDir dir;
  std::ofstream(dir.file("bad.map")) << "slgp-map 1\nname bad\npalette red\nstart 1 2 1 2\ngoal 1 2 3 4\ngrid\n###\n#.\n";
  test::expect_commands({{"collect --transitions 100 --map '" + dir.file("bad.map") + "' --out '" + dir.file("d.bin") + "'",
                          1, "bad.map:"},
                         {"data info --map '" + dir.file("bad.map") + "' '" + dir.file("d.bin") + "'", 1, ""}});
  EXPECT_FALSE(std::filesystem::exists(dir.file("d.bin"))) << "nothing written for a bad map";
  const test::CommandResult r = test::run_slgp("env --map '" + three + "' --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["routes"].size(), 27u);
  EXPECT_EQ(j["height"], 21);
  EXPECT_EQ(j["rooms"].size(), 4u);
  EXPECT_EQ(j["routes"][26]["door_c"], "red");
}

// A dataset and the models trained on it belong to their map: data info asks
// for it, and a ColorDoor planner or a ColorDoor world model refuses them.
TEST(Maze, DataAndModelsKeepTheirMap) {
  test::TempDir dir;
  const std::string three = render::find_asset("maps/three-walls.map").string();
  const std::string run = "'" + dir.file("three") + "'";
  const test::CommandResult collected =
      test::run_slgp("collect --transitions 4000 --seed 2 --map '" + three + "' --run " + run + " --json");
  ASSERT_EQ(collected.exit_code, 0) << collected.output;
  EXPECT_EQ(nlohmann::json::parse(collected.output)["map"]["name"], "three-walls");
  // A --map given to training must be the data's map; nothing is written when it is not.
  test::expect_commands({{"train-wm --run " + run + " --epochs 1 --decoder-epochs 1 --map '" +
                              render::find_asset("maps/four-doors.map").string() + "'",
                          1, "not 'four-doors'"}});
  EXPECT_FALSE(std::filesystem::exists(dir.file("three/wm"))) << "nothing written for another map";
  test::expect_commands({
      {"data info --run " + run, 1, "belongs to the map 'three-walls'"},
      {"data info --run " + run + " --map '" + three + "'", 0, "room between walls A and B"},
      {"data info --run " + run + " --map '" + render::find_asset("maps/four-doors.map").string() + "'", 1,
       "not 'four-doors'"},
      {"train-wm --run " + run + " --epochs 1 --decoder-epochs 1 --map '" + three + "'", 0, ""},
      {"train-clf --run " + run + " --epochs 1 --map '" + render::find_asset("maps/colordoor.map").string() + "'", 1,
       "not 'colordoor'"},
      // The bundled ColorDoor world model cannot encode three-walls data.
      {"train-clf --run " + run + " --wm '" + render::find_asset("models/wm/world_model.ckpt").parent_path().string() + "' --epochs 1", 1,
       "was trained on the map 'colordoor'"},
      {"train-clf --run " + run + " --epochs 1", 0, ""},
      // Planning runs on the bundled ColorDoor: three-walls models are refused.
      {"plan --run " + run + " --uncalibrated", 1, "was trained on the map 'three-walls'"},
  });
}

// A training state from before maps resumes on ColorDoor data, and only there.
TEST(Maze, TrainingStatesFromBeforeMapsAreColorDoors) {
  const std::string colordoor_hash = fmt::format("xxh3:{:016x}", bundled_colordoor().hash());
  const nlohmann::json saved = {{"transitions", 10}, {"checksum", "ab"}};
  nlohmann::json current = saved;
  current["map"] = {{"name", "colordoor"}, {"hash", colordoor_hash}};
  EXPECT_TRUE(models::same_data(saved, current));
  EXPECT_TRUE(models::same_data(current, current));
  nlohmann::json other_map = saved;
  other_map["map"] = {{"name", "three-walls"}, {"hash", "xxh3:0000000000000001"}};
  EXPECT_FALSE(models::same_data(saved, other_map));
  nlohmann::json other_data = current;
  other_data["checksum"] = "cd";
  EXPECT_FALSE(models::same_data(saved, other_data));
}

}  // namespace
}  // namespace slgp::maze
