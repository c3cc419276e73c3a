// Explorer session files (see session_file.h): JSON, checked field by field
// and step by step against the simulator.
#include "explorer/session_file.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "slgp/engine/binary_io.h"
#include "slgp/engine/error.h"

namespace slgp::explorer {
namespace {

using json = nlohmann::ordered_json;

// A session file larger than this is not one (a path of 1000 steps is ~200 kB).
constexpr std::uintmax_t kMaxSessionBytes = 64u << 20;
// How far a saved state may differ from the simulator's replay of its step
// (the file holds floats printed so that they read back exactly).
constexpr float kReplayTolerance = 1e-4f;

json state_json(const maze::State& s) { return json::array({s.x, s.y, s.vx, s.vy}); }

// Reads fields of one JSON object, naming the file and the field in every error.
class Fields {
 public:
  Fields(const json& object, std::string where, const std::string& path) : object_(object), where_(std::move(where)), path_(path) {
    if (!object_.is_object()) fail("is not a JSON object");
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw Error(fmt::format("session file {}: {} {}", path_, where_, what));
  }
  bool has_text(const char* key) const {
    const auto it = object_.find(key);
    return it != object_.end() && it->is_string();
  }
  const json& at(const char* key) const {
    const auto it = object_.find(key);
    if (it == object_.end()) fail(fmt::format("has no field '{}'", key));
    return *it;
  }
  std::string text(const char* key) const {
    const json& v = at(key);
    if (!v.is_string()) fail(fmt::format("field '{}' is not a string", key));
    return v.get<std::string>();
  }
  double number(const char* key) const { return number_of(at(key), key); }
  double number_of(const json& v, const std::string& what) const {
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(fmt::format("'{}' is not a finite number", what));
    return v.get<double>();
  }
  float single(const char* key) const { return finite_float(number(key), key); }
  float finite_float(double v, const std::string& what) const {
    if (std::fabs(v) > 1e30) fail(fmt::format("'{}' is out of range ({})", what, v));
    return static_cast<float>(v);
  }
  bool boolean(const char* key) const {
    const json& v = at(key);
    if (!v.is_boolean()) fail(fmt::format("field '{}' is not true or false", key));
    return v.get<bool>();
  }
  uint64_t whole(const char* key) const {
    const json& v = at(key);
    if (!v.is_number_unsigned()) fail(fmt::format("field '{}' is not a non-negative whole number", key));
    return v.get<uint64_t>();
  }
  maze::State state(const char* key) const {
    const json& v = at(key);
    if (!v.is_array() || v.size() != 4) fail(fmt::format("field '{}' is not [x, y, vx, vy]", key));
    const std::string name = key;
    return {finite_float(number_of(v[0], name + "[0]"), name), finite_float(number_of(v[1], name + "[1]"), name),
            finite_float(number_of(v[2], name + "[2]"), name), finite_float(number_of(v[3], name + "[3]"), name)};
  }

 private:
  const json& object_;
  std::string where_;
  const std::string& path_;
};

json parse_file(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  if (ec) throw Error(fmt::format("cannot read session file {}: {}", path, ec.message()));
  if (size > kMaxSessionBytes) {
    throw Error(fmt::format("session file {} is {} bytes; a session file is at most {} MiB", path, size,
                            kMaxSessionBytes >> 20));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(fmt::format("cannot read session file {}", path));
  std::stringstream buffer;
  buffer << in.rdbuf();
  try {
    return json::parse(buffer.str());
  } catch (const json::exception& e) {
    // parse_error for bad syntax; out_of_range (406) for a number past a double, such as 1e309.
    throw Error(fmt::format("session file {} is damaged (not JSON: {})", path, e.what()));
  }
}

void check_header(const Fields& top, const std::string& path, const maze::Maze& maze) {
  if (top.text("format") != kSessionFormat) {
    top.fail(fmt::format("is not an explorer session (format '{}', expected '{}')", top.text("format"), kSessionFormat));
  }
  const json& version = top.at("version");
  if (!version.is_number_integer()) top.fail("field 'version' is not a whole number");
  if (version.get<int64_t>() != kSessionFormatVersion) {
    throw Error(fmt::format("session file {} is format version {}; this build reads version {} (saved by {}): "
                            "save it again with this build",
                            path, version.get<int64_t>(), kSessionFormatVersion,
                            top.has_text("saved_by") ? top.text("saved_by") : "an unknown build"));
  }
  const Fields map(top.at("map"), "map", path);
  const std::string hash = map.text("hash");
  if (hash != fmt::format("{:016x}", maze.hash())) {
    throw Error(fmt::format("session file {} was saved on map '{}' (hash {}); this session is on map '{}' "
                            "(hash {:016x}): switch to that map with `map FILE` (or `map {}` if it is a bundled "
                            "map), then load the file again, or start the explorer with --map FILE",
                            path, map.text("name"), hash, maze.name(), maze.hash(), map.text("name")));
  }
}

}  // namespace

void write_session_file(const std::string& path, const SessionSnapshot& s) {
  json j;
  j["format"] = kSessionFormat;
  j["version"] = kSessionFormatVersion;
  j["saved_by"] = "slgp 0.1.0";
  j["map"] = {{"name", s.map_name}, {"hash", fmt::format("{:016x}", s.map_hash)}};
  j["method"] = s.method;
  json params = json::object();
  for (const auto& [key, value] : s.params) params[key] = value;
  j["params"] = params;
  j["instruction"] = s.instruction;
  j["start"] = state_json(s.start);
  j["goal"] = json::array({s.goal_x, s.goal_y});
  j["seed"] = s.seed;
  json steps = json::array();
  for (const SavedStep& step : s.steps) {
    steps.push_back({{"state", state_json(step.state)},
                     {"action", json::array({step.action.ax, step.action.ay})},
                     {"safe_mass", step.safe_mass},
                     {"plan_safety", step.plan_safety},
                     {"fell_back", step.fell_back}});
  }
  j["steps"] = steps;
  const std::string text = j.dump(1) + "\n";
  AtomicFileWriter out(path);
  out.write_bytes(text.data(), text.size());
  out.commit();
}

SessionSnapshot read_session_file(const std::string& path, const maze::Maze& maze) {
  const json root = parse_file(path);
  const Fields top(root, "(top level)", path);
  check_header(top, path, maze);
  SessionSnapshot s;
  s.map_name = maze.name();
  s.map_hash = maze.hash();
  s.method = top.text("method");
  const json& params = top.at("params");
  if (!params.is_object()) top.fail("field 'params' is not an object of key: value strings");
  for (const auto& [key, value] : params.items()) {
    if (!value.is_string()) top.fail(fmt::format("parameter '{}' is not a string", key));
    s.params.emplace_back(key, value.get<std::string>());
  }
  s.instruction = top.text("instruction");
  s.start = top.state("start");
  if (const auto problem = maze.state_problem(s.start)) top.fail(fmt::format("start: {}", *problem));
  const json& goal = top.at("goal");
  if (!goal.is_array() || goal.size() != 2) top.fail("field 'goal' is not [x, y]");
  s.goal_x = top.finite_float(top.number_of(goal[0], "goal[0]"), "goal");
  s.goal_y = top.finite_float(top.number_of(goal[1], "goal[1]"), "goal");
  if (const auto problem = maze.position_problem(s.goal_x, s.goal_y)) top.fail(fmt::format("goal: {}", *problem));
  s.seed = top.whole("seed");
  const json& steps = top.at("steps");
  if (!steps.is_array()) top.fail("field 'steps' is not an array");
  if (static_cast<int>(steps.size()) > maze.physics().max_steps) {
    top.fail(fmt::format("has {} steps, more than the map's step limit ({})", steps.size(), maze.physics().max_steps));
  }
  maze::State previous = s.start;
  for (size_t k = 0; k < steps.size(); ++k) {
    const Fields f(steps[k], fmt::format("step {}", k + 1), path);
    SavedStep step;
    step.state = f.state("state");
    const json& action = f.at("action");
    if (!action.is_array() || action.size() != 2) f.fail("field 'action' is not [ax, ay]");
    step.action = {f.finite_float(f.number_of(action[0], "action[0]"), "action"),
                   f.finite_float(f.number_of(action[1], "action[1]"), "action")};
    step.safe_mass = f.number("safe_mass");
    step.plan_safety = f.single("plan_safety");
    step.fell_back = f.boolean("fell_back");
    // The simulator is deterministic: each saved state must be its step's result.
    const maze::State replay = maze.step(previous, step.action).next;
    const float error = std::max({std::fabs(replay.x - step.state.x), std::fabs(replay.y - step.state.y),
                                  std::fabs(replay.vx - step.state.vx), std::fabs(replay.vy - step.state.vy)});
    if (!(error <= kReplayTolerance)) {
      f.fail(fmt::format("does not follow from the step before (the simulator gives ({:.4f}, {:.4f}), the file "
                         "({:.4f}, {:.4f})): the file is damaged or from another simulator",
                         replay.x, replay.y, step.state.x, step.state.y));
    }
    // Within the tolerance a file could still drift a little each step, into a wall or past the top
    // speed; every saved state is checked as the start is.
    if (const auto problem = maze.state_problem(step.state)) f.fail(fmt::format("state: {}", *problem));
    s.steps.push_back(step);
    previous = step.state;
  }
  return s;
}

}  // namespace slgp::explorer
