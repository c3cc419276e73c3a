// Issue 30: every valid map works end to end. The map generator's maps are
// valid and within their bounds; the corridor analysis finds the routes an
// agent can take without a wall-adjacent cell; the route field prefers them
// and the privileged planner crosses where a map has none instead of
// freezing; demonstrations go around pillars; the corpus covers one to four
// walls.
#include <fstream>
#include <set>
#include <string>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "language_test_util.h"
#include "slgp/engine/error.h"
#include "slgp/engine/language/aligner.h"
#include "slgp/engine/language/corpus.h"
#include "slgp/engine/language/demonstrations.h"
#include "slgp/engine/language/route_episodes.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/maze_corridors.h"
#include "slgp/engine/maze_generator.h"
#include "slgp/engine/planner/episode.h"
#include "slgp/engine/planner/planner.h"
#include "slgp/engine/planner/route_field.h"
#include "slgp/render/assets.h"
#include "test_util.h"

namespace slgp {
namespace {

// ColorDoor's rooms and doors with `edit` applied to the rows (rows[y], y = 0 at the bottom).
maze::Maze colordoor_like(const std::string& name, const std::string& wall_b,
                          const std::vector<std::pair<int, int>>& pillars) {
  std::vector<std::string> rows(19, "#" + std::string(17, '.') + "#");
  rows[0] = rows[18] = std::string(19, '#');
  rows[6] = "##ggg###bbb###rrr##";
  rows[12] = wall_b;
  for (const auto& [x, y] : pillars) rows[static_cast<size_t>(y)][static_cast<size_t>(x)] = '#';
  std::string text = "slgp-map 1\nname " + name + "\npalette green blue red\nstart 2 17 2 5\ngoal 2 17 14 17\ngrid\n";
  for (int y = 18; y >= 0; --y) text += rows[static_cast<size_t>(y)] + "\n";
  return maze::Maze::parse(text, name);
}

// The exit of wall A's green door (x = 3) is a pocket: a pillar at (2, 9) leaves
// the cell above the door only a diagonal safe neighbour (the issue's stuck map).
const maze::Maze& pocket() {
  static const maze::Maze m = colordoor_like("pocket", "##rrr###ggg###bbb##", {{2, 9}});
  return m;
}
// Every door of wall B two cells wide: no route has a fully safe corridor.
const maze::Maze& narrow() {
  static const maze::Maze m = colordoor_like("narrow", "##rr####gg####bb###", {});
  return m;
}

TEST(MapGenerator, MapsAreValidWithinTheirBoundsAndReproducible) {
  const maze::GeneratorConfig config;
  std::set<int> walls, doors, widths;
  int with_pillars = 0;
  for (int index = 0; index < 150; ++index) {
    const maze::GeneratedMap map = maze::generate_map(config, 11, index);
    const maze::Maze m = maze::Maze::parse(map.text, map.name);  // the text alone parses
    EXPECT_EQ(m.hash(), map.maze.hash());
    EXPECT_EQ(m.name(), map.name);
    EXPECT_GE(m.width(), 13);
    EXPECT_LE(m.width(), 31);
    EXPECT_GE(m.height(), 13);
    EXPECT_LE(m.height(), 31);
    walls.insert(m.wall_count());
    for (const maze::Wall& w : m.walls()) {
      doors.insert(static_cast<int>(w.doors.size()));
      bool wide = false;
      for (const maze::Door& d : w.doors) {
        widths.insert(d.width);
        wide = wide || d.width >= 3;
      }
      EXPECT_TRUE(wide) << map.name << ": a wall without a door of width 3 or more";
    }
    for (const std::string& color : m.palette()) {
      EXPECT_NE(std::find(maze::generator_colors().begin(), maze::generator_colors().end(), color),
                maze::generator_colors().end());
    }
    const maze::CorridorReport corridors = maze::corridor_report(m);
    EXPECT_GT(corridors.safe_routes, 0) << map.name;
    EXPECT_GE(m.physics().max_steps, 800);
    with_pillars += map.text.find("pillars, ") != std::string::npos && map.text.find(" 0 pillars") == std::string::npos;
  }
  EXPECT_EQ(walls, (std::set<int>{1, 2, 3, 4}));
  EXPECT_EQ(doors, (std::set<int>{2, 3, 4}));
  EXPECT_EQ(widths, (std::set<int>{2, 3, 4}));
  EXPECT_GT(with_pillars, 50);
  // Map I of a seed does not depend on the others; another seed gives other maps.
  EXPECT_EQ(maze::generate_map(config, 11, 37).text, maze::generate_map(config, 11, 37).text);
  EXPECT_NE(maze::generate_map(config, 12, 37).text, maze::generate_map(config, 11, 37).text);
}

TEST(MapGenerator, ImpossibleConfigsAreRefused) {
  maze::GeneratorConfig c;
  c.min_walls = 3;
  c.max_walls = 2;
  EXPECT_THROW(maze::generate_map(c, 1, 0), Error);
  c = {};
  c.min_walls = c.max_walls = 5;
  c.max_size = 20;  // five walls need 25 rows
  EXPECT_THROW(maze::generate_map(c, 1, 0), Error);
  c = {};
  c.pillar_density = -1;
  EXPECT_TRUE(maze::generator_config_problem(c).has_value());
}

TEST(MapCorridors, ThePocketAndTheNarrowDoorsAreFound) {
  const maze::CorridorReport p = maze::corridor_report(pocket());
  EXPECT_EQ(p.safe_routes, 4);
  // Routes through wall A's green door (ids 0-2) pass the pocket.
  for (int route = 0; route < 3; ++route) EXPECT_GT(p.unsafe_cells[static_cast<size_t>(route)], 0) << route;
  const std::vector<bool> fast = maze::routes_with_safe_corridor(pocket());
  for (int route = 0; route < pocket().route_count(); ++route)
    EXPECT_EQ(fast[static_cast<size_t>(route)], p.unsafe_cells[static_cast<size_t>(route)] == 0) << route;
  const maze::CorridorReport n = maze::corridor_report(narrow());
  EXPECT_EQ(n.safe_routes, 0);
  EXPECT_EQ(n.fewest_unsafe, 3);  // the row below, the door, the row above
  EXPECT_EQ(maze::corridor_report(maze::bundled_colordoor()).safe_routes, 9);
}

TEST(RouteChoice, PrefersAFullySafeCorridor) {
  // From under the green door to a goal above wall B's red door, the shortest route is green then red,
  // through the pocket; with the unsafe cells priced in, a route with a safe corridor is chosen.
  planner::FieldParams blind;
  blind.unsafe_weight = 0.0f;
  const planner::DoorChoice shortest = planner::choose_route(pocket(), 3.5f, 3.5f, 3.5f, 15.5f, blind);
  EXPECT_EQ(shortest, (planner::DoorChoice{0, 0}));
  const planner::DoorChoice chosen = planner::choose_route(pocket(), 3.5f, 3.5f, 3.5f, 15.5f);
  EXPECT_EQ(maze::corridor_report(pocket()).unsafe_cells[static_cast<size_t>(pocket().route_id(chosen))], 0);
}

// The privileged planner on a map: `episodes` random-goal episodes from the map's regions.
int reference_successes(const maze::Maze& m, int episodes, float unsafe_weight, int stall_steps = 0) {
  const planner::PlanningModels models = planner::simulator_planning_models(m);
  auto reference = planner::make_planner("reference", models);
  reference->params().set("unsafe_weight", std::to_string(unsafe_weight));
  reference->params().set("stall_steps", std::to_string(stall_steps));
  int successes = 0;
  for (int e = 0; e < episodes; ++e) {
    Rng rng = Rng::stream(3, static_cast<uint64_t>(e));
    planner::EpisodeSpec spec;
    spec.start = {rng.uniform(m.start().x_min, m.start().x_max), rng.uniform(m.start().y_min, m.start().y_max), 0, 0};
    spec.goal_x = rng.uniform(m.goal().x_min, m.goal().x_max);
    spec.goal_y = rng.uniform(m.goal().y_min, m.goal().y_max);
    successes += planner::run_episode(*reference, spec, rng, 500).success;
  }
  return successes;
}

TEST(NeverStuck, TheReferenceCrossesWhereNoRouteIsSafe) {
  // Doors two cells wide: waiting beside them is safe, crossing is not. The field's
  // price on unsafe cells outbids the plan's safety term, so the agent crosses.
  EXPECT_EQ(reference_successes(narrow(), 3, 100.0f), 3);
  EXPECT_EQ(reference_successes(narrow(), 3, 15.0f), 0) << "the freeze the default weight removes";
}

TEST(NeverStuck, TheStallRuleUnfreezesAPlannerWhoseSafetyTermOutbidsTheField) {
  // The same freeze at unsafe_weight 15, undone by halving the safety weight after 40
  // planning calls without a cell of progress (the default of our objective).
  EXPECT_EQ(reference_successes(narrow(), 3, 15.0f, 40), 3);
  const planner::PlanningModels models = planner::simulator_planning_models(narrow());
  EXPECT_EQ(planner::make_planner("reference", models)->params().get("stall_steps"), "40");
}

TEST(NeverStuck, SimulatorModelsServeOnlyTheSimulatorPlanners) {
  const planner::PlanningModels models = planner::simulator_planning_models(pocket());
  EXPECT_NO_THROW(planner::make_planner("mpc_oracle", models));
  EXPECT_THROW(planner::make_planner("slgp", models), Error);
}

TEST(Demonstrations, GoAroundPillars) {
  // Pillars on the straight legs between wall A's doors and wall B's at the middle room's centre row.
  const maze::Maze m = colordoor_like("pillars", "##rrr###ggg###bbb##", {{6, 9}, {7, 9}, {12, 9}, {12, 10}});
  language::DemonstrationConfig config;
  config.per_route = 4;
  const auto demos = language::make_demonstrations(config, 5, m);
  const language::Prototypes p = language::route_prototypes(demos, m);  // throws when a route has none
  EXPECT_LE(p.discarded, 2);
  for (int route = 0; route < m.route_count(); ++route) EXPECT_GE(p.count[static_cast<size_t>(route)], 3) << route;
}

TEST(Demonstrations, NeverSlipThroughTheCornerOfTwoPillars) {
  // Generated map 3 of seed 9: the way to wall B's yellow door turns around pillars that touch the wall
  // and each other at corners. The field once ran diagonally between two blocked cells and the
  // demonstrations of route 1 stuck in that corner for their 2,000 steps.
  const maze::Maze m = maze::generate_map({}, 9, 3).maze;
  language::DemonstrationConfig config;
  config.per_route = 4;
  const language::Prototypes p = language::route_prototypes(language::make_demonstrations(config, 5, m), m);
  for (int route = 0; route < m.route_count(); ++route) EXPECT_GE(p.count[static_cast<size_t>(route)], 3) << route;
}

TEST(Demonstrations, TakeTheirOwnDoorWhenAStraightLegCrossesAnother) {
  // Generated map 10 of seed 9: a pillar under wall B's blue door hides the waypoint below it, and the
  // straight leg on from wall A would cross wall B through the yellow door (every demonstration of
  // route 1 took yellow until the other doors counted as closed).
  const maze::Maze m = maze::generate_map({}, 9, 10).maze;
  language::DemonstrationConfig config;
  config.per_route = 4;
  const language::Prototypes p = language::route_prototypes(language::make_demonstrations(config, 1, m), m);
  for (int route = 0; route < m.route_count(); ++route) EXPECT_GE(p.count[static_cast<size_t>(route)], 3) << route;
}

const language::Corpus& corpus() {
  static const language::Corpus c =
      language::load_corpus(render::find_asset("language/templates.txt").parent_path().string());
  return c;
}

TEST(CorpusWalls, OneToFourWallsHaveWholeRoutesAndNegatives) {
  const language::Lexicon base =
      language::Lexicon::load_file(render::find_asset("language/lexicon.json").string());
  for (int walls = 1; walls <= 4; ++walls) {
    maze::GeneratorConfig c;
    c.min_walls = c.max_walls = walls;
    const maze::Maze m = maze::generate_map(c, 21, walls).maze;
    const language::Lexicon lexicon = base.for_maze(m);
    const auto instructions =
        language::generate_instructions(corpus(), language::Split::kHeldOut, 1, {}, lexicon, 3, m);
    std::set<int> routes;
    for (const auto& in : instructions) {
      if (!in.one_door) routes.insert(in.route);
      EXPECT_LT(in.route, m.route_count());
    }
    EXPECT_EQ(static_cast<int>(routes.size()), m.route_count()) << walls << " walls: every route in the held-out set";
    const auto negatives = language::negative_instructions(corpus(), lexicon, 5, 3, m);
    for (const auto& n : negatives) {
      if (n.expected == language::Rejection::kNoDoor) EXPECT_FALSE(n.text.empty()) << walls << " walls: nothing to try";
    }
  }
}

TEST(CorpusWalls, AOneWallAlignerMatchesItsDoors) {
  maze::GeneratorConfig c;
  c.min_walls = c.max_walls = 1;
  c.min_doors = c.max_doors = 3;
  const maze::Maze m = maze::generate_map(c, 4, 0).maze;
  const test::TempDir dir;
  const std::string path = dir.file("aligner.ckpt");
  const language::Lexicon base =
      language::Lexicon::load_file(render::find_asset("language/lexicon.json").string());
  language::train_aligner(corpus(), base, {}, {}, test::small_aligner_training(60, 4, 4), path, {}, {}, nullptr, m);
  language::Aligner aligner = language::Aligner::load_file(path, m);
  for (int route = 0; route < m.route_count(); ++route) {
    const std::string color = m.palette()[static_cast<size_t>(m.route_colors(route)[0])];
    const language::Match match = aligner.match("go through the " + color + " door");
    EXPECT_TRUE(match.accepted) << color;
    EXPECT_EQ(match.routes, std::vector<int>{route}) << color;
  }
  EXPECT_FALSE(aligner.match("go through the " + m.palette()[0] + " door then the " + m.palette()[1] + " door").accepted);
}

}  // namespace
}  // namespace slgp

namespace slgp {
namespace {

// Every phase on generated maps of one, three and four walls with pillars, at
// the quick sizes, through the real program: prepare (collect, both trainings,
// the language, the calibration), then planning, random goals and route
// episodes on the run, and the explorer; none may end in an internal error.
TEST(EveryPhase, RunsOnGeneratedMapsOfOneToFourWalls) {
  const test::TempDir dir;
  for (const int walls : {1, 3, 4}) {
    SCOPED_TRACE(fmt::format("{} walls", walls));
    maze::GeneratorConfig c;
    c.min_walls = c.max_walls = walls;
    c.max_doors = 3;
    c.pillar_density = 2.0f;
    const maze::GeneratedMap map = maze::generate_map(c, 30, walls);
    const std::string file = dir.file(map.name + ".map");
    std::ofstream(file) << map.text;
    const std::string run = dir.file("run-" + std::to_string(walls));
    const std::string seed = run + "/seed-0";
    test::expect_commands({
        {"env check-map '" + file + "'", 0, "safe corridors"},
        {"prepare --quick --threads 2 --map '" + file + "' --out '" + run + "'", 0, "ready in"},
        {"plan --run '" + seed + "' --uncalibrated --set iterations=1", 0, "best plan"},
        {"evaluate --run '" + seed + "' --uncalibrated --methods slgp,reference --episodes 1 --max-steps 20", 0,
         "reference"},
        {"evaluate --run '" + seed + "' --uncalibrated --methods slgp_lang --per-route 1 --max-steps 10", 0,
         "slgp_lang"},
        {"explore --run '" + seed + "' --uncalibrated --script /dev/null", 0, "method slgp_lang"},
    });
  }
}

}  // namespace
}  // namespace slgp

namespace slgp {
namespace {

// A route episode whose instruction the aligner refused fails for the
// instruction-following methods without a step, and runs for the others.
TEST(RouteEpisodes, ARefusedInstructionIsAFailedEpisodeNotAnError) {
  language::RouteEpisode e;
  e.spec.start = {9.5f, 3.5f, 0, 0};
  e.spec.goal_x = 9.5f;
  e.spec.goal_y = 15.5f;
  e.spec.instructed_route = 4;
  e.spec.instruction_refused = true;
  const auto followers = language::specs_for_method({e}, true);
  const auto others = language::specs_for_method({e}, false);
  EXPECT_TRUE(followers.front().instruction_refused);
  EXPECT_FALSE(others.front().instruction_refused);
  const planner::PlanningModels models = planner::simulator_planning_models(maze::bundled_colordoor());
  auto reference = planner::make_planner("reference_lang", models);
  Rng rng(1);
  const planner::EpisodeResult refused = planner::run_episode(*reference, followers.front(), rng, 50);
  EXPECT_TRUE(refused.instruction_refused);
  EXPECT_FALSE(refused.success);
  EXPECT_EQ(refused.steps, 0);
  EXPECT_EQ(refused.route, -1);
  EXPECT_EQ(planner::to_json(refused, false)["instruction_refused"], true);
  EXPECT_GT(planner::run_episode(*reference, others.front(), rng, 50).steps, 0);
}

}  // namespace
}  // namespace slgp

namespace slgp {
namespace {

TEST(MapsCommand, BadRangesAndCountsAreRefusedAndNothingIsWritten) {
  const test::TempDir dir;
  const std::string out = dir.file("maps");
  test::expect_commands({
      {"maps generate --seed 1 --count 0 --out '" + out + "'", 1, "--count must be 1 to 100000"},
      {"maps generate --seed 1 --walls 4-2 --out '" + out + "'", 1, "walls must be a range"},
      {"maps generate --seed 1 --walls x --out '" + out + "'", 1, "--walls must be a range LO-HI"},
      {"maps generate --seed 1 --sizes 13-15 --walls 4 --out '" + out + "'", 1, "4 walls need a map of 21 rows"},
      {"maps generate --seed 1 --pillars nan --out '" + out + "'", 1, "nan"},
      {"prepare --map /nonexistent.map --out '" + dir.file("run") + "'", 1, "cannot read the map"},
      {"prepare --map '" + render::find_asset("maps/colordoor.map").string() + "' --calibration-samples 5 --out '" +
           dir.file("run") + "'",
       1, "--calibration-samples must be 1000"},
  });
  EXPECT_FALSE(std::filesystem::exists(dir.file("maps/gen-1-0.map")));
  EXPECT_FALSE(std::filesystem::exists(dir.file("run/seed-0/wm")));
}

}  // namespace
}  // namespace slgp
