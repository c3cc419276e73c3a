// The calibration report as Markdown, one function per section (calibration_markdown.h).
#include "calibration_markdown.h"

#include <cmath>

#include <fmt/format.h>

#include "slgp/engine/paper_numbers.h"

namespace slgp::app {
namespace {

using calibration::BoundTerms;
using calibration::CalibrationReport;
using calibration::GradientNormSummary;
using calibration::MeasuredRate;
using calibration::RiskPoint;
using calibration::RoundRecord;

std::string percent(double v, int digits = 2) { return fmt::format("{:.{}f}%", 100.0 * v, digits); }
std::string fsr_text(const RiskPoint& p) { return p.accepted > 0 ? percent(p.false_safe_rate, 3) : "— (none accepted)"; }
std::string rate_text(const MeasuredRate& r) { return r.trials > 0 ? percent(r.rate, 2) : "—"; }
std::string thousands(int n) { return n >= 1000 ? fmt::format("{},{:03d}", n / 1000, n % 1000) : fmt::format("{}", n); }
int confidence_percent(const CalibrationReport& r) { return static_cast<int>(std::round(100 * r.config.confidence)); }

// Appends lines to a Markdown document.
struct Lines {
  std::string md;
  void operator()(const std::string& s) { md += s + "\n"; }
};

void headline_and_rounds(Lines& line, const CalibrationReport& r) {
  const int cp = confidence_percent(r);
  line("# Planner-induced calibration and safety bounds");
  line("");
  if (r.certified) {
    line(fmt::format("**τ\\* = {}** certifies FSR_plan(τ\\*) ≤ {} per step at {}% confidence for `{}` (H = {}).",
                     r.threshold, r.target_fsr, cp, r.method, r.horizon));
  } else {
    line(fmt::format("**No threshold was certified** for FSR_plan ≤ {} at {}% confidence: {}.", r.target_fsr, cp,
                     r.rounds.note));
  }
  if (r.corollary) line(fmt::format("\nTarget from δ = {}: {}.", r.corollary->delta, r.corollary->message));
  line("");
  line("**How τ was chosen.** Learn-then-Test: fixed-sequence testing of H₀: FSR_plan(τ) > β over the descending grid "
       "1 − step, 1 − 2·step, … with exact binomial p-values P[Bin(m, β) ≤ k] (k unsafe among m accepted), stopping at "
       "the first τ not rejected; τ\\* is the last rejected one. The test uses only the *calibration* episodes of a "
       "round; every number at τ\\* below is measured on the disjoint *held-out* episodes (" +
       percent(r.config.holdout_fraction, 0) + " of each round's episodes), which played no part in choosing τ\\*.");
  line("");
  line(fmt::format("Rounds ({}; {}):", r.rounds.rounds.size(), r.rounds.note));
  line("");
  line("| round | planner τ | chosen τ | grid points certified | planner τ certified | steps (calibration / held "
       "out) | episodes | seconds |");
  line("|---|---|---|---|---|---|---|---|");
  for (const RoundRecord& k : r.rounds.rounds) {
    line(fmt::format("| {}{} | {} | {} | {} | {} | {} ({} / {}) | {} | {:.0f} |", k.round,
                     k.round == r.rounds.final_round ? " (reported)" : "", k.collected_at,
                     k.selection.certified ? fmt::format("{}", k.selection.threshold) : std::string("none"),
                     k.selection.passed, k.self_certified ? "yes" : "no", k.steps, k.calibration_steps,
                     k.holdout_steps, k.episodes, k.seconds));
  }
  line("");
}

std::string ratio_text(double ratio, const RiskPoint& planner) {
  if (planner.accepted == 0 || planner.false_safe_rate == 0) return "undefined (no unsafe accepted planner step)";
  return fmt::format("{:.2f}× ({})", ratio,
                     ratio >= 1 ? "random data overestimate the planner's FSR, as in the paper"
                                : "random data underestimate the planner's FSR: the opposite direction to the paper");
}

void selection_bias(Lines& line, const CalibrationReport& r) {
  const int cp = confidence_percent(r);
  line("## Selection bias (Table 1)");
  line("");
  line(fmt::format("FSR = unsafe accepted / accepted (accepted: c(s, z) ≥ τ). Bounds: Clopper–Pearson, one-sided {}% "
                   "upper and two-sided {}% interval.",
                   cp, cp));
  line("");
  line("| data | τ | steps | accepted | acceptance rate | FSR | upper bound | interval |");
  line("|---|---|---|---|---|---|---|---|");
  auto row = [&](const std::string& name, const RiskPoint& p) {
    line(fmt::format("| {} | {} | {} | {} | {} | {} | {} | [{}, {}] |", name, p.threshold, p.total, p.accepted,
                     percent(p.acceptance_rate, 1), fsr_text(p), percent(p.false_safe_upper, 3),
                     percent(p.false_safe_interval.lower, 3), percent(p.false_safe_interval.upper, 3)));
  };
  row("random policy (validation split)", r.random);
  row("planner, held out", r.planner);
  row("planner, calibration split", r.planner_calibration);
  row("random policy", r.random_at_paper);
  row("planner, held out", r.planner_at_paper);
  const std::string paper_data = fmt::format("{:g} | {}", paper::kThreshold, thousands(paper::kTable1Steps));
  line(fmt::format("| paper: random policy | {} | — | — | {} | — | — |", paper_data, percent(paper::kTable1RandomFsr)));
  line(fmt::format("| paper: planner | {} | — | {} | {} | — | — |", paper_data, percent(paper::kTable1Acceptance, 1),
                   percent(paper::kTable1PlannerFsr)));
  line("");
  line(fmt::format("FSR_random / FSR_plan at τ\\* = {}: {}; at the paper's τ = {:g}: {}. Paper: {:g}× ({} vs {}).",
                   r.threshold, ratio_text(r.fsr_ratio, r.planner), paper::kThreshold,
                   ratio_text(r.fsr_ratio_at_paper, r.planner_at_paper), paper::kTable1Ratio,
                   percent(paper::kTable1RandomFsr), percent(paper::kTable1PlannerFsr)));
  line("");
}

void world_model_error(Lines& line, const CalibrationReport& r) {
  const calibration::WorldModelError& e = r.world_model;
  line("## World-model error ε_wm");
  line("");
  line("| ε_wm | value (state units) |");
  line("|---|---|");
  line(fmt::format("| one-step RMSE per dimension (paper: {:g}) | {:.5f} |", paper::kOneStepRmse, e.one_step_rmse));
  line(fmt::format("| one-step RMS Euclidean error over (x, y, vx, vy) | {:.5f} |", e.one_step));
  line(fmt::format("| {}-step open-loop RMS Euclidean error (validation windows) | {:.5f} |", e.horizon, e.horizon_step));
  line(fmt::format("| {}-step open-loop mean position error | {:.5f} |", e.horizon, e.horizon_position));
  line(fmt::format("| planner one-step ‖ŝ₁ − s_(t+1)‖ on held-out steps (world model + action decoder): RMS / median / "
                   "95th percentile | {:.5f} / {:.5f} / {:.5f} |",
                   e.planner_one_step, e.planner_one_step_median, e.planner_one_step_q95));
  if (r.has_open_loop) {
    line(fmt::format("| planner open loop max_t ‖ŝ_t − s\\*_t‖ over accepted plans: RMS / 95th percentile | {:.4f} / {:.4f} |",
                     e.planner_open_loop, e.planner_open_loop_q95));
  }
  line("");
}

void lipschitz(Lines& line, const CalibrationReport& r) {
  line("## Lipschitz constant L_c of c with respect to the state");
  line("");
  line("‖∇_s c(s, z)‖₂ by the analytic gradient through the MLP and its normaliser, in state units (per cell, per "
       "cell/s). The maximum over data is a lower estimate of the global constant the theorem assumes.");
  line("");
  line("| data | pairs | max | 99.9% | 99% | 95% | median |");
  line("|---|---|---|---|---|---|---|");
  auto row = [&](const std::string& name, const GradientNormSummary& s) {
    line(fmt::format("| {} | {} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.4f} |", name, s.samples, s.max, s.q999, s.q99,
                     s.q95, s.median));
  };
  row("random policy, all 4 dims", r.lipschitz_random);
  row("planner held out, all 4 dims", r.lipschitz_planner);
  row("random policy, position only", r.lipschitz_random_position);
  row("planner held out, position only", r.lipschitz_planner_position);
  line(fmt::format("\nL_c used below: {:.3f} (paper: L_c ≈ {:g}, not estimated).", r.lipschitz, paper::kLipschitz));
  line("");
}

void theorem_bound(Lines& line, const CalibrationReport& r) {
  line("## Theorem 5.5: P[trajectory unsafe] ≤ H·β̄ + H·L_c·ε_wm");
  line("");
  line(fmt::format("β̄ = {} (Corollary 5.7: {}% Clopper–Pearson upper bound of FSR_plan(τ\\*) on held-out steps), H = {}.",
                   percent(r.planner.false_safe_upper, 3), confidence_percent(r), r.horizon));
  line("");
  line("| ε_wm | ε | H·β̄ | H·L_c·ε | bound |");
  line("|---|---|---|---|---|");
  for (const BoundTerms& b : r.bounds) {
    line(fmt::format("| {} | {:.5f} | {:.4f} | {:.4f} | {:.4f}{} |", b.epsilon_name, b.epsilon, b.fsr_term,
                     b.model_term, b.total, b.total >= 1 ? " (vacuous)" : ""));
  }
  const double fsr_term = paper::kHorizon * paper::kTargetFsr;
  const double model_term = paper::kHorizon * paper::kLipschitz * paper::kOneStepRmse;
  line(fmt::format("| paper: β = {:g}, L_c = {:g}, ε = {:g} | {:g} | {:.2f} | {:.2f} | {:.2f}{} |", paper::kTargetFsr,
                   paper::kLipschitz, paper::kOneStepRmse, paper::kOneStepRmse, fsr_term, model_term,
                   paper::kTheoremBound, paper::kTheoremBound >= 1 ? " (vacuous)" : ""));
  line("");
}

void trajectory_rates(Lines& line, const CalibrationReport& r) {
  line("## Trajectory-level safety, measured directly");
  line("");
  line("| measurement | trials | unsafe | rate | upper bound | interval |");
  line("|---|---|---|---|---|---|");
  auto row = [&](const std::string& name, const MeasuredRate& m) {
    line(fmt::format("| {} | {} | {} | {} | {} | [{}, {}] |", name, m.trials, m.events, rate_text(m),
                     percent(m.upper, 2), percent(m.interval.lower, 2), percent(m.interval.upper, 2)));
  };
  row(fmt::format("H = {} executed steps, all accepted (c ≥ τ\\*)", r.horizon), r.window_rate);
  row(fmt::format("H = {} executed steps, any", r.horizon), r.window_rate_all);
  if (r.has_open_loop) {
    row("accepted plan (min_t c(ŝ_t, z_t) ≥ τ\\*) executed open loop", r.open_loop_accepted);
    row("any plan executed open loop", r.open_loop_all);
  }
  line("");
  line(fmt::format("Held-out episodes: {}, success rate {}, mean length {:.0f} steps.", r.holdout_episodes,
                   percent(r.holdout_success_rate, 1), r.holdout_mean_steps));
  line("");
}

// The curve every 0.05 and above 0.99 (report.json has every grid point).
bool shown_in_markdown(double threshold) {
  const long hundredths = std::lround(threshold * 100);
  return (std::fabs(threshold * 100 - static_cast<double>(hundredths)) < 1e-9 && hundredths % 5 == 0) ||
         threshold > 0.99;
}

void selective_risk(Lines& line, const CalibrationReport& r) {
  line("## Selective risk: FSR against acceptance rate");
  line("");
  line("Every 0.05 here; `report.json` has 0.01 … 0.99, 0.995, 0.999 (`selective_risk`).");
  line("");
  line("| τ | random: acceptance | random: FSR | random: upper | planner: acceptance | planner: FSR | planner: upper |");
  line("|---|---|---|---|---|---|---|");
  for (size_t i = 0; i < r.curve_thresholds.size(); ++i) {
    const double t = r.curve_thresholds[i];
    if (!shown_in_markdown(t)) continue;
    const RiskPoint& a = r.random_curve[i];
    const RiskPoint& b = r.planner_curve[i];
    line(fmt::format("| {} | {} | {} | {} | {} | {} | {} |", t, percent(a.acceptance_rate, 1), fsr_text(a),
                     percent(a.false_safe_upper, 3), percent(b.acceptance_rate, 1), fsr_text(b),
                     percent(b.false_safe_upper, 3)));
  }
  line("");
  line("Caveat: steps (and windows) within one episode are not independent; the Clopper–Pearson bounds treat them as "
       "independent trials, as the paper does. Episodes are independent.");
}

}  // namespace

std::string calibration_markdown(const CalibrationReport& report) {
  Lines line;
  headline_and_rounds(line, report);
  selection_bias(line, report);
  world_model_error(line, report);
  lipschitz(line, report);
  theorem_bound(line, report);
  trajectory_rates(line, report);
  selective_risk(line, report);
  return line.md;
}

}  // namespace slgp::app
