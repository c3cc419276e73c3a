// `slgp plan` (one planning call, iteration by iteration), `slgp evaluate`
// (MPC episodes per method: the Table 2 metrics) and `slgp safemass` (safe
// mass per iteration with and without the mixture: the Figure 3 data).
#include <filesystem>
#include <functional>
#include <optional>
#include <memory>
#include <numeric>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "command_flags.h"
#include "explorer/episode_animation.h"
#include "slgp/render/gl_renderer.h"
#include "cli_common.h"
#include "command_runs.h"
#include "commands.h"
#include "lang_options.h"
#include "model_options.h"
#include "resource_budget.h"
#include "run_folder.h"
#include "slgp/engine/calibration/statistics.h"
#include "slgp/engine/error.h"
#include "slgp/engine/language/route_episodes.h"
#include "slgp/engine/planner/cem_planner.h"
#include "slgp/engine/planner/episode.h"
#include "slgp/engine/planner/planner.h"

namespace slgp::app {
namespace {

using json = nlohmann::ordered_json;

void apply_settings(planner::Planner& p, const std::vector<std::string>& settings) {
  for (const std::string& s : settings) p.params().set_assignment(s);
  p.validate();
}

// --state x,y,vx,vy on the maze; empty: the middle of its start region, at rest.
maze::State parse_state(const std::string& text, const maze::Maze& maze) {
  if (text.empty()) return {maze.start().x_center(), maze.start().y_center(), 0.0f, 0.0f};
  const auto v = parse_numbers(text, 4, "--state", "x,y,vx,vy");
  const maze::State state{v[0], v[1], v[2], v[3]};
  if (const auto problem = maze.state_problem(state)) throw Error(fmt::format("--state {} {}", text, *problem));
  return state;
}

// --goal x,y on the maze; empty: the middle of its goal region.
std::array<float, 2> parse_goal(const std::string& text, const maze::Maze& maze) {
  if (text.empty()) return {maze.goal().x_center(), maze.goal().y_center()};
  const auto v = parse_numbers(text, 2, "--goal", "x,y");
  if (const auto problem = maze.position_problem(v[0], v[1])) {
    throw Error(fmt::format("--goal {} {}", text, *problem));
  }
  return {v[0], v[1]};
}

// safemass's default start: two cells below wall A, under the wall segment
// between its last two doors, moving up, so part of the prior is unsafe.
std::string below_wall_segment(const maze::Maze& maze) {
  const maze::Wall& a = maze.walls().front();
  const float x = a.doors.size() > 1 ? 0.5f * (a.doors[a.doors.size() - 2].x_center() + a.doors.back().x_center())
                                     : 0.5f * static_cast<float>(a.doors.front().first_column);
  return fmt::format("{},{},0,1", x, a.row - 2);
}

struct PlanOptions {
  ModelOptions models;
  std::string state, goal, method = "slgp";  // empty: the map's start and goal region centres
  std::vector<std::string> settings;
  uint64_t seed = 0;
  bool json = false, show_params = false;
};

void run_plan(const PlanOptions& o) {
  const planner::PlanningModels models = o.models.load_for({o.method});
  const maze::State state = parse_state(o.state, models.maze);
  const auto goal = parse_goal(o.goal, models.maze);
  auto planner = planner::make_planner(o.method, models);
  apply_settings(*planner, o.settings);
  check_planner_memory(*planner, 1, "--set");
  planner->set_cancel_token(&interrupt_token());
  if (o.show_params) {
    fmt::print("{} parameters:\n{}", planner->name(), planner->params().describe());
    return;
  }
  Rng rng(o.seed);
  planner->begin({state, goal[0], goal[1], std::nullopt}, rng);
  json iterations = json::array();
  while (planner->iterations_done() < planner->iterations_per_plan()) {
    if (interrupt_token().cancelled()) throw Cancelled("interrupted between iterations");
    const planner::IterationReport& r = planner->iterate(rng);
    iterations.push_back({{"iteration", r.iteration},
                          {"safe_mass", r.safe_mass},
                          {"feasible", r.feasible},
                          {"fell_back", r.fell_back},
                          {"best_cost", r.best_cost},
                          {"elite_mean_cost", r.elite_mean_cost},
                          {"milliseconds", r.milliseconds}});
  }
  const planner::Plan& best = planner->best();
  const maze::Action action = planner->first_action(state);
  json states = json::array();
  for (Eigen::Index t = 0; t < best.states.cols(); ++t) {
    states.push_back({best.states(0, t), best.states(1, t), best.states(2, t), best.states(3, t)});
  }
  json report = {{"method", planner->name()},
                 {"params", json(planner->params().to_json())},
                 {"state", {state.x, state.y, state.vx, state.vy}},
                 {"goal", {goal[0], goal[1]}},
                 {"iterations", iterations},
                 {"best",
                  {{"cost", best.cost},
                   {"min_safety", best.min_safety},
                   {"found_at_iteration", best.found_at_iteration},
                   {"states", states}}},
                 {"first_action", {action.ax, action.ay}}};
  add_threshold_fields(report, models);
  if (o.json) {
    print_json(report);
    return;
  }
  fmt::print("{} from ({:.2f}, {:.2f}) to goal ({:.2f}, {:.2f}); {}\n", planner->name(), state.x, state.y, goal[0],
             goal[1], threshold_line(models));
  fmt::print("{:>4} {:>10} {:>9} {:>10} {:>11} {:>9} {:>8}\n", "iter", "safe mass", "feasible", "best cost",
             "elite mean", "fallback", "ms");
  for (const auto& it : iterations) {
    fmt::print("{:>4} {:>10.3f} {:>9} {:>10.4f} {:>11.4f} {:>9} {:>8.2f}\n", it["iteration"].get<int>(),
               it["safe_mass"].get<double>(), it["feasible"].get<int>(), it["best_cost"].get<float>(),
               it["elite_mean_cost"].get<float>(), it["fell_back"].get<bool>() ? "yes" : "no",
               it["milliseconds"].get<double>());
  }
  const auto last = best.states.cols() - 1;
  fmt::print("best plan: cost {:.4f}, min safety {:.3f}, ends at ({:.2f}, {:.2f}); first action ({:.3f}, {:.3f})\n",
             best.cost, best.min_safety, best.states(0, last), best.states(1, last), action.ax, action.ay);
}

struct EvaluateOptions {
  ModelOptions models;
  std::string methods = "random,cem,rce,cem_safety,slgp,mpc_oracle";
  std::vector<std::string> settings;
  int episodes = 10, threads = 0, max_steps = 0;  // max_steps 0: the map's
  uint64_t seed = 42;
  std::string out;
  bool json = false, paths = false;
  int per_route = -1;          // language: route-specific episodes per route (-1: not given, random goals)
  int constraint_episodes = 0;  // language: episodes with held-out constraint instructions (0: none)
  LanguageOptions language;
  std::string animate, animate_episodes = "0", animate_size = "640x480";  // --animate DIR: GIFs of chosen episodes
  int animate_fps = 10;
};

// --animate: which episodes, at what size; checked before any episode runs.
struct AnimateRequest {
  std::vector<int> episodes;
  explorer::AnimationOptions options;
};

std::optional<AnimateRequest> animate_request(const EvaluateOptions& o, int episode_count) {
  if (o.animate.empty()) return std::nullopt;
  AnimateRequest request;
  for (const std::string& item : split_list(o.animate_episodes, "--animate-episodes")) {
    size_t used = 0;
    int index = -1;
    try {
      index = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || index < 0 || index >= episode_count) {
      throw Error(fmt::format("--animate-episodes: '{}' is not an episode index 0..{}", item, episode_count - 1));
    }
    request.episodes.push_back(index);
  }
  request.options.fps = o.animate_fps;
  explorer::parse_animation_size(o.animate_size, request.options);
  if (std::filesystem::exists(o.animate) && !std::filesystem::is_directory(o.animate)) {
    throw Error(fmt::format("--animate {} is a file; give a folder for the GIFs", o.animate));
  }
  if (const auto reason = render::renderer_unavailable_reason()) {
    throw Error(fmt::format("--animate needs the EGL renderer: {}", *reason));
  }
  return request;
}

// Films each chosen episode of one method again (the same episode: same clone
// seed and stream) and writes DIR/METHOD-episode-I.gif.
void write_animations(const AnimateRequest& request, const std::string& dir, const planner::Planner& prototype,
                      const std::vector<planner::EpisodeSpec>& specs, const std::vector<planner::EpisodeResult>& results,
                      uint64_t seed, int max_steps, render::Renderer& renderer, bool quiet) {
  std::filesystem::create_directories(dir);
  for (int index : request.episodes) {
    planner::EpisodeResult again;
    const auto& spec = specs[static_cast<size_t>(index)];
    const std::string title = fmt::format("{}, episode {} (seed {})", prototype.name(), index, seed);
    const explorer::EpisodeFilm film =
        explorer::film_episode(prototype, spec, seed, index, max_steps, title, &again, &interrupt_token());
    if (again.steps != results[static_cast<size_t>(index)].steps || again.success != results[static_cast<size_t>(index)].success) {
      fmt::print(stderr, "warning: the filmed episode {} of {} differs from the evaluated one ({} vs {} steps)\n",
                 index, prototype.name(), again.steps, results[static_cast<size_t>(index)].steps);
    }
    const std::string path = fmt::format("{}/{}-episode-{}.gif", dir, prototype.name(), index);
    ProgressBar bar(fmt::format("{} #{}", prototype.name(), index), "frames");
    const explorer::AnimationResult r =
        explorer::write_animation(renderer, film, path, request.options, bar.callback(), &interrupt_token());
    bar.finish();
    if (!quiet) {
      fmt::print("wrote {} ({} frames, {:.1f} kB, {:.1f} s)\n", path, r.frames, static_cast<double>(r.bytes) / 1024,
                 r.seconds);
    }
  }
}

// The instructed episodes of --per-route or --constraint-episodes, with
// their refusals listed (human output); `aligner_path` says which aligner.
std::vector<language::RouteEpisode> instructed_episodes(const EvaluateOptions& o, const planner::PlanningModels& models,
                                                        std::string& aligner_path) {
  aligner_path = o.language.aligner_path(o.models.run, models.maze);
  language::Aligner aligner = language::Aligner::load_file(aligner_path, models.maze);
  std::vector<language::RouteEpisode> episodes =
      o.per_route > 0 ? language::route_episodes(aligner, o.per_route, o.seed)
                      : language::constraint_episodes(aligner, o.constraint_episodes, o.seed);
  if (o.json) return episodes;
  if (o.per_route > 0) {
    fmt::print("{} route-specific episodes ({} per route), instructions from the held-out templates, aligner {}\n",
               episodes.size(), o.per_route, aligner_path);
  } else {
    fmt::print("{} episodes with held-out constraint instructions (docs/LANGUAGE.md), aligner {}\n", episodes.size(),
               aligner_path);
  }
  for (const auto& e : episodes) {
    if (e.spec.instruction_refused) {
      fmt::print("  instruction for route {} refused ({}), a failed episode for the instruction-following "
                 "methods: '{}'\n",
                 e.spec.instructed_route, e.refusal, e.instruction);
    }
  }
  return episodes;
}

// The report's record of the instructed episodes: their instructions, sets and refusals.
void add_instruction_fields(json& report, const EvaluateOptions& o, const std::vector<language::RouteEpisode>& episodes,
                            const std::string& aligner_path) {
  if (o.per_route > 0) report["per_route"] = o.per_route;
  if (o.constraint_episodes > 0) {
    report["constraint_episodes"] = o.constraint_episodes;
    report["allowed_routes"] = json::array();
    for (const auto& e : episodes) report["allowed_routes"].push_back(e.allowed_routes);
  }
  report["aligner"] = aligner_path;
  report["instructions"] = json::array();
  for (const auto& e : episodes) report["instructions"].push_back(e.instruction);
  report["instructions_refused"] = json::array();
  for (const auto& e : episodes) {
    if (e.spec.instruction_refused)
      report["instructions_refused"].push_back(
          {{"route", e.spec.instructed_route}, {"instruction", e.instruction}, {"why", e.refusal}});
  }
}

void run_evaluate(const EvaluateOptions& o) {
  const std::vector<std::string> methods = split_list(o.methods, "--methods");
  if (methods.empty()) throw Error("--methods is empty");
  if (o.episodes < 1) throw Error(fmt::format("--episodes must be at least 1 (got {})", o.episodes));
  if (o.per_route == 0 || o.per_route < -1) throw Error(fmt::format("--per-route must be at least 1 (got {})", o.per_route));
  if (o.constraint_episodes < 0) {
    throw Error(fmt::format("--constraint-episodes must be at least 1 (got {})", o.constraint_episodes));
  }
  if (o.per_route > 0 && o.constraint_episodes > 0) throw Error("give --per-route or --constraint-episodes, not both");
  const bool instructed = o.per_route > 0 || o.constraint_episodes > 0;
  const int threads = resolve_threads(o.threads);
  const maze::Maze maze = o.models.maze();
  const int max_steps = step_limit(o.max_steps, maze);
  {
    // Per episode and method: its spec, its result and their JSON (~4 KiB), and with --paths the path twice.
    const double episodes = o.per_route > 0             ? static_cast<double>(maze.route_count()) * o.per_route
                            : o.constraint_episodes > 0 ? static_cast<double>(o.constraint_episodes)
                                                        : static_cast<double>(o.episodes);
    const double per_episode = 4096.0 + (o.paths ? 160.0 * max_steps : 0.0);
    check_memory(fmt::format("{} episodes of {} methods{}", episodes, methods.size(), o.paths ? " with --paths" : ""),
                 episodes * static_cast<double>(methods.size()) * per_episode);
  }
  const planner::PlanningModels models = o.models.load_for(methods);
  // Build every planner first so a bad name or setting fails before any work.
  std::vector<std::unique_ptr<planner::Planner>> planners;
  for (const std::string& name : methods) {
    planners.push_back(planner::make_planner(name, models));
    for (const std::string& s : o.settings) {
      const std::string key = s.substr(0, s.find('='));
      if (planners.back()->params().find(key)) planners.back()->params().set_assignment(s);
    }
    planners.back()->validate();
    check_planner_memory(*planners.back(), threads, "--set");
  }
  // Language (issue 6): --per-route N gives 9 N route-specific episodes with
  // held-out instructions; --constraint-episodes N episodes with held-out
  // constraint instructions (issue 33).
  std::string aligner_path;
  const std::vector<language::RouteEpisode> route_episodes =
      instructed ? instructed_episodes(o, models, aligner_path) : std::vector<language::RouteEpisode>{};
  if (!instructed) {
    for (const std::string& name : methods) {
      if (planner::method_uses_language(name)) {
        throw Error(fmt::format("{} follows instructions: give --per-route N for route-specific episodes (or "
                                "--constraint-episodes N)",
                                name));
      }
    }
  }
  const std::vector<planner::EpisodeSpec> specs = instructed
                                                      ? language::specs_for_method(route_episodes, false)
                                                      : planner::random_goal_episodes(o.episodes, o.seed, models.maze);
  json report = {{"seed", o.seed},
                 {"episodes", static_cast<int>(specs.size())},
                 {"threads", threads}};
  add_threshold_fields(report, models);
  report["methods"] = json::array();
  if (!o.json) fmt::print("{}\n", threshold_line(models));
  if (instructed) add_instruction_fields(report, o, route_episodes, aligner_path);
  const std::optional<AnimateRequest> animate = animate_request(o, static_cast<int>(specs.size()));
  std::unique_ptr<render::Renderer> renderer;
  if (animate) renderer = std::make_unique<render::Renderer>();
  std::vector<planner::MethodSummary> summaries;
  for (auto& p : planners) {
    ProgressBar bar(p->name(), "episodes");
    const auto& method_specs =
        instructed ? language::specs_for_method(route_episodes, planner::method_uses_language(p->name())) : specs;
    const auto results = planner::evaluate_episodes(*p, method_specs, o.seed, threads, max_steps, bar.callback(),
                                                    &interrupt_token());
    bar.finish();
    if (animate) write_animations(*animate, o.animate, *p, method_specs, results, o.seed, max_steps, *renderer, o.json);
    summaries.push_back(planner::summarize(p->name(), results));
    json method = json(planner::to_json(summaries.back()));
    method["params"] = json(p->params().to_json());
    method["results"] = json::array();
    for (const auto& r : results) method["results"].push_back(json(planner::to_json(r, o.paths)));
    const int routes = models.maze.route_count();
    if (instructed) method["confusion"] = json(language::to_json(language::route_confusion(results, routes)));
    const int crossings = language::forbidden_crossings(route_episodes, results);
    if (o.constraint_episodes > 0) method["forbidden_crossings"] = crossings;
    report["methods"].push_back(method);
    if (!o.json) {
      const auto& s = summaries.back();
      fmt::print("{:<11} success {:>4.0f}%  goal {:>6.2f} ± {:<5.2f}  wall {:>5.1f}%  collisions {:>6.1f}  "
                 "steps {:>5.0f}  {:>7.2f} ms/step\n",
                 s.method, 100 * s.success_rate, s.goal_distance.mean, s.goal_distance.std, 100 * s.wall_contact.mean,
                 s.collisions.mean, s.steps.mean, s.planning_ms_per_step.mean);
      if (o.constraint_episodes > 0) {
        fmt::print("{:<11} {} of {} finished episodes crossed a door their instruction forbids; the route the "
                   "matcher chose {:.0f}%\n",
                   "", crossings, s.episodes, 100 * s.route_accuracy);
      }
      if (o.per_route > 0) {
        fmt::print("{:<11} route accuracy {:.0f}% ({} instructed episodes; chance {:.0f}%); route confusion:\n{}",
                   "", 100 * s.route_accuracy, s.episodes, 100.0 / routes,
                   language::format_confusion(language::route_confusion(results, routes), models.maze));
      }
      std::fflush(stdout);
    }
  }
  std::string out = o.out;
  if (out.empty() && !o.models.run.empty()) out = RunFolder{o.models.run}.evaluation() + "/evaluate.json";
  if (!out.empty()) write_json_file(out, report);
  if (o.json) print_json(report);
  else if (!out.empty()) fmt::print("wrote {}\n", out);
}

using ConfigurePlanner = std::function<void(planner::Planner&)>;

// p_min: safe mass of the prior N(0, I), from many samples.
double prior_safe_mass(const SafeMassOptions& o, const planner::PlanningModels& models,
                       const planner::PlanningProblem& problem, const ConfigurePlanner& configure) {
  auto prior = planner::make_planner("slgp", models);
  configure(*prior);
  prior->params().set("samples", std::to_string(o.prior_samples));
  prior->params().set("elites", "1");
  prior->validate();
  check_planner_memory(*prior, 1, "--prior-samples");
  prior->set_cancel_token(&interrupt_token());
  Rng prior_rng = Rng::stream(o.seed, 999);
  prior->begin(problem, prior_rng);
  return prior->iterate(prior_rng).safe_mass;
}

std::vector<std::string> parse_updates(const std::string& text) {
  std::vector<std::string> updates;
  for (const std::string& u : split_list(text, "--updates")) {
    if (u != "moment" && u != "exact") throw Error(fmt::format("--updates expects moment and/or exact (got '{}')", u));
    if (std::find(updates.begin(), updates.end(), u) == updates.end()) updates.push_back(u);
  }
  if (updates.empty()) throw Error("--updates is empty: give moment, exact or both");
  return updates;
}

// One Figure 3 run: the safe mass of every CEM iteration at α with one mixture update, tested against α·p_min.
json safemass_run(const SafeMassOptions& o, const planner::PlanningModels& models,
                  const planner::PlanningProblem& problem, const ConfigurePlanner& configure,
                  const std::string& alpha_text, double alpha, const std::string& update, double p_min) {
  auto p = planner::make_planner("slgp", models);
  configure(*p);
  p->params().set("alpha", alpha_text);
  p->params().set("exact_mixture", update == "exact" ? "true" : "false");
  p->validate();
  check_planner_memory(*p, 1, "--set");
  p->set_cancel_token(&interrupt_token());
  Rng rng = Rng::stream(o.seed, 0);
  p->begin(problem, rng);
  std::vector<double> mass;
  while (p->iterations_done() < p->iterations_per_plan()) mass.push_back(p->iterate(rng).safe_mass);
  const double bound = alpha * p_min;
  // Theorem 5.2 bounds the distribution's safe mass; each iteration sees N
  // samples of it. An iteration contradicts the bound when its count of
  // safe samples is improbably low under Binomial(N, α p_min): one-sided
  // p-value below 0.05 / iterations (Bonferroni over the iterations).
  const int n = std::stoi(p->params().get("samples"));
  int below = 0;
  double min_p_value = 1.0;
  for (double m : mass) {
    below += m < bound;
    const auto safe = static_cast<int64_t>(std::llround(m * n));
    min_p_value = std::min(min_p_value, calibration::binomial_cdf(safe, n, bound));
  }
  const double level = 0.05 / static_cast<double>(mass.size());
  return {{"alpha", alpha},
          {"update", update == "moment" ? "moment_matching" : update == "exact" ? "exact_mixture" : "none"},
          {"bound", bound},
          {"min_safe_mass", *std::min_element(mass.begin(), mass.end())},
          {"mean_safe_mass", std::accumulate(mass.begin(), mass.end(), 0.0) / static_cast<double>(mass.size())},
          {"iterations_below_bound", below},
          {"min_p_value", min_p_value},
          {"test_level", level},
          {"held", bound <= 0 || min_p_value >= level},
          {"safe_mass", mass}};
}

void print_safemass_run(const json& r, int iterations) {
  std::string line;
  for (double m : r["safe_mass"]) line += fmt::format(" {:.2f}", m);
  const bool no_bound = r["alpha"].get<double>() == 0;
  const std::string update = r["update"].get<std::string>();
  const std::string test = fmt::format("{:.3g} {} {:.3g}", r["min_p_value"].get<double>(),
                                       r["held"].get<bool>() ? ">=" : "<", r["test_level"].get<double>());
  fmt::print("alpha {:.2f}{}: bound alpha*p_min = {:.4f}, safe mass min {:.4f} mean {:.4f}, {} of {} iterations "
             "below -> {}\n ",
             r["alpha"].get<double>(),
             update == "moment_matching" ? " (moment-matched Gaussian)"
             : update == "exact_mixture" ? " (exact mixture)"
                                         : "",
             r["bound"].get<double>(), r["min_safe_mass"].get<double>(), r["mean_safe_mass"].get<double>(),
             r["iterations_below_bound"].get<int>(), iterations,
             no_bound              ? std::string("no bound (alpha = 0)")
             : r["held"].get<bool>() ? "held (smallest binomial p-value " + test + ")"
                                     : "VIOLATED (binomial p-value " + test + ")");
  fmt::print("{}\n", line);
}

}  // namespace

void run_safemass(const SafeMassOptions& o) {
  const planner::PlanningModels models = o.models.load(o.calibration);
  const maze::State state = parse_state(o.state.empty() ? below_wall_segment(models.maze) : o.state, models.maze);
  const auto goal = parse_goal(o.goal, models.maze);
  const planner::PlanningProblem problem{state, goal[0], goal[1], std::nullopt};
  const ConfigurePlanner configure = [&](planner::Planner& p) {
    apply_settings(p, o.settings);
    p.params().set("horizon", std::to_string(o.horizon));
    p.params().set("iterations", std::to_string(o.iterations));
    p.validate();
  };
  const double p_min = prior_safe_mass(o, models, problem, configure);
  const std::vector<std::string> updates = parse_updates(o.updates);
  json runs = json::array();
  bool moment_held = true, exact_held = true;
  for (const std::string& alpha_text : split_list(o.alphas, "--alphas")) {
    auto probe = planner::make_planner("slgp", models);
    probe->params().set("alpha", alpha_text);
    const double alpha = std::stod(probe->params().get("alpha"));
    // At α = 0 both updates are the elite fit: one run.
    for (const std::string& update : alpha > 0 ? updates : std::vector<std::string>{"none"}) {
      runs.push_back(safemass_run(o, models, problem, configure, alpha_text, alpha, update, p_min));
      const bool held = runs.back()["held"].get<bool>();
      if (update == "moment") moment_held = moment_held && held;
      if (update == "exact") exact_held = exact_held && held;
    }
  }
  const json report = {{"state", {state.x, state.y, state.vx, state.vy}},
                       {"goal", {goal[0], goal[1]}},
                       {"horizon", o.horizon},
                       {"iterations", o.iterations},
                       {"p_min", p_min},
                       {"prior_samples", o.prior_samples},
                       {"runs", runs}};
  if (!o.models.run.empty()) write_json_file(RunFolder{o.models.run}.evaluation() + "/safemass.json", report);
  if (o.json) {
    print_json(report);
    return;
  }
  fmt::print("safe mass per iteration, H = {}, {} iterations; p_min = {:.4f} (prior N(0, I), {} samples)\n",
             o.horizon, o.iterations, p_min, o.prior_samples);
  for (const auto& r : runs) print_safemass_run(r, o.iterations);
  const bool ran_exact = std::find(updates.begin(), updates.end(), "exact") != updates.end();
  if (!moment_held) {
    fmt::print("the moment-matched Gaussian (SPEC §4's update) did not keep alpha*p_min for every alpha > 0 "
               "(docs/RESULTS.md, Safe mass){}\n",
               !ran_exact   ? "; --updates exact (or --set exact_mixture=true) samples the mixture itself"
               : exact_held ? "; sampling the mixture itself (exact) kept it"
                            : "; sampling the mixture itself (exact) did not keep it either");
  }
}

void register_plan_commands(CLI::App& app) {
  {
    auto o = std::make_shared<PlanOptions>();
    auto* cmd = app.add_subcommand("plan", "One planning call from a state, iteration by iteration");
    o->models.add_to(cmd);
    cmd->add_option("--state", o->state, "Start state x,y,vx,vy (default: the start region's centre, at rest)");
    cmd->add_option("--goal", o->goal, "Goal x,y (default: the goal region's centre)");
    PlannerFlags::add_to(cmd, o->method, o->settings,
                         "Planner: " + fmt::format("{}", fmt::join(planner::method_names(), ", ")));
    cmd->add_option("--seed", o->seed, "Random seed")->capture_default_str();
    cmd->add_flag("--params", o->show_params, "List the method's parameters and exit");
    cmd->add_flag("--json", o->json, "Machine-readable output");
    add_max_memory_option(cmd);
    cmd->callback([o] { run_plan(*o); });
  }
  {
    auto o = std::make_shared<EvaluateOptions>();
    auto* cmd = app.add_subcommand("evaluate", "MPC episodes per method: success, goal distance, wall contact");
    o->models.add_to(cmd);
    cmd->add_option("--methods", o->methods, "Comma-separated methods")->capture_default_str();
    cmd->add_option("--episodes", o->episodes, "Episodes per method")->capture_default_str();
    cmd->add_option("--per-route", o->per_route,
                    "Route-specific episodes per route with held-out instructions (9 N episodes; replaces "
                    "--episodes); slgp_lang follows them, other methods record the instructed route only");
    cmd->add_option("--constraint-episodes", o->constraint_episodes,
                    "N episodes with held-out constraint instructions (\"avoid the red door\", \"the left door "
                    "then ...\"; replaces --episodes): success, and how many crossed a door the instruction forbids");
    o->language.add_to(cmd);
    cmd->add_option("--seed", o->seed, "Seed of starts, goals and planner noise")->capture_default_str();
    add_threads_flag(cmd, o->threads);
    add_max_steps_flag(cmd, o->max_steps);
    cmd->add_option("--set", o->settings, "Parameter key=value for every method that has it (repeatable)");
    cmd->add_option("--out", o->out, "Write the JSON report here (default: RUN/eval/evaluate.json with --run)");
    cmd->add_option("--animate", o->animate, "Write a GIF of chosen episodes of each method into DIR");
    cmd->add_option("--animate-episodes", o->animate_episodes, "Comma-separated episode indices to animate")
        ->capture_default_str();
    cmd->add_option("--animate-fps", o->animate_fps, "Frames per second of the GIFs (1..50)")->capture_default_str();
    cmd->add_option("--animate-size", o->animate_size, "GIF size WIDTHxHEIGHT")->capture_default_str();
    cmd->add_flag("--paths", o->paths, "Include every executed path in the JSON");
    cmd->add_flag("--json", o->json, "Machine-readable output");
    add_max_memory_option(cmd);
    cmd->callback([o] { run_evaluate(*o); });
  }
  {
    auto o = std::make_shared<SafeMassOptions>();
    auto* cmd = app.add_subcommand("safemass", "Safe mass per CEM iteration for alpha = 0 and 0.2 (Figure 3)");
    o->models.add_to(cmd);
    cmd->add_option("--state", o->state,
                    "Start state x,y,vx,vy (default: below a wall-A segment, moving up: part of the prior is unsafe)");
    cmd->add_option("--goal", o->goal, "Goal x,y (default: the goal region's centre)");
    cmd->add_option("--alphas", o->alphas, "Comma-separated mixture weights")->capture_default_str();
    cmd->add_option("--updates", o->updates,
                    "Mixture updates for alpha > 0: moment (moment-matched Gaussian), exact (sample the mixture)")
        ->capture_default_str();
    cmd->add_option("--iterations", o->iterations, "CEM iterations")->capture_default_str();
    cmd->add_option("--horizon", o->horizon, "Planning horizon H")->capture_default_str();
    cmd->add_option("--prior-samples", o->prior_samples, "Samples used to estimate p_min")->capture_default_str();
    cmd->add_option("--set", o->settings, "Planner parameter key=value (repeatable)");
    cmd->add_option("--seed", o->seed, "Random seed")->capture_default_str();
    cmd->add_flag("--json", o->json, "Machine-readable output");
    add_max_memory_option(cmd);
    cmd->callback([o] { run_safemass(*o); });
  }
}

}  // namespace slgp::app
