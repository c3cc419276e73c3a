// `slgp calibrate` (planner-induced calibration of τ with its selection-bias
// analysis and safety bounds, paper §5.2, §6.6, Table 1) and
// `slgp samplecomplexity` (Appendix C, Table 4). The statistics, the data
// collection and the report live in engine/calibration; this file parses
// flags, shows progress and writes DIR/calib/{threshold.json, report.json,
// report.md}.
#include <cmath>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

#include <fmt/format.h>

#include "command_flags.h"
#include "calibration_markdown.h"
#include "cli_common.h"
#include "command_runs.h"
#include "commands.h"
#include "map_option.h"
#include "model_options.h"
#include "resource_budget.h"
#include "slgp/engine/paper_numbers.h"
#include "run_folder.h"
#include "slgp/data/dataset.h"
#include "slgp/engine/binary_io.h"
#include "slgp/engine/calibration/calibration.h"
#include "slgp/engine/error.h"
#include "slgp/engine/planner/planner.h"

namespace slgp::app {
namespace {

using json = nlohmann::ordered_json;
namespace cal = calibration;


std::vector<double> parse_list(const std::string& text, const std::string& option) {
  std::vector<double> values;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (item.empty()) continue;
    size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || !std::isfinite(v)) {
      throw Error(fmt::format("{} expects comma-separated numbers, but '{}' is not one", option, item));
    }
    values.push_back(v);
  }
  if (values.empty()) throw Error(fmt::format("{} is empty", option));
  return values;
}

void write_text_file(const std::string& path, const std::string& text) {
  AtomicFileWriter out(path);
  out.write_bytes(text.data(), text.size());
  out.commit();
}

// ε_wm for Corollary 5.6, known before any planner data exist.
double epsilon_for_delta(const std::string& name, const models::WorldModelMetrics& m, int horizon) {
  if (name == "one-step") return m.one_step_rmse;
  if (name == "one-step-euclidean") return std::sqrt(models::kStateDim * m.one_step_mse);
  if (name == "horizon") {
    if (m.rollout_mse.empty()) throw Error("the world-model metrics have no rollout curve");
    const size_t k = static_cast<size_t>(std::min<int>(horizon, static_cast<int>(m.rollout_mse.size()))) - 1;
    return std::sqrt(models::kStateDim * m.rollout_mse[k]);
  }
  throw Error(fmt::format("--epsilon must be one-step, one-step-euclidean or horizon (got '{}')", name));
}

// The planner to calibrate, set up from the options, at the starting τ.
struct CalibrationPlanner {
  std::unique_ptr<planner::Planner> prototype;
  double initial = 0;          // the starting τ
  int horizon = 0;
  std::string elite_mode;      // "—" for a planner without elites
  bool reads_threshold = false;  // false: soft elites, τ does not change the plan
};

CalibrationPlanner calibration_planner(const CalibrateOptions& o, const planner::PlanningModels& models) {
  CalibrationPlanner c;
  c.prototype = planner::make_planner(o.method, models);
  planner::ParamTable& params = c.prototype->params();
  for (const std::string& s : o.settings) params.set_assignment(s);
  if (!params.find("tau") || !params.find("horizon")) {
    throw Error(fmt::format("method '{}' has no safety threshold to calibrate; use a latent CEM method "
                            "(slgp, cem_safety, cem, rce)",
                            o.method));
  }
  // τ from a file is a float: print it as the number it was written as.
  c.initial = o.initial_threshold.value_or(std::stod(fmt::format("{:.7g}", planner::threshold_for(o.method, models))));
  params.set("tau", fmt::format("{:.9g}", c.initial));
  c.prototype->validate();
  check_planner_memory(*c.prototype, o.collection.threads, "--set");
  c.horizon = std::stoi(params.get("horizon"));
  c.elite_mode = params.find("elite_mode") ? params.get("elite_mode") : "—";
  c.reads_threshold = params.find("elite_mode") && c.elite_mode != "soft";
  return c;
}

// The random-policy reference: ε_wm of the world model and L_c of the classifier on the validation split.
struct RandomReference {
  models::WorldModelMetrics world_model;
  cal::ScoredTransitions scored;
  cal::GradientNormSummary lipschitz, lipschitz_position;
};

RandomReference random_reference(const CalibrateOptions& o, const planner::PlanningModels& models,
                                 const std::string& data_path, int horizon) {
  const MappedDataset data(data_path, models.maze);
  const models::TransitionView& view = data.view();
  if (view.validation_count() <= 0) throw Error(fmt::format("{} has no validation split", data_path));
  if (!o.json) {
    fmt::print("random-policy reference: {} validation transitions of {}; world-model errors over {} steps\n",
               view.validation_count(), data_path, horizon);
    std::fflush(stdout);
  }
  RandomReference r;
  models::WorldModel world_model = models.world_model;  // the models keep scratch buffers
  models::SafetyClassifier classifier = models.classifier;
  r.world_model = models::evaluate_world_model(world_model, view, horizon);
  r.scored = cal::score_random_policy(world_model, classifier, view);
  // ‖∇_s c‖ at every scored transition, each part of the data on its own map.
  std::vector<float> norms, position;
  const int64_t first = view.train_count;
  models::for_each_map_range(view, first, view.count, [&](int64_t begin, int64_t end, const maze::Maze* maze) {
    if (maze != nullptr) classifier.network().bind(*maze);
    std::vector<float> part_position;
    const std::vector<float> part = cal::classifier_state_gradient_norms(
        classifier, r.scored.state.data() + 4 * (begin - first),
        r.scored.latent_action.data() + r.scored.latent * (begin - first), end - begin, &part_position);
    norms.insert(norms.end(), part.begin(), part.end());
    position.insert(position.end(), part_position.begin(), part_position.end());
  });
  r.lipschitz = cal::summarize_norms(std::move(norms));
  r.lipschitz_position = cal::summarize_norms(std::move(position));
  return r;
}

void print_round(const cal::RoundRecord& r) {
  const auto& s = r.selection;
  fmt::print("round {}: planner at τ = {}: {} steps in {} episodes ({} calibration / {} held out), {}; ", r.round,
             r.collected_at, r.steps, r.episodes, r.calibration_steps, r.holdout_steps, format_duration(r.seconds));
  if (s.certified) {
    fmt::print("chosen τ = {} ({} grid points certified", s.threshold, s.passed);
    if (!s.tests.empty() && !s.tests.back().passed) {
      fmt::print("; stopped at τ = {}: {} unsafe of {} accepted, p = {:.3g}", s.tests.back().threshold,
                 s.tests.back().unsafe_accepted, s.tests.back().accepted, s.tests.back().p_value);
    }
    fmt::print(")\n");
  } else {
    fmt::print("no threshold certified\n");
  }
  std::fflush(stdout);
}

void print_calibration_summary(const cal::CalibrationReport& report, int horizon, const std::string& out) {
  const auto& p = report.planner;
  const auto& r = report.random;
  fmt::print("τ* = {}{}: {}\n", report.threshold, report.certified ? "" : " (NOT certified)", report.rounds.note);
  fmt::print("planner (held out): FSR {:.3f}% of {} accepted (upper {:.3f}%), acceptance {:.1f}%; random policy: "
             "FSR {:.3f}% of {} accepted (upper {:.3f}%); ratio random/planner {:.2f} (paper {:g})\n",
             100 * p.false_safe_rate, p.accepted, 100 * p.false_safe_upper, 100 * p.acceptance_rate,
             100 * r.false_safe_rate, r.accepted, 100 * r.false_safe_upper, report.fsr_ratio, paper::kTable1Ratio);
  fmt::print("ε_wm one-step RMSE {:.5f}, {}-step {:.4f}; L_c {:.3f} (max ‖∇_s c‖); Theorem 5.5 bound {:.3f} "
             "(paper {:.2f})\n",
             report.world_model.one_step_rmse, horizon, report.world_model.horizon_step, report.lipschitz,
             report.bounds.front().total, paper::kTheoremBound);
  fmt::print("trajectory level: {} of {} accepted {}-step windows unsafe ({:.2f}%, upper {:.2f}%)",
             report.window_rate.events, report.window_rate.trials, horizon, 100 * report.window_rate.rate,
             100 * report.window_rate.upper);
  if (report.has_open_loop) {
    fmt::print("; accepted plans executed open loop: {} of {} unsafe ({:.2f}%, upper {:.2f}%)",
               report.open_loop_accepted.events, report.open_loop_accepted.trials,
               100 * report.open_loop_accepted.rate, 100 * report.open_loop_accepted.upper);
  }
  fmt::print("\nwrote {}/report.json, {}/report.md{}\n", out, out,
             report.certified ? fmt::format(", {}/threshold.json", out) : std::string());
}

void check_calibrate_options(const CalibrateOptions& o) {
  if (o.epsilon != "one-step" && o.epsilon != "one-step-euclidean" && o.epsilon != "horizon") {
    throw Error(fmt::format("--epsilon must be one-step, one-step-euclidean or horizon (got '{}')", o.epsilon));
  }
  if (planner::method_traits(o.method).kind == planner::MethodKind::kSimulator) {
    throw Error(fmt::format("{} plans raw actions with the simulator and true labels: nothing to calibrate", o.method));
  }
  if (o.collection.samples < 1) throw Error(fmt::format("--samples must be at least 1 (got {})", o.collection.samples));
  // Each executed step's record (state, latent, labels, scores, open-loop check: ~80 bytes), its
  // calibration / held-out copy, and the last episode beyond --samples.
  check_memory(fmt::format("--samples {}", o.collection.samples),
               200.0 * (static_cast<double>(o.collection.samples) + o.collection.max_steps));
}

// τ* checked on maps the calibration never planned on: planner episodes at τ*
// over every map of --held-out-maps, the per-step FSR among accepted steps
// and its Clopper–Pearson upper bound, as the report's held-out split.
json check_held_out_maps(const CalibrateOptions& o, const planner::PlanningModels& models, double threshold) {
  const std::vector<maze::Maze> maps = load_map_folder(o.held_out_maps);
  std::vector<std::unique_ptr<planner::Planner>> planners;
  std::vector<const planner::Planner*> prototypes;
  for (const maze::Maze& map : maps) {
    planner::PlanningModels on_map = models;
    on_map.bind(map);
    planners.push_back(calibration_planner(o, on_map).prototype);  // the --set settings of the calibration
    planners.back()->params().set("tau", fmt::format("{:.9g}", threshold));
    planners.back()->validate();
    prototypes.push_back(planners.back().get());
  }
  cal::CollectionConfig config = o.collection;
  config.seed = Rng::stream(o.collection.seed, 1'000'003).next_u64();  // none of the rounds' episodes
  ProgressBar bar(fmt::format("held-out maps at tau {}", threshold), "steps");
  cal::PlannerSteps steps = cal::collect_planner_steps(prototypes, models, config, bar.callback(), &interrupt_token());
  bar.finish();
  models::SafetyClassifier classifier = models.classifier;
  cal::score_steps(steps, classifier, &maps);
  const cal::RiskPoint point = cal::risk_point(cal::SelectiveRisk(steps.score, steps.safe), threshold,
                                               o.config.confidence);
  int successes = 0;
  for (const uint8_t s : steps.episode_success) successes += s;
  std::vector<std::string> names;
  for (const maze::Maze& m : maps) names.push_back(m.name());
  if (!o.json) {
    fmt::print("held-out maps ({} of {}): FSR {:.3f}% of {} accepted steps (upper {:.3f}%), acceptance {:.1f}%, {} of "
               "{} episodes reached the goal\n",
               maps.size(), o.held_out_maps, 100 * point.false_safe_rate, point.accepted, 100 * point.false_safe_upper,
               100 * point.acceptance_rate, successes, steps.episode_success.size());
  }
  return {{"folder", o.held_out_maps},
          {"scope", planner::generated_maps_scope(names)},
          {"episodes", steps.episode_success.size()},
          {"successes", successes},
          {"steps", steps.size()},
          {"seed", config.seed},
          {"planner", cal::to_json(point)}};
}

// The maps of --maps (none without it), for map-general models only; --held-out-maps likewise.
std::vector<maze::Maze> calibration_maps(const CalibrateOptions& o, const planner::PlanningModels& models) {
  if (!o.held_out_maps.empty() && !models.map_general()) {
    throw Error(fmt::format("--held-out-maps: {} read the absolute state of the map '{}' and plan only there",
                            o.models.label(), models.maze.name()));
  }
  if (o.maps.empty()) return {};
  if (!models.map_general()) {
    throw Error(fmt::format("--maps: {} read the absolute state of the map '{}' and plan only there; calibrate "
                            "them without --maps, or pass models trained with `slgp train-wm --features egocentric`",
                            o.models.label(), models.maze.name()));
  }
  return load_map_folder(o.maps);
}

// What τ is certified over: the maps of --maps, or the one map planned on.
json certification_scope(const std::vector<maze::Maze>& maps, const maze::Maze& map) {
  if (maps.empty()) return planner::map_scope(map.name(), map.hash());
  std::vector<std::string> names;
  for (const maze::Maze& m : maps) names.push_back(m.name());
  return planner::generated_maps_scope(names);
}

}  // namespace

void run_calibrate(CalibrateOptions o) {
  const std::string out = resolve_path(o.out, o.models.run, &RunFolder::calibration, "--out");
  const std::string data_path = resolve_path(o.data, o.models.run, &RunFolder::dataset, "--data");
  o.collection.threads = resolve_threads(o.collection.threads);
  // Over many maps a step limit left unset is each map's own.
  if (o.maps.empty()) o.collection.max_steps = step_limit(o.collection.max_steps, o.models.maze());
  check_calibrate_options(o);
  o.collection.open_loop_check = !o.no_open_loop;

  // A calibration there (perhaps of older models) is only the starting τ.
  planner::PlanningModels models = o.models.load(planner::CalibrationUse::kStartingPoint);
  const std::vector<maze::Maze> maps = calibration_maps(o, models);
  std::vector<CalibrationPlanner> map_planners;  // across maps: a prototype planner on each
  for (const maze::Maze& map : maps) {
    planner::PlanningModels on_map = models;
    on_map.bind(map);
    map_planners.push_back(calibration_planner(o, on_map));
  }
  CalibrationPlanner planned = calibration_planner(o, models);
  const int horizon = planned.horizon;
  const RandomReference random = random_reference(o, models, data_path, horizon);

  std::optional<cal::Corollary56> corollary;
  if (o.delta) {
    const double epsilon = epsilon_for_delta(o.epsilon, random.world_model, horizon);
    corollary = cal::corollary_5_6(*o.delta, horizon, random.lipschitz.max, epsilon);
    if (!corollary->feasible) throw Error(corollary->message);
    o.config.target_fsr = corollary->target_fsr;
    if (!o.json) fmt::print("{}\n", corollary->message);
  }
  if (!o.json) {
    fmt::print("calibrating τ for {} (H = {}, elites {}): {} executed steps per round, {} threads, target FSR_plan "
               "≤ {:.4g} at {:.0f}% confidence, starting at τ = {} ({})\n",
               o.method, horizon, planned.elite_mode, o.collection.samples, o.collection.threads, o.config.target_fsr,
               100 * o.config.confidence, planned.initial,
               o.initial_threshold ? "--initial-threshold" : planner::threshold_source_for(o.method, models));
    if (!planned.reads_threshold) {
      fmt::print("soft elites never read τ: the planner's data are the same at every τ, so one round is the fixed "
                 "point\n");
    }
    std::fflush(stdout);
  }

  // The planners episodes run with: one per map, or the --map's.
  std::vector<const CalibrationPlanner*> sources;
  for (const CalibrationPlanner& c : map_planners) sources.push_back(&c);
  if (sources.empty()) sources.push_back(&planned);
  auto collect = [&](double threshold, int round) {
    std::vector<std::unique_ptr<planner::Planner>> planners;
    for (const CalibrationPlanner* c : sources) {
      planners.push_back(c->prototype->clone());
      planners.back()->params().set("tau", fmt::format("{:.9g}", threshold));
      planners.back()->validate();
    }
    std::vector<const planner::Planner*> prototypes;
    for (const auto& p : planners) prototypes.push_back(p.get());
    cal::CollectionConfig config = o.collection;
    config.seed = Rng::stream(o.collection.seed, static_cast<uint64_t>(round)).next_u64();
    ProgressBar bar(fmt::format("round {} at tau {}", round, threshold), "steps");
    cal::PlannerSteps steps = cal::collect_planner_steps(prototypes, models, config, bar.callback(), &interrupt_token());
    bar.finish();
    cal::score_steps(steps, models.classifier, maps.empty() ? nullptr : &maps);
    return steps;
  };
  auto on_round = [&](const cal::RoundRecord& r) {
    if (!o.json) print_round(r);
  };
  cal::RoundsResult rounds = cal::calibrate_rounds(collect, planned.initial, planned.reads_threshold, o.config, on_round);

  cal::ReportInputs inputs;
  inputs.method = o.method;
  planned.prototype->params().set("tau", fmt::format("{:.9g}", rounds.threshold));
  inputs.planner_params = json(planned.prototype->params().to_json());  // with tau = τ*
  inputs.config = o.config;
  inputs.collection = o.collection;
  inputs.corollary = corollary;
  inputs.horizon = horizon;
  inputs.random = &random.scored;
  inputs.world_model = &random.world_model;
  inputs.classifier = &models.classifier;
  inputs.lipschitz_random = random.lipschitz;
  inputs.lipschitz_random_position = random.lipschitz_position;
  if (!maps.empty()) inputs.maps = &maps;
  inputs.scope = certification_scope(maps, models.maze);
  const cal::CalibrationReport report = cal::build_report(std::move(rounds), inputs);

  json report_json = cal::to_json(report);
  if (!o.held_out_maps.empty()) {
    report_json["held_out_maps"] = check_held_out_maps(o, models, report.threshold);
  }
  write_json_file(out + "/report.json", report_json);
  write_text_file(out + "/report.md", calibration_markdown(report));
  if (report.certified) write_json_file(out + "/threshold.json", cal::threshold_json(report, models.hashes));
  if (o.json) {
    print_json(report_json);
  } else {
    print_calibration_summary(report, horizon, out);
    fmt::print("τ is {}\n", planner::threshold_scope_text(report.scope));
  }
  if (!report.certified && o.require_certified) {
    throw Error(fmt::format("no threshold was certified ({}); {}/threshold.json was not written", report.rounds.note,
                            out));
  }
}

json sample_complexity_report(const SampleComplexityConfig& o) {
  const bool paper_setting = o.k == 10 && o.delta == 0.05;
  json rows = json::array();
  for (double p : o.p_safe) {
    const cal::SampleComplexity s = cal::sample_complexity(o.k, p, o.delta);
    auto candidate = [&](double n) {
      const double probability = cal::probability_enough_safe(n, o.k, p);
      return json{{"n", n}, {"probability_k_safe", probability}, {"valid", probability >= 1.0 - o.delta}};
    };
    json row = {{"p_safe", p},
                {"eq9_printed", candidate(s.eq9_printed)},
                {"eq9_tabulated_formula", candidate(s.eq9_tabulated)},
                {"chernoff_exact", candidate(s.chernoff_exact)},
                {"binomial_quantile", candidate(static_cast<double>(s.binomial_quantile))}};
    row["paper"] = nullptr;
    if (paper_setting) {
      for (const paper::Table4Row& t : paper::kTable4) {
        if (std::fabs(t.p_safe - p) < 1e-12) {
          row["paper"] = {{"theoretical", candidate(t.theoretical)},
                          {"empirical_mean", t.empirical_mean},
                          {"empirical_std", t.empirical_std}};
        }
      }
    }
    json empirical = json::array();
    for (size_t i = 0; i < o.trials.size(); ++i) {
      const cal::EmpiricalSampleCount e =
          cal::empirical_sample_complexity(o.k, p, o.trials[i], Rng::stream(o.seed, i).next_u64());
      empirical.push_back({{"trials", o.trials[i]},
                           {"mean", e.mean},
                           {"std", e.std},
                           {"q95", e.q95},
                           {"within_eq9_printed", e.fraction_within(s.eq9_printed)},
                           {"within_quantile", e.fraction_within(static_cast<double>(s.binomial_quantile))}});
    }
    row["empirical"] = empirical;
    row["expected"] = o.k / p;
    rows.push_back(row);
  }
  return {{"k", o.k},
          {"delta", o.delta},
          {"seed", o.seed},
          {"valid_means", "P[Binomial(ceil N, p_safe) >= K] >= 1 - delta"},
          {"rows", rows}};
}

namespace {

struct SampleComplexityOptions {
  int k = 10;
  double delta = 0.05;
  std::string p_safe = "0.05,0.1,0.2,0.3,0.5", trials = "50,10000";
  uint64_t seed = 0;
  bool json = false;
};

void run_samplecomplexity(const SampleComplexityOptions& o) {
  SampleComplexityConfig config;
  config.k = o.k;
  config.delta = o.delta;
  config.seed = o.seed;
  config.p_safe = parse_list(o.p_safe, "--p-safe");
  config.trials.clear();
  for (double t : parse_list(o.trials, "--trials")) {
    if (t < 1 || t != std::floor(t) || t > 10'000'000) {
      throw Error(fmt::format("--trials expects whole numbers from 1 to 10,000,000 (got {})", t));
    }
    config.trials.push_back(static_cast<int>(t));
  }
  const std::vector<int>& trial_counts = config.trials;
  const bool paper_setting = o.k == 10 && o.delta == 0.05;
  const json report = sample_complexity_report(config);
  const json& rows = report["rows"];
  if (o.json) {
    print_json(report);
    return;
  }
  fmt::print("samples needed for K = {} safe ones with probability >= 1 - delta = {} (paper Appendix C, Table 4)\n",
             o.k, 1.0 - o.delta);
  fmt::print("each N is followed by P[Bin(ceil N, p) >= K]; '*' marks a valid 1 - delta bound\n\n");
  fmt::print("{:>6} | {:>16} | {:>16} | {:>16} | {:>16} | {:>16}", "p_safe", "Eq. 9 as printed", "paper's N",
             "Chernoff exact", "exact quantile", "Eq.9 with /p");
  for (int t : trial_counts) fmt::print(" | {:>22}", fmt::format("empirical, {} trials", t));
  fmt::print("\n");
  auto cell = [&](const json& c) {
    return fmt::format("{:>7.1f} {:.3f}{}", c["n"].get<double>(), c["probability_k_safe"].get<double>(),
                       c["valid"].get<bool>() ? "*" : " ");
  };
  for (const json& row : rows) {
    fmt::print("{:>6} | {:>16} | {:>16} | {:>16} | {:>16} | {:>16}", row["p_safe"].get<double>(),
               cell(row["eq9_printed"]), row["paper"].is_null() ? std::string("—") : cell(row["paper"]["theoretical"]),
               cell(row["chernoff_exact"]), cell(row["binomial_quantile"]), cell(row["eq9_tabulated_formula"]));
    for (const json& e : row["empirical"]) {
      fmt::print(" | {:>22}", fmt::format("{:.1f} ± {:.1f}, q95 {}", e["mean"].get<double>(), e["std"].get<double>(),
                                          e["q95"].get<int64_t>()));
    }
    fmt::print("\n");
  }
  if (paper_setting) {
    fmt::print("\npaper's empirical (50 trials): ");
    for (const paper::Table4Row& t : paper::kTable4) fmt::print("p {}: {} ± {}; ", t.p_safe, t.empirical_mean, t.empirical_std);
    fmt::print("\n");
  }
  fmt::print(
      "\nValid 1 - delta bounds: the exact binomial quantile (the smallest valid N), Eq. 9 as printed and the exact "
      "Chernoff solution (both conservative). The paper's tabulated 'theoretical N' is K/p + sqrt(2 K log(1/delta) / "
      "p), not Eq. 9: it is below the exact quantile, hence NOT a 1 - delta bound, wherever its probability above is "
      "under 1 - delta. Empirical means estimate K/p, the expected count, not a 1 - delta requirement; the 95th "
      "percentile estimates the exact quantile.\n");
}

}  // namespace

void register_calibrate_commands(CLI::App& app) {
  {
    auto o = std::make_shared<CalibrateOptions>();
    auto* cmd = app.add_subcommand("calibrate",
                                   "Planner-induced calibration of tau, the selection-bias analysis and the bounds");
    o->models.add_to(cmd);
    cmd->add_option("--data", o->data, "Dataset for the random-policy reference (default: RUN/dataset.bin)");
    cmd->add_option("--out", o->out, "Output folder (default: RUN/calib)");
    cmd->add_option("--maps", o->maps,
                    "Folder of maps (`slgp maps generate --out DIR`): certify tau for map-general models from "
                    "episodes over all of them (episode e on map e mod N) instead of --map's alone");
    cmd->add_option("--held-out-maps", o->held_out_maps,
                    "Folder of maps never calibrated on: after certifying, check tau* on planner episodes over them "
                    "(FSR and its upper bound, in report.json's held_out_maps)");
    PlannerFlags::add_to(cmd, o->method, o->settings, "Planner to calibrate");
    auto* target = cmd->add_option("--target-fsr", o->config.target_fsr, "Per-step FSR_plan to certify")
                       ->capture_default_str();
    auto* delta = cmd->add_option("--delta", o->delta,
                                  "Trajectory risk delta: target (delta - H L_c eps_wm) / H (Corollary 5.6)");
    delta->excludes(target);
    cmd->add_option("--epsilon", o->epsilon, "eps_wm for --delta: one-step (paper), one-step-euclidean, horizon")
        ->capture_default_str();
    cmd->add_option("--samples", o->collection.samples, "Executed planner steps per round (whole episodes)")
        ->capture_default_str();
    add_max_steps_flag(cmd, o->collection.max_steps);
    cmd->add_option("--seed", o->collection.seed, "Seed of starts, goals and planner noise")->capture_default_str();
    add_threads_flag(cmd, o->collection.threads);
    cmd->add_option("--confidence", o->config.confidence, "Confidence 1 - gamma of the test and the bounds")
        ->capture_default_str();
    cmd->add_option("--grid-step", o->config.grid_step, "Spacing of the descending tau grid")->capture_default_str();
    cmd->add_option("--holdout-fraction", o->config.holdout_fraction,
                    "Share of episodes held out of the choice of tau for the reported bounds")
        ->capture_default_str();
    cmd->add_option("--max-rounds", o->config.max_rounds, "Collection rounds at most")->capture_default_str();
    cmd->add_option("--tolerance", o->config.tolerance, "Tau is stable when a round moves it by at most this")
        ->capture_default_str();
    cmd->add_option("--initial-threshold", o->initial_threshold,
                    "Tau of the first round (default: the models' current tau)");
    cmd->add_flag("--no-open-loop", o->no_open_loop, "Skip executing every plan open loop (trajectory check)");
    cmd->add_flag("--json", o->json, "Machine-readable output");
    add_max_memory_option(cmd);
    cmd->callback([o] { run_calibrate(*o); });
  }
  {
    auto o = std::make_shared<SampleComplexityOptions>();
    auto* cmd = app.add_subcommand("samplecomplexity",
                                   "Samples needed for K safe trajectories: Eq. 9, Chernoff, exact (Table 4)");
    cmd->add_option("--k", o->k, "Safe samples wanted (K)")->capture_default_str();
    cmd->add_option("--delta", o->delta, "Failure probability delta")->capture_default_str();
    cmd->add_option("--p-safe", o->p_safe, "Comma-separated safe masses")->capture_default_str();
    cmd->add_option("--trials", o->trials, "Comma-separated Monte Carlo trial counts")->capture_default_str();
    cmd->add_option("--seed", o->seed, "Seed of the Monte Carlo trials")->capture_default_str();
    cmd->add_flag("--json", o->json, "Machine-readable output");
    cmd->callback([o] { run_samplecomplexity(*o); });
  }
}

}  // namespace slgp::app
