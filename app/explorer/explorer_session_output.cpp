// The explorer's commands that take an episode out of the session or bring
// one in (see explorer_session.h): `export` (figures and the animation),
// `compare`, `save` and `load`, and clicks on the maze.
#include <algorithm>
#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "explorer/command_text.h"
#include "explorer/explorer_figures.h"
#include "explorer/explorer_session.h"
#include "explorer/session_file.h"
#include "slgp/engine/error.h"
#include "slgp/render/gl_renderer.h"

namespace slgp::explorer {

void ExplorerSession::cmd_export(const std::vector<std::string>& args, bool interactive, CommandResult& result) {
  const auto kinds = export_kinds();
  if (args.size() < 2 || std::find(kinds.begin(), kinds.end(), lower(args[0])) == kinds.end()) {
    throw Error(fmt::format("usage: export maze|rollouts|confusion|safemass|compare FILE.png, or export animation "
                            "FILE.gif [fps N] [size WxH]"));
  }
  const std::string kind = lower(args[0]);
  const std::string& path = args[1];
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    throw Error(fmt::format("cannot write {}: the folder {} does not exist", path, parent.string()));
  }
  if (!exporter_) exporter_ = std::make_unique<FigureExporter>(config_.egl_platform);
  if (kind == "animation") return cmd_export_animation(args, interactive, result);
  if (args.size() != 2) throw Error(fmt::format("usage: export {} FILE.png", kind));
  if (!ends_with(path, ".png")) throw Error(fmt::format("export writes PNG files: '{}' should end in .png", path));
  const render::Scene scene = session_figure(*this, kind);
  exporter_->renderer().render_png(scene, path);
  add(result, LogKind::kResult, fmt::format("wrote {} ({}x{}, {})", path, scene.width(), scene.height(), kind));
}

void ExplorerSession::cmd_export_animation(const std::vector<std::string>& args, bool interactive,
                                           CommandResult& result) {
  const std::string& path = args[1];
  if (!ends_with(path, ".gif")) throw Error(fmt::format("export animation writes GIF files: '{}' should end in .gif", path));
  AnimationOptions options;
  for (size_t k = 2; k < args.size(); k += 2) {
    const std::string key = lower(args[k]);
    if (k + 1 >= args.size() || (key != "fps" && key != "size")) {
      throw Error("usage: export animation FILE.gif [fps N] [size WxH] (e.g. `export animation run.gif fps 10 size 640x480`)");
    }
    if (key == "fps") options.fps = parse_int(args[k + 1], 1, 50, "fps");
    else parse_animation_size(args[k + 1], options);
  }
  if (steps_executed() == 0) throw Error("no executed step to animate yet: `play` (or `exec`) first");
  animation_ = std::make_unique<AnimationExport>(exporter_->renderer(), session_film(*this), path, options);
  if (std::any_of(steps_.begin(), steps_.end(), [](const StepRecord& st) { return !st.picture; })) {
    add(result, LogKind::kInfo, "steps of a loaded session have no samples to draw: their frames show the path only");
  }
  if (interactive) {
    // A frame per front-end loop, so the screen shows the progress and a key stops it.
    add(result, LogKind::kInfo, fmt::format("writing {} frames to {} (any key stops)", animation_->frames(), path));
    job_ = Job::kAnimate;
    result.start_play = true;
    return;
  }
  while (!animation_->done()) animation_->write_next_frame();
  finish_animation(result);
}

void ExplorerSession::finish_animation(CommandResult& result) {
  const std::unique_ptr<AnimationExport> animation = std::move(animation_);
  const AnimationResult r = animation->finish();
  add(result, LogKind::kResult,
      fmt::format("wrote {} ({} frames, {}x{}, {} fps, {:.1f} kB, {:.1f} s)", animation->path(), r.frames,
                  animation->options().width, animation->options().height, animation->options().fps,
                  static_cast<double>(r.bytes) / 1024, r.seconds));
}

std::pair<int, int> ExplorerSession::export_progress() const {
  return animation_ ? std::pair{animation_->frames_written(), animation_->frames()} : std::pair{0, 0};
}

void ExplorerSession::cmd_compare(const std::vector<std::string>& args, bool interactive, CommandResult& result) {
  if (args.empty() || static_cast<int>(args.size()) > kMaxComparedMethods) {
    throw Error(fmt::format("usage: compare METHOD [METHOD...] (1 to {} of: {})", kMaxComparedMethods,
                            fmt::join(planner::method_names(), ", ")));
  }
  Comparison setup;
  setup.episode = {start_, goal_x_, goal_y_, std::nullopt, -1};
  const bool instructed = match_ && match_->accepted && match_->lateral_targets;
  if (instructed) setup.instruction = instruction_;
  setup.seed = seed_;
  std::vector<std::unique_ptr<planner::Planner>> prototypes;
  std::vector<planner::EpisodeSpec> specs;
  for (const std::string& name : args) {
    for (const auto& run : setup.runs) {
      if (run.method == name) throw Error(fmt::format("compare names {} twice", name));
    }
    // The current method keeps its parameters; the others are their presets.
    auto prototype = name == method_ ? planner_->clone() : planner::make_planner(name, models_);
    prototype->validate();
    planner::EpisodeSpec spec = setup.episode;
    if (instructed && planner::method_uses_language(name)) {
      spec.lateral_targets = match_->lateral_targets;
      if (!match_->one_door && !match_->routes.empty()) spec.instructed_route = match_->routes[0];
    }
    prototypes.push_back(std::move(prototype));
    specs.push_back(spec);
    setup.runs.push_back({name, {}});
  }
  add(result, LogKind::kInfo,
      fmt::format("comparing {} on one episode: start ({:.2f}, {:.2f}), goal ({:.2f}, {:.2f}), {}, seed {}{}",
                  fmt::join(args, ", "), start_.x, start_.y, goal_x_, goal_y_,
                  instructed ? "\"" + instruction_ + "\"" : "no instruction", seed_,
                  interactive ? " (any key stops)" : ""));
  comparison_.reset();
  compare_runner_.start(std::move(setup), std::move(prototypes), specs, /*threads=*/0, interactive);
  if (interactive) {
    job_ = Job::kCompare;
    result.start_play = true;
    return;
  }
  finish_compare(result);
}

void ExplorerSession::finish_compare(CommandResult& result) {
  try {
    comparison_ = compare_runner_.take();
  } catch (const Cancelled&) {
    add(result, LogKind::kInfo, "compare stopped before its episodes finished");
    return;
  } catch (const std::exception& e) {
    add(result, LogKind::kError, fmt::format("error: compare failed: {}", e.what()));
    return;
  }
  for (const std::string& line : comparison_table(*comparison_)) add(result, LogKind::kResult, line);
  add(result, LogKind::kInfo, "the map shows each method's path by its number; `export compare FILE.png` draws them");
  result.changed |= kChangedMap;
}

void ExplorerSession::cmd_save(const std::vector<std::string>& args, CommandResult& result) {
  if (args.empty()) throw Error("usage: save FILE.json");
  const std::string path = fmt::format("{}", fmt::join(args, " "));
  SessionSnapshot snapshot;
  snapshot.map_name = models_.maze.name();
  snapshot.map_hash = models_.maze.hash();
  snapshot.method = method_;
  for (const std::string& key : planner_->params().names()) snapshot.params.emplace_back(key, planner_->params().get(key));
  snapshot.instruction = instruction_;
  snapshot.start = start_;
  snapshot.goal_x = goal_x_;
  snapshot.goal_y = goal_y_;
  snapshot.seed = seed_;
  for (const StepRecord& r : steps_) snapshot.steps.push_back({r.state, r.action, r.safe_mass, r.plan_safety, r.fell_back});
  write_session_file(path, snapshot);
  add(result, LogKind::kResult,
      fmt::format("saved the session to {} ({}, {} parameters, {}, {} steps, seed {})", path, method_,
                  snapshot.params.size(), instruction_.empty() ? "no instruction" : "\"" + instruction_ + "\"",
                  snapshot.steps.size(), seed_));
}

void ExplorerSession::cmd_load(const std::vector<std::string>& args, CommandResult& result) {
  if (args.empty()) throw Error("usage: load FILE.json");
  const std::string path = fmt::format("{}", fmt::join(args, " "));
  restore(read_session_file(path, models_.maze), result);
  add(result, LogKind::kResult,
      fmt::format("loaded {}: {}, seed {}, {} steps, at ({:.2f}, {:.2f})", path, method_, seed_, steps_executed(),
                  state_.x, state_.y));
  if (steps_executed() > 0) {
    add(result, LogKind::kInfo, "planning goes on from the last saved state with a fresh warm start (the planner's "
                                "internal state is not saved)");
  }
}

CommandResult ExplorerSession::load_session(const std::string& path) {
  CommandResult result;
  try {
    cmd_load({path}, result);
  } catch (const Error& e) {
    result.ok = false;
    add(result, LogKind::kError, fmt::format("error: {}", e.what()));
  }
  return result;
}

void ExplorerSession::restore(const SessionSnapshot& snapshot, CommandResult& result) {
  // Everything is checked before anything changes: a refused file leaves the session as it was.
  auto next = planner::make_planner(snapshot.method, models_);
  for (const auto& [key, value] : snapshot.params) {
    if (!next->params().find(key)) {
      throw Error(fmt::format("the session's method {} has no parameter '{}' in this build", snapshot.method, key));
    }
    next->params().set(key, value);
  }
  next->validate();
  std::optional<language::Match> match;
  if (!snapshot.instruction.empty()) {
    if (!aligner_) throw Error(aligner_error_);
    match = aligner_->match(snapshot.instruction);
  }
  planner_ = std::move(next);
  method_ = snapshot.method;
  instruction_ = snapshot.instruction;
  match_ = std::move(match);
  start_ = snapshot.start;
  goal_x_ = snapshot.goal_x;
  goal_y_ = snapshot.goal_y;
  seed_ = snapshot.seed;
  comparison_.reset();
  restart_episode();
  for (const SavedStep& saved : snapshot.steps) {
    const maze::StepResult r = models_.maze.step(state_, saved.action);
    StepRecord record;
    record.step = steps_executed() + 1;
    record.state = saved.state;
    record.action = saved.action;
    record.safe_mass = saved.safe_mass;
    record.plan_safety = saved.plan_safety;
    record.fell_back = saved.fell_back;
    record.safe = r.safe;
    record.collision = r.collision;
    steps_.push_back(record);
    tracker_.observe(state_, saved.state);
    state_ = saved.state;
    path_.push_back(state_);
  }
  finish_episode_if_over(&result);
  result.changed |= kChangedEverything;
}

CommandResult ExplorerSession::click_cell(int i, int j, bool set_start) {
  const maze::Maze& maze = models_.maze;
  if (i < 0 || j < 0 || i >= maze.width() || j >= maze.height()) {
    CommandResult result;
    add(result, LogKind::kInfo, fmt::format("click outside the maze (cell {}, {}): nothing moved", i, j));
    return result;
  }
  if (maze.is_wall_cell(i, j)) {
    CommandResult result;
    add(result, LogKind::kInfo, fmt::format("clicked a wall at cell ({}, {}): nothing moved; click a free cell to "
                                            "set the goal (right or Ctrl-click: the start)", i, j));
    return result;
  }
  return execute(fmt::format("{} {:.1f},{:.1f}", set_start ? "start" : "goal", i + 0.5, j + 0.5));
}

}  // namespace slgp::explorer
