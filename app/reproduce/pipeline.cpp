// The per-seed phases of `slgp reproduce`: each calls the library (or the
// commands' bodies in command_runs.h, so the files are those the commands
// write) and finishes by writing its marker.
#include "pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <functional>
#include <numeric>

#include <sys/resource.h>

#include <fmt/format.h>

#include "../cli_common.h"
#include "../map_option.h"
#include "../command_runs.h"
#include "../run_folder.h"
#include "json_files.h"
#include "slgp/data/collect.h"
#include "slgp/data/dataset.h"
#include "slgp/engine/calibration/statistics.h"
#include "slgp/engine/error.h"
#include "slgp/engine/language/route_episodes.h"
#include "slgp/engine/models/model_map.h"
#include "slgp/engine/planner/episode.h"
#include "slgp/engine/planner/planner.h"
#include "slgp/engine/parallel.h"
#include "slgp/engine/progress.h"
#include "slgp/engine/rng.h"

namespace slgp::app::reproduce {
namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

// CPU seconds (user + system) of this process and its threads so far.
double process_cpu_seconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto sec = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return sec(usage.ru_utime) + sec(usage.ru_stime);
}

void check_cancelled() {
  if (interrupt_token().cancelled()) throw Cancelled("interrupted between phases; finished phases are kept");
}

// The profile's planner settings apply to the latent planners; the oracle and
// the random baseline keep their own short horizons and sample counts.
bool takes_profile_settings(const std::string& method) { return !planner::method_traits(method).own_sizes; }

std::unique_ptr<planner::Planner> make_configured(const std::string& method, const planner::PlanningModels& models,
                                                  const std::vector<std::string>& profile_settings,
                                                  const std::vector<std::string>& extra) {
  auto p = planner::make_planner(method, models);
  auto apply = [&](const std::string& s) {
    const std::string key = s.substr(0, s.find('='));
    if (p->params().find(key)) p->params().set_assignment(s);
  };
  if (takes_profile_settings(method)) {
    for (const std::string& s : profile_settings) apply(s);
  }
  for (const std::string& s : extra) apply(s);
  p->validate();
  return p;
}

planner::PlanningModels load_models(const std::string& seed_dir) {
  const RunFolder run{seed_dir};
  // A profile that certifies no τ leaves the paper's (marked uncalibrated); the report says so.
  return planner::load_planning_models(run.world_model(), run.classifier(), run.calibration(),
                                       planner::CalibrationUse::kIfPresent, seed_map(seed_dir));
}


// Route episodes from the seed's aligner. A weak aligner (the quick profile)
// may mis-match a drawn instruction; then the next instruction seed is tried
// (at most 20), and the seed used is recorded.
std::pair<std::vector<language::RouteEpisode>, uint64_t> draw_route_episodes(const std::string& seed_dir,
                                                                             int per_route, uint64_t seed) {
  language::Aligner aligner =
      language::Aligner::load_file(RunFolder{seed_dir}.language() + "/aligner.ckpt", seed_map(seed_dir));
  std::string last_error;
  for (uint64_t attempt = 0; attempt < 20; ++attempt) {
    auto episodes = language::route_episodes(aligner, per_route, seed + 1000 * attempt);
    const auto refused = std::find_if(episodes.begin(), episodes.end(),
                                      [](const language::RouteEpisode& e) { return e.spec.instruction_refused; });
    if (refused == episodes.end()) return {std::move(episodes), seed + 1000 * attempt};
    last_error = fmt::format("'{}': {}", refused->instruction, refused->refusal);
  }
  throw Error(fmt::format("the aligner in {}/lang does not match held-out instructions to their routes ({}); "
                          "delete that folder and {} to retrain it",
                          seed_dir, last_error, marker_path(seed_dir, "lang")));
}

// One method of a table (or one ablation cell) with its episodes.
struct MethodRun {
  std::string method;
  std::unique_ptr<planner::Planner> planner;
  std::vector<planner::EpisodeSpec> specs;
};

MethodRun method_run(const std::string& method, const planner::PlanningModels& models,
                     const std::vector<std::string>& profile_settings, const std::vector<std::string>& extra,
                     const std::vector<planner::EpisodeSpec>& plain,
                     const std::vector<language::RouteEpisode>* routes) {
  return {method, make_configured(method, models, profile_settings, extra),
          routes ? language::specs_for_method(*routes, planner::method_uses_language(method)) : plain};
}

// A method's entry of an evaluation file: its summary, parameters, the
// seconds its episodes took (summed over the workers) and every episode.
json method_report(const MethodRun& run, const std::vector<planner::EpisodeResult>& results, bool routes,
                   bool with_paths) {
  const planner::MethodSummary s = planner::summarize(run.method, results);
  json m = json(planner::to_json(s));
  m["params"] = json(run.planner->params().to_json());
  double episode_seconds = 0;
  for (const auto& r : results) episode_seconds += r.seconds;
  m["episode_seconds"] = episode_seconds;
  m["results"] = json::array();
  for (const auto& r : results) m["results"].push_back(json(planner::to_json(r, with_paths)));
  if (routes) {
    const int count = run.planner->maze().route_count();
    m["confusion"] = json(language::to_json(language::route_confusion(results, count)));
  }
  return m;
}

void print_method_line(const json& m, const std::string& name) {
  const double route = m["route_accuracy"].is_number() ? m["route_accuracy"].get<double>() : -1.0;
  fmt::print("    {:<15} success {:>4.0f}%  goal {:>6.2f}  wall {:>5.1f}%{}  ({} of episodes)\n", name, 100 * m["success_rate"].get<double>(),
             m["goal_distance"]["mean"].get<double>(), 100 * m["wall_contact"]["mean"].get<double>(),
             route >= 0 ? fmt::format("  route {:>4.0f}%", 100 * route) : std::string(),
             format_duration(m["episode_seconds"].get<double>()));
  std::fflush(stdout);
}

// Runs every episode of every run in one pool (no core waits on one method's
// slowest episode) and calls `on_done` with each run's results as soon as its
// last episode finishes (one call at a time). Every run's episode i draws from
// Rng::stream(seed, i), as a run on its own would.
void run_methods(const std::vector<MethodRun>& runs, uint64_t seed, int threads, int max_steps,
                 const std::string& label,
                 const std::function<void(size_t, const std::vector<planner::EpisodeResult>&)>& on_done) {
  std::vector<planner::EpisodeJob> jobs;
  for (const MethodRun& r : runs) jobs.push_back({r.planner.get(), r.specs, seed});
  ProgressBar bar(label, "episodes");
  try {
    planner::evaluate_episode_jobs(jobs, threads, max_steps, bar.callback(), &interrupt_token(), on_done);
  } catch (const Cancelled&) {
    bar.finish();
    throw Cancelled(fmt::format("interrupted while evaluating ({})", label));
  }
  bar.finish();
  if (interrupt_token().cancelled()) throw Cancelled(fmt::format("interrupted while evaluating ({})", label));
}

// Runs `methods` on the episodes and returns {"methods": [summary + results
// (+ confusion)]}. Route episodes give methods that follow instructions the
// lateral targets; `plain` is used when `routes` is null.
json evaluate_methods(const planner::PlanningModels& models, const std::vector<std::string>& methods,
                      const std::vector<std::string>& profile_settings,
                      const std::vector<planner::EpisodeSpec>& plain,
                      const std::vector<language::RouteEpisode>* routes, uint64_t seed, int threads, int max_steps,
                      bool with_paths, const std::string& label) {
  std::vector<MethodRun> runs;
  for (const std::string& method : methods) runs.push_back(method_run(method, models, profile_settings, {}, plain, routes));
  std::vector<json> entries(runs.size());
  run_methods(runs, seed, threads, max_steps, label, [&](size_t j, const std::vector<planner::EpisodeResult>& r) {
    entries[j] = method_report(runs[j], r, routes != nullptr, with_paths);
  });
  json out = json::array();
  for (const json& m : entries) {
    print_method_line(m, m["method"].get<std::string>());
    out.push_back(m);
  }
  return out;
}

// `count` of the route episodes, spread evenly over the routes.
std::vector<language::RouteEpisode> spread(const std::vector<language::RouteEpisode>& all, int count) {
  if (count >= static_cast<int>(all.size())) return all;
  std::vector<language::RouteEpisode> picked;
  for (int i = 0; i < count; ++i) picked.push_back(all[static_cast<size_t>(i) * all.size() / count]);
  return picked;
}

struct SeedContext {
  const PipelineOptions& options;
  const Profile& profile;
  uint64_t seed;
  std::string dir;
  RunFolder run;
  int threads;
};

void phase_collect(const SeedContext& c) {
  data::CollectConfig config;
  config.transitions = c.profile.transitions;
  config.seed = c.seed;
  config.threads = c.threads;
  ProgressBar bar("collect", "transitions");
  const data::Dataset dataset = data::collect(seed_map(c.dir), config, bar.callback(), &interrupt_token());
  bar.finish();
  if (interrupt_token().cancelled()) throw Cancelled("interrupted while collecting");
  data::save_dataset(c.run.dataset(), dataset);
  fmt::print("    {} transitions into {}\n", dataset.config.transitions, c.run.dataset());
}

void phase_world_model(const SeedContext& c, bool dropout) {
  TrainWmOptions o;
  o.run = c.dir;
  o.train.epochs = dropout ? c.profile.dropout_epochs : c.profile.wm_epochs;
  o.train.patience = c.profile.wm_patience;
  o.train.seed = c.seed;
  o.threads = c.threads;
  o.decoder.epochs = c.profile.decoder_epochs;
  o.horizon = c.profile.horizon;
  if (dropout) o.model.dropout = c.profile.dropout;
  o.resume = fs::exists(c.run.world_model() + (dropout ? "/world_model_dropout_training.ckpt"
                                                       : "/world_model_training.ckpt"));
  if (o.resume) fmt::print("    resuming from the saved training state\n");
  run_train_wm(o);
}

void phase_classifier(const SeedContext& c) {
  TrainClfOptions o;
  o.run = c.dir;
  o.train.epochs = c.profile.clf_epochs;
  o.train.patience = c.profile.clf_patience;
  o.train.seed = c.seed;
  o.threads = c.threads;
  o.resume = fs::exists(c.run.classifier() + "/safety_classifier_training.ckpt");
  if (o.resume) fmt::print("    resuming from the saved training state\n");
  run_train_clf(o);
}

// DAgger rounds into seed-S/dagger/, then τ calibrated for the refined
// classifier into seed-S/dagger/calib/ (random-policy reference: the seed's dataset).
void phase_dagger(const SeedContext& c) {
  DaggerOptions o;
  o.models.run = c.dir;
  o.models.map = seed_map_path(c.dir);
  o.settings = c.profile.planner_settings;
  o.rounds = c.profile.dagger_rounds;
  o.steps = c.profile.dagger_steps;
  o.max_steps = c.profile.episode_steps(seed_map(c.dir));
  o.seed = c.seed;
  o.threads = c.threads;
  o.train.epochs = c.profile.clf_epochs;
  o.train.patience = c.profile.clf_patience;
  o.train.seed = c.seed;
  run_dagger(o);
  CalibrateOptions k;
  k.models.run = c.dir;
  k.models.map = seed_map_path(c.dir);
  k.models.clf = read_json_file(c.dir + "/dagger/report.json")["classifier"].get<std::string>();
  k.out = c.dir + "/dagger/calib";
  k.settings = c.profile.planner_settings;
  k.collection.samples = c.profile.calibration_samples;
  k.collection.max_steps = c.profile.episode_steps(seed_map(c.dir));
  k.collection.seed = c.seed + 1'000'003;  // other episodes than the first calibration's
  k.collection.threads = c.threads;
  k.require_certified = false;
  fs::remove(k.out + "/threshold.json");
  run_calibrate(k);
}

void phase_language(const SeedContext& c) {
  TrainLangOptions o;
  o.run = c.dir;
  o.map = seed_map_path(c.dir);
  o.train.seed = c.seed;
  o.train.epochs = c.profile.lang_epochs;
  o.train.patience = c.profile.lang_patience;
  o.train.train_draws = c.profile.lang_draws;
  o.train.demonstrations.per_route = c.profile.lang_demos_per_route;
  run_train_lang(o, fmt::format("slgp reproduce --profile {} (phase lang, seed {})", c.profile.name, c.seed));
}

// One calibration of `method` at the profile's size into `out`; a threshold.json
// of an interrupted earlier attempt must not seed it.
void calibrate_into(const SeedContext& c, const std::string& method, const std::string& out) {
  CalibrateOptions o;
  o.models.run = c.dir;
  o.models.map = seed_map_path(c.dir);
  o.method = method;
  o.out = out;
  o.settings = c.profile.planner_settings;
  o.collection.samples = c.profile.calibration_samples;
  o.collection.max_steps = c.profile.episode_steps(seed_map(c.dir));
  o.collection.seed = c.seed;
  o.collection.threads = c.threads;
  o.require_certified = false;
  fs::remove(out + "/threshold.json");
  run_calibrate(o);
}

void phase_calibrate(const SeedContext& c) {
  calibrate_into(c, "slgp", c.run.calibration());
  if (!fs::exists(c.run.calibration() + "/threshold.json")) {
    fmt::print("    no τ was certified at this size: the later phases use the paper's τ = {} (the report says so)\n",
               planner::kPaperThreshold);
  }
}

// The paper's objective calibrated too (Table 1 for both objectives), into
// calib/paper/: the run's τ stays the one certified for slgp.
void phase_calibrate_paper(const SeedContext& c) { calibrate_into(c, "slgp_paper", c.run.calibration() + "/paper"); }

void phase_samplecomplexity(const SeedContext& c) {
  // `slgp samplecomplexity --trials T --seed S --json` at the paper's K = 10, δ = 0.05.
  SampleComplexityConfig config;
  config.trials = {c.profile.samplecomplexity_trials};
  config.seed = c.seed;
  write_json_file(c.run.evaluation() + "/samplecomplexity.json", sample_complexity_report(config));
}

json evaluation_header(const planner::PlanningModels& models, const SeedContext& c) {
  json header = {{"seed", c.seed},
                 {"profile", c.profile.name},
                 {"threshold", models.threshold},
                 {"threshold_source", models.threshold_source},
                 {"max_steps", c.profile.episode_steps(seed_map(c.dir))},
                 {"map", json(models::map_entry(models.maze))},
                 {"planner_settings", c.profile.planner_settings}};
  if (models.paper_threshold) {  // the τ of the paper's presets (calib/paper/)
    header["paper_threshold"] = *models.paper_threshold;
    header["paper_threshold_source"] = models.paper_threshold_source;
  }
  return header;
}

void phase_evaluate(const SeedContext& c) {
  const planner::PlanningModels models = load_models(c.dir);
  const auto specs = planner::random_goal_episodes(c.profile.episodes, c.seed, models.maze);
  json report = evaluation_header(models, c);
  report["episodes"] = c.profile.episodes;
  report["methods"] = evaluate_methods(models, c.profile.table2_methods, c.profile.planner_settings, specs, nullptr,
                                       c.seed, c.threads, c.profile.episode_steps(seed_map(c.dir)), false, "table 2");
  write_json_file(c.run.evaluation() + "/table2.json", report);
}

void phase_routes(const SeedContext& c) {
  const planner::PlanningModels models = load_models(c.dir);
  const auto [routes, instruction_seed] = draw_route_episodes(c.dir, c.profile.per_route, c.seed);
  json report = evaluation_header(models, c);
  report["per_route"] = c.profile.per_route;
  report["episodes"] = routes.size();
  report["instruction_seed"] = instruction_seed;
  report["instructions"] = json::array();
  report["episode_specs"] = json::array();
  for (const auto& e : routes) {
    report["instructions"].push_back(e.instruction);
    report["episode_specs"].push_back({{"start", {e.spec.start.x, e.spec.start.y}},
                                       {"goal", {e.spec.goal_x, e.spec.goal_y}},
                                       {"instructed_route", e.spec.instructed_route},
                                       {"instruction", e.instruction}});
  }
  report["methods"] = evaluate_methods(models, c.profile.route_methods, c.profile.planner_settings, {}, &routes,
                                       c.seed, c.threads, c.profile.episode_steps(seed_map(c.dir)), true, "routes");
  write_json_file(c.run.evaluation() + "/routes.json", report);
}

void phase_safemass(const SeedContext& c) {
  // What `slgp safemass --run SEED` does (start below a wall-A segment, where
  // part of the prior is unsafe), at the profile's sizes.
  SafeMassOptions o;
  o.models.run = c.dir;
  o.models.map = seed_map_path(c.dir);
  o.calibration = planner::CalibrationUse::kIfPresent;  // a profile that certifies no τ: the paper's, said so
  o.iterations = c.profile.safemass_iterations;
  o.horizon = c.profile.safemass_horizon;
  o.prior_samples = c.profile.safemass_prior_samples;
  o.seed = c.seed;
  o.settings = {fmt::format("samples={}", c.profile.safemass_samples),
                fmt::format("elites={}", std::max(1, c.profile.safemass_samples / 10))};
  run_safemass(o);
}

// Returns true when every cell of the profile exists afterwards.
bool phase_ablations(const SeedContext& c) {
  std::vector<AblationCell> cells = c.profile.all_cells();
  if (!c.options.cells.empty()) {
    for (const std::string& key : c.options.cells) {
      if (std::none_of(cells.begin(), cells.end(), [&](const AblationCell& x) { return x.key() == key; })) {
        throw Error(fmt::format("--cells: '{}' is not an ablation cell of the {} profile (see `slgp reproduce "
                                "--emit-jobs`)",
                                key, c.profile.name));
      }
    }
    std::erase_if(cells, [&](const AblationCell& x) {
      return std::find(c.options.cells.begin(), c.options.cells.end(), x.key()) == c.options.cells.end();
    });
  }
  const planner::PlanningModels models = load_models(c.dir);
  int most = 0;
  for (const AblationCell& cell : cells) most = std::max(most, cell.episodes);
  const int routes_count = models.maze.route_count();
  const int per_route = std::max(1, (most + routes_count - 1) / routes_count);
  const auto [routes, instruction_seed] = draw_route_episodes(c.dir, per_route, c.seed + 7);
  // The cells not yet saved, all in one pool; each is saved as soon as its
  // last episode finishes, so an interrupt loses only the cells in progress.
  std::vector<const AblationCell*> todo;
  std::vector<MethodRun> runs;
  for (const AblationCell& cell : cells) {
    if (fs::exists(ablation_cell_path(c.dir, cell.key()))) continue;
    const auto episodes = spread(routes, cell.episodes);
    todo.push_back(&cell);
    runs.push_back(method_run(kAblationMethod, models, c.profile.planner_settings, cell.settings(), {}, &episodes));
  }
  fmt::print("    {} of {} cells to run ({} episodes)\n", todo.size(), cells.size(),
             std::accumulate(runs.begin(), runs.end(), size_t{0},
                             [](size_t n, const MethodRun& r) { return n + r.specs.size(); }));
  check_cancelled();
  const json header = evaluation_header(models, c);
  run_methods(runs, c.seed, c.threads, c.profile.episode_steps(seed_map(c.dir)), "cells",
              [&](size_t j, const std::vector<planner::EpisodeResult>& r) {
                json report = header;
                report["cell"] = todo[j]->to_json();
                report["instruction_seed"] = instruction_seed;
                report["methods"] = json::array({method_report(runs[j], r, true, false)});
                print_method_line(report["methods"][0], todo[j]->key());
                write_json_file(ablation_cell_path(c.dir, todo[j]->key()), report);
              });
  for (const AblationCell& cell : c.profile.all_cells()) {
    if (!fs::exists(ablation_cell_path(c.dir, cell.key()))) return false;
  }
  return true;
}

// The seed folder's map: written on the first run (the map file's bytes, so
// its hash is the map's), and every later run must name the same map. Every
// phase passes that copy as --map to the commands it runs.
void check_map(const SeedContext& c) {
  const maze::Maze wanted = app::load_map(c.options.map);
  const std::string path = seed_map_path(c.dir);
  if (fs::exists(path)) {
    const maze::Maze recorded = maze::Maze::load(path);
    if (recorded.hash() != wanted.hash()) {
      throw Error(fmt::format("{} was made on the map '{}' (xxh3:{:016x}), not '{}' (xxh3:{:016x}): pass that map "
                              "with --map, or give another --out",
                              c.dir, recorded.name(), recorded.hash(), wanted.name(), wanted.hash()));
    }
    return;
  }
  if (wanted.hash() != maze::bundled_colordoor().hash() && fs::exists(marker_path(c.dir, "collect"))) {
    throw Error(fmt::format("{} was made on ColorDoor (it has no map.map), not on '{}': give another --out", c.dir,
                            wanted.name()));
  }
  fs::create_directories(c.dir);
  std::string text(maze::bundled_colordoor_text());
  if (!c.options.map.empty()) {
    std::ifstream in(c.options.map, std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  write_text_file(path, text);
}

void check_profile(const SeedContext& c) {
  const std::string path = c.dir + "/profile.json";
  const json mine = c.profile.to_json();
  if (fs::exists(path)) {
    const json theirs = read_json_file(path);
    if (theirs.value("name", "") != c.profile.name) {
      throw Error(fmt::format("{} was made with the {} profile, not {}: give another --out, or delete the folder",
                              c.dir, theirs.value("name", "?"), c.profile.name));
    }
    // The methods are the run's choice (--table2-methods, --route-methods), not
    // the build's: a seed's phases must all use the lists it started with.
    const std::pair<const char*, const char*> lists[] = {{"table2_methods", "--table2-methods"},
                                                         {"route_methods", "--route-methods"}};
    for (const auto& [list, flag] : lists) {
      if (theirs.contains(list) && theirs[list] != mine[list]) {
        throw Error(fmt::format("{} was started with {} {}, not {}: give the same list ({}), or another --out", c.dir,
                                list, theirs[list].dump(), mine[list].dump(), flag));
      }
    }
    if (theirs != mine) {
      fmt::print("note: {} differs from this build's {} profile; finished phases are kept as they are\n", path,
                 c.profile.name);
    }
    return;
  }
  fs::create_directories(c.dir);
  write_json_file(path, mine);
}

}  // namespace

namespace {

// A phase of the pipeline: its name, its relative cost (used only for the
// ETA; the measured speed of finished phases rescales it) and what it runs.
// Full weights: seconds of the seed-42 run of 2026-12-17 on the 2-core machine
// with both threads busy (docs/BENCHMARKS.md, "The whole machine"); quick:
// seconds of a quick run. `run` returns false when the phase is not complete
// afterwards (ablations run with --cells).
struct Phase {
  const char* name;
  double quick_weight, full_weight;
  std::function<bool(const SeedContext&)> run;
};

// How much of a seed the reference weights count for in the ETA, against the measured phases.
constexpr double kEtaPriorShare = 0.1;

template <void (*F)(const SeedContext&)>
bool always_complete(const SeedContext& c) {
  F(c);
  return true;
}

const std::vector<Phase>& phases() {
  static const std::vector<Phase> kPhases = {
      {"collect", 0.3, 1, always_complete<phase_collect>},
      {"wm", 1, 230, [](const SeedContext& c) { return phase_world_model(c, false), true; }},
      {"wm_dropout", 1, 560, [](const SeedContext& c) { return phase_world_model(c, true), true; }},
      {"clf", 1, 125, always_complete<phase_classifier>},
      {"lang", 3, 18, always_complete<phase_language>},
      {"calibrate", 4, 1215, always_complete<phase_calibrate>},
      {"calibrate_paper", 4, 1330, always_complete<phase_calibrate_paper>},
      {"samplecomplexity", 0.2, 1, always_complete<phase_samplecomplexity>},
      {"evaluate", 6, 1050, always_complete<phase_evaluate>},
      {"routes", 10, 1335, always_complete<phase_routes>},
      {"safemass", 1, 1, always_complete<phase_safemass>},
      {"ablations", 12, 1320, phase_ablations},
      {"dagger", 5, 3500, always_complete<phase_dagger>},  // only with --dagger or --only dagger
  };
  return kPhases;
}

const Phase& phase_named(const std::string& name) {
  for (const Phase& p : phases()) {
    if (name == p.name) return p;
  }
  throw Error(fmt::format("unknown phase '{}'", name));
}

// The full weights of the calibrations are for the full profile's planner steps; a
// profile of fewer (prepare: 20,000) scales them.
double phase_weight(const Profile& profile, const std::string& name) {
  const Phase& p = phase_named(name);
  if (profile.name == "quick") return p.quick_weight;
  const bool calibration = name == "calibrate" || name == "calibrate_paper";
  return calibration ? p.full_weight * static_cast<double>(profile.calibration_samples) /
                           static_cast<double>(full_profile().calibration_samples)
                     : p.full_weight;
}

}  // namespace

const std::vector<std::string>& phase_names() {
  static const std::vector<std::string> kNames = [] {
    std::vector<std::string> names;
    for (const Phase& p : phases()) names.emplace_back(p.name);
    return names;
  }();
  return kNames;
}

void check_phase_name(const std::string& name) {
  const auto& names = phase_names();
  if (std::find(names.begin(), names.end(), name) == names.end()) {
    std::string known;
    for (const auto& n : names) known += (known.empty() ? "" : ", ") + n;
    throw Error(fmt::format("unknown phase '{}'; the phases are {}", name, known));
  }
}

SeedRunSummary run_seed(const PipelineOptions& options, uint64_t seed, int seed_index, int seed_count) {
  const std::string dir = seed_folder(options.out, seed);
  const SeedContext c{options, options.profile, seed, dir, RunFolder{dir}, resolve_thread_count(options.threads)};
  check_profile(c);
  check_map(c);
  fs::create_directories(c.run.evaluation());
  fs::create_directories(dir + "/phases");
  const auto& names = phase_names();
  std::vector<std::string> selected;
  for (const auto& n : names) {
    const bool named = std::find(options.phases.begin(), options.phases.end(), n) != options.phases.end();
    if (n == "dagger" && !options.dagger && !named) continue;  // only with --dagger (or --only dagger)
    if (options.phases.empty() || named) selected.push_back(n);
  }
  double weight_total = 0, weight_done = 0;
  for (const auto& n : selected) {
    if (!fs::exists(marker_path(dir, n))) weight_total += phase_weight(options.profile, n);
  }
  SeedRunSummary summary;
  const auto seed_start = Clock::now();
  double measured = 0;
  int index = 0;
  for (const std::string& phase : selected) {
    ++index;
    const std::string tag = fmt::format("[seed {} ({}/{}) phase {}/{} {}]", seed, seed_index + 1, seed_count, index,
                                        selected.size(), phase);
    if (fs::exists(marker_path(dir, phase))) {
      fmt::print("{} skipped: already done ({})\n", tag, marker_path(dir, phase));
      ++summary.phases_skipped;
      continue;
    }
    check_cancelled();
    fmt::print("{} running\n", tag);
    std::fflush(stdout);
    const auto start = Clock::now();
    const double cpu_start = process_cpu_seconds();
    bool complete = true;
    try {
    complete = phase_named(phase).run(c);
    } catch (const Cancelled& e) {
      throw Cancelled(fmt::format("{}; phase {} of seed {} was not finished, every finished phase is kept: run the "
                                  "same command again to resume",
                                  e.what(), phase, seed));
    }
    const double seconds = seconds_since(start);
    const double cpu_seconds = process_cpu_seconds() - cpu_start;
    const double cpu_share = seconds > 0 ? cpu_seconds / seconds : 0.0;
    measured += seconds;
    weight_done += phase_weight(options.profile, phase);
    ++summary.phases_run;
    if (complete) {
      write_json_file(marker_path(dir, phase), {{"phase", phase},
                                                {"seed", seed},
                                                {"profile", options.profile.name},
                                                {"seconds", seconds},
                                                {"cpu_seconds", cpu_seconds},
                                                {"cpu_share", cpu_share},
                                                {"threads", c.threads}});
    }
    // The weights are seconds of a reference run; the finished phases' speed rescales them, trusted in
    // proportion to the share of the seed they cover (a first phase of 0.3 s says little about the rest).
    const double prior = kEtaPriorShare * weight_total;
    const double scale = (measured + prior) / (weight_done + prior);
    const double eta = std::max(0.0, (weight_total - weight_done) * scale);
    fmt::print("{} {} in {}, CPU {} ({:.0f}% of {} cores; seed elapsed {}, seed ETA {})\n", tag,
               complete ? "done" : "cells done", format_duration(seconds), format_duration(cpu_seconds),
               100 * cpu_share, c.threads, format_duration(seconds_since(seed_start)), format_duration(eta));
    std::fflush(stdout);
  }
  summary.seconds = seconds_since(seed_start);
  return summary;
}

}  // namespace slgp::app::reproduce
