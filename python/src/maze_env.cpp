// slgp.Maze (a map and its simulator), slgp.maps_generate and slgp.Env: the
// Gymnasium API — reset(seed, options) → (obs, info), step(action) → (obs,
// reward, terminated, truncated, info) — without depending on Gymnasium,
// plus step_many for a batch of actions in one call (docs/PYTHON.md).
#include <chrono>
#include <cmath>
#include <cstring>

#include <fmt/format.h>
#include <pybind11/stl.h>

#include "binding.h"
#include "slgp/engine/error.h"
#include "slgp/engine/maze_corridors.h"
#include "slgp/engine/maze_generator.h"
#include "slgp/engine/planner/episode.h"

namespace slgp::python {

namespace {

py::dict region_dict(const maze::Region& r) {
  py::dict d;
  d["x_min"] = r.x_min;
  d["x_max"] = r.x_max;
  d["y_min"] = r.y_min;
  d["y_max"] = r.y_max;
  return d;
}

py::list walls_list(const maze::Maze& m) {
  py::list walls;
  for (int w = 0; w < m.wall_count(); ++w) {
    py::dict wall;
    wall["name"] = maze::Maze::wall_name(w);
    wall["row"] = m.walls()[static_cast<size_t>(w)].row;
    py::list doors;
    for (const maze::Door& d : m.walls()[static_cast<size_t>(w)].doors) {
      py::dict door;
      door["slot"] = d.slot;
      door["color"] = m.palette()[static_cast<size_t>(d.color)];
      door["first_column"] = d.first_column;
      door["width"] = d.width;
      door["x_center"] = d.x_center();
      doors.append(door);
    }
    wall["doors"] = doors;
    walls.append(wall);
  }
  return walls;
}

py::list routes_list(const maze::Maze& m) {
  py::list routes;
  for (int r = 0; r < m.route_count(); ++r) {
    py::dict route;
    route["id"] = r;
    py::list colors;
    for (int c : m.route_colors(r)) colors.append(m.palette()[static_cast<size_t>(c)]);
    route["colors"] = colors;
    route["slots"] = m.route_slots(r);
    route["label"] = m.route_short_label(r);
    routes.append(route);
  }
  return routes;
}

// (height, width) arrays indexed [row, column], row 0 at the bottom as in the map's cells.
py::array_t<uint8_t> cell_array(const maze::Maze& m, bool (maze::Maze::*test)(int, int) const) {
  py::array_t<uint8_t> grid({m.height(), m.width()});
  auto g = grid.mutable_unchecked<2>();
  for (int j = 0; j < m.height(); ++j) {
    for (int i = 0; i < m.width(); ++i) g(j, i) = (m.*test)(i, j) ? 1 : 0;
  }
  return grid;
}

py::array_t<int8_t> door_color_array(const maze::Maze& m) {
  py::array_t<int8_t> grid({m.height(), m.width()});
  auto g = grid.mutable_unchecked<2>();
  for (int j = 0; j < m.height(); ++j) {
    for (int i = 0; i < m.width(); ++i) g(j, i) = static_cast<int8_t>(m.door_color_at(i, j));
  }
  return grid;
}

maze::Action action_argument(const py::handle& value) {
  // Fast paths: a tuple or list of two Python floats/ints.
  if (PyTuple_Check(value.ptr()) || PyList_Check(value.ptr())) {
    PyObject* seq = value.ptr();
    const bool tuple = PyTuple_Check(seq);
    const Py_ssize_t n = tuple ? PyTuple_GET_SIZE(seq) : PyList_GET_SIZE(seq);
    if (n == 2) {
      PyObject* a = tuple ? PyTuple_GET_ITEM(seq, 0) : PyList_GET_ITEM(seq, 0);
      PyObject* b = tuple ? PyTuple_GET_ITEM(seq, 1) : PyList_GET_ITEM(seq, 1);
      const double ax = PyFloat_AsDouble(a), ay = PyFloat_AsDouble(b);
      if (!PyErr_Occurred() && std::isfinite(ax) && std::isfinite(ay)) {
        return {static_cast<float>(ax), static_cast<float>(ay)};
      }
      PyErr_Clear();
    }
  }
  auto array = py::array_t<float, py::array::forcecast>::ensure(value);
  if (!array || array.size() != 2) raise_value_error("an action is 2 numbers (ax, ay), each clipped to [-1, 1]");
  const float ax = array.data()[0], ay = array.data()[1];
  if (!std::isfinite(ax) || !std::isfinite(ay)) raise_value_error("an action's numbers must be finite");
  return {ax, ay};
}

// The index of the first NaN or infinity among n floats, or -1: one
// vectorisable pass over the bits (all exponent bits set), then a search only
// when there is one.
py::ssize_t first_non_finite(const float* a, py::ssize_t n) {
  uint32_t any = 0;
  for (py::ssize_t i = 0; i < n; ++i) {
    uint32_t bits;
    std::memcpy(&bits, a + i, sizeof bits);
    any |= static_cast<uint32_t>((bits & 0x7f800000u) == 0x7f800000u);
  }
  if (!any) return -1;
  for (py::ssize_t i = 0; i < n; ++i) {
    if (!std::isfinite(a[i])) return i;
  }
  return -1;
}

// The environment: one agent on one map, episodes as `slgp evaluate` draws them.
class Env {
 public:
  Env(maze::Maze maze, std::optional<int> max_steps, uint64_t seed)
      : maze_(std::move(maze)), tracker_(maze_), seed_(seed) {
    max_steps_ = max_steps.value_or(maze_.physics().max_steps);
    if (max_steps_ < 1) raise_value_error(fmt::format("max_steps must be at least 1 (got {})", max_steps_));
    goal_x_ = maze_.goal().x_center();
    goal_y_ = maze_.goal().y_center();
    slots_.assign(static_cast<size_t>(maze_.wall_count()), -1);
  }

  py::tuple reset(std::optional<uint64_t> seed, const py::object& options) {
    if (seed) {
      seed_ = *seed;
      episode_ = 0;
    }
    const planner::EpisodeSpec spec = planner::random_goal_episode(seed_, episode_++, maze_);
    state_ = spec.start;
    goal_x_ = spec.goal_x;
    goal_y_ = spec.goal_y;
    if (!options.is_none()) apply_options(options);
    tracker_.reset();
    steps_ = 0;
    started_ = true;
    ended_ = false;
    last_collision_ = false;
    last_unsafe_ = maze_.position_is_wall_adjacent(state_.x, state_.y);
    doors_ = py::none();
    goal_ = py::make_tuple(goal_x_, goal_y_);
    return py::make_tuple(observation(), info());
  }

  py::tuple step(const py::handle& action_value) {
    const maze::Action action = action_argument(action_value);
    require_running();
    const maze::State previous = state_;
    const maze::StepResult r = maze_.step(state_, action);
    state_ = r.next;
    tracker_.observe(previous, state_);
    ++steps_;
    last_collision_ = r.collision;
    last_unsafe_ = !r.safe;
    const bool terminated = maze_.reached_goal(state_, goal_x_, goal_y_);
    const bool truncated = !terminated && steps_ >= max_steps_;
    ended_ = terminated || truncated;
    if (previous_route_slots_changed()) doors_ = py::none();
    return py::make_tuple(observation(), terminated ? 1.0 : 0.0, terminated, truncated, info());
  }

  // Steps through actions (T, 2) until the episode ends; arrays of the steps taken.
  py::dict step_many(const py::array_t<float, py::array::c_style | py::array::forcecast>& actions) {
    if (actions.ndim() != 2 || actions.shape(1) != 2) raise_value_error("step_many takes actions of shape (T, 2)");
    require_running();
    const py::ssize_t t_max = actions.shape(0);
    py::array_t<float> obs({t_max, py::ssize_t{4}});
    py::array_t<float> reward(t_max);
    py::array_t<bool> collision(t_max), unsafe(t_max);
    Record record{obs.mutable_data(), reward.mutable_data(), collision.mutable_data(), unsafe.mutable_data()};
    py::ssize_t done = 0;
    {
      py::gil_scoped_release release;
      done = run_steps<true>(actions.data(), t_max, record);
    }
    if (done < 0) raise_value_error(fmt::format("action {} has a number that is not finite (nothing was stepped)", -done - 1));
    if (previous_route_slots_changed()) doors_ = py::none();
    py::dict out;
    const auto taken = [&](const py::array& a) -> py::object {
      return done == t_max ? py::object(a) : py::object(a[py::slice(0, done, 1)]);  // no view when every step ran
    };
    out["obs"] = taken(obs);
    out["reward"] = taken(reward);
    out["collision"] = taken(collision);
    out["unsafe"] = taken(unsafe);
    out["terminated"] = last_terminated_;  // only the last step taken can end the episode
    out["truncated"] = last_truncated_;
    out["info"] = info();
    return out;
  }

  py::array_t<float> observation() const {
    py::array_t<float> obs(4);
    float* o = obs.mutable_data();
    o[0] = state_.x;
    o[1] = state_.y;
    o[2] = state_.vx;
    o[3] = state_.vy;
    return obs;
  }

  py::dict info() {
    if (doors_.is_none()) {
      py::tuple doors(maze_.wall_count());
      for (int w = 0; w < maze_.wall_count(); ++w) doors[static_cast<size_t>(w)] = tracker_.last_slot(w);
      doors_ = doors;
      route_ = tracker_.route();
      for (int w = 0; w < maze_.wall_count(); ++w) slots_[static_cast<size_t>(w)] = tracker_.last_slot(w);
    }
    py::dict d;
    d["goal"] = goal_;
    d["unsafe"] = last_unsafe_;
    d["collision"] = last_collision_;
    d["doors"] = doors_;
    d["route"] = route_;
    d["steps"] = steps_;
    return d;
  }

  // step_many's steps in C++ alone, nothing recorded: the env advances as
  // step_many advances it (bench/bench_python.py's reference). (seconds, steps).
  std::pair<double, int64_t> native_steps(const py::array_t<float, py::array::c_style | py::array::forcecast>& actions) {
    if (actions.ndim() != 2 || actions.shape(1) != 2) raise_value_error("actions must have shape (T, 2)");
    require_running();
    py::gil_scoped_release release;
    const auto t0 = std::chrono::steady_clock::now();
    Record none{};
    const py::ssize_t done = run_steps<false>(actions.data(), actions.shape(0), none);
    return {std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), done};
  }

  const maze::Maze& maze() const { return maze_; }
  maze::State state() const { return state_; }
  std::pair<float, float> goal() const { return {goal_x_, goal_y_}; }
  int steps() const { return steps_; }
  int max_steps() const { return max_steps_; }
  bool ended() const { return ended_; }

 private:
  // Where step_many writes each step (row i of each array).
  struct Record {
    float* obs = nullptr;
    float* reward = nullptr;
    bool* collision = nullptr;
    bool* unsafe = nullptr;
  };

  // Up to n steps of actions a (n, 2) until the episode ends, each recorded
  // when kRecord; the steps taken, or -(i + 1) when action i is not finite
  // (the episode then is as the call found it). Actions are checked a block
  // at a time just before they are stepped, so a batch the episode ends
  // early in is not read to its end. The state lives in locals while
  // stepping (the output stores could otherwise alias it).
  template <bool kRecord>
  py::ssize_t run_steps(const float* a, py::ssize_t n, const Record& out) {
    constexpr py::ssize_t kBlock = 1024;
    const Snapshot before = snapshot();
    maze::State s = state_;
    int steps = steps_;
    bool ended = false, reached = false, out_of_time = false, collision = false, unsafe = false;
    py::ssize_t done = 0;
    while (done < n && !ended) {
      const py::ssize_t block_end = std::min(n, done + kBlock);
      if (const py::ssize_t bad = first_non_finite(a + 2 * done, 2 * (block_end - done)); bad >= 0) {
        restore(before);
        return -(done + bad / 2) - 1;
      }
      for (; done < block_end && !ended; ++done) {
        const maze::State previous = s;
        const maze::StepResult r = maze_.step(s, {a[2 * done], a[2 * done + 1]});
        s = r.next;
        tracker_.observe(previous, s);
        ++steps;
        reached = maze_.reached_goal(s, goal_x_, goal_y_);
        out_of_time = !reached && steps >= max_steps_;
        ended = reached || out_of_time;
        collision = r.collision;
        unsafe = !r.safe;
        if constexpr (kRecord) {
          float* o = out.obs + 4 * done;
          o[0] = s.x, o[1] = s.y, o[2] = s.vx, o[3] = s.vy;
          out.reward[done] = reached ? 1.0f : 0.0f;
          out.collision[done] = collision;
          out.unsafe[done] = unsafe;
        }
      }
    }
    state_ = s;
    steps_ = steps;
    ended_ = ended;
    if (done > 0) {
      last_collision_ = collision, last_unsafe_ = unsafe;
      last_terminated_ = reached, last_truncated_ = out_of_time;
    }
    return done;
  }

  // What stepping changes, to put an episode back as it was.
  struct Snapshot {
    maze::State state;
    maze::RouteTracker tracker;
    int steps;
    bool ended, collision, unsafe;
  };
  Snapshot snapshot() const { return {state_, tracker_, steps_, ended_, last_collision_, last_unsafe_}; }
  void restore(const Snapshot& s) {
    state_ = s.state;
    tracker_ = s.tracker;
    steps_ = s.steps;
    ended_ = s.ended;
    last_collision_ = s.collision;
    last_unsafe_ = s.unsafe;
  }

  void require_running() const {
    if (!started_) throw Error("call reset() before step(): the episode has not started");
    if (ended_) throw Error("the episode has ended (terminated or truncated): call reset() to start another");
  }

  bool previous_route_slots_changed() {
    for (int w = 0; w < maze_.wall_count(); ++w) {
      if (slots_[static_cast<size_t>(w)] != tracker_.last_slot(w)) return true;
    }
    return false;
  }

  void apply_options(const py::object& options) {
    if (!py::isinstance<py::dict>(options)) raise_value_error("options must be a dict (keys 'start', 'goal')");
    for (const auto& [key, value] : options.cast<py::dict>()) {
      const std::string name = py::str(key);
      if (name == "start") {
        state_ = state_argument(value, "options['start']");
        check_state(maze_, state_, "options['start']");
      } else if (name == "goal") {
        std::tie(goal_x_, goal_y_) = goal_argument(maze_, value);
      } else {
        raise_value_error(fmt::format("unknown reset option '{}' (known: 'start', 'goal')", name));
      }
    }
  }

  maze::Maze maze_;
  maze::RouteTracker tracker_;
  uint64_t seed_ = 0;
  int episode_ = 0;
  maze::State state_;
  float goal_x_ = 0, goal_y_ = 0;
  int steps_ = 0, max_steps_ = 800;
  bool started_ = false, ended_ = false;
  bool last_collision_ = false, last_unsafe_ = false;
  bool last_terminated_ = false, last_truncated_ = false;  // step_many: whether its last step ended the episode
  int route_ = -1;
  std::vector<int> slots_;
  py::object goal_ = py::none(), doors_ = py::none();
};

}  // namespace

void bind_maze(py::module_& m) {
  py::class_<maze::Maze>(m, "Maze", "A map (docs/MAPS.md) and its simulator: grid, walls and coloured doors, regions.")
      .def_static(
          "load",
          [](const py::object& path) {
            const std::string p = py::str(py::module_::import("os").attr("fspath")(path));
            require_path(p, "map file");
            return maze::Maze::load(p);
          },
          py::arg("path"), "Reads a map file; a malformed map raises slgp.Error naming the line.")
      .def_static("bundled", [](const std::string& name) { return maze::Maze::load(bundled_map_path(name)); },
                  py::arg("name") = "colordoor", "A bundled map: colordoor, three-walls, four-doors.")
      .def_static("parse", &maze::Maze::parse, py::arg("text"), py::arg("source") = "<string>",
                  "Parses a map from its text.")
      .def_property_readonly("name", &maze::Maze::name)
      .def_property_readonly("hash", &maze::Maze::hash)
      .def_property_readonly("text", &maze::Maze::text)
      .def_property_readonly("width", &maze::Maze::width)
      .def_property_readonly("height", &maze::Maze::height)
      .def_property_readonly("palette", &maze::Maze::palette)
      .def_property_readonly("walls", &walls_list, "Each wall bottom first: name, row, doors (slot, color, columns).")
      .def_property_readonly("routes", &routes_list, "Every route: id, door colours bottom wall first, slots, label.")
      .def_property_readonly("route_count", &maze::Maze::route_count)
      .def_property_readonly("start", [](const maze::Maze& x) { return region_dict(x.start()); })
      .def_property_readonly("goal", [](const maze::Maze& x) { return region_dict(x.goal()); })
      .def_property_readonly("physics",
                             [](const maze::Maze& x) {
                               const maze::Physics& p = x.physics();
                               py::dict d;
                               d["dt"] = p.dt;
                               d["damping"] = p.damping;
                               d["action_gain"] = p.action_gain;
                               d["radius"] = p.radius;
                               d["success_radius"] = p.success_radius;
                               d["max_steps"] = p.max_steps;
                               d["top_speed"] = x.top_speed();
                               return d;
                             })
      .def_property_readonly("grid", [](const maze::Maze& x) { return cell_array(x, &maze::Maze::is_wall_cell); },
                             "(height, width) uint8, 1 where a wall cell is; index [row, column], row 0 at the bottom.")
      .def_property_readonly("wall_adjacent",
                             [](const maze::Maze& x) { return cell_array(x, &maze::Maze::is_wall_adjacent_cell); },
                             "(height, width) uint8, 1 for free cells next to a wall (unsafe to end a step in).")
      .def_property_readonly("door_colors", &door_color_array,
                             "(height, width) int8: the palette index of each door cell, -1 elsewhere.")
      .def("region_at", &maze::Maze::region_at, py::arg("column"), py::arg("row"))
      .def("route_colors", [](const maze::Maze& x, int route) {
             if (route < 0 || route >= x.route_count()) raise_value_error(fmt::format("route must be 0 to {}", x.route_count() - 1));
             return x.route_colors_text(route);
           }, py::arg("route"))
      .def("position_problem", &maze::Maze::position_problem, py::arg("x"), py::arg("y"),
           "Why (x, y) is no place for the agent, or None.")
      .def("safe_corridors", [](const maze::Maze& x) { return corridor_report(x).unsafe_cells; },
           "Per route: the fewest wall-adjacent cells a path must cross (0: a fully safe corridor; -1: none).")
      .def("step",
           [](const maze::Maze& x, const py::handle& state, const py::handle& action) {
             const maze::State s = state_argument(state, "state");
             check_state(x, s, "state");
             const maze::StepResult r = x.step(s, action_argument(action));
             py::array_t<float> next(4);
             float* o = next.mutable_data();
             o[0] = r.next.x, o[1] = r.next.y, o[2] = r.next.vx, o[3] = r.next.vy;
             return py::make_tuple(next, r.collision, r.safe);
           },
           py::arg("state"), py::arg("action"), "One simulator step: (next state, collision, safe).")
      .def("__repr__", [](const maze::Maze& x) {
        return fmt::format("<slgp.Maze '{}' {}x{}, {} walls, {} routes>", x.name(), x.width(), x.height(), x.wall_count(),
                           x.route_count());
      });

  m.def(
      "maps_generate",
      [](uint64_t seed, int count, int min_walls, int max_walls, int min_doors, int max_doors, int min_size,
         int max_size, float pillar_density) {
        if (count < 1 || count > 100000) raise_value_error(fmt::format("count must be 1 to 100000 (got {})", count));
        maze::GeneratorConfig config;
        config.min_walls = min_walls, config.max_walls = max_walls;
        config.min_doors = min_doors, config.max_doors = max_doors;
        config.min_size = min_size, config.max_size = max_size;
        config.pillar_density = pillar_density;
        if (const auto problem = maze::generator_config_problem(config)) raise_value_error(*problem);
        std::vector<maze::Maze> mazes;
        {
          py::gil_scoped_release release;
          for (int i = 0; i < count; ++i) mazes.push_back(maze::generate_map(config, seed, i).maze);
        }
        return mazes;
      },
      py::arg("seed") = 0, py::arg("count") = 1, py::arg("min_walls") = 1, py::arg("max_walls") = 4,
      py::arg("min_doors") = 2, py::arg("max_doors") = 4, py::arg("min_size") = 13, py::arg("max_size") = 31,
      py::arg("pillar_density") = 1.0f,
      "Random valid maps, as `slgp maps generate` makes them (map I of a seed is always the same).");
}

void bind_env(py::module_& m) {
  py::class_<Env>(m, "Env", R"(The simulator as a Gymnasium-style environment (no Gymnasium needed).

Episodes are drawn as `slgp evaluate` draws them: reset k after reset(seed=S) has
episode k's start and goal. obs is float32 (x, y, vx, vy); the reward is 1 on
reaching the goal, else 0; info has the goal, whether the step was unsafe or
collided, the door crossed last at each wall (-1: none yet) and the route (-1
until every wall is crossed).)")
      .def(py::init([](const py::object& maze, std::optional<int> max_steps, uint64_t seed) {
             return std::make_unique<Env>(maze_argument(maze), max_steps, seed);
           }),
           py::arg("maze") = py::none(), py::arg("max_steps") = py::none(), py::arg("seed") = 0)
      .def("reset", &Env::reset, py::arg("seed") = py::none(), py::arg("options") = py::none(),
           "Starts an episode: (obs, info). options: {'start': (x, y[, vx, vy]), 'goal': (x, y)}.")
      .def("step", &Env::step, py::arg("action"), "(obs, reward, terminated, truncated, info)")
      .def("step_many", &Env::step_many, py::arg("actions"),
           "Steps through actions (T, 2) until the episode ends: a dict of the arrays obs (n, 4), reward, collision "
           "and unsafe (n,) over the n steps taken, terminated and truncated (whether the last step ended the "
           "episode), and the last step's info. A non-finite action raises ValueError and steps nothing.")
      .def("_native_steps", &Env::native_steps, py::arg("actions"))
      .def_property_readonly("maze", &Env::maze)
      .def_property_readonly("state", [](const Env& e) {
        const maze::State s = e.state();
        return py::make_tuple(s.x, s.y, s.vx, s.vy);
      })
      .def_property_readonly("goal", &Env::goal)
      .def_property_readonly("steps", &Env::steps)
      .def_property_readonly("max_steps", &Env::max_steps)
      .def_property_readonly("ended", &Env::ended)
      .def_property_readonly("observation_bounds",
                             [](const Env& e) {
                               const float v = e.maze().top_speed();
                               return py::make_tuple(py::make_tuple(0.0f, 0.0f, -v, -v),
                                                     py::make_tuple(float(e.maze().width()), float(e.maze().height()), v, v));
                             })
      .def_property_readonly("action_bounds", [](const Env&) { return py::make_tuple(-1.0f, 1.0f); });
}

}  // namespace slgp::python
