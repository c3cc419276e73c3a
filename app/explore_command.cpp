// `slgp explore` (and `slgp` with no subcommand): the interactive explorer on
// the bundled models or a run's, its script mode (`--script FILE`, or stdin
// when it is not a terminal) and `--measure` (keypress-to-screen latency of a
// CEM step). The explorer itself lives in app/explorer/.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <fmt/format.h>

#include "cli_common.h"
#include "commands.h"
#include "explorer/explorer_session.h"
#include "explorer/screen.h"
#include "explorer/command_text.h"
#include "explorer/screen_picture.h"
#include "explorer/script_mode.h"
#include "slgp/render/gl_renderer.h"
#include "explorer/tui.h"
#include "lang_options.h"
#include "model_options.h"
#include "run_folder.h"
#include "slgp/engine/planner/planner.h"
#include "slgp/render/assets.h"
#include "slgp/engine/error.h"

namespace slgp::app {
namespace {

struct ExploreOptions {
  ModelOptions models;
  LanguageOptions language;
  std::string method = "slgp_lang", script, session, measure_size = "120x40", screenshot, screenshot_size = "120x40";
  uint64_t seed = 0;
  bool measure = false, ascii = false, no_color = false;
  int measure_repetitions = 200;
};

// The map's file: --map, else a pipeline run folder's map.map (what ModelOptions::maze() reads), else none
// (the built-in ColorDoor).
std::string map_file(const ModelOptions& models) {
  if (!models.map.empty()) return models.map;
  const std::string run_map = RunFolder{models.run}.root + "/map.map";
  return !models.run.empty() && std::filesystem::exists(run_map) ? run_map : "";
}

explorer::ExplorerConfig explorer_config(const ExploreOptions& o) {
  explorer::ExplorerConfig c;
  c.maze = o.models.maze();
  c.map_file = map_file(o.models);
  // A simulator planner on a map without bundled models plans without any (ModelOptions::load_for).
  const bool simulator_method = planner::method_traits(o.method).kind == planner::MethodKind::kSimulator;
  c.simulator_models =
      simulator_method && o.models.bundled() && !render::find_bundled_models(c.maze.name(), c.maze.hash()).models;
  if (!c.simulator_models) {
    c.wm_dir = o.models.wm_dir();
    c.clf_dir = o.models.clf_dir();
    c.calib_dir = o.models.calib_dir();
  }
  if (o.models.uncalibrated) c.calibration = planner::CalibrationUse::kUncalibrated;
  if (!o.language.lang.empty()) {
    c.aligner_path = o.language.aligner_path(o.models.run, c.maze);  // asked for: a wrong folder is an error
  } else {
    try {
      c.aligner_path = o.language.aligner_path(o.models.run, c.maze);
    } catch (const Error&) {
      c.aligner_path = "";  // none found: the session says that instructions cannot be matched
    }
  }
  c.bundled = o.models.bundled() && !c.simulator_models;
  c.models_label = c.simulator_models ? planner::kSimulatorModelsDescription : o.models.label();
  c.find_aligner = [language = o.language](const maze::Maze& m) { return language.aligner_path("", m); };
  c.models_choice = o.models.choice;
  c.method = o.method;
  c.seed = o.seed;
  return c;
}

// "WIDTHxHEIGHT" of a screen, from the smallest the layout fits to the given maximum.
std::pair<int, int> screen_size(const std::string& text, const char* flag, int max_width, int max_height) {
  const auto size = explorer::parse_width_by_height(text);
  const auto [width, height] = size.value_or(std::pair{0, 0});
  if (width < explorer::kMinScreenWidth || height < explorer::kMinScreenHeight || width > max_width ||
      height > max_height) {
    throw Error(fmt::format("{} must be WIDTHxHEIGHT, from {}x{} to {}x{} (got '{}')", flag, explorer::kMinScreenWidth,
                            explorer::kMinScreenHeight, max_width, max_height, text));
  }
  return {width, height};
}

void run_measure(explorer::ExplorerSession& session, const ExploreOptions& o) {
  const auto [width, height] = screen_size(o.measure_size, "--measure-size", 1000, 1000);
  if (o.measure_repetitions < 1) throw Error("--repetitions must be positive");
  const explorer::LatencyReport r = explorer::measure_latency(session, o.measure_repetitions, width, height);
  fmt::print("keypress -> screen for `step` ({} method, {} repetitions, {}x{} screen{}):\n", session.method(),
             r.repetitions, r.width, r.height, r.with_curses ? ", ncurses to /dev/null" : ", composition only");
  fmt::print("  total    median {:.2f} ms, p95 {:.2f} ms, max {:.2f} ms\n", r.median_ms, r.p95_ms, r.max_ms);
  fmt::print("  parts    step {:.2f} ms, compose {:.2f} ms, draw {:.2f} ms (medians)\n", r.step_median_ms,
             r.compose_median_ms, r.draw_median_ms);
}

// The screen after the script, as the TUI would draw it at `size`, rendered to a PNG.
void write_screenshot(const explorer::ExplorerSession& session, const ExploreOptions& o) {
  const auto [width, height] = screen_size(o.screenshot_size, "--screenshot-size", 400, 200);
  const explorer::CellGrid grid = explorer::compose_screen(session, {}, {width, height, true});
  render::Renderer renderer;
  const render::Scene scene = explorer::screen_scene(grid);
  renderer.render_png(scene, o.screenshot);
  fmt::print("wrote {} ({}x{} pixels: the {}x{} screen)\n", o.screenshot, scene.width(), scene.height(), width, height);
}

void run_explore(const ExploreOptions& o) {
  const bool interactive_terminal = ::isatty(STDIN_FILENO) == 1 && ::isatty(STDOUT_FILENO) == 1;
  // The script first: a bad path fails before the models load.
  std::ifstream file;
  if (!o.script.empty()) {
    if (std::filesystem::is_directory(o.script)) {
      throw Error(fmt::format("--script {} is a folder; give a file of explorer commands, one a line", o.script));
    }
    file.open(o.script);
    if (!file) throw Error(fmt::format("cannot read the script {}", o.script));
  }
  if (!o.screenshot.empty() && (o.script.empty() || o.measure)) {
    throw Error("--screenshot draws the screen after a script: give --script FILE too");
  }
  if (!o.screenshot.empty() && (o.screenshot.size() < 5 || o.screenshot.substr(o.screenshot.size() - 4) != ".png")) {
    throw Error(fmt::format("--screenshot writes a PNG: '{}' should end in .png", o.screenshot));
  }
  if (!o.session.empty() && !std::filesystem::is_regular_file(o.session)) {
    throw Error(fmt::format("--session {}: no such file (a session file is written by the explorer's `save FILE`)",
                            o.session));
  }
  explorer::ExplorerSession session(explorer_config(o));
  if (!o.session.empty()) {
    const explorer::CommandResult loaded = session.load_session(o.session);
    if (!loaded.ok) {
      std::string reason = loaded.lines.empty() ? "cannot load it" : loaded.lines.back().text;
      if (reason.rfind("error: ", 0) == 0) reason = reason.substr(7);
      throw Error(reason);
    }
  }
  if (o.measure) return run_measure(session, o);
  int status = 0;
  if (!o.script.empty()) {
    status = explorer::run_script(session, file, std::cout);
    if (!o.screenshot.empty()) write_screenshot(session, o);
  } else if (!interactive_terminal) {
    status = explorer::run_script(session, std::cin, std::cout);
  } else {
    status = explorer::run_tui(session, {o.ascii, o.no_color, &interrupt_token()});
  }
  std::cout.flush();
  if (status != 0) throw CLI::RuntimeError(status);
}

}  // namespace

void register_explore_command(CLI::App& app) {
  auto o = std::make_shared<ExploreOptions>();
  auto* cmd = app.add_subcommand("explore", "The interactive explorer (also `slgp` alone); --script for a transcript");
  o->models.add_to(cmd);
  o->language.add_to(cmd);
  cmd->add_option("--script", o->script, "Run the commands in FILE without a terminal and print a transcript");
  cmd->add_option("--method", o->method, "Planner to start with")->capture_default_str();
  cmd->add_option("--session", o->session, "Start from a session saved with `save FILE` (method, parameters, "
                                           "instruction, start, goal, seed, steps)");
  cmd->add_option("--seed", o->seed, "Planner seed")->capture_default_str();
  cmd->add_flag("--ascii", o->ascii, "No Unicode box drawing, bars or sparklines");
  cmd->add_flag("--no-color", o->no_color, "No colours (also $NO_COLOR)");
  cmd->add_option("--screenshot", o->screenshot, "After --script, draw the screen as the TUI shows it into FILE.png");
  cmd->add_option("--screenshot-size", o->screenshot_size, "Screen size for --screenshot")->capture_default_str();
  cmd->add_flag("--measure", o->measure, "Time keypress -> screen for a CEM step and exit");
  cmd->add_option("--measure-size", o->measure_size, "Screen size for --measure")->capture_default_str();
  cmd->add_option("--repetitions", o->measure_repetitions, "Steps timed by --measure")->capture_default_str();
  cmd->footer("Without --script, stdin that is not a terminal is read as a script. Exit status: 0, or 1 when a "
              "script command failed. docs/EXPLORER.md lists the commands and keys.");
  cmd->callback([o] { run_explore(*o); });
}

bool run_default_explorer(const std::string& run) {
  if (::isatty(STDIN_FILENO) != 1 || ::isatty(STDOUT_FILENO) != 1) return false;
  ExploreOptions o;
  o.models.run = run;
  run_explore(o);
  return true;
}

}  // namespace slgp::app
