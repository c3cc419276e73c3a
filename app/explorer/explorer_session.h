// The explorer's interpreter: everything the explorer knows (models, the
// planner, the simulator state, start and goal, the instruction and its
// match, the executed path, the last CEM iteration, the log) and the commands
// that change it. It knows nothing of terminals: the ncurses front end
// (tui.h) and script mode (script_mode.h) both feed it lines of text and
// draw or print what it holds. Bad input of any kind becomes an error line in
// the log, never an exception out of execute().
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <functional>
#include <string>
#include <vector>

#include "explorer/comparison.h"
#include "explorer/episode_animation.h"
#include "slgp/engine/language/aligner.h"
#include "slgp/engine/maze.h"
#include "slgp/engine/planner/planner.h"
#include "slgp/engine/rng.h"

namespace slgp::explorer {

// Where the models come from (paths resolved by the caller).
struct ExplorerConfig {
  std::string wm_dir, clf_dir, calib_dir, aligner_path;
  maze::Maze maze = maze::bundled_colordoor();  // the map the models must belong to (--map)
  std::string map_file;                         // the map's file when known (`map` prints it); empty: built in
  bool simulator_models = false;  // no learned models (a map without any, a simulator method): wm/clf/calib unused
  planner::CalibrationUse calibration = planner::CalibrationUse::kRequired;  // kUncalibrated: --uncalibrated
  std::string models_label = "bundled models";  // shown in the log ("bundled models", "run runs/full")
  bool bundled = true;                           // the error on a model that does not load says how to retrain
  std::string method = "slgp_lang";
  uint64_t seed = 0;
  std::string egl_platform;  // for export; empty: $SLGP_EGL_PLATFORM or auto
  // The aligner for a map without bundled models (`map FILE`): the program's
  // lookup, which trains one on the map's first use; none: such a map takes no instructions.
  std::function<std::string(const maze::Maze&)> find_aligner;
  // `map FILE`'s bundled models (--models): "auto" (the map's own, else the general ones), "map", "general".
  std::string models_choice = "auto";
};

enum class LogKind { kInfo, kCommand, kResult, kError };
struct LogLine {
  LogKind kind = LogKind::kInfo;
  std::string text;
};

// What a command changed, so a front end redraws only from state.
enum Change : unsigned {
  kChangedNothing = 0,
  kChangedMap = 1u << 0,
  kChangedInstruction = 1u << 1,
  kChangedCem = 1u << 2,
  kChangedLog = 1u << 3,
  kChangedEverything = 0xFu,
};

struct CommandResult {
  bool ok = true;           // false when the command failed (its error is in `lines`)
  bool quit = false;        // `quit`
  bool start_play = false;  // `play` in interactive mode: the front end calls play_step() until it returns false
  unsigned changed = kChangedNothing;
  std::vector<LogLine> lines;  // the lines this command added to the log
};

// One finished episode (goal reached, step limit, or a new reset after exec).
struct EpisodeRecord {
  int instructed_route = -1;  // -1: no two-door instruction
  int route = -1;             // route taken (-1: a wall not crossed upward)
  bool success = false;
  int steps = 0;
};

// One executed MPC step of the current episode (the steps panel, `show steps`).
struct StepRecord {
  int step = 0;                 // 1-based, within the episode
  maze::State state;       // after the step
  maze::Action action;     // decoded first action of the plan
  double safe_mass = 0;         // safe mass of the plan's last CEM iteration
  float plan_safety = 1;        // min_t c(ŝ_t, z_t) of the executed plan
  bool fell_back = false;       // no sample passed τ: the planner's fallback chose the plan
  bool safe = true;             // the simulator's label y for the step
  bool collision = false;
  std::shared_ptr<const FramePicture> picture;  // what the planner saw (null for steps of a loaded session)
};

class ExplorerSession;
class FigureExporter;
struct SessionSnapshot;
using CommandArgs = std::vector<std::string>;

// What a session plans with on one map, loaded whole before it replaces
// anything (the constructor, `map FILE`): the models (their maze is the
// map), the aligner or why there is none, and what the models are.
struct SessionModels {
  planner::PlanningModels models;
  std::optional<language::Aligner> aligner;
  std::string aligner_path;   // the aligner's file
  std::string aligner_error;  // no aligner: why, and that instructions cannot be matched
  std::string label;          // "bundled colordoor models (assets/models)", "run runs/x", ...
};

// The bundled maps (assets/maps/NAME.map of every asset folder), by name: `map NAME` and its Tab completion.
std::vector<std::string> bundled_map_names();

// One command of the explorer, everything about it in one entry of one table
// (ExplorerSession::commands): name, usage, help, the completions of its
// first argument, and the handler.
struct ExplorerCommand {
  const char* name;
  const char* usage;
  std::string summary;
  // Candidates for the first argument (the line editor's Tab); null: none.
  std::vector<std::string> (*first_argument)(const ExplorerSession& session);
  // Runs the command; throws slgp::Error for bad arguments (a log line).
  void (*run)(ExplorerSession& session, const CommandArgs& args, bool interactive, CommandResult& result);
};
// Every command, in the order `help` lists them.
const std::vector<ExplorerCommand>& command_table();
std::vector<std::string> command_names();

class ExplorerSession {
 public:
  // Loads the models and the aligner; throws slgp::Error saying how to
  // retrain when a model file does not match this build's format.
  explicit ExplorerSession(const ExplorerConfig& config);
  ~ExplorerSession();
  ExplorerSession(const ExplorerSession&) = delete;
  ExplorerSession& operator=(const ExplorerSession&) = delete;

  // One line typed by the user: a command, or plain text that becomes the
  // instruction. `interactive`: `play` returns start_play instead of running
  // the whole episode. Never throws.
  CommandResult execute(const std::string& line, bool interactive = false);
  // One MPC step of a `play` started interactively; false when the episode is over.
  bool play_step();
  // Stops a `play` (a key was pressed); logs how far it got.
  void stop_play();
  // Whether `play` or a `compare` runs (interactive: the front end calls play_step()).
  bool playing() const { return job_ != Job::kNone; }
  bool comparing() const { return job_ == Job::kCompare; }
  // A running `compare`: episodes finished and the total.
  std::pair<int, int> compare_progress() const {
    return {compare_runner_.episodes_done(), compare_runner_.episodes_total()};
  }
  // An `export animation` running frame by frame on a terminal: frames written and the total (0, 0: none).
  std::pair<int, int> export_progress() const;
  // Loads a session file (`load FILE`, `slgp explore --session FILE`).
  CommandResult load_session(const std::string& path);
  // A click on maze cell (i, j): on a free cell it sets the goal (or the
  // start), on a wall or outside the maze it is a log line.
  CommandResult click_cell(int i, int j, bool set_start);

  // ---- State for the front ends (read-only) ----
  const planner::Planner& planner() const { return *planner_; }
  // Whether τ was certified for these models (false: --uncalibrated, the paper's τ).
  bool calibrated() const { return models_.calibrated; }
  // False on a map without models, where only the simulator planners (true dynamics and labels) plan.
  bool learned_models() const { return models_.description != planner::kSimulatorModelsDescription; }
  // The planner's parameters, read-only (Planner::params() has no const overload).
  const planner::ParamTable& params() const { return const_cast<planner::Planner&>(*planner_).params(); }
  const std::string& method() const { return method_; }
  const maze::State& state() const { return state_; }
  const maze::State& start() const { return start_; }
  float goal_x() const { return goal_x_; }
  float goal_y() const { return goal_y_; }
  const std::vector<maze::State>& executed_path() const { return path_; }
  int steps_executed() const { return static_cast<int>(path_.size()) - 1; }
  bool reached_goal() const;
  const std::string& instruction() const { return instruction_; }
  const std::optional<language::Match>& match() const { return match_; }
  // Whether the planner follows the instruction (an accepted match and a language method).
  bool following_instruction() const;
  // The door colours of the route the planner follows ("blue, green"), empty when it follows none.
  std::string followed_doors() const;
  // The last CEM iteration of the current planning call (null before the first).
  const planner::IterationReport* last_report() const { return has_report_ ? &planner_->last_report() : nullptr; }
  const planner::Plan* best_plan() const;
  // Safe mass of every iteration of the current planning call.
  const std::vector<double>& safe_mass_history() const { return safe_mass_history_; }
  // The elite mean cost of every iteration of the current planning call.
  const std::vector<double>& cost_history() const { return cost_history_; }
  // The last finished `compare` (cleared when the episode's start, goal or instruction change).
  const std::optional<Comparison>& comparison() const { return comparison_; }
  const std::deque<LogLine>& log() const { return log_; }
  const std::vector<EpisodeRecord>& episodes() const { return episodes_; }
  const std::vector<StepRecord>& step_records() const { return steps_; }
  const ExplorerConfig& config() const { return config_; }
  float threshold() const { return models_.threshold; }
  // What the models in use are ("bundled colordoor models (assets/models)", "run runs/x"), and the map's
  // file ("" when built in): both change with `map FILE`.
  const std::string& models_label() const { return models_label_; }
  const std::string& map_file() const { return map_file_; }

  // The maze the session plans on, and the screen and the exported figures
  // draw: its models' map. set_maze() draws another (tests of the screen); it
  // must outlive the session, or the next `map FILE`, which draws the new map.
  const maze::Maze& maze() const { return *maze_; }
  void set_maze(const maze::Maze& maze) { maze_ = &maze; }

  // The maze panel as text (one line per row, no colours), as `map` prints it.
  std::vector<std::string> map_lines() const;
  // What `map` prints above the maze: the map (name, size, walls, routes, file) and the models in use.
  std::vector<std::string> map_summary() const;

  // The command table (command_table() returns it); its handlers call the members below.
  static const std::vector<ExplorerCommand>& commands();

 private:
  void run_command(const std::string& name, const std::vector<std::string>& args, bool interactive,
                   CommandResult& result);
  void cmd_clear(CommandResult& result);
  void set_instruction(const std::string& text, CommandResult& result);
  void cmd_step(const std::vector<std::string>& args, CommandResult& result);
  void cmd_plan(CommandResult& result);
  void cmd_exec(const std::vector<std::string>& args, bool interactive, CommandResult& result);
  void cmd_play(bool interactive, int max_steps, CommandResult& result);
  void cmd_reset(const std::vector<std::string>& args, CommandResult& result);
  // Back to the start with the session's seed: path, steps, tracker and planner state cleared (no log line).
  void restart_episode();
  void cmd_position(const std::string& which, const std::vector<std::string>& args, CommandResult& result);
  void cmd_method(const std::vector<std::string>& args, CommandResult& result);
  void cmd_set(const std::vector<std::string>& args, CommandResult& result);
  void cmd_show(const std::vector<std::string>& args, CommandResult& result);
  void cmd_export(const std::vector<std::string>& args, bool interactive, CommandResult& result);
  void cmd_export_animation(const std::vector<std::string>& args, bool interactive, CommandResult& result);
  void finish_animation(CommandResult& result);
  void cmd_compare(const std::vector<std::string>& args, bool interactive, CommandResult& result);
  void finish_compare(CommandResult& result);
  void cmd_save(const std::vector<std::string>& args, CommandResult& result);
  void cmd_load(const std::vector<std::string>& args, CommandResult& result);
  void restore(const SessionSnapshot& snapshot, CommandResult& result);
  void cmd_help(const std::vector<std::string>& args, CommandResult& result);
  void cmd_status(CommandResult& result);
  void cmd_map(const std::vector<std::string>& args, CommandResult& result);
  // The models for `maze` (read from `file`; `requested`: what the user typed): the session's own when it
  // started on that map (--run, --wm), else the map's bundled ones, else none for a simulator method;
  // throws slgp::Error saying how to make them.
  SessionModels models_for_map(const maze::Maze& maze, const std::string& file, const std::string& requested) const;
  // "models: LABEL (what they are); tau … (its source)".
  std::string models_line() const;
  // Replaces the models, the aligner and the planner (already built on them), and starts on the map afresh:
  // start and goal at its regions' centres, no instruction, episode or iteration.
  void adopt_models(SessionModels loaded, std::unique_ptr<planner::Planner> planner, std::string map_file);

  planner::PlanningProblem problem() const;
  void begin_planning();
  // Runs one CEM iteration (beginning a planning call when none is open).
  const planner::IterationReport& iterate_once();
  // Plans from the current state (reusing a finished plan made from it) and executes its first action.
  void execute_one_step();
  void finish_episode_if_over(CommandResult* result);
  void invalidate_plan();
  void record_episode();
  std::string iteration_line(const planner::IterationReport& r) const;
  // "planning call from … to the goal …", with the instruction or the route it follows.
  std::string planning_call_line() const;
  void add(CommandResult& result, LogKind kind, std::string text);
  void push_log(LogLine line);

  ExplorerConfig config_;
  planner::PlanningModels models_;
  std::optional<language::Aligner> aligner_;
  std::string aligner_error_;
  std::string aligner_path_;
  std::string models_label_;
  std::string map_file_;
  std::unique_ptr<planner::Planner> planner_;
  std::string method_;
  Rng rng_;
  uint64_t seed_ = 0;

  const maze::Maze* maze_ = &maze::bundled_colordoor();
  maze::State start_;  // the start region's centre of the models' map (constructor)
  maze::State state_ = start_;
  float goal_x_ = 0.0f, goal_y_ = 0.0f;  // the goal region's centre of the models' map (constructor)
  std::vector<maze::State> path_;
  maze::RouteTracker tracker_{maze::bundled_colordoor()};  // on models_.maze once loaded
  bool episode_recorded_ = false;
  std::vector<EpisodeRecord> episodes_;
  std::vector<StepRecord> steps_;  // executed steps of the current episode

  std::string instruction_;
  std::optional<language::Match> match_;

  bool planning_open_ = false;  // begin() called for the current state and settings
  bool plan_complete_ = false;  // every iteration of the open planning call done
  bool has_report_ = false;
  std::vector<double> safe_mass_history_, cost_history_;

  std::optional<Comparison> comparison_;
  ComparisonRunner compare_runner_;

  std::unique_ptr<AnimationExport> animation_;  // an interactive `export animation` in progress

  enum class Job { kNone, kPlay, kCompare, kAnimate };
  Job job_ = Job::kNone;
  int play_started_at_ = 0;  // steps_executed() when play began
  int playing_limit_ = 0;    // play stops at this step count

  std::deque<LogLine> log_;
  std::unique_ptr<FigureExporter> exporter_;  // opened at the first export
};

}  // namespace slgp::explorer
