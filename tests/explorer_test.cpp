// Explorer tests (issue 8): the interpreter's commands on the bundled models,
// bad input as log messages, the line editor and completion, the screen
// composition (panels, small terminals, ASCII), script-mode transcripts
// through the real `slgp`, and the real TUI driven in tmux.
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "explorer/explorer_session.h"
#include "explorer/line_editor.h"
#include "explorer/screen.h"
#include "render_test_util.h"
#include "slgp/engine/colordoor.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/maze_generator.h"
#include "slgp/render/assets.h"
#include "slgp/render/ascii_map.h"
#include "slgp/render/gl_renderer.h"
#include "explorer_test_util.h"
#include "test_util.h"
#include "tmux_driver.h"

namespace slgp::explorer {
namespace {

using test::run_slgp;
using test::TempDir;

using test_support::bundled_config;
using test_support::kFastSettings;

bool mentions(const CommandResult& r, const std::string& text) {
  for (const auto& l : r.lines) {
    if (l.text.find(text) != std::string::npos) return true;
  }
  return false;
}

std::string joined(const CommandResult& r) {
  std::string out;
  for (const auto& l : r.lines) out += l.text + "\n";
  return out;
}

class ExplorerSessionTest : public ::testing::Test {
 protected:
  void SetUp() override { session = std::make_unique<ExplorerSession>(bundled_config()); }
  void fast() {
    for (const char* s : kFastSettings) ASSERT_TRUE(session->execute(s).ok) << s;
  }
  std::unique_ptr<ExplorerSession> session;
};

// The CEM panel says when τ is not certified for the models (--uncalibrated).
TEST(ExplorerPanels, AnUncalibratedThresholdIsShownOnTheCemPanel) {
  auto panel_text = [](const ExplorerSession& s) {
    std::string text;
    for (const std::string& line : cem_lines(s, 80)) text += line + "\n";
    return text;
  };
  const ExplorerSession calibrated(bundled_config());
  EXPECT_TRUE(calibrated.calibrated());
  EXPECT_EQ(panel_text(calibrated).find("UNCALIBRATED"), std::string::npos) << panel_text(calibrated);
  ExplorerConfig config = bundled_config();
  config.calib_dir.clear();
  config.calibration = planner::CalibrationUse::kUncalibrated;
  const ExplorerSession uncalibrated(config);
  EXPECT_FALSE(uncalibrated.calibrated());
  EXPECT_NE(panel_text(uncalibrated).find("tau 0.407 UNCALIBRATED"), std::string::npos) << panel_text(uncalibrated);
}

TEST_F(ExplorerSessionTest, StepRunsOneIterationAtATime) {
  EXPECT_EQ(session->last_report(), nullptr);
  const CommandResult r = session->execute("step");
  ASSERT_TRUE(r.ok) << joined(r);
  ASSERT_NE(session->last_report(), nullptr);
  EXPECT_EQ(session->last_report()->iteration, 1);
  EXPECT_EQ(session->last_report()->samples, 200);
  EXPECT_TRUE(mentions(r, "iter 1/5"));
  EXPECT_EQ(session->safe_mass_history().size(), 1u);
  const CommandResult rest = session->execute("step 4");
  EXPECT_TRUE(mentions(rest, "iter 5/5"));
  EXPECT_TRUE(mentions(rest, "plan done"));
  ASSERT_NE(session->best_plan(), nullptr);
  // The next step opens a new planning call.
  EXPECT_TRUE(mentions(session->execute("step"), "iter 1/5"));
}

TEST_F(ExplorerSessionTest, InstructionMatchesAndSteersThePlanner) {
  const CommandResult r = session->execute("go through the red door then the green door");
  ASSERT_TRUE(r.ok) << joined(r);
  ASSERT_TRUE(session->match().has_value());
  EXPECT_TRUE(session->match()->accepted);
  ASSERT_EQ(session->match()->routes.size(), 1u);
  EXPECT_EQ(session->match()->routes[0], 6);
  EXPECT_TRUE(session->following_instruction());
  EXPECT_TRUE(mentions(session->execute("plan"), "following the instruction"));
  session->execute("method slgp");
  EXPECT_FALSE(session->following_instruction());  // slgp ignores instructions
  session->execute("clear");
  EXPECT_FALSE(session->match().has_value());
}

TEST_F(ExplorerSessionTest, RejectedInstructionShowsNearestCandidates) {
  const CommandResult r = session->execute("go through the purple door");
  EXPECT_TRUE(r.ok);
  ASSERT_TRUE(session->match().has_value());
  EXPECT_FALSE(session->match()->accepted);
  EXPECT_TRUE(mentions(r, "rejected"));
  EXPECT_FALSE(session->following_instruction());
}

TEST_F(ExplorerSessionTest, BadInputBecomesLogMessages) {
  const std::vector<std::string> bad = {
      "step x",           "step 0",         "step 1 2",         "exec -1",
      "exec many",        "set",            "set samples",      "set samples 0",
      "set samples lots", "set bogus 1",    "set elites 500",   "start 1",
      "start a,b",        "start 0,0",      "goal 100,100",     "goal nan,3",
      "method nope",      "export maze",    "export bogus a.png", "export maze a.txt",
      "export maze /nonexistent-folder/a.png", "export rollouts " + std::string("r.png"),
      "export confusion c.png", "reset -1",  "reset x",          "help nope",
      ":nope",            "show nothing",   "plan now",         "quit now",
      "stepp 2",
  };
  for (const std::string& line : bad) {
    CommandResult r;
    ASSERT_NO_THROW(r = session->execute(line)) << line;
    EXPECT_FALSE(r.ok) << line;
    EXPECT_TRUE(mentions(r, "error")) << line << ": " << joined(r);
    EXPECT_FALSE(r.quit) << line;
  }
  // A failed `set` leaves the value as it was (K > N is refused by validate()).
  EXPECT_EQ(session->params().get("elites"), "20");
  // Bytes that are not text are an instruction that the matcher rejects.
  EXPECT_NO_THROW(session->execute(std::string("\x01\xff\xfe garbage \x7f")));
  EXPECT_NO_THROW(session->execute(std::string(20000, 'x')));
  EXPECT_TRUE(session->execute("step").ok);  // still usable
}

TEST_F(ExplorerSessionTest, ExecResetStartAndGoal) {
  ASSERT_TRUE(session->execute("exec 2").ok);
  EXPECT_EQ(session->steps_executed(), 2);
  EXPECT_EQ(session->executed_path().size(), 3u);
  EXPECT_NE(session->state().x, session->start().x);
  ASSERT_TRUE(session->execute("goal 4.5,15").ok);
  EXPECT_FLOAT_EQ(session->goal_x(), 4.5f);
  ASSERT_TRUE(session->execute("start 12,3.5").ok);
  EXPECT_FLOAT_EQ(session->state().x, 12.0f);
  EXPECT_EQ(session->steps_executed(), 0);
  ASSERT_TRUE(session->execute("exec").ok);
  ASSERT_TRUE(session->execute("reset 5").ok);
  EXPECT_EQ(session->steps_executed(), 0);
  EXPECT_FLOAT_EQ(session->state().y, 3.5f);
}

TEST_F(ExplorerSessionTest, PlayRunsAnEpisodeToTheGoal) {
  fast();
  ASSERT_TRUE(session->execute("go through the blue door then the blue door").ok);
  const CommandResult r = session->execute("play");
  ASSERT_TRUE(r.ok) << joined(r);
  EXPECT_TRUE(session->reached_goal()) << joined(r);
  ASSERT_EQ(session->episodes().size(), 1u);
  EXPECT_EQ(session->episodes()[0].instructed_route, 4);
  EXPECT_FALSE(session->execute("exec").ok);  // the episode is over
  // Interactive play advances one step per call and stops on request.
  session->execute("reset");
  EXPECT_TRUE(session->execute("play", /*interactive=*/true).start_play);
  EXPECT_TRUE(session->playing());
  EXPECT_TRUE(session->play_step());
  session->stop_play();
  EXPECT_FALSE(session->playing());
  EXPECT_EQ(session->steps_executed(), 1);
}

TEST_F(ExplorerSessionTest, MethodsParamsHelpAndQuit) {
  const CommandResult methods = session->execute("method");
  for (const std::string& m : planner::method_names()) EXPECT_TRUE(mentions(methods, m)) << m;
  const CommandResult params = session->execute("show params");
  for (const char* p : {"samples", "elites", "alpha", "tau", "horizon"}) EXPECT_TRUE(mentions(params, p));
  ASSERT_TRUE(session->execute("set alpha 0.5").ok);
  EXPECT_EQ(session->params().get("alpha"), "0.5");
  ASSERT_TRUE(session->execute("method mpc_oracle").ok);
  EXPECT_EQ(session->method(), "mpc_oracle");
  EXPECT_TRUE(session->execute("step").ok);
  EXPECT_TRUE(mentions(session->execute("help"), "export"));
  EXPECT_TRUE(mentions(session->execute("help set"), "samples"));
  EXPECT_TRUE(session->execute("quit").quit);
  EXPECT_TRUE(session->execute("exit").quit);
}

TEST(LineEditorTest, EditingAndHistory) {
  LineEditor e;
  e.insert("stap");
  e.left();
  e.backspace();
  e.insert("e");
  EXPECT_EQ(e.text(), "step");
  e.end();
  e.insert(" 3");
  EXPECT_EQ(e.submit(), "step 3");
  EXPECT_EQ(e.text(), "");
  e.insert("plan");
  e.submit();
  e.insert("draft");
  e.history_up();
  EXPECT_EQ(e.text(), "plan");
  e.history_up();
  EXPECT_EQ(e.text(), "step 3");
  e.history_up();
  EXPECT_EQ(e.text(), "step 3");
  e.history_down();
  e.history_down();
  EXPECT_EQ(e.text(), "draft");
  // UTF-8 moves by code points.
  e.kill_line();
  e.insert("αβ");
  e.backspace();
  EXPECT_EQ(e.text(), "α");
  e.left();
  EXPECT_EQ(e.cursor(), 0u);
}

TEST_F(ExplorerSessionTest, EveryCommandOfTheTableIsDispatchedHelpedAndCompleted) {
  // The one table gives each command its help and its completions; `help NAME`
  // prints the usage, and a command with arguments it does not take is a log line.
  const auto names = command_names();
  EXPECT_EQ(names.size(), command_table().size());
  for (const ExplorerCommand& c : command_table()) {
    EXPECT_TRUE(mentions(session->execute(std::string("help ") + c.name), c.usage)) << c.name;
    ASSERT_NE(c.run, nullptr) << c.name;
    LineEditor e;
    e.insert(c.name);
    e.complete(*session);
    EXPECT_EQ(e.text(), std::string(c.name) + " ") << "the name completes: " << c.name;
  }
  for (const char* no_args : {"plan", "status", "clear", "quit"}) {
    const CommandResult r = session->execute(std::string(no_args) + " extra");
    EXPECT_FALSE(r.ok) << no_args;
    EXPECT_TRUE(mentions(r, "takes no arguments")) << no_args;
  }
  EXPECT_TRUE(mentions(session->execute("help play"), "the map's step limit"));
  LineEditor e;
  e.insert("show st");
  EXPECT_EQ(e.complete(*session), (std::vector<std::string>{"state", "steps"}));
}

TEST_F(ExplorerSessionTest, TabCompletesCommandsAndParameters) {
  LineEditor e;
  e.insert("ste");
  EXPECT_TRUE(e.complete(*session).empty());
  EXPECT_EQ(e.text(), "step ");
  e.kill_line();
  e.insert("st");
  const auto candidates = e.complete(*session);
  EXPECT_EQ(candidates, (std::vector<std::string>{"step", "start", "status"}));
  e.kill_line();
  e.insert("set sam");
  e.complete(*session);
  EXPECT_EQ(e.text(), "set samples ");
  e.kill_line();
  e.insert("set elite_mode h");
  EXPECT_EQ(e.complete(*session), (std::vector<std::string>{"hard", "hybrid"}));
  e.kill_line();
  e.insert("method slgp_lang_");
  e.complete(*session);
  EXPECT_EQ(e.text(), "method slgp_lang_paper ");
  e.kill_line();
  e.insert("export ro");
  e.complete(*session);
  EXPECT_EQ(e.text(), "export rollouts ");
  // `map` completes the bundled maps' names (assets/maps/*.map).
  e.kill_line();
  e.insert("map ");
  const auto maps = e.complete(*session);
  for (const std::string& name : test::kBundledMaps) {
    EXPECT_NE(std::find(maps.begin(), maps.end(), name), maps.end()) << name;
  }
  EXPECT_EQ(maps, bundled_map_names());
  e.kill_line();
  e.insert("map fo");
  e.complete(*session);
  EXPECT_EQ(e.text(), "map four-doors ");
}

TEST_F(ExplorerSessionTest, WithoutAnInstructionTheShortestRouteIsFollowedAndShown) {
  fast();
  ASSERT_TRUE(session->execute("start 15.5,3").ok);
  ASSERT_TRUE(session->execute("goal 15.5,15.5").ok);
  ASSERT_TRUE(session->execute("step").ok);
  const std::string text = compose_screen(*session, {"", 0, ""}, {120, 40, true}).text();
  EXPECT_NE(text.find("shortest route: red, blue"), std::string::npos) << text;
  ASSERT_TRUE(session->planner().route().has_value());
  EXPECT_EQ(*session->planner().route(), (planner::DoorChoice{2, 2}));
}

// A constraint instruction: the panel lists the set ("+") and the route
// followed (">"), chosen from where the agent stands, and the planner gets
// that route's doors.
TEST_F(ExplorerSessionTest, AConstraintInstructionShowsItsSetAndTheRouteFollowed) {
  fast();
  ASSERT_TRUE(session->execute("start 3.5,3").ok);
  const CommandResult r = session->execute("avoid the red door");
  ASSERT_TRUE(r.ok) << joined(r);
  ASSERT_TRUE(session->match() && session->match()->accepted);
  EXPECT_EQ(session->match()->routes, (std::vector<int>{0, 1, 3, 4}));
  const int followed = session->match()->chosen_route;
  EXPECT_EQ(followed, 0) << "from x 3.5 the green doors are nearest";  // green then green
  const std::string text = compose_screen(*session, {"", 0, ""}, {120, 40, true}).text();
  EXPECT_NE(text.find("allowed: 4 routes (+), following route 0"), std::string::npos) << text;
  // The route rows: ">" the route followed, "+" the others of the set, nothing before the rest.
  for (const char* row : {">0 ", "+1 ", "+3 ", "+4 ", " 2 ", " 5 ", " 8 "}) {
    EXPECT_NE(text.find(row), std::string::npos) << row << "\n" << text;
  }
  for (const char* row : {"+2 ", "+5 ", "+8 ", ">3 "}) EXPECT_EQ(text.find(row), std::string::npos) << row;
  ASSERT_TRUE(session->execute("step").ok);
  ASSERT_TRUE(session->planner().route().has_value());
  EXPECT_EQ(*session->planner().route(), (planner::DoorChoice{0, 1}));  // green at A (slot 0), green at B (slot 1)
}

TEST_F(ExplorerSessionTest, ScreenShowsEveryPanel) {
  session->execute("go through the red door then the green door");
  session->execute("step");
  const CellGrid grid = compose_screen(*session, {"set samp", 8, ""}, {120, 40, true});
  const std::string text = grid.text();
  for (const char* panel : {"maze", "instruction", "CEM", "log"}) EXPECT_NE(text.find(panel), std::string::npos) << panel;
  EXPECT_NE(text.find("matched: route 6"), std::string::npos) << text;
  EXPECT_NE(text.find("iter 1/5"), std::string::npos) << text;
  EXPECT_NE(text.find("> set samp"), std::string::npos);
  EXPECT_NE(text.find("F2 step"), std::string::npos);
  EXPECT_EQ(grid.cursor_row, 38);
  EXPECT_EQ(grid.cursor_column, 2 + 8);
  // The maze shows the agent, the goal, samples or elites, and the best plan.
  const CellGrid maze = maze_cells(*session, true);
  int agent = 0, goal = 0, samples = 0, plan = 0;
  for (int r = 0; r < maze.height(); ++r) {
    for (int c = 0; c < maze.width(); ++c) {
      const Ink ink = maze.at(c, r).ink;
      agent += ink == Ink::kAgent, goal += ink == Ink::kGoal, plan += ink == Ink::kPlan;
      samples += ink == Ink::kSample || ink == Ink::kElite;
    }
  }
  EXPECT_EQ(agent, 1);
  EXPECT_EQ(goal, 1);
  EXPECT_GT(samples, 10);
  EXPECT_GE(plan, 2) << "a plan from rest spans ~3 cells at most";
}

TEST_F(ExplorerSessionTest, StepsAreRecordedShownAndFillTheWideLayout) {
  fast();
  EXPECT_TRUE(session->step_records().empty());
  ASSERT_TRUE(session->execute("exec 4").ok);
  const auto& steps = session->step_records();
  ASSERT_EQ(steps.size(), 4u);
  for (size_t k = 0; k < steps.size(); ++k) {
    EXPECT_EQ(steps[k].step, static_cast<int>(k) + 1);
    EXPECT_FLOAT_EQ(steps[k].state.x, session->executed_path()[k + 1].x);
    EXPECT_GE(steps[k].safe_mass, 0.0);
    EXPECT_LE(steps[k].safe_mass, 1.0);
    EXPECT_GE(steps[k].plan_safety, 0.0f);
    EXPECT_LE(steps[k].plan_safety, 1.0f);
  }
  // Each record's label is the simulator's, replayed from the previous state.
  colordoor::State previous = session->start();
  for (const StepRecord& r : steps) {
    const colordoor::StepResult replay = colordoor::step(previous, r.action);
    EXPECT_FLOAT_EQ(replay.next.y, r.state.y);
    EXPECT_EQ(replay.safe, r.safe);
    EXPECT_EQ(replay.collision, r.collision);
    previous = replay.next;
  }
  // Wide terminals show them under the maze; narrow ones keep the log there.
  EXPECT_NE(compose_screen(*session, {"", 0, ""}, {160, 40, true}).text().find("lowest plan min c"), std::string::npos);
  EXPECT_EQ(compose_screen(*session, {"", 0, ""}, {120, 40, true}).text().find("lowest plan min c"), std::string::npos);
  auto results = [](const CommandResult& r) {
    return std::count_if(r.lines.begin(), r.lines.end(), [](const LogLine& l) { return l.kind == LogKind::kResult; });
  };
  const CommandResult all = session->execute("show steps");
  ASSERT_TRUE(all.ok);
  EXPECT_TRUE(mentions(all, "4 steps:")) << joined(all);
  EXPECT_TRUE(mentions(all, "safe mass")) << joined(all);
  EXPECT_EQ(results(all), 2 + 4);  // summary, header, four steps
  const CommandResult last = session->execute("show steps 2");
  ASSERT_TRUE(last.ok);
  EXPECT_EQ(results(last), 2 + 2);
  EXPECT_TRUE(last.lines.back().text.rfind("    4 ", 0) == 0) << joined(last);
  for (const char* bad : {"show steps 0", "show steps -3", "show steps x", "show steps 2 3"}) {
    const CommandResult r = session->execute(bad);
    EXPECT_FALSE(r.ok) << bad;
  }
  ASSERT_TRUE(session->execute("reset").ok);
  EXPECT_TRUE(session->step_records().empty());
  const CommandResult after = session->execute("show steps");
  EXPECT_TRUE(mentions(after, "finished episodes 1")) << joined(after);
}

TEST_F(ExplorerSessionTest, ScreenFitsEverySizeAndAscii) {
  for (auto [w, h] : {std::pair{80, 24}, {80, 26}, {100, 30}, {124, 40}, {200, 60}}) {
    const CellGrid grid = compose_screen(*session, {"", 0, ""}, {w, h, false});
    EXPECT_EQ(grid.width(), w);
    const std::string text = grid.text();
    EXPECT_NE(text.find("instruction"), std::string::npos) << w << "x" << h;
    for (char c : text) EXPECT_TRUE(static_cast<unsigned char>(c) < 0x80) << "non-ASCII in ASCII mode";
  }
  for (auto [w, h] : {std::pair{79, 40}, {120, 23}, {20, 5}, {0, 0}}) {
    const CellGrid grid = compose_screen(*session, {"", 0, ""}, {w, h, true});
    if (w >= 30) {
      EXPECT_NE(grid.text().find("too small"), std::string::npos) << w << "x" << h;
    }
    EXPECT_EQ(grid.cursor_row, -1);
  }
}

// ---- Any maze on the screen (issue 18) -----------------------------------------

bool is_door_ink(Ink ink) {
  return ink == Ink::kGreen || ink == Ink::kBlue || ink == Ink::kRed || ink == Ink::kYellow || ink == Ink::kOtherDoor;
}

// Checks that `screen` shows `maze` whole in its maze panel at `cell_width`
// columns per cell and `rows_per_line` maze rows per screen row (merged from
// the bottom: y = 0 and 1 share the last line; a door's initial shows over a
// wall's '#', and a wall over free cells): every wall and door, one door ink
// per door column, and the panel's right and bottom borders after the last
// line. Lines with the session's start, goal or agent marks are not checked
// (the session runs on ColorDoor: on another maze they may fall on a wall).
// Returns the panel's right border column.
int expect_maze_panel(const CellGrid& screen, const ExplorerSession& session, int cell_width, int rows_per_line = 1) {
  const maze::Maze& maze = session.maze();
  const auto marked = [&](int i, int j) {
    for (const auto& [x, y] : {std::pair{session.start().x, session.start().y}, {session.goal_x(), session.goal_y()},
                               {session.state().x, session.state().y}}) {
      if (maze.cell_x(x) == i && maze.cell_y(y) == j) return true;
    }
    return false;
  };
  const int lines = (maze.height() + rows_per_line - 1) / rows_per_line;
  int door_inks = 0, door_columns = 0;
  const int right = 1 + maze.width() * cell_width;
  for (int line = 0; line < lines; ++line) {
    const int row = 1 + line;  // under the box's top border
    const int lowest = (lines - 1 - line) * rows_per_line, highest = std::min(lowest + rows_per_line, maze.height());
    for (int i = 0; i < maze.width(); ++i) {
      bool skip = false;
      char expected = '\0';
      for (int j = lowest; j < highest; ++j) {
        skip = skip || marked(i, j);
        const int color = maze.door_color_at(i, j);
        if (color >= 0) expected = render::door_glyph(maze.palette()[static_cast<size_t>(color)]);
        else if (maze.is_wall_cell(i, j) && expected == '\0') expected = '#';
      }
      if (skip) continue;
      const bool door = expected != '\0' && expected != '#';
      door_columns += door ? cell_width : 0;
      for (int k = 0; k < cell_width; ++k) {
        const Cell& cell = screen.at(1 + i * cell_width + k, row);
        if (expected) {
          EXPECT_EQ(cell.glyph, static_cast<char32_t>(expected)) << "cell " << i << ", rows " << lowest << ".." << highest - 1;
        }
        door_inks += is_door_ink(cell.ink);
      }
    }
    EXPECT_EQ(screen.at(right, row).glyph, U'│') << "row " << row;
  }
  EXPECT_EQ(door_inks, door_columns);
  EXPECT_EQ(screen.at(0, lines + 1).glyph, U'└');
  EXPECT_EQ(screen.at(right, lines + 1).glyph, U'┘');
  return right;
}

// The maze, instruction and CEM panels tile the top without overlapping (each
// corner where it belongs, none drawn over), above the command line; the
// maze panel's right border is column `maze_right`.
void expect_panels_apart(const CellGrid& screen, int maze_right, int maze_lines) {
  EXPECT_EQ(screen.at(0, 0).glyph, U'┌');
  EXPECT_EQ(screen.at(maze_right, 0).glyph, U'┐');
  const int x = maze_right + 1;  // the instruction and CEM panels' left border
  ASSERT_EQ(screen.at(x, 0).glyph, U'┌') << screen.text();
  int instruction_bottom = 1;
  while (instruction_bottom < screen.height() && screen.at(x, instruction_bottom).glyph == U'│') ++instruction_bottom;
  EXPECT_EQ(screen.at(x, instruction_bottom).glyph, U'└') << screen.text();
  EXPECT_EQ(screen.at(x, instruction_bottom + 1).glyph, U'┌') << "the CEM panel right under it\n" << screen.text();
  int cem_bottom = instruction_bottom + 2;
  while (cem_bottom < screen.height() && screen.at(x, cem_bottom).glyph == U'│') ++cem_bottom;
  EXPECT_EQ(screen.at(x, cem_bottom).glyph, U'└') << screen.text();
  EXPECT_LE(maze_lines + 1, cem_bottom) << "the maze panel ends beside the right column";
  EXPECT_LT(cem_bottom, screen.height() - 2) << "a row of log (or steps) above the command line";
  int right = x + 1;  // the right column's right border on its top row
  while (right < screen.width() && screen.at(right, 0).glyph != U'┐') ++right;
  ASSERT_LT(right, screen.width());
  for (int r = 1; r < cem_bottom; ++r) {
    if (r == instruction_bottom || r == instruction_bottom + 1) continue;
    EXPECT_EQ(screen.at(right, r).glyph, U'│') << "row " << r << "\n" << screen.text();
  }
}

// The instruction panel's route rows (id, door initials) and the count it says are not shown.
struct ListedRoutes {
  std::vector<std::pair<int, std::string>> rows;
  int hidden = 0;
};
ListedRoutes listed_routes(const CellGrid& screen, int panel_x) {
  ListedRoutes listed;
  for (int row = 3; row < screen.height(); ++row) {
    std::string inside;  // after the panel's border and margin, ASCII only
    for (int c = panel_x + 2; c < screen.width(); ++c) {
      const char32_t glyph = screen.at(c, row).glyph;
      inside += glyph < 0x80 ? static_cast<char>(glyph) : '~';
    }
    int id = -1;
    std::string initials;
    std::istringstream route(inside.substr(1));  // after the match marker
    const bool parsed = static_cast<bool>(route >> id >> initials);
    if (parsed && std::all_of(initials.begin(), initials.end(), [](char c) { return std::isupper(c) != 0; })) {
      listed.rows.emplace_back(id, initials);
      continue;
    }
    std::string more;
    std::istringstream(inside) >> listed.hidden >> more;
    if (more != "more") listed.hidden = 0;
    break;
  }
  return listed;
}

// Every bundled map (and one with a colour without an ink), and generated
// maps of 1 to 4 walls up to 31 x 31 cells, on the screen at the smallest
// (80 x 24) and larger sizes: the maze whole (two maze rows a screen row where
// the rows are too few), the panels apart, every route listed or counted as
// not shown, the newest log line still visible.
TEST_F(ExplorerSessionTest, ScreenDrawsEveryMapWhole) {
  std::vector<maze::Maze> mazes;
  for (const std::string& name : test::kBundledMaps) mazes.push_back(test::bundled_map(name));
  mazes.push_back(test::map_with_a_purple_door());
  for (int walls = 1; walls <= 4; ++walls) {
    maze::GeneratorConfig config;
    config.min_walls = config.max_walls = walls;
    config.min_size = config.max_size = 31;
    mazes.push_back(maze::generate_map(config, 30 + static_cast<uint64_t>(walls), 0).maze);
    config.min_size = 13, config.max_size = 31;
    mazes.push_back(maze::generate_map(config, 7, walls).maze);
  }
  ASSERT_FALSE(session->execute("set samples 0").ok);  // the newest log line, an error
  for (const maze::Maze& m : mazes) {
    session->set_maze(m);
    for (auto [width, height] : {std::pair{80, 24}, {80, 26}, {100, 30}, {124, 40}, {200, 60}}) {
      SCOPED_TRACE(fmt::format("{} ({}x{}, {} walls, {}) at {}x{}", m.name(), m.width(), m.height(), m.wall_count(),
                               m.palette().back(), width, height));
      const CellGrid screen = compose_screen(*session, {"", 0, ""}, {width, height, true});
      // Two columns per cell where they leave the right column (and, from 124 columns, the log) its width:
      // not four-doors' 22 cells at 80 columns, nor 31 cells below 200.
      const int right_column = width >= 124 ? 44 + 30 : 40;
      const int cell_width = 2 * m.width() + 2 + right_column <= width ? 2 : 1;
      // Rows inside the maze panel: the screen less the command line, the key hints, a log row (below 124
      // columns) and the panel's border; a maze taller than that shares each screen row between two.
      const int maze_rows = height - 2 - (width >= 124 ? 0 : 1) - 2;
      const int rows_per_line = m.height() <= maze_rows ? 1 : 2;
      ASSERT_LE(m.height(), 2 * maze_rows);
      if (m.height() == 31 && height <= 30) {
        EXPECT_EQ(rows_per_line, 2);
      }
      const int maze_right = expect_maze_panel(screen, *session, cell_width, rows_per_line);
      expect_panels_apart(screen, maze_right, (m.height() + rows_per_line - 1) / rows_per_line);
      const ListedRoutes listed = listed_routes(screen, 2 + m.width() * cell_width);
      EXPECT_EQ(static_cast<int>(listed.rows.size()) + listed.hidden, m.route_count());
      EXPECT_GE(listed.rows.size(), std::min<size_t>(8u, static_cast<size_t>(m.route_count())));
      for (size_t k = 0; k < listed.rows.size(); ++k) {
        const auto& [route, initials] = listed.rows[k];
        if (listed.hidden == 0) {
          EXPECT_EQ(route, static_cast<int>(k)) << "all shown: in id order";
        }
        ASSERT_GE(route, 0);
        ASSERT_LT(route, m.route_count());
        const std::vector<int> slots = m.route_slots(route);
        std::string expected;
        for (size_t w = 0; w < slots.size(); ++w) {
          const maze::Door& door = m.walls()[w].doors[static_cast<size_t>(slots[w])];
          expected += render::door_glyph(m.palette()[static_cast<size_t>(door.color)]);
        }
        EXPECT_EQ(initials, expected) << "route " << route;
      }
      // The newest log line ends just above the command line (and the log box's border), wrapped in a
      // narrow log column.
      int error_glyphs = 0;
      for (int row = height - 5; row <= height - 3; ++row) {
        for (int c = 0; c < width; ++c) {
          error_glyphs += screen.at(c, row).ink == Ink::kError && screen.at(c, row).glyph != U' ';
        }
      }
      EXPECT_GT(error_glyphs, 10) << "the log's newest line:\n" << screen.text();
      EXPECT_NE(screen.text().find("steering to the goal"), std::string::npos) << "the CEM panel's last line";
    }
    EXPECT_EQ(session->map_lines().size(), static_cast<size_t>(m.height())) << "`map` prints every row";
  }
  session->set_maze(maze::bundled_colordoor());
}

// Where two maze rows share a screen row, the character shows the more
// important cell: the agent over a plan or a path, marks over walls, a door
// over a wall, a wall over samples and free cells.
TEST_F(ExplorerSessionTest, MergedMazeRowsShowTheMoreImportantCell) {
  fast();
  ASSERT_TRUE(session->execute("step").ok);
  const CellGrid rows = maze_cells(*session, false, 1);
  const CellGrid merged = maze_cells(*session, false, 1, 2);
  const int height = session->maze().height();
  ASSERT_EQ(merged.height(), (height + 1) / 2);
  ASSERT_EQ(merged.width(), rows.width());
  auto rank = [](const Cell& c) {
    if (c.ink == Ink::kAgent) return 20;
    if (c.ink == Ink::kGoal) return 19;
    if (c.ink == Ink::kStartRegion && c.glyph == U'S') return 18;  // the start's mark (its region: a tint)
    if (c.ink == Ink::kPlan) return 17;
    if (c.ink == Ink::kPath) return 16;
    if (is_door_ink(c.ink)) return 10;
    if (c.ink == Ink::kWall) return 9;
    if (c.ink == Ink::kElite) return 8;
    if (c.ink == Ink::kEliteMean) return 7;
    if (c.ink == Ink::kSample) return 6;
    if (c.ink == Ink::kStartRegion || c.ink == Ink::kGoalRegion) return 2;
    return c.ink == Ink::kWallAdjacent ? 1 : 0;
  };
  int from_the_upper_row = 0;
  for (int line = 0; line < merged.height(); ++line) {
    const int lower = height - 1 - 2 * (merged.height() - 1 - line), upper = lower - 1;  // top-down rows
    for (int col = 0; col < merged.width(); ++col) {
      const Cell& shown = merged.at(col, line);
      const Cell& low = rows.at(col, lower);
      if (upper < 0) {
        EXPECT_EQ(shown, low) << "the top line holds one row";
        continue;
      }
      const Cell& high = rows.at(col, upper);
      const Cell& expected = rank(high) > rank(low) ? high : low;
      EXPECT_EQ(shown, expected) << "line " << line << " column " << col << ": '" << static_cast<char>(low.glyph)
                                 << "' below, '" << static_cast<char>(high.glyph) << "' above";
      from_the_upper_row += !(shown == low);
    }
  }
  EXPECT_GT(from_the_upper_row, 10) << "both rows of a line show";
  int agents = 0;
  for (int line = 0; line < merged.height(); ++line) {
    for (int col = 0; col < merged.width(); ++col) agents += merged.at(col, line).ink == Ink::kAgent;
  }
  EXPECT_EQ(agents, 1) << "the agent is never hidden";
}

// With more routes than rows, the matched ones come first.
TEST_F(ExplorerSessionTest, RoutesThatDoNotFitListTheMatchedFirst) {
  const maze::Maze three_walls = test::bundled_map("three-walls");
  session->set_maze(three_walls);
  ASSERT_TRUE(session->execute("go through the red door then the green door").ok);
  const CellGrid screen = compose_screen(*session, {"", 0, ""}, {80, 26, true});
  const ListedRoutes listed = listed_routes(screen, 40);
  ASSERT_FALSE(listed.rows.empty());
  EXPECT_GT(listed.hidden, 0);
  EXPECT_EQ(listed.rows.front().first, session->match()->routes.front());
  EXPECT_EQ(screen.at(42, 3).glyph, U'>');
  session->set_maze(maze::bundled_colordoor());
}

// ---- Script mode through the real program ------------------------------------

TEST(ExplorerScriptTest, TranscriptOfAnInstructionStepsAnEpisodeAndAnExport) {
  TempDir dir;
  const std::string png = dir.file("maze.png");
  const bool can_render = !render::renderer_unavailable_reason().has_value();
  {
    std::ofstream script(dir.file("tour.txt"));
    script << "# the tour of README.md, faster\n";
    for (const char* s : kFastSettings) script << s << "\n";
    script << "go through the red door then the green door\nstep\nstep 2\nplay\nmap\n";
    if (can_render) script << "export maze " << png << "\n";
    script << "quit\nstep\n";
  }
  const auto r = run_slgp("explore --script '" + dir.file("tour.txt") + "'");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* expected : {"> go through the red door then the green door", "matched route 6", "iter 1/3",
                               "iter 3/3", "plan done", "> play", "goal reached", "> map", "@"}) {
    EXPECT_NE(r.output.find(expected), std::string::npos) << expected << "\n" << r.output;
  }
  EXPECT_EQ(r.output.find("> step\n", r.output.find("> quit")), std::string::npos) << "ran past quit";
  if (!can_render) GTEST_SKIP() << "no EGL display here: the PNG export was not tried";
  EXPECT_NE(r.output.find("wrote " + png), std::string::npos) << r.output;
  std::ifstream file(png, std::ios::binary);
  char signature[8] = {};
  file.read(signature, 8);
  EXPECT_EQ(std::string(signature + 1, 3), "PNG");
}

TEST(ExplorerScriptTest, StdinScriptWithErrorsExitsOne) {
  TempDir dir;
  {
    std::ofstream script(dir.file("bad.txt"));
    script << "set samples 0\nfrobnicate the flux capacitor\nexport maze /nonexistent-folder/x.png\nstep\n";
  }
  const auto r = run_slgp("explore < '" + dir.file("bad.txt") + "'");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("out of range"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("rejected"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("does not exist"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("iter 1/5"), std::string::npos) << r.output;
}

TEST(ExplorerScriptTest, NoArgumentsWithoutATerminalPrintsTheMapAndHelp) {
  const auto r = run_slgp("< /dev/null");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("explore"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("--run"), std::string::npos) << r.output;
}

TEST(ExplorerScriptTest, BundledModelsInAnotherFormatSayHowToRetrain) {
  TempDir dir;
  for (const char* f : {"models/wm/world_model.ckpt", "models/wm/action_decoder.ckpt",
                        "models/clf/safety_classifier.ckpt"}) {
    std::filesystem::create_directories((dir.path() / f).parent_path());
    std::ofstream(dir.path() / f) << "not a checkpoint";
  }
  ::setenv("SLGP_ASSETS", dir.path().c_str(), 1);
  const auto r = run_slgp("explore --script /dev/null");
  ::unsetenv("SLGP_ASSETS");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("bundled models do not load"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("slgp prepare --map"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("slgp --run"), std::string::npos) << r.output;
}

// ---- The real TUI in a terminal (tmux) ------------------------------------------

using test::Tmux;

TEST(ExplorerTuiTest, TypesAnInstructionStepsAndHandlesResize) {
  if (!Tmux::available()) GTEST_SKIP() << "tmux is not installed (setup.sh installs it)";
  Tmux tmux;
  // `slgp` with no arguments opens the explorer on a terminal.
  ASSERT_EQ(tmux.run(fmt::format("new-session -d -s explorer -x 120 -y 40 \"'{}'\"", SLGP_SLGP_EXE)), 0);
  ASSERT_TRUE(tmux.wait_for("F2 step")) << tmux.screen();
  EXPECT_NE(tmux.screen().find("instruction"), std::string::npos);
  tmux.type("go through the red door then the green door");
  tmux.key("Enter");
  ASSERT_TRUE(tmux.wait_for("matched: route 6")) << tmux.screen();
  tmux.key("F2");
  ASSERT_TRUE(tmux.wait_for("iter 1/5")) << tmux.screen();
  tmux.type("step");
  tmux.key("Enter");
  ASSERT_TRUE(tmux.wait_for("iter 2/5")) << tmux.screen();
  // Tab completion and history.
  tmux.type("sho");
  tmux.key("Tab");
  ASSERT_TRUE(tmux.wait_for("> show")) << tmux.screen();  // capture-pane drops the trailing space
  tmux.type("params");
  tmux.key("Enter");
  ASSERT_TRUE(tmux.wait_for("latent_prior_weight")) << tmux.screen();  // the last of `show params`
  tmux.key("Up");
  ASSERT_TRUE(tmux.wait_for("> show params")) << tmux.screen();
  tmux.key("C-u");
  // Bad input is a message, not a crash.
  tmux.type("set samples -3");
  tmux.key("Enter");
  ASSERT_TRUE(tmux.wait_for("out of range")) << tmux.screen();
  // `play` updates the map step by step until a key stops it.
  tmux.type("play");
  tmux.key("Enter");
  ASSERT_TRUE(tmux.wait_for("PLAYING")) << tmux.screen();
  tmux.type("x");
  ASSERT_TRUE(tmux.wait_for("play stopped")) << tmux.screen();
  EXPECT_EQ(tmux.screen().find("> x"), std::string::npos) << "the key that stops play is not typed";
  // A terminal too small shows a message until it is resized.
  tmux.run("resize-window -t explorer -x 60 -y 20");
  ASSERT_TRUE(tmux.wait_for("too small")) << tmux.screen();
  tmux.run("resize-window -t explorer -x 90 -y 30");
  ASSERT_TRUE(tmux.wait_for("F2 step")) << tmux.screen();
  EXPECT_EQ(tmux.screen().find("too small"), std::string::npos);
  // The classic 80 x 24 terminal shows every panel: the map and the models are named in their titles.
  tmux.run("resize-window -t explorer -x 80 -y 24");
  ASSERT_TRUE(tmux.wait_for("F2 step")) << tmux.screen();
  for (const char* shown : {"maze: colordoor", "instruction", "CEM - bundled colordoor models"}) {
    EXPECT_NE(tmux.screen().find(shown), std::string::npos) << shown << "\n" << tmux.screen();
  }
  EXPECT_EQ(tmux.screen().find("too small"), std::string::npos);
  tmux.type("quit");
  tmux.key("Enter");
  EXPECT_TRUE(tmux.wait_for_exit()) << tmux.screen();
}

}  // namespace
}  // namespace slgp::explorer
