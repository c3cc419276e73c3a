// Explorer features of issue 19: sessions saved and loaded (and every kind of
// bad file refused), `compare` on one episode, clicks on the maze, the log
// scrolled, the elite mean and the cost sparkline, episodes exported as GIF
// animations (from the explorer and from `slgp evaluate --animate`), and the
// real TUI in tmux doing all of it.
#include <algorithm>
#include <array>
#include <functional>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "explorer/explorer_figures.h"
#include "explorer/explorer_session.h"
#include "explorer/screen.h"
#include "explorer/session_file.h"
#include "slgp/engine/nn/dense_kernels_bf16.h"
#include "slgp/render/assets.h"
#include "slgp/render/gif.h"
#include "slgp/render/gl_renderer.h"
#include "slgp/render/image.h"
#include "explorer_test_util.h"
#include "render_test_util.h"
#include "test_util.h"
#include "tmux_driver.h"

namespace slgp::explorer {
namespace {

using test::TempDir;

using test_support::bundled_config;
using test_support::kFastSettings;

// A copy of three-walls under another name: a valid map without bundled models.
std::string unbundled_map(const TempDir& dir) {
  std::ifstream in(render::find_asset("maps/three-walls.map"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find("name three-walls");
  text.replace(at, std::string("name three-walls").size(), "name unbundled");
  const std::string path = (dir.path() / "unbundled.map").string();
  std::ofstream(path) << text;
  return path;
}

std::string joined(const CommandResult& r) {
  std::string out;
  for (const auto& l : r.lines) out += l.text + "\n";
  return out;
}

bool can_render() { return !render::renderer_unavailable_reason().has_value(); }

class ExplorerFeatures : public ::testing::Test {
 protected:
  void SetUp() override { session = std::make_unique<ExplorerSession>(bundled_config()); }
  void fast(ExplorerSession& s) {
    for (const char* line : kFastSettings) ASSERT_TRUE(s.execute(line).ok) << line;
  }
  CommandResult ok(const std::string& line) {
    CommandResult r = session->execute(line);
    EXPECT_TRUE(r.ok) << line << "\n" << joined(r);
    return r;
  }
  CommandResult fails(const std::string& line, const std::string& reason) {
    CommandResult r = session->execute(line);
    EXPECT_FALSE(r.ok) << line << "\n" << joined(r);
    EXPECT_NE(joined(r).find(reason), std::string::npos) << line << "\nexpected '" << reason << "' in\n" << joined(r);
    return r;
  }
  std::unique_ptr<ExplorerSession> session;
};

// ---- Sessions -------------------------------------------------------------------

TEST_F(ExplorerFeatures, ASavedSessionLoadsBackWithEverythingItHeld) {
  TempDir dir;
  fast(*session);
  ok("set alpha 0.3");
  ok("go through the red door then the green door");
  ok("reset 7");
  ok("exec 5");
  const std::string path = (dir.path() / "s.json").string();
  ok("save " + path);
  ASSERT_TRUE(std::filesystem::exists(path));

  ExplorerSession loaded(bundled_config());
  const CommandResult r = loaded.load_session(path);
  ASSERT_TRUE(r.ok) << joined(r);
  EXPECT_EQ(loaded.method(), session->method());
  EXPECT_EQ(loaded.params().get("alpha"), "0.3");
  EXPECT_EQ(loaded.params().get("samples"), "60");
  EXPECT_EQ(loaded.instruction(), session->instruction());
  ASSERT_TRUE(loaded.match() && loaded.match()->accepted);
  EXPECT_EQ(loaded.steps_executed(), 5);
  ASSERT_EQ(loaded.executed_path().size(), session->executed_path().size());
  for (size_t k = 0; k < loaded.executed_path().size(); ++k) {
    EXPECT_EQ(loaded.executed_path()[k].x, session->executed_path()[k].x) << k;
    EXPECT_EQ(loaded.executed_path()[k].vy, session->executed_path()[k].vy) << k;
  }
  EXPECT_EQ(loaded.state().x, session->state().x);
  EXPECT_EQ(loaded.step_records().back().action.ax, session->step_records().back().action.ax);
  EXPECT_NE(joined(loaded.execute("show state")).find("seed 7"), std::string::npos);
  // Planning goes on from the loaded state.
  EXPECT_TRUE(loaded.execute("exec").ok);
  EXPECT_EQ(loaded.steps_executed(), 6);
}

TEST_F(ExplorerFeatures, DamagedOrForeignSessionFilesAreRefusedAndChangeNothing) {
  TempDir dir;
  fast(*session);
  ok("exec 3");
  const std::string good = (dir.path() / "good.json").string();
  ok("save " + good);
  std::ifstream in(good);
  const nlohmann::json original = nlohmann::json::parse(in);
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string p = (dir.path() / name).string();
    std::ofstream(p) << text;
    return p;
  };
  auto edited = [&](const std::string& name, const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = original;
    edit(j);
    return write(name, j.dump());
  };
  ExplorerSession target(bundled_config());
  ASSERT_TRUE(target.execute("goal 3.5,15.5").ok);
  const struct {
    std::string path, reason;
  } cases[] = {
      {(dir.path() / "missing.json").string(), "cannot read session file"},
      {write("truncated.json", original.dump().substr(0, 40)), "is damaged (not JSON"},
      {write("array.json", "[1, 2]"), "is not a JSON object"},
      // A number past a double: nlohmann's out_of_range, not a parse_error (fuzz finding 8).
      {write("overflow.json", R"({"format": "slgp-explorer-session", "version": 1e309})"), "is damaged (not JSON"},
      {edited("format.json", [](auto& j) { j["format"] = "something-else"; }), "is not an explorer session"},
      {edited("version.json", [](auto& j) { j["version"] = 2; }), "format version 2; this build reads version 1"},
      {edited("map.json", [](auto& j) { j["map"]["hash"] = "0123456789abcdef"; }), "was saved on map"},
      {edited("method.json", [](auto& j) { j["method"] = "warp_drive"; }), "warp_drive"},
      {edited("param.json", [](auto& j) { j["params"]["warp"] = "9"; }), "has no parameter 'warp'"},
      {edited("range.json", [](auto& j) { j["params"]["samples"] = "-4"; }), "samples"},
      {edited("start.json", [](auto& j) { j["start"] = {0.5, 9.5, 0, 0}; }), "start:"},
      {edited("goal.json", [](auto& j) { j["goal"] = {1e9, 2}; }), "goal"},
      {edited("field.json", [](auto& j) { j.erase("seed"); }), "has no field 'seed'"},
      {edited("seed.json", [](auto& j) { j["seed"] = -3; }), "'seed' is not a non-negative whole number"},
      {edited("step.json", [](auto& j) { j["steps"][1]["state"][0] = 12.0; }), "does not follow from the step before"},
      {edited("nan.json", [](auto& j) { j["steps"][0]["action"] = {"x", 0}; }), "is not a finite number"},
      // Each step within the replay tolerance (1e-4) of the one before, but drifting into the left wall
      // (the disc's edge at x - 0.2 < 1): every state is checked against the maze (fuzz finding 9).
      {edited("drift.json",
              [](auto& j) {
                j["start"] = {1.20009, 3.5, 0.0, 0.0};
                j["steps"] = nlohmann::json::array();
                for (const double x : {1.2, 1.19991, 1.19982}) {
                  j["steps"].push_back({{"state", {x, 3.5, 0.0, 0.0}}, {"action", {0.0, 0.0}}, {"safe_mass", 0.5},
                                        {"plan_safety", 0.9}, {"fell_back", false}});
                }
              }),
       "state: is not free"},
  };
  for (const auto& c : cases) {
    const CommandResult r = target.execute("load " + c.path);
    EXPECT_FALSE(r.ok) << c.path;
    EXPECT_NE(joined(r).find(c.reason), std::string::npos) << c.path << ": expected '" << c.reason << "' in\n"
                                                           << joined(r);
    EXPECT_EQ(joined(r).find("internal error"), std::string::npos) << joined(r);
    // Nothing changed: the goal set above and no steps.
    EXPECT_EQ(target.goal_x(), 3.5f) << c.path;
    EXPECT_EQ(target.steps_executed(), 0) << c.path;
  }
  EXPECT_TRUE(target.execute("load " + good).ok);
  EXPECT_EQ(target.steps_executed(), 3);
}

// The explorer plans in bf16 on request (issue 32), where the CPU has
// AVX512-BF16; elsewhere the step is refused with what to do. A bad value is refused.
TEST(ExplorerSessionCli, PrecisionBf16IsASettingLikeAnyOther) {
  ExplorerSession s(bundled_config());
  for (const char* line : kFastSettings) ASSERT_TRUE(s.execute(line).ok);
  ASSERT_TRUE(s.execute("set precision bf16").ok);
  EXPECT_FALSE(s.execute("set precision fp16").ok);
  const auto stepped = s.execute("exec 2");
  if (nn::bf16_available()) {
    EXPECT_TRUE(stepped.ok);
  } else {
    EXPECT_FALSE(stepped.ok);
  }
  ASSERT_TRUE(s.execute("set precision fp32").ok);
  EXPECT_TRUE(s.execute("exec 1").ok);
}

TEST(ExplorerSessionCli, ExploreStartsFromASessionFileAndRefusesABadOne) {
  TempDir dir;
  const std::string path = (dir.path() / "s.json").string();
  {
    ExplorerSession s(bundled_config());
    for (const char* line : kFastSettings) ASSERT_TRUE(s.execute(line).ok);
    ASSERT_TRUE(s.execute("goal 15.5,15.5").ok);
    ASSERT_TRUE(s.execute("exec 2").ok);
    ASSERT_TRUE(s.execute("save " + path).ok);
  }
  const std::string script = (dir.path() / "script.txt").string();
  std::ofstream(script) << "show state\n";
  const auto r = test::run_slgp(fmt::format("explore --session '{}' --script '{}'", path, script));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("goal (15.50, 15.50)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("step 2"), std::string::npos) << r.output;
  std::ofstream(dir.path() / "bad.json") << "{\"format\": \"slgp-explorer-session\", \"version\": 9}";
  test::expect_command({fmt::format("explore --session '{}' --script '{}'", (dir.path() / "bad.json").string(), script),
                        1, "format version 9"});
  test::expect_command({fmt::format("explore --session '{}'", (dir.path() / "none.json").string()), 1,
                        "no such file"});
}

// ---- Maps (`map`) ----------------------------------------------------------------------

// A map file of `maze_name` (four-doors' layout): no models are bundled for it.
std::string map_without_models(const TempDir& dir, const std::string& maze_name) {
  std::string text = test::bundled_map_text("four-doors");
  text.replace(text.find("name four-doors"), std::string("name four-doors").size(), "name " + maze_name);
  const std::string path = (dir.path() / (maze_name + ".map")).string();
  std::ofstream(path) << text;
  return path;
}

TEST_F(ExplorerFeatures, MapAlonePrintsTheMapItsModelsAndTheMaze) {
  const CommandResult r = ok("map");
  const std::string text = joined(r);
  EXPECT_NE(text.find("map colordoor: 19 x 19 cells, 2 walls, 9 routes; file built in"), std::string::npos) << text;
  EXPECT_NE(text.find("models: bundled models"), std::string::npos) << text;  // bundled_config()'s label
  EXPECT_NE(text.find("instructions: matched by"), std::string::npos) << text;
  EXPECT_NE(text.find('@'), std::string::npos) << "and the maze" << text;
  EXPECT_EQ(session->map_file(), "");
}

// With --models map (no general models), a map without models of its own is refused.
TEST_F(ExplorerFeatures, AMapWithoutModelsIsRefusedWithWhatToRunAndChangesNothing) {
  TempDir dir;
  ExplorerConfig own_only = bundled_config();
  own_only.models_choice = "map";
  session = std::make_unique<ExplorerSession>(own_only);
  fast(*session);
  ok("go through the red door then the green door");
  ok("goal 3.5,15.5");
  ok("exec 2");
  const std::string path = map_without_models(dir, "untrained");
  const CommandResult r = fails("map " + path, "the map 'untrained' has no bundled models");
  for (const std::string& expected :
       {"slgp prepare --map " + path + " --out runs/untrained", std::string("slgp explore --run runs/untrained/seed-0"),
        std::string("simulator planners need no models (`method reference`")}) {
    EXPECT_NE(joined(r).find(expected), std::string::npos) << expected << "\n" << joined(r);
  }
  EXPECT_EQ(session->maze().name(), "colordoor");
  EXPECT_EQ(session->method(), "slgp_lang");
  EXPECT_EQ(session->params().get("samples"), "60");
  EXPECT_EQ(session->steps_executed(), 2);
  EXPECT_EQ(session->goal_x(), 3.5f);
  EXPECT_TRUE(session->following_instruction());
  EXPECT_TRUE(session->execute("exec").ok) << "the session still plans";
}

TEST_F(ExplorerFeatures, AMalformedOrMissingMapIsRefusedWithTheReason) {
  TempDir dir;
  const std::string broken = (dir.path() / "broken.map").string();
  std::ofstream(broken) << "slgp-map 1\nname broken\npalette green\ngrid\n#####\n#.x.#\n#####\n";
  std::string parser_message;
  try {
    maze::Maze::load(broken);
  } catch (const Error& e) {
    parser_message = e.what();
  }
  ASSERT_FALSE(parser_message.empty()) << "the file must be malformed";
  fails("map " + broken, parser_message);
  fails("map nowhere", "no map file 'nowhere' and no bundled map of that name; the bundled maps: colordoor");
  fails("map " + dir.path().string(), "is not a map file");
  fails("map colordoor three-walls", "usage: map [FILE|NAME]");
  EXPECT_EQ(session->maze().name(), "colordoor");
  EXPECT_TRUE(session->execute("step").ok);
}

// A map without models of its own plans with the bundled general models (issue 31); the
// instructions need the aligner the program trains on the map's first use (find_aligner).
TEST_F(ExplorerFeatures, AMapWithoutModelsOfItsOwnPlansWithTheGeneralModels) {
  const TempDir dir;
  const std::string unbundled = unbundled_map(dir);
  fast(*session);
  ok("exec 1");
  const CommandResult r = ok("map " + unbundled);
  EXPECT_NE(joined(r).find("bundled general models (assets/models/general), on the map 'unbundled', which has no "
                           "models of its own"),
            std::string::npos)
      << joined(r);
  EXPECT_NE(joined(r).find("certified over 48 maps drawn from the generator"), std::string::npos) << joined(r);
  EXPECT_NE(joined(r).find("instructions cannot be matched"), std::string::npos) << "no find_aligner here\n" << joined(r);
  EXPECT_EQ(session->maze().name(), "unbundled");
  EXPECT_EQ(session->method(), "slgp_lang");
  ok("method slgp");
  ok("exec 3");
  EXPECT_EQ(session->steps_executed(), 3);
  // --models general on a bundled map: the general models with the map's own aligner.
  ExplorerConfig general = bundled_config();
  general.models_choice = "general";
  session = std::make_unique<ExplorerSession>(general);
  fast(*session);
  const CommandResult three = ok("map three-walls");
  EXPECT_NE(joined(three).find("on the map 'three-walls' (--models general)"), std::string::npos) << joined(three);
  ok("go through the green door, then the blue door, then the red door");
}

TEST_F(ExplorerFeatures, SwitchingMapsStartsAfreshAndBackWorks) {
  const TempDir dir;
  const std::string unbundled = unbundled_map(dir);
  ExplorerConfig own_only = bundled_config();
  own_only.models_choice = "map";
  session = std::make_unique<ExplorerSession>(own_only);
  fast(*session);
  ok("go through the red door then the green door");
  ok("exec 2");
  ok("reset");  // one finished episode on ColorDoor
  ASSERT_EQ(session->episodes().size(), 1u);
  ok("goal 3.5,15.5");
  fails("map " + unbundled, "has no bundled models");
  // The simulator planners plan on a map without models.
  ok("method reference");
  const CommandResult r = ok("map " + unbundled);
  EXPECT_NE(joined(r).find("map unbundled: 19 x 21 cells, 3 walls, 27 routes; file "), std::string::npos) << joined(r);
  EXPECT_NE(joined(r).find("instruction was dropped"), std::string::npos) << joined(r);
  EXPECT_EQ(session->maze().name(), "unbundled");
  EXPECT_NE(session->map_file().find("unbundled.map"), std::string::npos) << session->map_file();
  EXPECT_EQ(session->models_label(), planner::kSimulatorModelsDescription);
  EXPECT_EQ(session->method(), "reference");
  EXPECT_EQ(session->instruction(), "");
  EXPECT_TRUE(session->episodes().empty());
  EXPECT_EQ(session->steps_executed(), 0);
  EXPECT_EQ(session->goal_x(), session->maze().goal().x_center());
  EXPECT_EQ(session->goal_y(), session->maze().goal().y_center());
  EXPECT_EQ(session->start().y, session->maze().start().y_center());
  fails("method slgp_lang", "plans with learned models");
  fails("go through the red door", "instructions cannot be matched");
  ok("exec 2");
  EXPECT_EQ(session->steps_executed(), 2);
  // The screen names the map and the models.
  const std::string screen = compose_screen(*session, {}, {120, 40, true}).text();
  EXPECT_NE(screen.find("maze: unbundled"), std::string::npos) << screen;
  EXPECT_NE(screen.find("CEM - no learned models"), std::string::npos) << screen;
  // Back on ColorDoor: its models, and every method again.
  ok("map colordoor");
  EXPECT_EQ(session->maze().name(), "colordoor");
  EXPECT_EQ(session->models_label(), "bundled models") << "the models the session started with";
  EXPECT_TRUE(session->calibrated());
  ok("method slgp_lang");
  fast(*session);
  ok("go through the red door then the green door");
  EXPECT_TRUE(session->following_instruction());
  ok("step");
  EXPECT_NE(compose_screen(*session, {}, {120, 40, true}).text().find("CEM - bundled models"), std::string::npos);
}

TEST_F(ExplorerFeatures, TheMapOfARunFolderKeepsTheRunsModels) {
  ExplorerConfig config = bundled_config();
  config.models_label = "run runs/mine/seed-0";  // the bundled folders, named as --run names them
  config.bundled = false;
  config.map_file = "runs/mine/seed-0/map.map";
  ExplorerSession run(config);
  ASSERT_TRUE(run.execute("method mpc_oracle").ok);
  ASSERT_TRUE(run.execute("map three-walls").ok);
  ASSERT_TRUE(run.execute("map " + render::find_asset("maps/colordoor.map").string()).ok);
  EXPECT_EQ(run.models_label(), "run runs/mine/seed-0");
  EXPECT_NE(run.log().back().text.find("mpc_oracle rebuilt"), std::string::npos) << run.log().back().text;
}

TEST_F(ExplorerFeatures, ASessionSavedOnAnotherMapIsRefusedUntilTheMapIsSwitched) {
  TempDir dir;
  ok("method reference");
  ok("map three-walls");
  ok("exec 2");
  const std::string on_three_walls = (dir.path() / "three.json").string();
  ok("save " + on_three_walls);
  ok("map colordoor");
  ok("goal 3.5,15.5");
  const CommandResult refused = fails("load " + on_three_walls, "was saved on map 'three-walls'");
  EXPECT_NE(joined(refused).find("`map three-walls`"), std::string::npos) << joined(refused);
  EXPECT_EQ(session->maze().name(), "colordoor");
  EXPECT_EQ(session->goal_x(), 3.5f);
  EXPECT_EQ(session->steps_executed(), 0);
  const std::string on_colordoor = (dir.path() / "colordoor.json").string();
  ok("save " + on_colordoor);
  ok("map three-walls");
  fails("load " + on_colordoor, "was saved on map 'colordoor'");
  ok("load " + on_three_walls);
  EXPECT_EQ(session->steps_executed(), 2);
  EXPECT_EQ(session->method(), "reference");
}

// The bundled models of four-doors, once assets/models/maps/four-doors/ holds them (issue 30).
TEST_F(ExplorerFeatures, TheBundledFourDoorsModelsPlan) {
  const maze::Maze four_doors = maze::Maze::load(render::find_asset("maps/four-doors.map").string());
  const render::BundledModelsLookup bundle = render::find_bundled_models(four_doors.name(), four_doors.hash());
  if (!bundle.models) GTEST_SKIP() << "no bundled four-doors models yet: " << bundle.why_not;
  ok("map four-doors");
  EXPECT_EQ(session->maze().name(), "four-doors");
  EXPECT_EQ(session->models_label(), bundle.models->label);
  fast(*session);
  const CommandResult r = ok("step");
  EXPECT_NE(joined(r).find("iter 1/3"), std::string::npos) << joined(r);
}

TEST(ExplorerMapScript, TheMapCommandInATranscriptAndExploreOnAMapWithoutModels) {
  TempDir dir;
  const std::string script = (dir.path() / "maps.txt").string();
  const std::string unbundled = unbundled_map(dir);
  std::ofstream(script) << "map " << unbundled << "\nmethod reference\nmap " << unbundled << "\nexec 2\nmap\nmap colordoor\n";
  const auto r = test::run_slgp(fmt::format("explore --models map --script '{}'", script));
  EXPECT_EQ(r.exit_code, 1) << "the first `map` failed\n" << r.output;
  for (const char* expected : {"has no bundled models", "map unbundled: 19 x 21 cells, 3 walls, 27 routes",
                               "executed 2 steps", "models: none on the map 'unbundled'",
                               "map colordoor: 19 x 19 cells, 2 walls, 9 routes"}) {
    EXPECT_NE(r.output.find(expected), std::string::npos) << expected << "\n" << r.output;
  }
  // `slgp explore --map FILE --method reference` on a map without models plans with the simulator.
  const std::string exec = (dir.path() / "exec.txt").string();
  std::ofstream(exec) << "exec 1\nmap\n";
  const std::string& map = unbundled;
  const auto sim = test::run_slgp(fmt::format("explore --map '{}' --method reference --script '{}'", map, exec));
  EXPECT_EQ(sim.exit_code, 0) << sim.output;
  EXPECT_NE(sim.output.find("file " + map), std::string::npos) << sim.output;
  EXPECT_NE(sim.output.find("executed 1 step"), std::string::npos) << sim.output;
}

// `slgp explore --map NEW.map` on a map typed a minute ago: the general models,
// an aligner trained on the map's first use (then read from the cache), an
// instruction in its colours followed at once. The times are printed, not asserted.
TEST(ExplorerMapScript, ANewMapTakesInstructionsAtOnce) {
  TempDir dir;
  const std::string map = unbundled_map(dir);
  const std::string script = (dir.path() / "new.txt").string();
  std::ofstream(script) << "go through the green door, then the blue door, then the red door\nexec 1\n";
  const std::string command = fmt::format("SLGP_CACHE='{}' '{}' explore --map '{}' --script '{}'",
                                          (dir.path() / "cache").string(), SLGP_SLGP_EXE, map, script);
  for (const bool first : {true, false}) {
    const auto start = std::chrono::steady_clock::now();
    const auto r = test::run_shell(command);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("explore --map NEW.map to its first executed plan (%s use of the map): %.2f s\n", first ? "first" : "second",
                seconds);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("bundled general models"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("training one on its first use") != std::string::npos, first) << r.output;
    EXPECT_NE(r.output.find("then the red door at wall C"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("executed 1 step"), std::string::npos) << r.output;
    EXPECT_EQ(r.output.find("cannot be matched"), std::string::npos) << r.output;
  }
}

// ---- Compare ----------------------------------------------------------------------

TEST_F(ExplorerFeatures, CompareRunsTheMethodsOnOneEpisodeAndTabulatesThem) {
  fast(*session);
  ok("go through the red door then the green door");
  fails("compare", "usage: compare METHOD");
  fails("compare slgp_lang slgp_lang", "twice");
  fails("compare warp", "warp");
  const CommandResult r = ok("compare slgp_lang random");
  const std::string text = joined(r);
  EXPECT_NE(text.find("success"), std::string::npos) << text;
  EXPECT_NE(text.find("ms/step"), std::string::npos) << text;
  ASSERT_TRUE(session->comparison());
  const Comparison& c = *session->comparison();
  ASSERT_EQ(c.runs.size(), 2u);
  EXPECT_EQ(c.runs[0].method, "slgp_lang");
  EXPECT_EQ(c.instruction, session->instruction());
  EXPECT_TRUE(c.runs[0].result.success) << text;  // slgp_lang reaches the goal with the fast settings
  EXPECT_GT(c.runs[0].result.steps, 0);
  EXPECT_EQ(c.runs[0].result.path.front().x, session->start().x);
  EXPECT_EQ(c.runs[1].result.path.front().x, session->start().x);
  // The same comparison again gives the same numbers (same seed).
  const std::vector<float> first_path_x = [&] {
    std::vector<float> xs;
    for (const auto& s : c.runs[0].result.path) xs.push_back(s.x);
    return xs;
  }();
  ok("compare slgp_lang random");
  ASSERT_TRUE(session->comparison());
  ASSERT_EQ(session->comparison()->runs[0].result.path.size(), first_path_x.size());
  for (size_t k = 0; k < first_path_x.size(); ++k) EXPECT_EQ(session->comparison()->runs[0].result.path[k].x, first_path_x[k]);
  // The map shows each method's path by its number.
  const std::string map = fmt::format("{}", fmt::join(session->map_lines(), "\n"));
  EXPECT_NE(map.find('1'), std::string::npos) << map;
  EXPECT_NE(map.find('2'), std::string::npos) << map;
  // A new goal clears it.
  ok("goal 15.5,15.5");
  EXPECT_FALSE(session->comparison());
  fails("export compare x.png", "no comparison yet");
}

TEST_F(ExplorerFeatures, AnInteractiveCompareRunsInTheBackgroundAndAKeyStopsIt) {
  fast(*session);
  CommandResult r = session->execute("compare slgp_lang random", /*interactive=*/true);
  ASSERT_TRUE(r.ok) << joined(r);
  EXPECT_TRUE(r.start_play);
  EXPECT_TRUE(session->comparing());
  std::string panel;
  for (const std::string& l : cem_lines(*session, 80)) panel += l + "\n";
  EXPECT_NE(panel.find("COMPARING ("), std::string::npos) << panel;
  EXPECT_EQ(session->compare_progress().second, 2);
  int polls = 0;
  while (session->play_step() && polls < 100000) ++polls;
  EXPECT_FALSE(session->comparing());
  ASSERT_TRUE(session->comparison());
  EXPECT_EQ(session->comparison()->runs.size(), 2u);
  // Stopped at once: no comparison, a log line, and the session answers again.
  r = session->execute("compare slgp_lang", true);
  ASSERT_TRUE(session->comparing());
  session->stop_play();
  EXPECT_FALSE(session->comparing());
  EXPECT_FALSE(session->comparison());
  EXPECT_NE(session->log().back().text.find("compare stopped"), std::string::npos) << session->log().back().text;
  EXPECT_TRUE(session->execute("step").ok);
}

// ---- Mouse and the screen -------------------------------------------------------------

TEST_F(ExplorerFeatures, ClicksSetTheGoalOrTheStartAndAWallIsALogLine) {
  const maze::Maze& m = session->maze();
  int wall_i = -1, wall_j = -1;
  for (int j = 0; j < m.height() && wall_i < 0; ++j) {
    for (int i = 0; i < m.width(); ++i) {
      if (m.is_wall_cell(i, j) && i > 0 && i < m.width() - 1 && j > 0 && j < m.height() - 1) {
        wall_i = i, wall_j = j;
        break;
      }
    }
  }
  ASSERT_GE(wall_i, 0);
  const float goal_x = session->goal_x();
  CommandResult r = session->click_cell(wall_i, wall_j, false);
  EXPECT_NE(joined(r).find("clicked a wall"), std::string::npos) << joined(r);
  EXPECT_EQ(session->goal_x(), goal_x);
  r = session->click_cell(3, 15, false);
  EXPECT_TRUE(r.ok) << joined(r);
  EXPECT_EQ(session->goal_x(), 3.5f);
  EXPECT_EQ(session->goal_y(), 15.5f);
  r = session->click_cell(15, 3, true);
  EXPECT_TRUE(r.ok) << joined(r);
  EXPECT_EQ(session->start().x, 15.5f);
  EXPECT_EQ(session->state().y, 3.5f);
  r = session->click_cell(-1, 400, false);
  EXPECT_NE(joined(r).find("outside the maze"), std::string::npos);
}

TEST_F(ExplorerFeatures, ScreenPositionsMapBackToTheCellsTheyShow) {
  for (const ScreenOptions o : {ScreenOptions{120, 40, true}, ScreenOptions{80, 26, true}, ScreenOptions{80, 24, true},
                                ScreenOptions{200, 60, true}}) {
    const CellGrid grid = compose_screen(*session, {}, o);
    // The agent '@' is drawn in the cell of the state: clicking it maps back there.
    int found = 0;
    for (int row = 0; row < grid.height(); ++row) {
      for (int col = 0; col < grid.width(); ++col) {
        if (grid.at(col, row).glyph != U'@' || grid.at(col, row).ink != Ink::kAgent) continue;
        const auto cell = maze_cell_at(*session, o, col, row);
        ASSERT_TRUE(cell) << o.width << "x" << o.height;
        EXPECT_EQ((*cell)[0], static_cast<int>(session->state().x));
        EXPECT_EQ((*cell)[1], static_cast<int>(session->state().y));
        ++found;
      }
    }
    EXPECT_GE(found, 1) << o.width << "x" << o.height;
    EXPECT_FALSE(maze_cell_at(*session, o, 0, 0)) << "the border is not a cell";
    EXPECT_FALSE(maze_cell_at(*session, o, o.width - 1, o.height - 1));
  }
}

// At 80 x 24, three-walls' 21 rows share the screen rows two by two (from the
// bottom): a click picks the cell its character shows, or, where that is a
// wall, the free cell of the pair.
TEST_F(ExplorerFeatures, AClickOnAMergedMazePicksTheCellItShowsOrTheFreeOne) {
  ok("method reference");  // the simulator planners need no models: three-walls has none bundled
  ok("map three-walls");
  ASSERT_EQ(session->maze().name(), "three-walls");
  const ScreenOptions o{80, 24, true};
  const CellGrid grid = compose_screen(*session, {}, o);
  ASSERT_EQ(grid.at(0, 12).glyph, U'└') << "11 lines for 21 rows\n" << grid.text();
  // Two columns per cell (19 cells leave the right column its 40): cell i is at column 1 + 2i.
  auto at = [&](int i, int line) { return maze_cell_at(*session, o, 1 + 2 * i, 1 + line); };
  auto cell = [](int i, int j) { return std::optional<std::array<int, 2>>(std::array<int, 2>{i, j}); };
  // The last line holds y = 0 (the border) and y = 1 (room): it shows the wall, a click picks the room.
  EXPECT_EQ(grid.at(1 + 2 * 6, 11).glyph, U'#');
  EXPECT_EQ(at(6, 10), cell(6, 1));
  // y = 4 (room) and y = 5 (wall A, "##rrr###ggg###bbb##" from x = 0): a wall over the room picks the room,
  // a door over the room picks the door.
  EXPECT_EQ(grid.at(1 + 2 * 6, 9).glyph, U'#');
  EXPECT_EQ(at(6, 8), cell(6, 4));
  EXPECT_EQ(grid.at(1 + 2 * 3, 9).glyph, U'R');
  EXPECT_EQ(at(3, 8), cell(3, 5));
  // The top line holds the top border alone.
  EXPECT_EQ(at(6, 0), cell(6, 20));
  // The agent's '@' maps back to the agent's cell, whichever row of its line it is on.
  int agents = 0;
  for (int row = 1; row < 12; ++row) {
    for (int col = 1; col < 39; ++col) {
      if (grid.at(col, row).ink != Ink::kAgent) continue;
      ++agents;
      EXPECT_EQ(maze_cell_at(*session, o, col, row),
                cell(static_cast<int>(session->state().x), static_cast<int>(session->state().y)));
    }
  }
  EXPECT_EQ(agents, 1);
  // The click goes where it says: a goal at the picked cell's centre.
  const auto picked = at(6, 10);
  ASSERT_TRUE(picked);
  EXPECT_TRUE(session->click_cell((*picked)[0], (*picked)[1], false).ok);
  EXPECT_EQ(session->goal_x(), 6.5f);
  EXPECT_EQ(session->goal_y(), 1.5f);
}

TEST_F(ExplorerFeatures, TheLogScrollsBackAndSaysSo) {
  for (int k = 0; k < 30; ++k) session->execute("show state");
  const CellGrid newest = compose_screen(*session, {}, {120, 40, true});
  InputView scrolled;
  scrolled.log_scroll = 20;
  const CellGrid back = compose_screen(*session, scrolled, {120, 40, true});
  EXPECT_EQ(newest.text().find("newer lines below"), std::string::npos);
  EXPECT_NE(back.text().find("20 newer lines below"), std::string::npos) << back.text();
  EXPECT_NE(newest.text(), back.text());
}

TEST_F(ExplorerFeatures, TheEliteMeanAndTheCostSparklineAreShown) {
  fast(*session);
  ok("exec 12");
  ok("step 3");
  // Each elite-mean point is drawn '~' unless the plan, the path, the agent or a wall is on its cell.
  const CellGrid grid = maze_cells(*session, false, 2);
  const planner::IterationReport* report = session->last_report();
  ASSERT_TRUE(report);
  const std::vector<render::Point> elite_mean = elite_mean_path(*report);
  int drawn = 0;
  for (size_t t = 1; t < elite_mean.size(); ++t) {
    const int col = static_cast<int>(elite_mean[t].x * 2), row = session->maze().height() - 1 - static_cast<int>(elite_mean[t].y);
    const Cell& c = grid.at(col, row);
    if (c.glyph == U'~') ++drawn;
    else EXPECT_TRUE(c.ink == Ink::kPlan || c.ink == Ink::kPath || c.ink == Ink::kAgent || c.ink == Ink::kWall ||
                     c.ink == Ink::kGoal || c.ink == Ink::kStartRegion) << "step " << t << ": '" << static_cast<char>(c.glyph) << "'";
  }
  EXPECT_GT(drawn, 0) << grid.text();
  ASSERT_EQ(session->cost_history().size(), 3u);
  std::string panel;
  for (const std::string& l : cem_lines(*session, 80, true)) panel += l + "\n";
  EXPECT_NE(panel.find("cost "), std::string::npos) << panel;
  EXPECT_EQ(scaled_sparkline({3, 2, 1}, 8, false), "#=_");  // highest first, lowest last
  EXPECT_EQ(scaled_sparkline({5, 5}, 8, false).size(), 2u);
  const planner::IterationReport* r = session->last_report();
  ASSERT_TRUE(r);
  const auto mean = elite_mean_path(*r);
  ASSERT_EQ(mean.size(), static_cast<size_t>(r->rollouts.rows() / 4));
  // The mean of the elites' first predicted state is the state planned from.
  EXPECT_NEAR(mean[0].x, session->state().x, 1e-4);
}

// ---- Animations -----------------------------------------------------------------------

TEST_F(ExplorerFeatures, AnEpisodeExportsAsAGifWithAFramePerStep) {
  TempDir dir;
  fast(*session);
  fails("export animation " + (dir.path() / "a.gif").string(), "no executed step");
  ok("exec 6");
  fails("export animation " + (dir.path() / "a.png").string(), "should end in .gif");
  fails("export animation " + (dir.path() / "a.gif").string() + " fps 0", "fps must be in [1, 50]");
  fails("export animation " + (dir.path() / "a.gif").string() + " size 10x10", "160..2048");
  fails("export animation " + (dir.path() / "a.gif").string() + " speed 3", "usage: export animation");
  if (!can_render()) GTEST_SKIP() << "no EGL display here";
  const std::string path = (dir.path() / "a.gif").string();
  const CommandResult r = ok("export animation " + path + " fps 20 size 320x240");
  EXPECT_NE(joined(r).find("7 frames"), std::string::npos) << joined(r);
  const render::GifInfo info = render::read_gif_info(path);
  EXPECT_EQ(info.width, 320);
  EXPECT_EQ(info.height, 240);
  EXPECT_EQ(info.frames, 7);  // the start and one per step
  ASSERT_FALSE(info.delays_cs.empty());
  EXPECT_EQ(info.delays_cs[0], 5);
  const auto frames = render::read_gif_frames(path);
  ASSERT_EQ(frames.size(), 7u);
  EXPECT_NE(frames[0].rgba, frames[6].rgba) << "the agent moved between the first and the last frame";

  // On a terminal it is written a frame per loop, the progress on the CEM panel; a key stops it with no file.
  const std::string interactive = (dir.path() / "b.gif").string();
  CommandResult started = session->execute("export animation " + interactive + " size 320x240", true);
  ASSERT_TRUE(started.start_play) << joined(started);
  EXPECT_EQ(session->export_progress(), (std::pair<int, int>{0, 7}));
  ASSERT_TRUE(session->play_step());
  EXPECT_EQ(session->export_progress().first, 1);
  std::string panel;
  for (const std::string& l : cem_lines(*session, 80)) panel += l + "\n";
  EXPECT_NE(panel.find("EXPORTING frame 1/7"), std::string::npos) << panel;
  while (session->play_step()) {
  }
  EXPECT_EQ(render::read_gif_info(interactive).frames, 7);
  EXPECT_NE(session->log().back().text.find("wrote " + interactive), std::string::npos);
  const std::string stopped = (dir.path() / "c.gif").string();
  ASSERT_TRUE(session->execute("export animation " + stopped + " size 320x240", true).start_play);
  ASSERT_TRUE(session->play_step());
  session->stop_play();
  EXPECT_NE(session->log().back().text.find("not written"), std::string::npos);
  EXPECT_EQ(session->export_progress().second, 0);
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_EQ(entry.path().filename().string().find("c.gif"), std::string::npos) << entry.path();
  }
}

TEST_F(ExplorerFeatures, FilmFramesCaptionTheStepSafeMassAndMinC) {
  fast(*session);
  ok("exec 2");
  const EpisodeFilm film = session_film(*session);
  ASSERT_EQ(film.frames(), 3);
  ASSERT_EQ(film.steps.size(), 2u);
  ASSERT_TRUE(film.steps[0]);
  EXPECT_FALSE(film.steps[0]->elites.empty());
  EXPECT_FALSE(film.steps[0]->plan.empty());
  const render::Scene scene = film_frame(film, 1, {});
  bool caption = false, title = false;
  for (const auto& p : scene.primitives()) {
    if (const auto* t = std::get_if<render::Text>(&p)) {
      caption = caption || (t->text.find("step 1/2") != std::string::npos && t->text.find("min c") != std::string::npos);
      title = title || t->text.find(session->method()) != std::string::npos;
    }
  }
  EXPECT_TRUE(caption);
  EXPECT_TRUE(title);
  EXPECT_THROW(film_frame(film, 3, {}), Error);
  // Every frame size keeps its text apart and inside the image, a long instruction included.
  EpisodeFilm wordy = film;
  wordy.title = "slgp_lang: \"go through the red door and then through the green door and on to the goal please\"";
  for (const auto& [w, h] : {std::pair{160, 160}, std::pair{320, 240}, std::pair{640, 480}, std::pair{1280, 720}}) {
    AnimationOptions o;
    o.width = w, o.height = h;
    for (int frame = 0; frame < wordy.frames(); ++frame) {
      SCOPED_TRACE(fmt::format("{}x{} frame {}", w, h, frame));
      test::expect_text_layout_clean(film_frame(wordy, frame, o));
    }
  }
}

TEST_F(ExplorerFeatures, TheComparisonFigureKeepsItsTextApartAndInside) {
  fast(*session);
  ok("go through the red door then the green door");
  ok("compare slgp_lang random cem_safety");
  test::expect_text_layout_clean(session_figure(*session, "compare"));
  ok("step");
  test::expect_text_layout_clean(session_figure(*session, "rollouts"));
}

TEST(EvaluateAnimate, WritesAGifOfTheChosenEpisodeWithItsSteps) {
  TempDir dir;
  const std::string base = "evaluate --methods slgp --episodes 2 --seed 3 --threads 1 --set samples=60 --set elites=6 "
                           "--set iterations=3 --set horizon=20 --json";
  test::expect_command({base + " --animate-episodes 5 --animate " + dir.path().string(), 1, "not an episode index"});
  test::expect_command({base + " --animate-size 9x9 --animate " + dir.path().string(), 1, "160..2048"});
  if (!can_render()) GTEST_SKIP() << "no EGL display here";
  const auto r = test::run_slgp(base + " --animate-episodes 1 --animate-size 320x240 --animate " + dir.path().string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto report = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  const int steps = report["methods"][0]["results"][1]["steps"].get<int>();
  const std::string gif = (dir.path() / "slgp-episode-1.gif").string();
  ASSERT_TRUE(std::filesystem::exists(gif)) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "slgp-episode-0.gif"));
  EXPECT_EQ(render::read_gif_info(gif).frames, steps + 1);
}

TEST(ExplorerScreenshot, TheScreenAfterAScriptIsDrawnAsAPicture) {
  TempDir dir;
  const std::string script = (dir.path() / "s.txt").string();
  std::ofstream(script) << "go through the red door then the green door\nstep\n";
  test::expect_command({"explore --screenshot x.png", 1, "give --script FILE too"});
  test::expect_command({fmt::format("explore --script '{}' --screenshot x.jpg", script), 1, "should end in .png"});
  test::expect_command(
      {fmt::format("explore --script '{}' --screenshot x.png --screenshot-size 20x5", script), 1, "from 80x24"});
  if (!can_render()) GTEST_SKIP() << "no EGL display here";
  const std::string png = (dir.path() / "screen.png").string();
  const auto r = test::run_slgp(fmt::format("explore --script '{}' --screenshot '{}'", script, png));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const render::Image image = render::read_png(png);
  EXPECT_GT(image.width, 120 * 6);  // 120 columns of a monospace font
  EXPECT_GT(image.height, 40 * 10);
  // The dark background and coloured text: more than a handful of colours.
  std::set<uint32_t> colours;
  for (size_t k = 0; k + 3 < image.rgba.size(); k += 4 * 97) {
    colours.insert(image.rgba[k] << 16 | image.rgba[k + 1] << 8 | image.rgba[k + 2]);
  }
  EXPECT_GT(colours.size(), 5u);
}

// ---- The real TUI ---------------------------------------------------------------------

TEST(ExplorerTuiFeatures, ClickCompareSaveLoadAndExportAnAnimation) {
  using test::Tmux;
  if (!Tmux::available()) GTEST_SKIP() << "tmux is not installed (setup.sh installs it)";
  TempDir dir;
  Tmux tmux("explorer-features");
  ASSERT_EQ(tmux.run(fmt::format("new-session -d -s explorer -x 120 -y 40 \"'{}'\"", SLGP_SLGP_EXE)), 0);
  ASSERT_TRUE(tmux.wait_for("F2 step")) << tmux.screen();
  auto command = [&](const std::string& line) {
    tmux.type(line);
    tmux.key("Enter");
  };
  for (const char* line : kFastSettings) command(line);
  ASSERT_TRUE(tmux.wait_for("horizon = 20")) << tmux.screen();
  // Where cells are on a 120x40 screen, from the layout the TUI draws.
  const ExplorerSession layout(bundled_config());
  auto position = [&](int i, int j) {
    for (int row = 0; row < 40; ++row) {
      for (int col = 0; col < 120; ++col) {
        const auto cell = maze_cell_at(layout, {120, 40, true}, col, row);
        if (cell && (*cell)[0] == i && (*cell)[1] == j) return std::array<int, 2>{col, row};
      }
    }
    ADD_FAILURE() << "cell " << i << "," << j << " is not on the screen";
    return std::array<int, 2>{0, 0};
  };
  const auto free_cell = position(3, 15), wall_cell = position(5, 6);  // a room cell, a cell of wall A
  tmux.click(free_cell[0], free_cell[1]);
  tmux.click(free_cell[0], free_cell[1], 3);  // the release
  ASSERT_TRUE(tmux.wait_for("goal at (3.50, 15.50)")) << tmux.screen();
  tmux.click(wall_cell[0], wall_cell[1]);
  tmux.click(wall_cell[0], wall_cell[1], 3);
  ASSERT_TRUE(tmux.wait_for("clicked a wall")) << tmux.screen();
  command("goal 9.5,15.5");
  command("compare slgp_lang random");
  ASSERT_TRUE(tmux.wait_for("ms/step")) << tmux.screen();
  const std::string session = (dir.path() / "tui.json").string();
  command("exec 4");
  ASSERT_TRUE(tmux.wait_for("played 4 steps")) << tmux.screen();  // on a terminal `exec n` plays
  command("save " + session);
  ASSERT_TRUE(tmux.wait_for("saved the session")) << tmux.screen();
  command("reset");
  command("load " + session);
  ASSERT_TRUE(tmux.wait_for("4 steps, at")) << tmux.screen();
  if (can_render()) {
    command("exec 2");
    ASSERT_TRUE(tmux.wait_for("played 2 steps")) << tmux.screen();
    const std::string gif = (dir.path() / "tui.gif").string();
    command("export animation " + gif + " size 320x240");
    ASSERT_TRUE(tmux.wait_for("(7 frames,")) << tmux.screen();  // the line after the last frame
    EXPECT_EQ(render::read_gif_info(gif).frames, 7);
  }
  command("quit");
  EXPECT_TRUE(tmux.wait_for_exit()) << tmux.screen();
}

}  // namespace
}  // namespace slgp::explorer
