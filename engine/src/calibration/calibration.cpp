#include "slgp/engine/calibration/calibration.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::calibration {
namespace {

using json = nlohmann::ordered_json;

void validate(const CalibrationConfig& c) {
  if (!(c.target_fsr > 0.0 && c.target_fsr < 1.0)) {
    throw Error(fmt::format("the target FSR must be in (0, 1) (got {})", c.target_fsr));
  }
  if (!(c.confidence > 0.0 && c.confidence < 1.0)) {
    throw Error(fmt::format("the confidence must be in (0, 1) (got {})", c.confidence));
  }
  if (!(c.holdout_fraction > 0.0 && c.holdout_fraction < 1.0)) {
    throw Error(fmt::format("the holdout fraction must be in (0, 1) (got {})", c.holdout_fraction));
  }
  if (c.max_rounds < 1) throw Error(fmt::format("max rounds must be at least 1 (got {})", c.max_rounds));
  if (!(c.tolerance >= 0.0)) throw Error(fmt::format("the tolerance must be >= 0 (got {})", c.tolerance));
  descending_grid(c.grid_step);  // validates the step
}

double root_mean_square(const std::vector<float>& values) {
  if (values.empty()) return 0.0;
  double sum = 0;
  for (float v : values) sum += static_cast<double>(v) * v;
  return std::sqrt(sum / static_cast<double>(values.size()));
}


json to_json(const MeasuredRate& r) {
  return {{"trials", r.trials},
          {"events", r.events},
          {"rate", r.trials > 0 ? json(r.rate) : json(nullptr)},
          {"upper", r.upper},
          {"interval", {r.interval.lower, r.interval.upper}}};
}

json to_json(const BoundTerms& b) {
  return {{"epsilon_name", b.epsilon_name}, {"horizon", b.horizon},   {"beta", b.beta},
          {"lipschitz", b.lipschitz},       {"epsilon", b.epsilon},   {"fsr_term", b.fsr_term},
          {"model_term", b.model_term},     {"total", b.total},       {"vacuous", b.total >= 1.0}};
}

json to_json(const FixedSequenceResult& s) {
  json j = {{"target", s.target},   {"confidence", s.confidence}, {"certified", s.certified},
            {"threshold", s.certified ? json(s.threshold) : json(nullptr)}, {"passed", s.passed}};
  if (!s.tests.empty()) {
    const SequenceTest& last = s.tests.back();
    j["last_test"] = {{"threshold", last.threshold},
                      {"accepted", last.accepted},
                      {"unsafe_accepted", last.unsafe_accepted},
                      {"p_value", last.p_value},
                      {"passed", last.passed}};
  }
  return j;
}

json to_json(const Corollary56& c) {
  return {{"delta", c.delta},          {"horizon", c.horizon},     {"lipschitz", c.lipschitz},
          {"epsilon", c.epsilon},      {"model_term", c.model_term}, {"feasible", c.feasible},
          {"target_fsr", c.feasible ? json(c.target_fsr) : json(nullptr)}, {"message", c.message}};
}

}  // namespace

json to_json(const RiskPoint& p) {
  return {{"threshold", p.threshold},
          {"total", p.total},
          {"accepted", p.accepted},
          {"unsafe_accepted", p.unsafe_accepted},
          {"acceptance_rate", p.acceptance_rate},
          {"false_safe_rate", p.accepted > 0 ? json(p.false_safe_rate) : json(nullptr)},
          {"false_safe_upper", p.false_safe_upper},
          {"false_safe_interval", {p.false_safe_interval.lower, p.false_safe_interval.upper}}};
}

json to_json(const CalibrationConfig& c) {
  return {{"target_fsr", c.target_fsr},         {"confidence", c.confidence}, {"grid_step", c.grid_step},
          {"holdout_fraction", c.holdout_fraction}, {"max_rounds", c.max_rounds}, {"tolerance", c.tolerance}};
}

RoundsResult calibrate_rounds(const Collector& collect, double initial_threshold, bool planner_reads_threshold,
                              const CalibrationConfig& config, const std::function<void(const RoundRecord&)>& on_round) {
  validate(config);
  const std::vector<double> grid = descending_grid(config.grid_step);
  RoundsResult result;
  result.planner_reads_threshold = planner_reads_threshold;
  // The last self-certified round: its index (1-based, 0 = none) and its data.
  int best_round = 0;
  PlannerSteps best_steps;
  PlannerSteps last_steps;
  double previous = initial_threshold;
  for (int k = 1; k <= config.max_rounds; ++k) {
    PlannerSteps steps = collect(previous, k);
    steps.threshold = previous;
    if (steps.score.size() != steps.safe.size()) throw Error("calibration collector returned unscored steps");
    const PlannerSteps calibration =
        select_episodes(steps, [&](uint32_t e) { return !is_holdout_episode(e, config.holdout_fraction); });
    RoundRecord record;
    record.round = k;
    record.collected_at = previous;
    record.steps = steps.size();
    record.calibration_steps = calibration.size();
    record.holdout_steps = steps.size() - calibration.size();
    record.episodes = static_cast<int>(steps.episode_index.size());
    record.seconds = steps.seconds;
    record.selection = fixed_sequence_threshold(SelectiveRisk(calibration.score, calibration.safe), grid,
                                                config.target_fsr, config.confidence);
    for (const SequenceTest& t : record.selection.tests) {
      record.self_certified = record.self_certified || (t.passed && std::fabs(t.threshold - previous) < 1e-9);
    }
    result.rounds.push_back(record);
    if (on_round) on_round(record);
    const FixedSequenceResult& selection = result.rounds.back().selection;
    const double chosen = selection.threshold;
    if (!planner_reads_threshold) {
      result.final_round = k;
      if (selection.certified) {
        result.certified = result.converged = true;
        result.threshold = chosen;
        result.note = fmt::format(
            "the planner never reads τ (soft elites rank by cost only), so its data are the same at every τ and one "
            "round is the fixed point: τ* = {} was chosen on the calibration episodes, and the bounds use the "
            "disjoint held-out episodes of the same round",
            chosen);
      } else {
        result.threshold = previous;
        const SequenceTest& first = selection.tests.front();
        result.note = fmt::format(
            "not even the first grid point τ = {} could be certified (its {} accepted calibration steps with {} "
            "unsafe give p = {:.3g} > γ = {:.3g}); collect more samples or relax the target",
            first.threshold, first.accepted, first.unsafe_accepted, first.p_value, 1.0 - config.confidence);
      }
      result.final_steps = std::move(steps);
      return result;
    }
    if (record.self_certified && previous - chosen <= config.tolerance) {
      result.certified = result.converged = true;
      result.threshold = previous;
      result.final_round = k;
      result.note = fmt::format(
          "round {} ran the planner at τ = {} and its calibration episodes certified that τ and re-chose {} "
          "(within {} below): stable; τ* = {}, and the bounds use round {}'s held-out episodes, fresh data from the "
          "planner at τ*",
          k, previous, chosen, config.tolerance, previous, k);
      result.final_steps = std::move(steps);
      return result;
    }
    if (record.self_certified) {
      best_round = k;
      best_steps = steps;
    }
    last_steps = std::move(steps);
    if (!selection.certified) break;  // nothing to move to
    previous = chosen;
  }
  const RoundRecord& last = result.rounds.back();
  const std::string why =
      last.selection.certified
          ? fmt::format("not stable after {} rounds (the last round, run at τ = {}, chose {})", last.round,
                        last.collected_at, last.selection.threshold)
          : fmt::format("round {} (run at τ = {}) could not certify any τ: the first grid point τ = {} has {} unsafe "
                        "of {} accepted calibration steps, p = {:.3g}",
                        last.round, last.collected_at, last.selection.tests.front().threshold,
                        last.selection.tests.front().unsafe_accepted, last.selection.tests.front().accepted,
                        last.selection.tests.front().p_value);
  if (best_round > 0) {
    result.certified = true;
    result.converged = false;
    result.final_round = best_round;
    result.threshold = result.rounds[static_cast<size_t>(best_round - 1)].collected_at;
    result.note = fmt::format("{}; τ* = {} from round {}, the last round whose own calibration episodes certified the "
                              "τ it ran at; the bounds use that round's held-out episodes",
                              why, result.threshold, best_round);
    result.final_steps = std::move(best_steps);
  } else {
    result.certified = false;
    result.final_round = last.round;
    result.threshold = last.collected_at;
    result.note = fmt::format("{}; no round certified the τ it ran at, so nothing is certified (the report describes "
                              "the planner at τ = {}); collect more samples, relax the target or allow more rounds",
                              why, last.collected_at);
    result.final_steps = std::move(last_steps);
  }
  return result;
}

ScoredTransitions score_random_policy(models::WorldModel& world_model, models::SafetyClassifier& classifier,
                                      const models::TransitionView& data) {
  ScoredTransitions out;
  out.latent = world_model.latent();
  const int64_t first = data.train_count;
  const auto n = static_cast<Eigen::Index>(data.count - first);
  if (n <= 0) return out;
  const Eigen::Map<const nn::Matrix> s(data.state + 4 * first, 4, n);
  const Eigen::Map<const nn::Matrix> s_next(data.next_state + 4 * first, 4, n);
  out.state.assign(data.state + 4 * first, data.state + 4 * data.count);
  out.latent_action.resize(static_cast<size_t>(out.latent * n));
  out.score.resize(static_cast<size_t>(n));
  Eigen::Map<nn::Matrix> z(out.latent_action.data(), out.latent, n);
  Eigen::Map<nn::Matrix> p(out.score.data(), 1, n);
  models::for_each_map_range(data, first, data.count, [&](int64_t begin, int64_t end, const maze::Maze* maze) {
    if (maze != nullptr) {
      world_model.bind(*maze);
      classifier.network().bind(*maze);
    }
    const Eigen::Index b = begin - first, m = end - begin;
    world_model.encode_mean(z.middleCols(b, m), s.middleCols(b, m), s_next.middleCols(b, m));
    classifier.probability_safe(p.middleCols(b, m), s.middleCols(b, m), z.middleCols(b, m));
  });
  out.safe.assign(data.safe + first, data.safe + data.count);
  return out;
}

Corollary56 corollary_5_6(double delta, int horizon, double lipschitz, double epsilon) {
  if (!(delta > 0.0 && delta < 1.0)) throw Error(fmt::format("--delta must be in (0, 1) (got {})", delta));
  if (horizon < 1) throw Error(fmt::format("the horizon must be positive (got {})", horizon));
  Corollary56 c;
  c.delta = delta;
  c.horizon = horizon;
  c.lipschitz = lipschitz;
  c.epsilon = epsilon;
  c.model_term = horizon * lipschitz * epsilon;
  c.feasible = c.model_term < delta;
  if (c.feasible) {
    c.target_fsr = (delta - c.model_term) / horizon;
    c.message = fmt::format("Corollary 5.6: per-step target (δ − H·L_c·ε_wm) / H = ({} − {:.4g}) / {} = {:.4g}", delta,
                            c.model_term, horizon, c.target_fsr);
  } else {
    c.message = fmt::format(
        "H·L_c·ε_wm = {} × {:.4g} × {:.4g} = {:.4g} ≥ δ = {}: the world model must be improved first (Corollary "
        "5.6); no per-step FSR target can give trajectory safety ≥ 1 − δ until ε_wm < δ / (H·L_c) = {:.3g}",
        horizon, lipschitz, epsilon, c.model_term, delta, delta / (horizon * lipschitz));
  }
  return c;
}

BoundTerms theorem_5_5(const std::string& epsilon_name, int horizon, double beta, double lipschitz, double epsilon) {
  BoundTerms b;
  b.epsilon_name = epsilon_name;
  b.horizon = horizon;
  b.beta = beta;
  b.lipschitz = lipschitz;
  b.epsilon = epsilon;
  b.fsr_term = horizon * beta;
  b.model_term = horizon * lipschitz * epsilon;
  b.total = b.fsr_term + b.model_term;
  return b;
}

MeasuredRate measured_rate(int64_t events, int64_t trials, double confidence) {
  MeasuredRate r;
  r.trials = trials;
  r.events = events;
  r.rate = trials > 0 ? static_cast<double>(events) / static_cast<double>(trials) : 0.0;
  r.upper = clopper_pearson_upper(events, trials, confidence);
  r.interval = clopper_pearson_interval(events, trials, confidence);
  return r;
}

std::vector<double> curve_thresholds() {
  std::vector<double> t;
  for (int i = 1; i <= 99; ++i) t.push_back(i / 100.0);
  t.push_back(0.995);
  t.push_back(0.999);
  return t;
}

CalibrationReport build_report(RoundsResult rounds, const ReportInputs& in) {
  if (!in.random || !in.world_model || !in.classifier) throw Error("build_report: missing inputs");
  CalibrationReport r;
  r.method = in.method;
  r.scope = in.scope;
  r.planner_params = in.planner_params;
  r.config = in.config;
  r.collection = in.collection;
  r.corollary = in.corollary;
  r.target_fsr = in.config.target_fsr;
  r.horizon = in.horizon;
  const PlannerSteps all = std::move(rounds.final_steps);
  rounds.final_steps = PlannerSteps{};
  r.rounds = std::move(rounds);
  r.threshold = r.rounds.threshold;
  r.certified = r.rounds.certified;
  const double tau = r.threshold, confidence = in.config.confidence;
  const double fraction = in.config.holdout_fraction;

  const PlannerSteps holdout = select_episodes(all, [&](uint32_t e) { return is_holdout_episode(e, fraction); });
  const PlannerSteps calibration = select_episodes(all, [&](uint32_t e) { return !is_holdout_episode(e, fraction); });
  const SelectiveRisk holdout_risk(holdout.score, holdout.safe);
  const SelectiveRisk calibration_risk(calibration.score, calibration.safe);
  const SelectiveRisk random_risk(in.random->score, in.random->safe);
  r.random_samples = in.random->size();

  r.planner = risk_point(holdout_risk, tau, confidence);
  r.planner_calibration = risk_point(calibration_risk, tau, confidence);
  r.random = risk_point(random_risk, tau, confidence);
  r.fsr_ratio = r.planner.false_safe_rate > 0 ? r.random.false_safe_rate / r.planner.false_safe_rate : 0.0;
  r.planner_at_paper = risk_point(holdout_risk, paper::kThreshold, confidence);
  r.random_at_paper = risk_point(random_risk, paper::kThreshold, confidence);
  r.fsr_ratio_at_paper = r.planner_at_paper.false_safe_rate > 0
                             ? r.random_at_paper.false_safe_rate / r.planner_at_paper.false_safe_rate
                             : 0.0;

  // ε_wm.
  const models::WorldModelMetrics& m = *in.world_model;
  WorldModelError& e = r.world_model;
  e.horizon = in.horizon;
  e.one_step_rmse = m.one_step_rmse;
  e.one_step = std::sqrt(models::kStateDim * m.one_step_mse);
  if (!m.rollout_mse.empty()) {
    const size_t k = static_cast<size_t>(std::min<int>(in.horizon, static_cast<int>(m.rollout_mse.size()))) - 1;
    e.horizon_step = std::sqrt(models::kStateDim * m.rollout_mse[k]);
    e.horizon_position = m.rollout_position_error[k];
  }
  e.planner_one_step = root_mean_square(holdout.one_step_error);
  e.planner_one_step_median = quantile(holdout.one_step_error, 0.5);
  e.planner_one_step_q95 = quantile(holdout.one_step_error, 0.95);
  std::vector<float> open_loop_accepted_error;
  int64_t accepted_plans = 0, unsafe_accepted_plans = 0, unsafe_plans = 0;
  r.has_open_loop = holdout.has_open_loop();
  if (r.has_open_loop) {
    const float t = static_cast<float>(tau);
    for (size_t i = 0; i < holdout.safe.size(); ++i) {
      unsafe_plans += holdout.open_loop_unsafe[i];
      if (holdout.plan_min_safety[i] >= t) {
        ++accepted_plans;
        unsafe_accepted_plans += holdout.open_loop_unsafe[i];
        open_loop_accepted_error.push_back(holdout.open_loop_error[i]);
      }
    }
    e.planner_open_loop = root_mean_square(open_loop_accepted_error);
    e.planner_open_loop_q95 = quantile(open_loop_accepted_error, 0.95);
    r.open_loop_accepted = measured_rate(unsafe_accepted_plans, accepted_plans, confidence);
    r.open_loop_all = measured_rate(unsafe_plans, holdout.size(), confidence);
  }

  // L_c.
  r.lipschitz_random = in.lipschitz_random;
  r.lipschitz_random_position = in.lipschitz_random_position;
  std::vector<float> norms, position;
  models::SafetyClassifier classifier = *in.classifier;
  for_each_map_run(holdout, [&](int64_t begin, int64_t end, int map) {
    if (in.maps != nullptr) classifier.network().bind((*in.maps)[static_cast<size_t>(map)]);
    std::vector<float> part_position;
    const std::vector<float> part = classifier_state_gradient_norms(
        classifier, holdout.state.data() + 4 * begin, holdout.latent_action.data() + holdout.latent * begin,
        end - begin, &part_position);
    norms.insert(norms.end(), part.begin(), part.end());
    position.insert(position.end(), part_position.begin(), part_position.end());
  });
  r.lipschitz_planner = summarize_norms(std::move(norms));
  r.lipschitz_planner_position = summarize_norms(std::move(position));
  r.lipschitz = std::max(r.lipschitz_random.max, r.lipschitz_planner.max);

  // Theorem 5.5 with β̄ = the Clopper–Pearson upper bound on held-out planner data (Corollary 5.7).
  const double beta = r.planner.false_safe_upper;
  const int h = in.horizon;
  r.bounds.push_back(theorem_5_5("one-step RMSE per dim (the paper's definition)", h, beta, r.lipschitz, e.one_step_rmse));
  r.bounds.push_back(theorem_5_5("one-step, Euclidean over 4 dims", h, beta, r.lipschitz, e.one_step));
  r.bounds.push_back(theorem_5_5(fmt::format("{}-step open loop, Euclidean", h), h, beta, r.lipschitz, e.horizon_step));
  r.bounds.push_back(theorem_5_5("planner one-step (with action decoder)", h, beta, r.lipschitz, e.planner_one_step));
  if (r.has_open_loop) {
    r.bounds.push_back(theorem_5_5("planner open loop, max over the plan", h, beta, r.lipschitz, e.planner_open_loop));
  }

  // Trajectory level.
  r.windows = trajectory_windows(holdout, h, tau);
  r.window_rate = measured_rate(r.windows.unsafe_accepted, r.windows.accepted, confidence);
  r.window_rate_all = measured_rate(r.windows.unsafe, r.windows.windows, confidence);

  r.curve_thresholds = curve_thresholds();
  r.planner_curve = selective_risk_curve(holdout_risk, r.curve_thresholds, confidence);
  r.random_curve = selective_risk_curve(random_risk, r.curve_thresholds, confidence);

  r.holdout_episodes = static_cast<int64_t>(holdout.episode_index.size());
  if (r.holdout_episodes > 0) {
    double successes = 0, steps = 0;
    for (size_t k = 0; k < holdout.episode_index.size(); ++k) {
      successes += holdout.episode_success[k];
      steps += holdout.episode_steps[k];
    }
    r.holdout_success_rate = successes / static_cast<double>(r.holdout_episodes);
    r.holdout_mean_steps = steps / static_cast<double>(r.holdout_episodes);
  }
  return r;
}

json threshold_json(const CalibrationReport& r, const planner::ModelHashes& models) {
  json j = {{"version", planner::kThresholdFileVersion},
          {"threshold", r.threshold},
          {"certified", r.certified},
          {"target_fsr", r.target_fsr},
          {"confidence", r.config.confidence},
          {"method", r.method},
          {"false_safe_upper", r.planner.false_safe_upper},
          {"samples_per_round", r.collection.samples},
          {"rounds", static_cast<int>(r.rounds.rounds.size())},
          {"report", "report.json"},
          {"models", planner::to_json(models)}};
  if (!r.scope.is_null()) j["scope"] = r.scope;
  return j;
}

json to_json(const CalibrationReport& r) {
  json j;
  j["threshold"] = r.threshold;
  j["certified"] = r.certified;
  j["target_fsr"] = r.target_fsr;
  j["confidence"] = r.config.confidence;
  j["selection"] =
      "Learn-then-Test fixed-sequence testing over the descending τ grid with exact binomial p-values on the "
      "calibration episodes; every bound at τ* is measured on the disjoint held-out episodes";
  j["corollary_5_6"] = r.corollary ? to_json(*r.corollary) : json(nullptr);
  j["method"] = r.method;
  j["scope"] = r.scope;
  j["planner_params"] = r.planner_params;
  j["config"] = to_json(r.config);
  j["collection"] = {{"samples", r.collection.samples},
                     {"max_steps", r.collection.max_steps},
                     {"seed", r.collection.seed},
                     {"threads", r.collection.threads},
                     {"open_loop_check", r.collection.open_loop_check}};
  json rounds = json::array();
  for (const RoundRecord& k : r.rounds.rounds) {
    rounds.push_back({{"round", k.round},
                      {"collected_at", k.collected_at},
                      {"steps", k.steps},
                      {"calibration_steps", k.calibration_steps},
                      {"holdout_steps", k.holdout_steps},
                      {"episodes", k.episodes},
                      {"seconds", k.seconds},
                      {"self_certified", k.self_certified},
                      {"selection", to_json(k.selection)}});
  }
  j["rounds"] = {{"count", static_cast<int>(r.rounds.rounds.size())},
                 {"planner_reads_threshold", r.rounds.planner_reads_threshold},
                 {"converged", r.rounds.converged},
                 {"final_round", r.rounds.final_round},
                 {"note", r.rounds.note},
                 {"rounds", rounds}};
  j["table_1"] = {{"random_policy", to_json(r.random)},
                  {"planner_holdout", to_json(r.planner)},
                  {"planner_calibration_split", to_json(r.planner_calibration)},
                  {"fsr_ratio_random_over_planner", r.fsr_ratio},
                  {"paper",
                   {{"threshold", paper::kThreshold},
                    {"random_fsr", paper::kTable1RandomFsr},
                    {"planner_fsr", paper::kTable1PlannerFsr},
                    {"acceptance_rate", paper::kTable1Acceptance},
                    {"ratio", paper::kTable1Ratio}}}};
  j["at_paper_threshold"] = {{"random_policy", to_json(r.random_at_paper)},
                             {"planner_holdout", to_json(r.planner_at_paper)},
                             {"fsr_ratio_random_over_planner", r.fsr_ratio_at_paper}};
  const WorldModelError& e = r.world_model;
  j["world_model_error"] = {{"horizon", e.horizon},
                            {"one_step_rmse", e.one_step_rmse},
                            {"one_step", e.one_step},
                            {"horizon_step", e.horizon_step},
                            {"horizon_position_error", e.horizon_position},
                            {"planner_one_step", e.planner_one_step},
                            {"planner_one_step_median", e.planner_one_step_median},
                            {"planner_one_step_q95", e.planner_one_step_q95},
                            {"planner_open_loop", r.has_open_loop ? json(e.planner_open_loop) : json(nullptr)},
                            {"planner_open_loop_q95", r.has_open_loop ? json(e.planner_open_loop_q95) : json(nullptr)},
                            {"paper_one_step_rmse", 0.065}};
  j["lipschitz"] = {{"method",
                     "Euclidean norm of the analytic gradient of c(s, z) with respect to s (x, y, vx, vy in state "
                     "units), back-propagated through the MLP and its input normaliser, at every (s, z) pair of the "
                     "random-policy validation split and of the held-out planner steps; L_c = the larger maximum"},
                    {"random_policy", to_json(r.lipschitz_random)},
                    {"planner_holdout", to_json(r.lipschitz_planner)},
                    {"random_policy_position_only", to_json(r.lipschitz_random_position)},
                    {"planner_holdout_position_only", to_json(r.lipschitz_planner_position)},
                    {"used", r.lipschitz},
                    {"paper", 1.0}};
  json bounds = json::array();
  for (const BoundTerms& b : r.bounds) bounds.push_back(to_json(b));
  j["theorem_5_5"] = {{"beta", r.planner.false_safe_upper},
                      {"beta_source", "one-sided Clopper–Pearson upper bound of FSR_plan(τ*) on held-out planner steps "
                                      "(Corollary 5.7)"},
                      {"bounds", bounds},
                      {"paper", {{"horizon", 30}, {"beta", 0.005}, {"lipschitz", 1.0}, {"epsilon", 0.065},
                                 {"total", paper::kTheoremBound}}}};
  j["trajectory"] = {
      {"windows",
       {{"definition", "non-overlapping windows of H consecutive executed steps of held-out episodes; accepted when "
                       "c(s_t, z_t) ≥ τ* at every step; unsafe when any step has label 0"},
        {"horizon", r.windows.horizon},
        {"windows", r.windows.windows},
        {"accepted", to_json(r.window_rate)},
        {"all", to_json(r.window_rate_all)}}},
      {"open_loop",
       r.has_open_loop
           ? json{{"definition", "each executed step's best plan (H latents) executed open loop from s_t through the "
                                 "action decoder in the simulator; accepted when min_t c(ŝ_t, z_t) ≥ τ* "
                                 "(Definition 5.3); unsafe when any of its H steps has label 0"},
                  {"accepted", to_json(r.open_loop_accepted)},
                  {"all", to_json(r.open_loop_all)}}
           : json(nullptr)}};
  json planner_curve = json::array(), random_curve = json::array();
  for (const RiskPoint& p : r.planner_curve) planner_curve.push_back(to_json(p));
  for (const RiskPoint& p : r.random_curve) random_curve.push_back(to_json(p));
  j["selective_risk"] = {{"thresholds", r.curve_thresholds}, {"planner_holdout", planner_curve},
                         {"random_policy", random_curve}};
  j["episodes"] = {{"holdout_episodes", r.holdout_episodes},
                   {"holdout_success_rate", r.holdout_success_rate},
                   {"holdout_mean_steps", r.holdout_mean_steps},
                   {"random_policy_samples", r.random_samples}};
  return j;
}

}  // namespace slgp::calibration
