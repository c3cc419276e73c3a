// slgp.Planner (a method of the registry on a slgp.Models: its parameter
// table as a dict-like view, an instruction, one MPC planning call act(), the
// explicit begin()/iterate() steps with numpy views of each iteration, whole
// episodes), slgp.match and the aligners they share (docs/PYTHON.md). Every
// planning call runs with the GIL released and stops on Ctrl-C.
#include <chrono>
#include <map>

#include <fmt/format.h>
#include <pybind11/stl.h>

#include "binding.h"
#include "lang_options.h"
#include "resource_budget.h"
#include "slgp/engine/error.h"
#include "slgp/engine/language/aligner.h"
#include "slgp/engine/planner/episode.h"
#include "slgp/engine/planner/planner.h"

namespace slgp::python {

namespace {

constexpr Eigen::Index kStateRows = 4;

// Aligners by checkpoint path, loaded once; match() is not thread-safe, so each has a mutex.
struct SharedAligner {
  language::Aligner aligner;
  std::mutex mutex;
};

std::shared_ptr<SharedAligner> aligner_for(const std::string& run_dir, const maze::Maze& maze) {
  static std::mutex cache_mutex;
  static std::map<std::string, std::shared_ptr<SharedAligner>> cache;
  // Finds (or trains on a map's first use, seconds) the aligner as the CLI does.
  const std::string path = app::LanguageOptions{}.aligner_path(run_dir, maze);
  const std::string key = fmt::format("{}|{:x}", path, maze.hash());
  std::lock_guard lock(cache_mutex);
  auto& entry = cache[key];
  if (!entry) {
    entry = std::make_shared<SharedAligner>();
    entry->aligner = language::Aligner::load_file(path, maze);
  }
  return entry;
}

// A match and the map it was made on (for its JSON).
struct PyMatch {
  language::Match match;
  maze::Maze maze;
};

language::ReadingContext reading_context(const maze::Maze& maze, const py::object& position, const py::object& goal) {
  language::ReadingContext context;
  if (!position.is_none()) {
    const maze::State s = state_argument(position, "position");
    if (const auto problem = maze.position_problem(s.x, s.y)) raise_value_error(fmt::format("position: {}", *problem));
    context = language::reading_context_at(maze, s.x, s.y);
  }
  if (!goal.is_none()) std::tie(context.goal_x, context.goal_y) = goal_argument(maze, goal);
  return context;
}

PyMatch match_text(const std::string& text, const std::string& run_dir, const maze::Maze& maze,
                   const language::ReadingContext& context) {
  PyMatch m{{}, maze};
  py::gil_scoped_release release;
  const auto shared = aligner_for(run_dir, maze);
  std::lock_guard lock(shared->mutex);
  m.match = shared->aligner.match(text, context);
  return m;
}

// One iteration's report and the best plan after it, owned by the Python object.
struct ReportSnapshot {
  planner::IterationReport report;
  planner::Plan best;
};

py::ssize_t horizon_of(const ReportSnapshot& s) { return s.report.rollouts.rows() / kStateRows - 1; }

// Positions (N, H, 2) of the predicted states after each step, a view of the rollouts.
py::array samples_of(const py::object& self) {
  const auto& s = self.cast<const ReportSnapshot&>();
  const py::ssize_t h = horizon_of(s), n = std::min<py::ssize_t>(s.report.samples, s.report.rollouts.cols());
  const py::ssize_t f = sizeof(float);
  return array_view(s.report.rollouts.data() + kStateRows, {n, h, 2}, {s.report.rollouts.rows() * f, kStateRows * f, f},
                    self);
}

py::array states_of(const py::object& self) {
  const auto& s = self.cast<const ReportSnapshot&>();
  const py::ssize_t h = horizon_of(s), n = std::min<py::ssize_t>(s.report.samples, s.report.rollouts.cols());
  const py::ssize_t f = sizeof(float);
  return array_view(s.report.rollouts.data(), {n, h + 1, kStateRows}, {s.report.rollouts.rows() * f, kStateRows * f, f},
                    self);
}

py::array elites_of(const ReportSnapshot& s) {
  const py::ssize_t h = horizon_of(s);
  py::array_t<float> out({static_cast<py::ssize_t>(s.report.elite_indices.size()), h, py::ssize_t{2}});
  auto o = out.mutable_unchecked<3>();
  for (size_t k = 0; k < s.report.elite_indices.size(); ++k) {
    const int i = s.report.elite_indices[k];
    for (py::ssize_t t = 0; t < h; ++t) {
      o(k, t, 0) = s.report.rollouts(kStateRows * (t + 1), i);
      o(k, t, 1) = s.report.rollouts(kStateRows * (t + 1) + 1, i);
    }
  }
  return out;
}

py::array elite_mean_of(const ReportSnapshot& s) {
  const py::ssize_t h = horizon_of(s);
  py::array_t<float> out({h, py::ssize_t{2}});
  auto o = out.mutable_unchecked<2>();
  for (py::ssize_t t = 0; t < h; ++t) o(t, 0) = o(t, 1) = 0;
  const auto& idx = s.report.elite_indices;
  for (int i : idx) {
    for (py::ssize_t t = 0; t < h; ++t) {
      o(t, 0) += s.report.rollouts(kStateRows * (t + 1), i);
      o(t, 1) += s.report.rollouts(kStateRows * (t + 1) + 1, i);
    }
  }
  const float k = idx.empty() ? 1.0f : static_cast<float>(idx.size());
  for (py::ssize_t t = 0; t < h; ++t) o(t, 0) /= k, o(t, 1) /= k;
  return out;
}

py::object best_of(const py::object& self) {
  const auto& s = self.cast<const ReportSnapshot&>();
  if (!s.best.valid) return py::none();
  const py::ssize_t h = s.best.states.cols() - 1;
  const py::ssize_t f = sizeof(float);
  return array_view(s.best.states.data() + kStateRows, {h, 2}, {kStateRows * f, f}, self);
}

py::array vector_of(const py::object& self, const std::vector<float> planner::IterationReport::*field) {
  const auto& v = self.cast<const ReportSnapshot&>().report.*field;
  return array_view(v.data(), {static_cast<py::ssize_t>(v.size())}, {sizeof(float)}, self);
}

// The sampling distribution (H, d) before or after the update.
py::array distribution_of(const py::object& self, const nn::Matrix planner::IterationReport::*field) {
  const auto& s = self.cast<const ReportSnapshot&>();
  const nn::Matrix& m = s.report.*field;
  const py::ssize_t d = std::max(1, s.report.control_dim);
  return array_view(m.data(), {m.rows() / d, d}, {d * static_cast<py::ssize_t>(sizeof(float)), sizeof(float)}, self);
}

struct PyPlanner {
  std::unique_ptr<planner::Planner> planner;
  std::shared_ptr<ModelsHolder> models;  // null for the simulator planners without models
  std::string run_dir;
  Rng rng;
  uint64_t seed = 0;
  std::optional<PyMatch> match;
  bool begun = false;
  std::mutex mutex;  // one planning call at a time

  const maze::Maze& maze() const { return planner->maze(); }
  bool following() const {
    return match && match->match.accepted && match->match.lateral_targets &&
           planner::method_uses_language(planner->name());
  }
  planner::PlanningProblem problem(const py::handle& obs, const py::handle& goal) const {
    const maze::State s = state_argument(obs, "obs");
    check_state(maze(), s, "obs");
    const auto [gx, gy] = goal_argument(maze(), goal);
    planner::PlanningProblem p{s, gx, gy, std::nullopt};
    if (following()) p.lateral_targets = match->match.lateral_targets;
    return p;
  }
};

using PlannerPtr = std::shared_ptr<PyPlanner>;

// The planner's parameter table as a mapping: values typed, bad ones ValueError.
struct ParamsView {
  PlannerPtr owner;
  planner::ParamTable& table() const { return owner->planner->params(); }
};

py::object param_value(const planner::ParamEntry& e) {
  return std::visit(
      [](auto* field) -> py::object {
        using T = std::remove_pointer_t<decltype(field)>;
        if constexpr (std::is_same_v<T, planner::EliteMode>) return py::str(planner::elite_mode_name(*field));
        else if constexpr (std::is_same_v<T, planner::Precision>) return py::str(planner::precision_name(*field));
        else return py::cast(*field);
      },
      e.field);
}

std::string param_text(const std::string& name, const py::handle& value) {
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(value) || py::isinstance<py::float_>(value) || py::isinstance<py::str>(value)) {
    return py::str(value);
  }
  raise_value_error(fmt::format("parameter {}: a value is a number, a bool or a string", name));
}

// Sets every (name, value), then checks the combination and the memory it
// needs; a refusal (ValueError) leaves every parameter as it was.
void set_params(const ParamsView& v, const std::vector<std::pair<std::string, py::object>>& values) {
  std::vector<std::pair<std::string, std::string>> texts;
  for (const auto& [name, value] : values) texts.emplace_back(name, param_text(name, value));
  auto lock = lock_releasing_gil(v.owner->mutex);
  planner::ParamTable& table = v.table();
  // Every field's value before, exactly (the table's text form rounds floats).
  using Value = std::variant<float, int, bool, planner::EliteMode, planner::Precision>;
  std::vector<Value> before;
  for (const planner::ParamEntry& e : table.entries()) before.push_back(std::visit([](auto* f) { return Value(*f); }, e.field));
  try {
    for (const auto& [name, text] : texts) table.set(name, text);
    v.owner->planner->validate();
    app::check_planner_memory(*v.owner->planner, 1, "the planner's parameters");
  } catch (const Error& e) {
    for (size_t i = 0; i < before.size(); ++i) {
      std::visit([&](auto* f) { *f = std::get<std::remove_pointer_t<decltype(f)>>(before[i]); }, table.entries()[i].field);
    }
    throw py::value_error(e.what());
  }
  v.owner->begun = false;
}

void set_param(const ParamsView& v, const std::string& name, const py::object& value) { set_params(v, {{name, value}}); }

PlannerPtr make(const std::string& method, const py::object& models, uint64_t seed, const py::object& map) {
  auto p = std::make_shared<PyPlanner>();
  const planner::MethodTraits& traits = [&]() -> const planner::MethodTraits& {
    try {
      return planner::method_traits(method);
    } catch (const Error& e) {
      throw py::value_error(e.what());
    }
  }();
  if (!models.is_none()) {
    if (!py::isinstance<ModelsHolder>(models)) raise_value_error("models must be a slgp.Models (or None: the map's bundled models)");
    p->models = models.cast<std::shared_ptr<ModelsHolder>>();
    if (!map.is_none()) raise_value_error("give the models or a map, not both (the models know their map)");
    auto lock = lock_releasing_gil(p->models->mutex);
    p->planner = planner::make_planner(method, p->models->models);
  } else if (traits.kind == planner::MethodKind::kSimulator) {
    p->planner = planner::make_planner(method, planner::simulator_planning_models(maze_argument(map)));
  } else {
    p->models = py::module_::import("slgp._slgp").attr("Models").attr("bundled")(map).cast<std::shared_ptr<ModelsHolder>>();
    p->planner = planner::make_planner(method, p->models->models);
  }
  if (p->models) p->run_dir = p->models->run_dir;
  p->seed = seed;
  p->rng = Rng(seed);
  p->planner->set_cancel_token(&python_cancel_token());
  return p;
}

py::array_t<float> act(const PlannerPtr& p, const py::handle& obs, const py::handle& goal) {
  const planner::PlanningProblem problem = p->problem(obs, goal);
  const maze::Action a = without_gil([&] {
    std::lock_guard lock(p->mutex);
    p->planner->validate();
    p->planner->plan(problem, p->rng);
    p->begun = true;
    return p->planner->first_action(problem.state);
  });
  py::array_t<float> out(2);
  out.mutable_data()[0] = a.ax;
  out.mutable_data()[1] = a.ay;
  return out;
}

std::shared_ptr<ReportSnapshot> iterate(const PlannerPtr& p) {
  if (!p->begun) throw Error("call begin(obs, goal) before iterate(): no planning call is open");
  return without_gil([&] {
    std::lock_guard lock(p->mutex);
    auto s = std::make_shared<ReportSnapshot>();
    s->report = p->planner->iterate(p->rng);
    s->best = p->planner->best();
    return s;
  });
}

py::dict episode(const PlannerPtr& p, uint64_t seed, int index, const py::object& start, const py::object& goal,
                 std::optional<int> max_steps) {
  if (index < 0) raise_value_error("index must be at least 0");
  planner::EpisodeSpec spec = planner::random_goal_episode(seed, index, p->maze());
  if (!start.is_none()) {
    spec.start = state_argument(start, "start");
    check_state(p->maze(), spec.start, "start");
  }
  if (!goal.is_none()) std::tie(spec.goal_x, spec.goal_y) = goal_argument(p->maze(), goal);
  if (p->following()) {
    spec.lateral_targets = p->match->match.lateral_targets;
    if (p->match->match.routes.size() == 1) spec.instructed_route = p->match->match.routes[0];
  }
  if (max_steps && *max_steps < 1) raise_value_error("max_steps must be at least 1");
  const planner::EpisodeResult r = without_gil([&] {
    std::lock_guard lock(p->mutex);
    Rng rng = Rng::stream(seed, static_cast<uint64_t>(index));  // episode `index` of `slgp evaluate --seed S`
    p->planner->validate();
    const auto start_time = std::chrono::steady_clock::now();
    planner::EpisodeResult result =
        planner::run_episode(*p->planner, spec, rng, max_steps.value_or(-1), {}, &python_cancel_token());
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
    p->begun = false;
    return result;
  });
  py::dict out = to_python(planner::to_json(r, false)).cast<py::dict>();
  py::array_t<float> path({static_cast<py::ssize_t>(r.path.size()), py::ssize_t{4}});
  auto w = path.mutable_unchecked<2>();
  for (size_t t = 0; t < r.path.size(); ++t) {
    w(t, 0) = r.path[t].x, w(t, 1) = r.path[t].y, w(t, 2) = r.path[t].vx, w(t, 3) = r.path[t].vy;
  }
  out["path"] = path;
  out["goal"] = py::make_tuple(spec.goal_x, spec.goal_y);
  return out;
}

// C++ alone: `repeats` planning calls as act() makes them, for the binding's overhead (bench/python).
double native_act_seconds(const PlannerPtr& p, const py::handle& obs, const py::handle& goal, int repeats) {
  const planner::PlanningProblem problem = p->problem(obs, goal);
  return without_gil([&] {
    std::lock_guard lock(p->mutex);
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < repeats; ++i) {
      p->planner->plan(problem, p->rng);
      (void)p->planner->first_action(problem.state);
    }
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
}

void bind_match(py::module_& m) {
  py::class_<PyMatch>(m, "Match", "An instruction matched to the map's routes (docs/LANGUAGE.md).")
      .def_property_readonly("instruction", [](const PyMatch& x) { return x.match.instruction; })
      .def_property_readonly("accepted", [](const PyMatch& x) { return x.match.accepted; })
      .def_property_readonly("routes", [](const PyMatch& x) { return x.match.routes; },
                             "The routes it allows (one, every route through a door, or a set).")
      .def_property_readonly("reason", [](const PyMatch& x) { return x.match.reason; }, "Why it was rejected ('' when accepted).")
      .def_property_readonly("rejection", [](const PyMatch& x) { return std::string(language::rejection_code(x.match.rejection)); })
      .def_property_readonly("constrained", [](const PyMatch& x) { return x.match.constrained; })
      .def_property_readonly("constraints", [](const PyMatch& x) { return x.match.constraints; })
      .def_property_readonly("chosen_route", [](const PyMatch& x) { return x.match.chosen_route; })
      .def_property_readonly("lateral_targets", [](const PyMatch& x) { return x.match.lateral_targets; },
                             "The door x per wall the planner aims at (NaN: any door), or None.")
      .def_property_readonly("corrections", [](const PyMatch& x) { return x.match.analysis.corrections; })
      .def("describe", [](const PyMatch& x) {
        return x.match.accepted ? language::describe_matched_routes(x.match, x.maze)
                                : fmt::format("rejected ({}): {}", language::rejection_code(x.match.rejection), x.match.reason);
      })
      .def("to_dict", [](const PyMatch& x) { return to_python(language::to_json(x.match, x.maze)); },
           "The JSON `slgp match --json` prints.")
      .def("__bool__", [](const PyMatch& x) { return x.match.accepted; })
      .def("__repr__", [](const PyMatch& x) {
        return fmt::format("<slgp.Match {} {}>", x.match.accepted ? "accepted" : "rejected",
                           x.match.accepted ? fmt::format("routes {}", fmt::join(x.match.routes, ",")) : x.match.reason);
      });

  m.def(
      "match",
      [](const std::string& text, const py::object& map, const py::object& run_dir, const py::object& position,
         const py::object& goal) {
        const maze::Maze maze = maze_argument(map);
        std::string run;
        if (!run_dir.is_none()) {
          run = py::str(py::module_::import("os").attr("fspath")(run_dir));
          require_path(run, "run folder");
        }
        return match_text(text, run, maze, reading_context(maze, position, goal));
      },
      py::arg("text"), py::arg("maze") = py::none(), py::arg("run_dir") = py::none(), py::arg("position") = py::none(),
      py::arg("goal") = py::none(),
      "Matches an instruction on a map (its bundled aligner, a run's, or one trained in seconds on a map's first "
      "use); position and goal place the agent for 'the door nearest to me' and the route a set follows.");
}

void bind_report(py::module_& m) {
  py::class_<ReportSnapshot, std::shared_ptr<ReportSnapshot>>(m, "IterationReport",
                                                              "One CEM iteration: numpy views of its samples and numbers.")
      .def_property_readonly("iteration", [](const ReportSnapshot& s) { return s.report.iteration; })
      .def_property_readonly("samples", &samples_of, "Predicted positions (N, H, 2) after each step, sample by sample.")
      .def_property_readonly("states", &states_of, "Predicted states (N, H + 1, 4), the start first.")
      .def_property_readonly("elites", &elites_of, "The elites' predicted positions (K, H, 2).")
      .def_property_readonly("elite_indices", [](const ReportSnapshot& s) { return s.report.elite_indices; })
      .def_property_readonly("elite_mean", &elite_mean_of, "The mean of the elites' positions (H, 2).")
      .def_property_readonly("best", &best_of, "The best plan's predicted positions (H, 2), or None.")
      .def_property_readonly("costs", [](const py::object& self) { return vector_of(self, &planner::IterationReport::cost); })
      .def_property_readonly("goal_costs", [](const py::object& self) { return vector_of(self, &planner::IterationReport::goal_cost); })
      .def_property_readonly("safety_costs", [](const py::object& self) { return vector_of(self, &planner::IterationReport::safety_cost); })
      .def_property_readonly("min_safety", [](const py::object& self) { return vector_of(self, &planner::IterationReport::min_safety); },
                             "min_t c(ŝ_t, z_t) of each sample.")
      .def_property_readonly("mean", [](const py::object& self) { return distribution_of(self, &planner::IterationReport::mean_after); },
                             "The sampling distribution's mean (H, d) after the update.")
      .def_property_readonly("std", [](const py::object& self) { return distribution_of(self, &planner::IterationReport::std_after); })
      .def_property_readonly("safe_mass", [](const ReportSnapshot& s) { return s.report.safe_mass; })
      .def_property_readonly("feasible", [](const ReportSnapshot& s) { return s.report.feasible; })
      .def_property_readonly("fell_back", [](const ReportSnapshot& s) { return s.report.fell_back; })
      .def_property_readonly("best_cost", [](const ReportSnapshot& s) { return s.report.best_cost; })
      .def_property_readonly("elite_mean_cost", [](const ReportSnapshot& s) { return s.report.elite_mean_cost; })
      .def_property_readonly("threshold", [](const ReportSnapshot& s) { return s.report.threshold; })
      .def_property_readonly("milliseconds", [](const ReportSnapshot& s) { return s.report.milliseconds; })
      .def("__repr__", [](const ReportSnapshot& s) {
        return fmt::format("<slgp.IterationReport {}: safe mass {:.3f}, feasible {}/{}, best {:.4f}>", s.report.iteration,
                           s.report.safe_mass, s.report.feasible, s.report.samples, s.report.best_cost);
      });

}

void bind_params(py::module_& m) {
  py::class_<ParamsView>(m, "Params", "A planner's parameters: params['samples'] = 500; bad values raise ValueError.")
      .def("__getitem__",
           [](const ParamsView& v, const std::string& name) {
             const planner::ParamEntry* e = v.table().find(name);
             if (!e) throw py::key_error(fmt::format("no parameter '{}'; known: {}", name, fmt::join(v.table().names(), ", ")));
             return param_value(*e);
           })
      .def("__setitem__", &set_param)
      .def("__contains__", [](const ParamsView& v, const std::string& name) { return v.table().find(name) != nullptr; })
      .def("__len__", [](const ParamsView& v) { return v.table().entries().size(); })
      .def("__iter__", [](const ParamsView& v) { return py::iter(py::cast(v.table().names())); })
      .def("keys", [](const ParamsView& v) { return v.table().names(); })
      .def("items",
           [](const ParamsView& v) {
             py::list items;
             for (const auto& e : v.table().entries()) items.append(py::make_tuple(e.name, param_value(e)));
             return items;
           })
      .def("to_dict",
           [](const ParamsView& v) {
             py::dict d;
             for (const auto& e : v.table().entries()) d[py::str(e.name)] = param_value(e);
             return d;
           })
      .def("update",
           [](const ParamsView& v, const py::dict& values) {
             std::vector<std::pair<std::string, py::object>> items;
             for (const auto& [k, value] : values) items.emplace_back(py::str(k), py::reinterpret_borrow<py::object>(value));
             set_params(v, items);
           },
           "Sets several parameters at once, checked together (samples and elites in any order).")
      .def("help", [](const ParamsView& v, const std::string& name) {
        const planner::ParamEntry* e = v.table().find(name);
        if (!e) throw py::key_error(name);
        return e->help;
      })
      .def("describe", [](const ParamsView& v) { return v.table().describe(); })
      .def("__repr__", [](const ParamsView& v) { return fmt::format("<slgp.Params {}>", v.table().to_json().dump()); });

}

}  // namespace

void bind_planner(py::module_& m) {
  bind_match(m);
  bind_report(m);
  bind_params(m);
  py::class_<PyPlanner, PlannerPtr>(m, "Planner", "A planning method of the registry (slgp.methods()) on a Models.")
      .def(py::init(&make), py::arg("method") = "slgp", py::arg("models") = py::none(), py::arg("seed") = 0,
           py::arg("map") = py::none())
      .def_property_readonly("method", [](const PyPlanner& p) { return p.planner->name(); })
      .def_property_readonly("params", [](const PlannerPtr& p) { return ParamsView{p}; })
      .def_property_readonly("maze", [](const PyPlanner& p) { return p.maze(); })
      .def_property_readonly("models", [](const PyPlanner& p) -> py::object {
        return p.models ? py::cast(p.models) : py::object(py::none());
      })
      .def_property_readonly("follows_instructions",
                             [](const PyPlanner& p) { return planner::method_uses_language(p.planner->name()); })
      .def_property_readonly("threshold", [](const PyPlanner& p) {
        const planner::ParamEntry* e = p.planner->params().find("tau");
        return e ? param_value(*e) : py::object(py::none());
      })
      .def(
          "set_instruction",
          [](const PlannerPtr& p, const py::object& text, const py::object& position, const py::object& goal) -> py::object {
            auto lock = lock_releasing_gil(p->mutex);
            p->begun = false;
            if (text.is_none()) {
              p->match.reset();
              return py::none();
            }
            p->match = match_text(py::str(text), p->run_dir, p->maze(), reading_context(p->maze(), position, goal));
            return py::cast(*p->match);
          },
          py::arg("text"), py::arg("position") = py::none(), py::arg("goal") = py::none(),
          "Matches an instruction (None clears it); an accepted one is followed by the *_lang methods. Returns the match.")
      .def_property_readonly("instruction", [](const PyPlanner& p) -> py::object {
        return p.match ? py::cast(p.match->match.instruction) : py::object(py::none());
      })
      .def("act", &act, py::arg("obs"), py::arg("goal") = py::none(),
           "One MPC planning call from obs (x, y, vx, vy): the action (ax, ay) to execute. goal None: the map's goal centre.")
      .def(
          "begin",
          [](const PlannerPtr& p, const py::handle& obs, const py::handle& goal) {
            const planner::PlanningProblem problem = p->problem(obs, goal);
            without_gil([&] {
              std::lock_guard lock(p->mutex);
              p->planner->validate();
              p->planner->begin(problem, p->rng);
              p->begun = true;
              return 0;
            });
          },
          py::arg("obs"), py::arg("goal") = py::none(), "Opens a planning call; iterate() then runs its iterations.")
      .def("iterate", &iterate, "One CEM iteration of the open planning call: its report.")
      .def_property_readonly("iterations_per_plan", [](const PyPlanner& p) { return p.planner->iterations_per_plan(); })
      .def_property_readonly("iterations_done", [](const PyPlanner& p) { return p.planner->iterations_done(); })
      .def("reset", [](PyPlanner& p) {
        auto lock = lock_releasing_gil(p.mutex);
        p.planner->reset_episode();
        p.begun = false;
      }, "Forgets what one planning call hands the next: a new episode starts.")
      .def("episode", &episode, py::arg("seed") = 0, py::arg("index") = 0, py::arg("start") = py::none(),
           py::arg("goal") = py::none(), py::arg("max_steps") = py::none(),
           "A whole MPC episode: episode `index` of `slgp evaluate --seed SEED` (start, goal, random stream) unless "
           "start or goal are given. A dict of its metrics with the path (T + 1, 4).")
      .def("_native_act_seconds", &native_act_seconds, py::arg("obs"), py::arg("goal"), py::arg("repeats"))
      .def("__repr__", [](const PyPlanner& p) {
        return fmt::format("<slgp.Planner {} on '{}'>", p.planner->name(), p.maze().name());
      });

  m.def("methods", &planner::method_names, "The planning methods, in the order of the paper's Table 2.");
  m.def("method_description", [](const std::string& name) {
    try {
      return planner::method_description(name);
    } catch (const Error& e) {
      throw py::value_error(e.what());
    }
  });
}

}  // namespace slgp::python
