// The explorer's interpreter (see explorer_session.h): command parsing and
// execution over the planner, the simulator and the aligner — the command
// table, instructions, planning, episodes, parameters and help. The commands
// that take an episode out or bring one in (export, compare, save, load,
// clicks) are in explorer_session_output.cpp. Every command catches its own
// errors into the log.
#include "explorer/explorer_session.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <chrono>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "explorer/command_text.h"
#include "explorer/explorer_figures.h"
#include "explorer/screen.h"
#include "slgp/engine/error.h"
#include "slgp/engine/planner/episode.h"
#include "slgp/engine/text.h"
#include "slgp/render/assets.h"

namespace slgp::explorer {
namespace {

constexpr size_t kMaxLogLines = 1000;
constexpr int kMaxStepsPerCommand = 1000;
constexpr int kComparePollMilliseconds = 20;  // how often play_step looks at a running `compare`



std::vector<std::string> split_words(const std::string& line) {
  std::vector<std::string> words;
  std::istringstream in(line);
  std::string w;
  while (in >> w) words.push_back(w);
  return words;
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

// A mistyped command is answered with the nearest name within this many edits.
constexpr int kMaxSuggestionDistance = 2;

std::optional<std::string> nearest_command(const std::string& word) {
  std::optional<std::string> best;
  int best_distance = kMaxSuggestionDistance + 1;
  for (const auto& c : command_table()) {
    const int d = text::edit_distance(word, c.name, kMaxSuggestionDistance);
    if (d < best_distance) best_distance = d, best = c.name;
  }
  return best;
}


// "x,y" or "x y" (or "x, y") as two finite floats.
std::array<float, 2> parse_point(const std::vector<std::string>& args, const std::string& command,
                                 const maze::Maze& maze) {
  // Two decimal numbers separated by one comma and/or blanks: "9.5,3", "9.5 3", "9.5, 3".
  std::string joined;
  for (const auto& a : args) joined += (joined.empty() ? "" : " ") + a;
  const std::string usage = fmt::format("{} expects two numbers x,y (e.g. `{} 9.5,3`)", command, command);
  std::vector<float> values;
  size_t i = 0;
  auto skip_blanks = [&] {
    while (i < joined.size() && joined[i] == ' ') ++i;
  };
  for (int k = 0; k < 2; ++k) {
    skip_blanks();
    if (k == 1 && i < joined.size() && joined[i] == ',') {
      ++i;
      skip_blanks();
    }
    const char* begin = joined.c_str() + i;
    char* end = nullptr;
    const float v = std::strtof(begin, &end);
    const bool hex = end - begin > 1 && (std::string_view(begin, 2) == "0x" || std::string_view(begin, 2) == "0X");
    if (end == begin || hex || !std::isfinite(v)) throw Error(fmt::format("{}; got '{}'", usage, joined));
    values.push_back(v);
    i = static_cast<size_t>(end - joined.c_str());
  }
  skip_blanks();
  if (i != joined.size()) throw Error(fmt::format("{}; got '{}'", usage, joined));
  if (const auto problem = maze.position_problem(values[0], values[1])) {
    throw Error(fmt::format("{} ({}, {}) {}", command, values[0], values[1], *problem));
  }
  return {values[0], values[1]};
}


}  // namespace

const std::vector<ExplorerCommand>& command_table() { return ExplorerSession::commands(); }

std::vector<std::string> command_names() {
  std::vector<std::string> names;
  for (const auto& c : command_table()) names.emplace_back(c.name);
  return names;
}

namespace {

// Where one set of models is read from.
struct ModelSource {
  std::string wm_dir, clf_dir, calib_dir, aligner_path, label;
  bool bundled = true;     // a model that does not load: the message says how to make new ones
  bool simulator = false;  // no learned models: the simulator planners' stand-in
};

ModelSource source_of(const ExplorerConfig& c) {
  return {c.wm_dir, c.clf_dir, c.calib_dir, c.aligner_path, c.models_label, c.bundled, c.simulator_models};
}

SessionModels load_session_models(const ModelSource& source, planner::CalibrationUse use, const maze::Maze& maze) {
  SessionModels s;
  s.label = source.label;
  if (source.simulator) {
    s.models = planner::simulator_planning_models(maze);
  } else {
    try {
      s.models = planner::load_planning_models(source.wm_dir, source.clf_dir, source.calib_dir, use, maze);
    } catch (const planner::CalibrationError&) {
      throw;  // the models load; the message says how to calibrate them (or --uncalibrated)
    } catch (const Error& e) {
      if (source.bundled) {
        throw Error(fmt::format(
            "the bundled models do not load with this build: {}\n"
            "Make models of the map with `slgp prepare --map FILE --out runs/mine` (collection, both trainings, the "
            "calibration and the language), then start the explorer on them with `slgp --run runs/mine/seed-0`",
            e.what()));
      }
      throw Error(fmt::format("the models of {} do not load: {}", source.label, e.what()));
    }
  }
  if (source.aligner_path.empty()) {
    s.aligner_error = fmt::format("no language aligner was found for the map '{}' (neither RUN/lang/aligner.ckpt "
                                  "nor a bundled one); instructions cannot be matched: train one with `slgp "
                                  "train-lang --run DIR`",
                                  maze.name());
    return s;
  }
  try {
    s.aligner = language::Aligner::load_file(source.aligner_path, s.models.maze);
    s.aligner_path = source.aligner_path;
  } catch (const Error& e) {
    s.aligner_error = fmt::format(
        "no language aligner ({}); instructions cannot be matched: train one with `slgp train-lang --run DIR`",
        e.what());
  }
  return s;
}

// `map ARG`: a map file, or the name of a bundled map. Throws the parser's message for a malformed file.
std::pair<maze::Maze, std::string> resolve_map(const std::string& arg) {
  std::error_code error;
  if (std::filesystem::is_regular_file(arg, error)) return {maze::Maze::load(arg), arg};
  const std::vector<std::string> names = bundled_map_names();
  if (std::find(names.begin(), names.end(), arg) != names.end()) {
    const std::string path = render::find_asset("maps/" + arg + ".map").string();
    return {maze::Maze::load(path), path};
  }
  if (std::filesystem::exists(arg, error)) {
    throw Error(fmt::format("map: {} is not a map file (docs/MAPS.md); the bundled maps: {}", arg, fmt::join(names, ", ")));
  }
  throw Error(fmt::format("no map file '{}' and no bundled map of that name; the bundled maps: {}", arg,
                          fmt::join(names, ", ")));
}

}  // namespace

std::vector<std::string> bundled_map_names() {
  std::vector<std::string> names;
  for (const std::filesystem::path& folder : render::asset_search_path()) {
    std::error_code error;
    for (std::filesystem::directory_iterator it(folder / "maps", error), end; !error && it != end; it.increment(error)) {
      if (it->path().extension() == ".map") names.push_back(it->path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  names.erase(std::unique(names.begin(), names.end()), names.end());
  return names;
}

ExplorerSession::ExplorerSession(const ExplorerConfig& config)
    : config_(config), method_(config.method), rng_(config.seed), seed_(config.seed) {
  SessionModels loaded = load_session_models(source_of(config), config.calibration, config.maze);
  auto planner = planner::make_planner(method_, loaded.models);
  planner->validate();
  adopt_models(std::move(loaded), std::move(planner), config.map_file);
  push_log({LogKind::kInfo, models_line()});
  if (!aligner_error_.empty()) push_log({LogKind::kError, aligner_error_});
  push_log({LogKind::kInfo, fmt::format("method {}: {}", method_, planner::method_description(method_))});
  push_log({LogKind::kInfo, "type an instruction (e.g. \"go through the red door, then the green door\"), "
                            "`step`, `exec`, `play`, or `help`"});
}

std::string ExplorerSession::models_line() const {
  if (!learned_models()) {
    return fmt::format("models: none on the map '{}' (the simulator planners reference and mpc_oracle plan with the "
                       "true dynamics and safety labels)",
                       models_.maze.name());
  }
  return fmt::format("models: {} ({}); tau {:.3f} ({}{}{})", models_label_,
                     models_.description.empty() ? config_.wm_dir : models_.description, models_.threshold,
                     models_.threshold_source, models_.calibrated ? "; " : "", models_.threshold_scope);
}

SessionModels ExplorerSession::models_for_map(const maze::Maze& maze, const std::string& file,
                                              const std::string& requested) const {
  // The map the session started on keeps the models it started with (--run, --wm, or the bundled ones).
  if (maze.hash() == config_.maze.hash() && !config_.simulator_models) {
    return load_session_models(source_of(config_), config_.calibration, maze);
  }
  const render::BundledModelsLookup lookup = render::find_bundled_models(maze.name(), maze.hash());
  if (lookup.models && config_.models_choice != "general") {
    const std::filesystem::path& root = lookup.models->root;
    std::error_code error;
    const std::filesystem::path aligner = root / "lang" / "aligner.ckpt";
    return load_session_models({(root / "wm").string(), (root / "clf").string(), (root / "calib").string(),
                                std::filesystem::exists(aligner, error) ? aligner.string() : "",
                                lookup.models->label, true, false},
                               config_.calibration, maze);
  }
  // A map without models of its own: the bundled general models, which read any map, and an
  // aligner trained on the map's first use (cached), so the map takes instructions at once.
  if (const render::BundledModelsLookup general = render::find_general_models();
      general.models && config_.models_choice != "map" &&
      planner::method_traits(method_).kind != planner::MethodKind::kSimulator) {
    const std::filesystem::path& root = general.models->root;
    std::string aligner;
    std::string aligner_problem;
    try {
      if (lookup.models && std::filesystem::exists(lookup.models->root / "lang" / "aligner.ckpt")) {
        aligner = (lookup.models->root / "lang" / "aligner.ckpt").string();  // the map's own aligner
      } else if (config_.find_aligner) {
        aligner = config_.find_aligner(maze);
      }
    } catch (const Error& e) {
      aligner_problem = e.what();
    }
    SessionModels s = load_session_models(
        {(root / "wm").string(), (root / "clf").string(), (root / "calib").string(), aligner,
         fmt::format("{}, on the map '{}'{}", general.models->label, maze.name(),
                     lookup.models ? " (--models general)" : ", which has no models of its own"),
         true, false},
        config_.calibration, maze);
    if (!aligner_problem.empty()) s.aligner_error = aligner_problem;
    return s;
  }
  if (planner::method_traits(method_).kind == planner::MethodKind::kSimulator) {
    ModelSource none;
    none.label = planner::kSimulatorModelsDescription;
    none.simulator = true;
    return load_session_models(none, config_.calibration, maze);
  }
  throw Error(fmt::format(
      "{}. Make the map's models with `slgp prepare --map {} --out runs/{}`, then explore them with `slgp explore "
      "--run runs/{}/seed-0`; the simulator planners need no models (`method reference`, then `map {}`)",
      lookup.why_not, file, maze.name(), maze.name(), requested));
}

void ExplorerSession::adopt_models(SessionModels loaded, std::unique_ptr<planner::Planner> planner,
                                   std::string map_file) {
  models_ = std::move(loaded.models);
  aligner_ = std::move(loaded.aligner);
  aligner_error_ = std::move(loaded.aligner_error);
  aligner_path_ = std::move(loaded.aligner_path);
  models_label_ = std::move(loaded.label);
  map_file_ = std::move(map_file);
  planner_ = std::move(planner);
  maze_ = &models_.maze;
  tracker_ = maze::RouteTracker(models_.maze);
  start_ = {models_.maze.start().x_center(), models_.maze.start().y_center(), 0.0f, 0.0f};
  goal_x_ = models_.maze.goal().x_center();
  goal_y_ = models_.maze.goal().y_center();
  instruction_.clear();
  match_.reset();
  comparison_.reset();
  animation_.reset();
  path_.assign(1, start_);  // nothing of the old map's episode is recorded
  restart_episode();
  episodes_.clear();
}

void ExplorerSession::cmd_map(const std::vector<std::string>& args, CommandResult& result) {
  if (args.empty()) {
    for (const std::string& l : map_summary()) add(result, LogKind::kResult, l);
    for (const std::string& l : map_lines()) add(result, LogKind::kResult, l);
    return;
  }
  if (args.size() > 1) throw Error("usage: map [FILE|NAME] (a map file, or a bundled map: " +
                                   fmt::format("{})", fmt::join(bundled_map_names(), ", ")));
  // Everything is loaded and built before anything changes: a refusal leaves the session as it was.
  const auto [next_maze, file] = resolve_map(args[0]);
  SessionModels loaded = models_for_map(next_maze, file, args[0]);
  auto planner = planner::make_planner(method_, loaded.models);
  planner->validate();
  const bool had_instruction = !instruction_.empty();
  adopt_models(std::move(loaded), std::move(planner), file);
  add(result, LogKind::kResult, map_summary().front());
  add(result, LogKind::kInfo, models_line());
  if (!aligner_error_.empty()) add(result, LogKind::kError, aligner_error_);
  add(result, LogKind::kInfo,
      fmt::format("method {} rebuilt with its preset parameters; start ({:.2f}, {:.2f}), goal ({:.2f}, {:.2f}){}",
                  method_, start_.x, start_.y, goal_x_, goal_y_, had_instruction ? "; the instruction was dropped" : ""));
  result.changed |= kChangedEverything;
}

std::vector<std::string> ExplorerSession::map_summary() const {
  const maze::Maze& m = models_.maze;
  std::vector<std::string> lines;
  lines.push_back(fmt::format("map {}: {} x {} cells, {} wall{}, {} routes; file {}", m.name(), m.width(), m.height(),
                              m.wall_count(), m.wall_count() == 1 ? "" : "s", m.route_count(),
                              map_file_.empty() ? "built in (assets/maps/colordoor.map)" : map_file_));
  lines.push_back(models_line());
  lines.push_back(aligner_ ? fmt::format("instructions: matched by {}", aligner_path_) : aligner_error_);
  return lines;
}

ExplorerSession::~ExplorerSession() = default;

bool ExplorerSession::reached_goal() const { return models_.maze.reached_goal(state_, goal_x_, goal_y_); }

bool ExplorerSession::following_instruction() const {
  return match_ && match_->accepted && match_->lateral_targets && planner::method_uses_language(method_);
}

std::string ExplorerSession::followed_doors() const {
  const auto route = planner_->route();
  if (!route) return "";
  std::string doors;
  const maze::Maze& maze = models_.maze;
  for (size_t w = 0; w < route->size(); ++w) {
    const int slot = (*route)[w];
    if (slot == planner::kAnyDoor) continue;
    doors += (doors.empty() ? "" : ", ") + maze.palette()[static_cast<size_t>(maze.door(static_cast<int>(w), slot).color)];
  }
  return doors;
}

std::string ExplorerSession::planning_call_line() const {
  std::string how;
  if (following_instruction()) how = " following the instruction";
  else if (const std::string doors = followed_doors(); !doors.empty()) how = " by the shortest route (" + doors + ")";
  return fmt::format("planning call from ({:.2f}, {:.2f}) to the goal ({:.2f}, {:.2f}){}", state_.x, state_.y,
                     goal_x_, goal_y_, how);
}

const planner::Plan* ExplorerSession::best_plan() const {
  if (!has_report_ || !planner_->best().valid) return nullptr;
  return &planner_->best();
}

planner::PlanningProblem ExplorerSession::problem() const {
  planner::PlanningProblem p{state_, goal_x_, goal_y_, std::nullopt};
  if (following_instruction()) p.lateral_targets = match_->lateral_targets;
  return p;
}

void ExplorerSession::push_log(LogLine line) {
  log_.push_back(std::move(line));
  while (log_.size() > kMaxLogLines) log_.pop_front();
}

void ExplorerSession::add(CommandResult& result, LogKind kind, std::string text) {
  // Multi-line text becomes several log lines.
  std::istringstream in(text);
  std::string line;
  bool any = false;
  while (std::getline(in, line)) {
    any = true;
    result.lines.push_back({kind, line});
    push_log({kind, line});
  }
  if (!any) {
    result.lines.push_back({kind, ""});
    push_log({kind, ""});
  }
  result.changed |= kChangedLog;
}

void ExplorerSession::invalidate_plan() {
  planning_open_ = false;
  plan_complete_ = false;
}

void ExplorerSession::begin_planning() {
  planner_->validate();
  planner_->begin(problem(), rng_);
  planning_open_ = true;
  plan_complete_ = false;
  safe_mass_history_.clear();
  cost_history_.clear();
}

const planner::IterationReport& ExplorerSession::iterate_once() {
  if (!planning_open_ || plan_complete_) begin_planning();
  const planner::IterationReport& r = planner_->iterate(rng_);
  has_report_ = true;
  safe_mass_history_.push_back(r.safe_mass);
  cost_history_.push_back(r.elite_mean_cost);
  plan_complete_ = planner_->iterations_done() >= planner_->iterations_per_plan();
  return r;
}

void ExplorerSession::execute_one_step() {
  if (!planning_open_ || !plan_complete_) {
    if (!planning_open_) begin_planning();
    while (!plan_complete_) iterate_once();
  }
  const maze::Action action = planner_->first_action(state_);
  const maze::StepResult r = models_.maze.step(state_, action);
  StepRecord record;
  record.step = steps_executed() + 1;
  record.state = r.next;
  record.action = action;
  record.safe_mass = planner_->last_report().safe_mass;
  record.fell_back = planner_->last_report().fell_back;
  if (const planner::Plan* best = best_plan()) record.plan_safety = best->min_safety;
  record.safe = r.safe;
  record.collision = r.collision;
  record.picture = std::make_shared<const FramePicture>(picture_of(planner_->last_report(), best_plan()));
  steps_.push_back(record);
  tracker_.observe(state_, r.next);
  state_ = r.next;
  path_.push_back(state_);
  invalidate_plan();
}

void ExplorerSession::record_episode() {
  if (episode_recorded_ || steps_executed() == 0) return;
  EpisodeRecord e;
  if (match_ && match_->accepted && !match_->one_door && !match_->routes.empty()) e.instructed_route = match_->routes[0];
  e.route = tracker_.route();
  e.success = reached_goal();
  e.steps = steps_executed();
  episodes_.push_back(e);
  episode_recorded_ = true;
}

void ExplorerSession::finish_episode_if_over(CommandResult* result) {
  const bool goal = reached_goal();
  const bool limit = steps_executed() >= models_.maze.physics().max_steps;
  if (!goal && !limit) return;
  const bool already = episode_recorded_;
  record_episode();
  if (already || !result) return;
  const int route = tracker_.route();
  std::string route_text = route >= 0 ? fmt::format("route {} ({})", route, models_.maze.route_colors_text(route)) : "no full route";
  if (episodes_.back().instructed_route >= 0) {
    route_text += episodes_.back().instructed_route == route ? ", as instructed" : ", NOT the instructed route";
  }
  add(*result, LogKind::kResult,
      goal ? fmt::format("goal reached in {} steps, {}", steps_executed(), route_text)
           : fmt::format("step limit ({}) reached, {:.2f} from the goal, {}", models_.maze.physics().max_steps,
                         maze::Maze::goal_distance(state_, goal_x_, goal_y_), route_text));
}

std::string ExplorerSession::iteration_line(const planner::IterationReport& r) const {
  return fmt::format("iter {}/{}: safe mass {:.3f}, feasible {}/{}, best {:.4f}, elite mean {:.4f}{}, {:.2f} ms",
                     r.iteration, planner_->iterations_per_plan(), r.safe_mass, r.feasible, r.samples, r.best_cost,
                     r.elite_mean_cost, r.fell_back ? ", fallback" : "", r.milliseconds);
}

CommandResult ExplorerSession::execute(const std::string& raw_line, bool interactive) {
  CommandResult result;
  std::string line = trim(raw_line);
  if (line.empty()) return result;
  bool forced_command = false;
  if (line[0] == ':' || line[0] == '/') {
    line = trim(line.substr(1));
    forced_command = true;
  }
  result.lines.push_back({LogKind::kCommand, "> " + line});
  push_log(result.lines.back());
  result.changed |= kChangedLog;
  try {
    if (playing()) stop_play();
    const std::vector<std::string> words = split_words(line);
    const std::string name = words.empty() ? "" : lower(words[0]);
    const auto names = command_names();
    const bool is_command = std::find(names.begin(), names.end(), name) != names.end() || name == "exit";
    if (is_command) {
      run_command(name == "exit" ? "quit" : name, std::vector<std::string>(words.begin() + 1, words.end()), interactive,
                  result);
    } else if (forced_command) {
      const auto near = nearest_command(name);
      throw Error(fmt::format("unknown command '{}'{}; `help` lists the commands", name,
                              near ? fmt::format(" (did you mean `{}`?)", *near) : ""));
    } else {
      // Plain text is an instruction, unless it is a short near-miss of a command.
      const auto near = words.size() <= 3 ? nearest_command(name) : std::nullopt;
      if (near && aligner_) {
        const language::Match probe = aligner_->match(line);
        if (!probe.accepted) {
          throw Error(fmt::format("unknown command '{}' (did you mean `{}`?); `help` lists the commands", name, *near));
        }
      }
      set_instruction(line, result);
    }
  } catch (const Error& e) {
    result.ok = false;
    add(result, LogKind::kError, fmt::format("error: {}", e.what()));
  } catch (const std::exception& e) {
    result.ok = false;
    add(result, LogKind::kError, fmt::format("internal error: {}", e.what()));
  }
  return result;
}

void ExplorerSession::run_command(const std::string& name, const std::vector<std::string>& args, bool interactive,
                                  CommandResult& result) {
  for (const ExplorerCommand& c : commands()) {
    if (name == c.name) return c.run(*this, args, interactive, result);
  }
  throw Error(fmt::format("unknown command '{}'", name));
}

void ExplorerSession::cmd_clear(CommandResult& result) {
  instruction_.clear();
  match_.reset();
  comparison_.reset();
  invalidate_plan();
  result.changed |= kChangedInstruction;
  add(result, LogKind::kResult, "instruction cleared: the planner steers to the goal only");
}

namespace {

void require_no_args(const char* name, const CommandArgs& args) {
  if (!args.empty()) throw Error(fmt::format("`{}` takes no arguments (got '{}')", name, fmt::join(args, " ")));
}

}  // namespace

const std::vector<ExplorerCommand>& ExplorerSession::commands() {
  using S = ExplorerSession;
  using R = CommandResult;
  static const std::vector<ExplorerCommand> kTable = {
      {"help", "help [command]", "list the commands, or explain one",
       [](const S&) { return command_names(); },
       [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_help(a, r); }},
      {"step", "step [n]", "run n CEM iterations (default 1) and show each; a new planning call starts when one is done",
       nullptr, [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_step(a, r); }},
      {"plan", "plan", "run a full planning call (every iteration) from the current state", nullptr,
       [](S& s, const CommandArgs& a, bool, R& r) { require_no_args("plan", a), s.cmd_plan(r); }},
      {"exec", "exec [n]", "execute n MPC steps (default 1): plan from the true state, apply the first action",
       nullptr, [](S& s, const CommandArgs& a, bool interactive, R& r) { s.cmd_exec(a, interactive, r); }},
      {"play", "play [max_steps]",
       "run the episode until the goal or the map's step limit; any key stops it", nullptr,
       [](S& s, const CommandArgs& a, bool interactive, R& r) {
         if (a.size() > 1) throw Error("usage: play [max_steps]");
         const int limit = s.models_.maze.physics().max_steps;
         const int max_steps = a.empty() ? limit : parse_int(a[0], 1, limit, "play's step limit");
         s.cmd_play(interactive, max_steps, r);
       }},
      {"reset", "reset [seed]", "put the agent back at the start, clear the path and reseed the planner",
       nullptr, [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_reset(a, r); }},
      {"start", "start x,y", "move the start (and the agent) to a free position, then reset", nullptr,
       [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_position("start", a, r); }},
      {"goal", "goal x,y", "move the goal to a free position", nullptr,
       [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_position("goal", a, r); }},
      {"method", "method [name]", "switch the planner (no name: list the methods)",
       [](const S&) { return planner::method_names(); },
       [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_method(a, r); }},
      {"set", "set key value", "set a planner parameter (range-checked; `show params` lists them)",
       [](const S& s) { return s.params().names(); },
       [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_set(a, r); }},
      {"show", "show params|methods|state|steps [N]",
       "print the planner's parameters, the methods, the state or the episode's executed steps (the last N)",
       [](const S&) { return std::vector<std::string>{"params", "methods", "state", "steps"}; },
       [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_show(a, r); }},
      {"export", "export KIND FILE [fps N] [size WxH]",
       "write a figure (maze, rollouts, confusion, safemass, compare: PNG) or the episode (animation: GIF)",
       [](const S&) { return export_kinds(); },
       [](S& s, const CommandArgs& a, bool interactive, R& r) { s.cmd_export(a, interactive, r); }},
      {"compare", "compare METHOD [METHOD...]",
       "run the methods on the same episode (start, goal, instruction, seed) and tabulate them",
       [](const S&) { return planner::method_names(); },
       [](S& s, const CommandArgs& a, bool interactive, R& r) { s.cmd_compare(a, interactive, r); }},
      {"save", "save FILE.json", "save the session (method, parameters, instruction, start, goal, seed, steps)",
       nullptr, [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_save(a, r); }},
      {"load", "load FILE.json", "load a saved session (refused with the reason when it is damaged or from elsewhere)",
       nullptr, [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_load(a, r); }},
      {"map", "map [FILE|NAME]",
       "switch to a map file or a bundled map, with its models (no argument: the map, its models, and the maze "
       "with the samples, the plan and the path as text)",
       [](const S&) { return bundled_map_names(); },
       [](S& s, const CommandArgs& a, bool, R& r) { s.cmd_map(a, r); }},
      {"status", "status", "print the CEM state", nullptr,
       [](S& s, const CommandArgs& a, bool, R& r) { require_no_args("status", a), s.cmd_status(r); }},
      {"clear", "clear", "drop the instruction (plan to the goal only)", nullptr,
       [](S& s, const CommandArgs& a, bool, R& r) { require_no_args("clear", a), s.cmd_clear(r); }},
      {"quit", "quit", "leave the explorer", nullptr,
       [](S&, const CommandArgs& a, bool, R& r) { require_no_args("quit", a), r.quit = true; }},
  };
  return kTable;
}

void ExplorerSession::set_instruction(const std::string& text, CommandResult& result) {
  if (!aligner_) throw Error(aligner_error_);
  // "The door nearest to me" is measured from where the agent is now.
  language::ReadingContext context = language::reading_context_at(models_.maze, state_.x, state_.y);
  context.goal_x = goal_x_;
  context.goal_y = goal_y_;
  match_ = aligner_->match(text, context);
  instruction_ = match_->instruction;
  comparison_.reset();
  invalidate_plan();
  result.changed |= kChangedInstruction | kChangedMap;
  const language::Match& m = *match_;
  for (const auto& [typed, fixed] : m.analysis.corrections) {
    add(result, LogKind::kInfo, fmt::format("corrected '{}' -> '{}'", typed, fixed));
  }
  if (m.accepted) {
    add(result, LogKind::kResult, fmt::format("matched {}", language::describe_matched_routes(m, models_.maze)));
    if (!planner::method_uses_language(method_)) {
      add(result, LogKind::kInfo,
          fmt::format("note: {} does not follow instructions; `method slgp_lang` does", method_));
    }
    return;
  }
  std::string text_out = fmt::format("rejected ({}): {}", language::rejection_code(m.rejection), m.reason);
  add(result, LogKind::kError, text_out);
  if (m.has_signature) {
    std::string nearest;
    for (const auto& s : m.nearest(3)) {
      nearest += fmt::format("{}route {} ({}) at {:.2f}", nearest.empty() ? "" : "; ", s.route, models_.maze.route_colors_text(s.route),
                             s.distance);
    }
    add(result, LogKind::kInfo, "nearest candidates: " + nearest);
  }
  add(result, LogKind::kInfo, "the planner steers to the goal without an instruction until one matches");
}

void ExplorerSession::cmd_step(const std::vector<std::string>& args, CommandResult& result) {
  if (args.size() > 1) throw Error("usage: step [n]");
  const int n = args.empty() ? 1 : parse_int(args[0], 1, kMaxStepsPerCommand, "step's count");
  for (int i = 0; i < n; ++i) {
    if (!planning_open_ || plan_complete_) {
      begin_planning();  // first, so the line can name the route the call follows
      add(result, LogKind::kInfo, planning_call_line());
    }
    add(result, LogKind::kResult, iteration_line(iterate_once()));
  }
  if (plan_complete_) {
    const planner::Plan& best = planner_->best();
    const auto last = best.states.cols() - 1;
    add(result, LogKind::kResult,
        fmt::format("plan done: cost {:.4f}, min safety {:.3f}, ends at ({:.2f}, {:.2f}); `exec` executes it",
                    best.cost, best.min_safety, best.states(0, last), best.states(1, last)));
  }
  result.changed |= kChangedCem | kChangedMap;
}

void ExplorerSession::cmd_plan(CommandResult& result) {
  begin_planning();
  add(result, LogKind::kInfo, planning_call_line());
  while (!plan_complete_) add(result, LogKind::kResult, iteration_line(iterate_once()));
  const planner::Plan& best = planner_->best();
  const auto last = best.states.cols() - 1;
  const maze::Action action = planner_->first_action(state_);
  add(result, LogKind::kResult,
      fmt::format("best plan: cost {:.4f}, min safety {:.3f}, ends at ({:.2f}, {:.2f}); first action ({:.3f}, {:.3f})",
                  best.cost, best.min_safety, best.states(0, last), best.states(1, last), action.ax, action.ay));
  result.changed |= kChangedCem | kChangedMap;
}

void ExplorerSession::cmd_exec(const std::vector<std::string>& args, bool interactive, CommandResult& result) {
  if (args.size() > 1) throw Error("usage: exec [n]");
  const int n = args.empty() ? 1 : parse_int(args[0], 1, models_.maze.physics().max_steps, "exec's count");
  if (reached_goal() || steps_executed() >= models_.maze.physics().max_steps) {
    throw Error("the episode is over (goal or step limit): `reset` starts it again");
  }
  // On a terminal, several steps run like `play`: the map follows each step
  // and a key stops them.
  if (interactive && n > 1) return cmd_play(true, n, result);
  int done = 0;
  for (; done < n && !reached_goal() && steps_executed() < models_.maze.physics().max_steps; ++done) execute_one_step();
  const planner::IterationReport* r = last_report();
  add(result, LogKind::kResult,
      fmt::format("executed {} step{}: step {}, at ({:.2f}, {:.2f}) v ({:.2f}, {:.2f}), {:.2f} from the goal{}", done,
                  done == 1 ? "" : "s", steps_executed(), state_.x, state_.y, state_.vx, state_.vy,
                  maze::Maze::goal_distance(state_, goal_x_, goal_y_),
                  r ? fmt::format(", last safe mass {:.3f}", r->safe_mass) : ""));
  finish_episode_if_over(&result);
  result.changed |= kChangedCem | kChangedMap;
}

void ExplorerSession::cmd_play(bool interactive, int max_steps, CommandResult& result) {
  if (reached_goal() || steps_executed() >= models_.maze.physics().max_steps) {
    throw Error("the episode is over (goal or step limit): `reset` starts it again");
  }
  play_started_at_ = steps_executed();
  playing_limit_ = std::min(models_.maze.physics().max_steps, steps_executed() + max_steps);
  add(result, LogKind::kInfo,
      fmt::format("playing {} from step {}{}", method_, steps_executed(),
                  interactive ? " (any key stops)" : ""));
  if (interactive) {
    job_ = Job::kPlay;
    result.start_play = true;
    return;
  }
  while (!reached_goal() && steps_executed() < playing_limit_) execute_one_step();
  add(result, LogKind::kResult,
      fmt::format("played {} steps: at ({:.2f}, {:.2f}), {:.2f} from the goal", steps_executed() - play_started_at_,
                  state_.x, state_.y, maze::Maze::goal_distance(state_, goal_x_, goal_y_)));
  finish_episode_if_over(&result);
  result.changed |= kChangedCem | kChangedMap;
}

bool ExplorerSession::play_step() {
  if (job_ == Job::kAnimate) {
    try {
      animation_->write_next_frame();
      if (!animation_->done()) return true;
      job_ = Job::kNone;
      CommandResult r;
      finish_animation(r);
    } catch (const std::exception& e) {
      job_ = Job::kNone;
      animation_.reset();
      push_log({LogKind::kError, fmt::format("error: export animation failed: {}", e.what())});
    }
    return false;
  }
  if (job_ == Job::kCompare) {
    if (!compare_runner_.finished()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(kComparePollMilliseconds));
      return true;
    }
    job_ = Job::kNone;
    CommandResult r;
    finish_compare(r);
    return false;
  }
  if (job_ != Job::kPlay) return false;
  try {
    execute_one_step();
  } catch (const std::exception& e) {
    job_ = Job::kNone;
    push_log({LogKind::kError, fmt::format("error: {}", e.what())});
    return false;
  }
  if (reached_goal() || steps_executed() >= playing_limit_) {
    job_ = Job::kNone;
    CommandResult r;
    add(r, LogKind::kResult,
        fmt::format("played {} steps: at ({:.2f}, {:.2f}), {:.2f} from the goal", steps_executed() - play_started_at_,
                    state_.x, state_.y, maze::Maze::goal_distance(state_, goal_x_, goal_y_)));
    finish_episode_if_over(&r);
    return false;
  }
  return true;
}

void ExplorerSession::stop_play() {
  if (job_ == Job::kAnimate) {
    job_ = Job::kNone;
    const std::string path = animation_->path();
    const int written = animation_->frames_written(), total = animation_->frames();
    animation_.reset();  // the writer removes its temporary: nothing under the path
    push_log({LogKind::kInfo, fmt::format("export stopped after {} of {} frames: {} not written", written, total, path)});
    return;
  }
  if (job_ == Job::kCompare) {
    job_ = Job::kNone;
    compare_runner_.cancel();
    push_log({LogKind::kInfo, fmt::format("compare stopped ({} of {} episodes had finished)",
                                          compare_runner_.episodes_done(), compare_runner_.episodes_total())});
    return;
  }
  if (job_ != Job::kPlay) return;
  job_ = Job::kNone;
  push_log({LogKind::kInfo, fmt::format("play stopped after {} steps, at step {}", steps_executed() - play_started_at_,
                                        steps_executed())});
}

void ExplorerSession::cmd_reset(const std::vector<std::string>& args, CommandResult& result) {
  if (args.size() > 1) throw Error("usage: reset [seed]");
  if (!args.empty()) {
    size_t used = 0;
    unsigned long long value = 0;
    try {
      if (!args[0].empty() && args[0][0] != '-') value = std::stoull(args[0], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != args[0].size()) {
      throw Error(fmt::format("reset's seed must be a non-negative whole number (got '{}')", args[0]));
    }
    seed_ = value;
  }
  restart_episode();
  add(result, LogKind::kResult,
      fmt::format("reset: agent at the start ({:.2f}, {:.2f}), seed {}", start_.x, start_.y, seed_));
  result.changed |= kChangedEverything;
}

void ExplorerSession::restart_episode() {
  if (steps_executed() > 0 && !episode_recorded_) record_episode();
  rng_.reseed(seed_);
  state_ = start_;
  path_.assign(1, state_);
  steps_.clear();
  tracker_.reset();
  episode_recorded_ = false;
  planner_->reset_episode();
  invalidate_plan();
  has_report_ = false;
  safe_mass_history_.clear();
  cost_history_.clear();
  job_ = Job::kNone;
}

void ExplorerSession::cmd_position(const std::string& which, const std::vector<std::string>& args,
                                   CommandResult& result) {
  const auto p = parse_point(args, which, models_.maze);
  comparison_.reset();
  if (which == "start") {
    start_ = {p[0], p[1], 0.0f, 0.0f};
    cmd_reset({}, result);
    return;
  }
  goal_x_ = p[0];
  goal_y_ = p[1];
  comparison_.reset();
  planner_->reset_episode();
  invalidate_plan();
  add(result, LogKind::kResult, fmt::format("goal at ({:.2f}, {:.2f})", goal_x_, goal_y_));
  result.changed |= kChangedMap | kChangedCem;
}

void ExplorerSession::cmd_method(const std::vector<std::string>& args, CommandResult& result) {
  if (args.empty()) {
    for (const auto& m : planner::method_names()) {
      add(result, LogKind::kResult,
          fmt::format("{} {:<11} {}", m == method_ ? "*" : " ", m, planner::method_description(m)));
    }
    return;
  }
  if (args.size() > 1) throw Error("usage: method NAME (`method` lists them)");
  auto next = planner::make_planner(args[0], models_);
  next->validate();
  planner_ = std::move(next);
  method_ = args[0];
  invalidate_plan();
  has_report_ = false;
  safe_mass_history_.clear();
  cost_history_.clear();
  add(result, LogKind::kResult, fmt::format("method {}: {}", method_, planner::method_description(method_)));
  if (match_ && match_->accepted && !planner::method_uses_language(method_)) {
    add(result, LogKind::kInfo, fmt::format("note: {} ignores the instruction; slgp_lang follows it", method_));
  }
  result.changed |= kChangedEverything;
}

void ExplorerSession::cmd_set(const std::vector<std::string>& args, CommandResult& result) {
  if (args.size() != 2) throw Error("usage: set key value (`show params` lists the keys and their ranges)");
  planner::ParamTable& table = planner_->params();
  if (!table.find(args[0])) {
    throw Error(fmt::format("{} has no parameter '{}'; its parameters: {}", method_, args[0],
                            fmt::join(table.names(), ", ")));
  }
  const std::string previous = table.get(args[0]);
  table.set(args[0], args[1]);
  try {
    planner_->validate();
    // An interactive planner stays small enough to answer a key within seconds.
    constexpr int64_t kExplorerPlannerBytes = int64_t{4} << 30;
    const int64_t bytes = planner_->working_set_bytes();
    if (bytes > kExplorerPlannerBytes) {
      throw Error(fmt::format("{} = {} would need {:.1f} GiB of planner buffers; the explorer keeps a planner under "
                              "4 GiB (use `slgp plan --set ...` for larger runs)",
                              args[0], args[1], static_cast<double>(bytes) / (1 << 30)));
    }
  } catch (const Error&) {
    table.set(args[0], previous);
    throw;
  }
  invalidate_plan();
  has_report_ = false;
  safe_mass_history_.clear();
  cost_history_.clear();
  add(result, LogKind::kResult, fmt::format("{} = {} (was {})", args[0], table.get(args[0]), previous));
  result.changed |= kChangedCem | kChangedMap;
}

void ExplorerSession::cmd_show(const std::vector<std::string>& args, CommandResult& result) {
  const std::string what = args.empty() ? "params" : lower(args[0]);
  if (what == "steps") {
    int rows = -1;
    if (args.size() == 2) {
      size_t used = 0;
      try {
        rows = args[1].empty() || args[1][0] == '-' ? -1 : std::stoi(args[1], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != args[1].size() || rows < 1) {
        throw Error(fmt::format("show steps N: N must be a positive whole number (got '{}')", args[1]));
      }
    } else if (args.size() > 2) {
      throw Error("usage: show steps [N]");
    }
    for (const std::string& l : step_lines(*this, rows)) add(result, LogKind::kResult, l);
    return;
  }
  if (args.size() > 1 || (what != "params" && what != "methods" && what != "state")) {
    throw Error("usage: show params|methods|state|steps [N]");
  }
  if (what == "params") {
    add(result, LogKind::kResult, fmt::format("{} parameters:", method_));
    add(result, LogKind::kResult, planner_->params().describe());
  } else if (what == "methods") {
    cmd_method({}, result);
  } else {
    add(result, LogKind::kResult,
        fmt::format("state ({:.3f}, {:.3f}) v ({:.3f}, {:.3f}), step {}, start ({:.2f}, {:.2f}), goal ({:.2f}, "
                    "{:.2f}), {:.2f} from the goal, seed {}",
                    state_.x, state_.y, state_.vx, state_.vy, steps_executed(), start_.x, start_.y, goal_x_, goal_y_,
                    maze::Maze::goal_distance(state_, goal_x_, goal_y_), seed_));
  }
}

void ExplorerSession::cmd_status(CommandResult& result) {
  for (const std::string& l : cem_lines(*this, 200)) add(result, LogKind::kResult, l);
}

void ExplorerSession::cmd_help(const std::vector<std::string>& args, CommandResult& result) {
  if (args.size() > 1) throw Error("usage: help [command]");
  if (!args.empty()) {
    const std::string name = lower(args[0]);
    for (const auto& c : commands()) {
      if (name == c.name) {
        add(result, LogKind::kResult, fmt::format("{}: {}", c.usage, c.summary));
        if (name == "set") add(result, LogKind::kResult, "keys: " + fmt::format("{}", fmt::join(planner_->params().names(), ", ")));
        if (name == "method") add(result, LogKind::kResult, "methods: " + fmt::format("{}", fmt::join(planner::method_names(), ", ")));
        return;
      }
    }
    const auto near = nearest_command(name);
    throw Error(fmt::format("no command '{}'{}", name, near ? fmt::format(" (did you mean `{}`?)", *near) : ""));
  }
  add(result, LogKind::kResult, "any other text is an instruction, e.g. \"go through the red door then the green door\"");
  for (const auto& c : commands()) add(result, LogKind::kResult, fmt::format("  {:<48} {}", c.usage, c.summary));
  add(result, LogKind::kResult, "keys: F2 step, F3 exec, F4 play, F5 export maze, Tab completes, Up/Down history, "
                                "PageUp/PageDown or the wheel scroll the log, F10 or Ctrl-C quits");
  add(result, LogKind::kResult, "mouse: a click on a free cell sets the goal; a right click (or Ctrl/Shift-click) "
                                "the start");
}

std::vector<std::string> ExplorerSession::map_lines() const {
  const CellGrid grid = maze_cells(*this, /*unicode=*/false);
  std::vector<std::string> lines;
  for (int row = 0; row < grid.height(); ++row) {
    std::string line;
    for (int col = 0; col < grid.width(); ++col) line += static_cast<char>(grid.at(col, row).glyph);
    while (!line.empty() && line.back() == ' ') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

}  // namespace slgp::explorer
