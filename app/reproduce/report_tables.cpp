// One function per table of the report (report_tables.h). Each says where its
// numbers are in the seed folders, the paper's numbers (paper_numbers.h), the
// tolerance that decides "agrees", and why ours differs when it does.
#include "report_tables.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "../cli_common.h"
#include "slgp/engine/paper_numbers.h"
#include "pipeline.h"
#include "slgp/engine/colordoor.h"
#include "slgp/engine/planner/planner.h"

namespace slgp::app::reproduce {
namespace {

using json = ordered_json;

// How far a number may be from the paper's and still "agree" (absolute, in the
// table's units; fractions for rates), per table.
constexpr double kSuccessTolerance = 0.15, kGoalTolerance = 0.5, kWallTolerance = 0.08,
                 kRouteTolerance = 0.15;                      // Table 2 and route accuracy
constexpr double kViolationTolerance = 0.1, kAblationRouteTolerance = 0.2,
                 kAblationGoalTolerance = 1.0;                // Table 3
constexpr double kEmpiricalRelativeTolerance = 0.15;         // Table 4: Monte Carlo noise, relative to the paper's
constexpr double kSweepWallTolerance = 0.1;                  // Table 6

const std::string kQuickPrefix = "quick profile; ";
std::string quick_prefix(const ReportContext& c) { return c.quick ? kQuickPrefix : ""; }

std::string paper_tau() { return fmt::format("τ = {:g}", paper::kThreshold); }

// The wall-contact floor beside an ablation table: the privileged reference on
// the route episodes, and our objective on the same episodes.
std::string floor_sentence(const ReportContext& c) {
  auto wall = [&](const char* method) {
    return c.over([&](const SeedData& s) { return method_value(s.routes, method, "/wall_contact/mean"); });
  };
  const Stat floor = wall("reference_lang"), ours = wall("slgp_lang");
  if (floor.empty()) return "";
  return fmt::format("Wall-contact floor on the route episodes (the privileged reference_lang): {}; our objective "
                     "(slgp_lang) there: {}.\n\n",
                     format_stat(floor, Unit::kPercent, 1), format_stat(ours, Unit::kPercent, 1));
}

// ---- Table 1 ---------------------------------------------------------------

// Table 1 for one objective: ours (slgp, whose τ the run uses) or the paper's (slgp_paper).
struct Table1Variant {
  json SeedData::*calib;
  const char* method;
  const char* key;
  const char* title;
  bool paper_objective;
};

Section table1(const ReportContext& c, const Table1Variant& v) {
  const auto calib = [&](const char* pointer) { return from(v.calib, pointer); };
  // The reasons differ by objective: the paper's planner spends its steps at walls, ours keeps off them.
  const std::string bias =
      v.paper_objective ? "the paper objective's accepted steps lie next to walls, where the classifier errs, so the "
                          "planner's FSR is higher, not lower (docs/RESULTS.md, Calibration)"
                        : "our objective keeps the planner off the walls (docs/PLANNER.md), so few or none of its "
                          "accepted steps are unsafe: the ratio is large or undefined";
  const std::string acceptance =
      v.paper_objective ? "the paper objective's planner spends long stretches stuck at walls (Table 2 notes), so "
                          "fewer of its steps are accepted"
                        : "our objective's steps keep clear of walls, where the classifier accepts nearly everything";
  const Stat certified = c.over([&](const SeedData& s) {
    const json& report = s.*v.calib;
    return report.is_null() ? kNaN : (report.value("certified", false) ? 1.0 : 0.0);
  });
  const std::string not_certified =
      !certified.empty() && certified.mean < 1.0
          ? fmt::format("{}not certified in {:.0f} of {} seeds (too few accepted steps): those seeds keep "
                        "the paper's {} and report their data at it",
                        quick_prefix(c), (1.0 - certified.mean) * certified.values.size(), certified.values.size(),
                        paper_tau())
          : "";
  const std::string at_paper = ", " + paper_tau();
  // The FSR ratio random / planner is undefined where the planner's FSR is 0 (the
  // calibration JSON stores 0 there): such seeds are left out of the mean, and a
  // row whose every seed has it says so instead of showing 0.
  const auto ratio = [&](const char* planner_fsr, const char* value) -> Getter {
    const Getter planner = calib(planner_fsr), stored = calib(value);
    return [planner, stored](const SeedData& s) { return planner(s) > 0 ? stored(s) : kNaN; };
  };
  const auto undefined_note = [&](const char* planner_fsr) {
    const Stat fsr = c.over(calib(planner_fsr));
    const bool every_seed = !fsr.empty() && std::all_of(fsr.values.begin(), fsr.values.end(), [](double f) { return f == 0; });
    return every_seed ? std::string("undefined: no accepted planner step is unsafe on any seed (planner FSR 0), so the "
                                    "ratio is infinite in the paper's direction")
                      : std::string();
  };
  constexpr const char* kPaperPlannerFsr = "/at_paper_threshold/planner_holdout/false_safe_rate";
  constexpr const char* kCalibratedPlannerFsr = "/table_1/planner_holdout/false_safe_rate";
  const std::vector<RowSpec> specs = {
      RowSpec("FSR, random policy" + at_paper, calib("/at_paper_threshold/random_policy/false_safe_rate"),
              paper::kTable1RandomFsr, Unit::kPercent, 2)
          .within(0.003, "classifier trained on other data"),
      RowSpec("FSR, planner (held out)" + at_paper, calib("/at_paper_threshold/planner_holdout/false_safe_rate"),
              paper::kTable1PlannerFsr, Unit::kPercent, 2)
          .within(0.002, bias),
      RowSpec("acceptance, planner" + at_paper, calib("/at_paper_threshold/planner_holdout/acceptance_rate"),
              paper::kTable1Acceptance, Unit::kPercent, 1)
          .within(0.05, acceptance),
      RowSpec("FSR ratio random / planner" + at_paper,
              ratio(kPaperPlannerFsr, "/at_paper_threshold/fsr_ratio_random_over_planner"), paper::kTable1Ratio,
              Unit::kNumber, 2)
          .within(0.3, bias)
          .noted(undefined_note(kPaperPlannerFsr)),
      RowSpec("calibrated τ*", calib("/threshold"), paper::kThreshold, Unit::kNumber, 3)
          .within(0.05, fmt::format("τ* is certified by fixed-sequence testing on our planner's own data "
                                    "(CALIBRATION.md); the paper's {:g} came from its planner and classifier",
                                    paper::kThreshold))
          .noted(not_certified),
      RowSpec("FSR, planner (held out), τ*", calib("/table_1/planner_holdout/false_safe_rate"), std::nullopt,
              Unit::kPercent, 2),
      RowSpec("FSR upper bound (Clopper–Pearson 95%), planner, τ*", calib("/table_1/planner_holdout/false_safe_upper"),
              paper::kTargetFsr, Unit::kPercent, 2)
          .within(0.0, "with few accepted steps the Clopper–Pearson bound cannot certify the target")
          .or_meets_target(fmt::format("meets the target FSR_plan ≤ {:g}%", 100 * paper::kTargetFsr)),
      RowSpec("FSR, random policy, τ*", calib("/table_1/random_policy/false_safe_rate"), std::nullopt, Unit::kPercent,
              2),
      RowSpec("acceptance, planner, τ*", calib("/table_1/planner_holdout/acceptance_rate"), std::nullopt,
              Unit::kPercent, 1),
      RowSpec("FSR ratio random / planner, τ*",
              ratio(kCalibratedPlannerFsr, "/table_1/fsr_ratio_random_over_planner"), std::nullopt, Unit::kNumber, 2)
          .noted(undefined_note(kCalibratedPlannerFsr)),
  };
  const std::vector<Row> rows = evaluate_rows(c, specs);
  Section s{v.key, {{"rows", rows_json(rows)}, {"certified_fraction", to_json(certified)}, {"method", v.method}}, ""};
  s.markdown = std::string(v.title) +
               fmt::format("Planner-induced calibration of `{}` ({} executed steps per seed; FSR = unsafe accepted / "
                           "accepted). Seeds with a certified τ*: {}.\n\n",
                           v.method, c.profile.calibration_samples,
                           certified.empty() ? std::string("—")
                                             : fmt::format("{:.0f} of {}", certified.mean * certified.values.size(),
                                                           certified.values.size())) +
               rows_markdown(rows, c.seeds.size()) + "\n";
  return s;
}

// ---- Table 2 ---------------------------------------------------------------

std::string table2_note(const ReportContext& c, const paper::Table2Row& p, const Stat& success, const Stat& goal,
                        const Stat& wall, const Stat& route) {
  if (success.empty()) return "not measured (the phase's output is missing)";
  const bool lang = planner::method_uses_language(p.method);
  std::vector<std::string> parts;
  if (p.success && std::fabs(success.mean - *p.success) > kSuccessTolerance)
    parts.push_back("success: goals above a wall segment trap every planner (a 30-step plan from rest "
                    "reaches ~3 cells, RESULTS.md)");
  if (p.goal && std::fabs(goal.mean - *p.goal) > kGoalTolerance)
    parts.push_back("goal distance: an episode ends at ‖p − goal‖ < 1, so a success ends near 0.95; "
                    "trapped episodes add large distances");
  if (p.wall && wall.mean > *p.wall + kWallTolerance)
    parts.push_back("wall contact: steps spent pressed against a wall count as contact");
  if (p.wall && wall.mean < *p.wall - kWallTolerance)
    parts.push_back(planner::method_traits(p.method).our_objective
                        ? "wall contact: lower than the paper's, our objective keeps off the walls (docs/PLANNER.md)"
                        : "wall contact: lower than the paper's");
  if (p.route && !route.empty() && std::fabs(route.mean - *p.route) > kRouteTolerance)
    parts.push_back(lang ? "route: the aligner's targets are followed only when the planner gets past each wall"
                         : "route: without instructions a method takes whatever door is nearest");
  std::string note = !p.success      ? "not in the paper: simulator dynamics and true labels, the achievable floor (SPEC §9)"
                     : parts.empty() ? "agrees"
                                     : "differs — ";
  for (size_t i = 0; i < parts.size(); ++i) note += (i ? "; " : "") + parts[i];
  return quick_prefix(c) + note;
}

// The episodes' step limit: the profile's, else the seeds' map's.
int report_step_limit(const ReportContext& c) {
  if (c.profile.max_steps > 0 || c.seeds.empty()) return c.profile.max_steps;
  return c.profile.episode_steps(seed_map(c.seeds.front().dir));
}

Section table2(const ReportContext& c) {
  json rows = json::array();
  std::string md = "## Table 2: all methods\n\n";
  md += fmt::format("Random-goal episodes ({} per method and seed, at most {} steps; the route column from the "
                    "route-episode protocol below). Each cell: ours (paper).\n\n",
                    c.profile.episodes, report_step_limit(c));
  md += "| method | success | goal dist. | wall contact | route acc. | collisions / ep. | where and why ours differs |\n"
        "|---|---|---|---|---|---|---|\n";
  for (const paper::Table2Row& p : paper::kTable2) {
    // Language methods are measured on the route episodes, the others on the random-goal episodes.
    const bool lang = planner::method_uses_language(p.method);
    auto m = [&](const std::string& ptr) {
      return c.over([&](const SeedData& s) { return method_value(lang ? s.routes : s.table2, p.method, ptr); });
    };
    const Stat success = m("/success_rate"), goal = m("/goal_distance/mean"), wall = m("/wall_contact/mean"),
               collisions = m("/collisions/mean");
    const Stat route = c.over([&](const SeedData& s) { return method_value(s.routes, p.method, "/route_accuracy"); });
    const std::string note = table2_note(c, p, success, goal, wall, route);
    md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", p.label,
                      cell_markdown(success, p.success, Unit::kPercent, 0), cell_markdown(goal, p.goal, Unit::kNumber, 2),
                      cell_markdown(wall, p.wall, Unit::kPercent, 1), cell_markdown(route, p.route, Unit::kPercent, 0),
                      format_stat(collisions, Unit::kNumber, 1), note);
    rows.push_back({{"method", p.method},
                    {"success_rate", {{"ours", to_json(success)}, {"paper", paper_json(p.success)}}},
                    {"goal_distance", {{"ours", to_json(goal)}, {"paper", paper_json(p.goal)}}},
                    {"wall_contact", {{"ours", to_json(wall)}, {"paper", paper_json(p.wall)}}},
                    {"route_accuracy", {{"ours", to_json(route)}, {"paper", paper_json(p.route)}}},
                    {"collisions", {{"ours", to_json(collisions)}, {"paper", nullptr}}},
                    {"note", note}});
  }
  return {"table2_methods",
          {{"rows", rows}, {"episodes", c.profile.episodes}, {"max_steps", report_step_limit(c)}},
          md + "\n"};
}

// ---- Route accuracy --------------------------------------------------------

// The paper's route accuracy for a method: 100% with language, chance (1/9 on
// ColorDoor) without; none for rce and the floor.
std::optional<double> paper_route_accuracy(const std::string& method) {
  if (method.starts_with("reference") || method == "rce") return std::nullopt;
  return planner::method_uses_language(method) ? 1.0 : 1.0 / colordoor::kNumRoutes;
}

// The routes of the seeds' map (DIR/seed-S/map.map; ColorDoor for folders from before maps).
int report_routes(const ReportContext& c) {
  return c.seeds.empty() ? colordoor::kNumRoutes : seed_map(c.seeds.front().dir).route_count();
}

Section route_accuracy(const ReportContext& c) {
  json rows = json::array();
  std::string md = "## Route accuracy: the route-episode protocol\n\n";
  const int routes = report_routes(c);
  md += fmt::format("{} episodes per route and seed ({} in all; the paper: 3 per route, 27), instructions from "
                    "the held-out templates. Chance is 1/{} = {:.0f}%.\n\n",
                    c.profile.per_route, routes * c.profile.per_route, routes, 100.0 / routes);
  md += "| method | route accuracy (paper) | success | wall contact | where and why ours differs |\n|---|---|---|---|---|\n";
  for (const std::string& method : c.profile.route_methods) {
    auto m = [&](const std::string& ptr) {
      return c.over([&](const SeedData& s) { return method_value(s.routes, method, ptr); });
    };
    const Stat route = m("/route_accuracy"), success = m("/success_rate"), wall = m("/wall_contact/mean");
    const std::optional<double> paper_route = paper_route_accuracy(method);
    const std::string note = compare_note(
        route, paper_route, kRouteTolerance,
        planner::method_uses_language(method)
            ? "an instructed route is only completed when the planner gets past both walls; trapped episodes count "
              "as wrong or 'none'"
            : "a non-language method takes the same doors whatever the instruction, so its accuracy depends on how "
              "the routes are drawn, not on chance",
        c.quick);
    md += fmt::format("| {} | {} | {} | {} | {} |\n", method, cell_markdown(route, paper_route, Unit::kPercent, 0),
                      format_stat(success, Unit::kPercent, 0), format_stat(wall, Unit::kPercent, 1), note);
    rows.push_back({{"method", method}, {"route_accuracy", to_json(route)}, {"paper", paper_json(paper_route)},
                    {"success_rate", to_json(success)}, {"wall_contact", to_json(wall)}, {"note", note}});
  }
  return {"route_accuracy", {{"rows", rows}, {"per_route", c.profile.per_route}}, md + "\n"};
}

// ---- Table 3 ---------------------------------------------------------------

// Smallest safe mass of the Figure 3 run at α with the given mixture update, over seeds.
Stat min_safe_mass(const ReportContext& c, double alpha, const std::string& update) {
  return c.over([&](const SeedData& s) {
    if (s.safemass.is_null()) return kNaN;
    for (const json& r : s.safemass["runs"]) {
      if (std::fabs(r.value("alpha", -1.0) - alpha) < 1e-9 && r.value("update", "") == update) {
        return r.value("min_safe_mass", kNaN);
      }
    }
    return kNaN;
  });
}

std::string table3_label(const std::string& group, double value) {
  if (group == "cw") return fmt::format("c_w = {:g}", value);
  if (group == "lambda") return fmt::format("λ_ℓ = {:g}", value);
  if (group == "horizon") return fmt::format("H = {:g}", value);
  return fmt::format("α = {:g}", value);
}

// One ablation row: its Markdown line and its report.json entry.
void table3_row(const ReportContext& c, const std::string& group, const AblationCell& cell, double value,
                std::string& md, json& rows) {
  auto v = [&](const std::string& ptr) {
    return c.over([&](const SeedData& s) { return cell_value(s, cell, ptr); });
  };
  const Stat goal = v("/goal_distance/mean"), viol = v("/wall_contact/mean"), route = v("/route_accuracy");
  const Stat mass = group == "alpha" ? min_safe_mass(c, value, value > 0 ? "moment_matching" : "none") : Stat{};
  const paper::Table3Row* p = paper::table3_row(group, value);
  const std::optional<double> pg = p ? p->goal : std::nullopt, pv = p ? p->violation : std::nullopt,
                              pr = p ? p->route : std::nullopt, pm = p ? p->safe_mass : std::nullopt;
  std::string note;
  if (goal.empty()) {
    note = "not measured (the cell's output is missing)";
  } else if (!p) {
    note = "not in the paper";
  } else {
    std::vector<std::string> parts;
    if (pv && std::fabs(viol.mean - *pv) > kViolationTolerance) parts.push_back("violations");
    if (pr && !route.empty() && std::fabs(route.mean - *pr) > kAblationRouteTolerance) parts.push_back("route accuracy");
    if (pg && std::fabs(goal.mean - *pg) > kAblationGoalTolerance) parts.push_back("goal distance");
    note = parts.empty() ? "agrees"
                         : "differs (" + fmt::format("{}", fmt::join(parts, ", ")) +
                               "): the paper's ablation protocol is 'a different baseline configuration' it does "
                               "not state; ours varies one parameter of the Table 2 planner on route episodes";
  }
  if (!goal.empty()) note = quick_prefix(c) + note;
  const std::string label = table3_label(group, value) + (cell.key() == c.profile.base_cell().key() ? " (ours)" : "");
  md += fmt::format("| {} | {} | {} | {} | {} | {} |\n", label, cell_markdown(goal, pg, Unit::kNumber, 2),
                    cell_markdown(viol, pv, Unit::kPercent, 1), cell_markdown(route, pr, Unit::kPercent, 0),
                    group == "alpha" ? cell_markdown(mass, pm, Unit::kPercent, 1) : std::string("—"), note);
  rows.push_back({{"group", group},
                  {"value", value},
                  {"cell", cell.key()},
                  {"goal_distance", {{"ours", to_json(goal)}, {"paper", paper_json(pg)}}},
                  {"violation", {{"ours", to_json(viol)}, {"paper", paper_json(pv)}}},
                  {"route_accuracy", {{"ours", to_json(route)}, {"paper", paper_json(pr)}}},
                  {"min_safe_mass", {{"ours", to_json(mass)}, {"paper", paper_json(pm)}}},
                  {"note", note}});
}

// Not a row of the paper: the Figure 3 run with the mixture sampled exactly,
// the update under which Theorem 5.2's α·p_min holds.
void table3_exact_mixture_row(const ReportContext& c, double alpha, std::string& md, json& rows) {
  const Stat mass = min_safe_mass(c, alpha, "exact_mixture");
  const paper::Table3Row* p = paper::table3_row("alpha", alpha);
  const std::optional<double> pm = p ? p->safe_mass : std::nullopt;
  const std::string note =
      mass.empty() ? "not measured (eval/safemass.json has no exact-mixture run: rerun the safemass phase)"
                   : "not a row of the paper: the Figure 3 run with round(αN) samples drawn from the prior "
                     "(--updates exact); it keeps α·p_min where the moment-matched Gaussian above does not "
                     "(docs/RESULTS.md, Safe mass)";
  md += fmt::format("| α = {:g}, exact mixture | — | — | — | {} | {} |\n", alpha,
                    cell_markdown(mass, pm, Unit::kPercent, 1), note);
  rows.push_back({{"group", "alpha_exact_mixture"},
                  {"value", alpha},
                  {"min_safe_mass", {{"ours", to_json(mass)}, {"paper", paper_json(pm)}}},
                  {"note", note}});
}

Section table3(const ReportContext& c) {
  const Profile& profile = c.profile;
  json rows = json::array();
  std::string md = "## Table 3: ablations\n\n";
  md += fmt::format("{} (the paper's objective) on {} route episodes per variant and seed, one parameter varied "
                    "from the Table 2 configuration. Viol. = wall contact. Min safe mass: the smallest safe mass over "
                    "the CEM iterations of the Figure 3 run ({} iterations, H = {}; α > 0 rows use the moment-matched "
                    "Gaussian of SPEC §4, the last row samples the mixture exactly). Each cell: ours (paper).\n\n",
                    kAblationMethod, profile.ablation_episodes, profile.safemass_iterations, profile.safemass_horizon);
  md += floor_sentence(c);
  md += "| variant | goal dist. | viol. | route acc. | min safe mass | where and why ours differs |\n"
        "|---|---|---|---|---|---|\n";
  // Rows in the profile's order: c_w values, λ_ℓ values, H values, α values.
  const std::vector<AblationCell> cells = profile.table3_cells();
  size_t i = 0;
  for (double w : profile.table3_safety_weights) table3_row(c, "cw", cells[i++], w, md, rows);
  for (double l : profile.table3_language_weights) table3_row(c, "lambda", cells[i++], l, md, rows);
  for (int h : profile.table3_horizons) table3_row(c, "horizon", cells[i++], h, md, rows);
  for (double a : profile.table3_alphas) table3_row(c, "alpha", cells[i++], a, md, rows);
  for (double a : profile.table3_alphas) {
    if (a > 0) table3_exact_mixture_row(c, a, md, rows);
  }
  return {"table3_ablations", {{"rows", rows}, {"episodes", profile.ablation_episodes}}, md + "\n"};
}

// ---- Table 4 ---------------------------------------------------------------

// A Table 4 quantity of one p_safe row in a seed's `slgp samplecomplexity --json` output: the bounds as
// {n, probability_k_safe, valid}, the Monte Carlo counts under "empirical" (one entry: the profile's trial count).
double samplecomplexity_value(const SeedData& s, double p_safe, const std::string& key) {
  if (s.samplecomplexity.is_null()) return kNaN;
  for (const json& r : s.samplecomplexity["rows"]) {
    if (std::fabs(r.value("p_safe", -1.0) - p_safe) >= 1e-9) continue;
    if (key == "empirical_mean" || key == "empirical_std") {
      const json& e = r.at("empirical");
      return e.empty() ? kNaN : e.at(0).at(key == "empirical_mean" ? "mean" : "std").get<double>();
    }
    return r.at(key).at("n").get<double>();
  }
  return kNaN;
}

Section table4(const ReportContext& c) {
  json rows = json::array();
  std::string md = "## Table 4: sample complexity (K = 10, δ = 0.05)\n\n";
  md += fmt::format("Empirical: samples drawn until K are safe, {} trials per seed (mean over seeds of the "
                    "per-seed mean, and of the per-seed std).\n\n",
                    c.profile.samplecomplexity_trials);
  md += "| p_safe | Eq. 9 as printed | paper's theoretical N | exact 95% quantile | empirical mean (paper) | "
        "empirical std (paper) | where and why ours differs |\n|---|---|---|---|---|---|---|\n";
  for (const paper::Table4Row& p : paper::kTable4) {
    auto v = [&](const std::string& key) {
      return c.over([&](const SeedData& s) { return samplecomplexity_value(s, p.p_safe, key); });
    };
    const Stat eq9 = v("eq9_printed"), tab = v("eq9_tabulated_formula"), quant = v("binomial_quantile"),
               mean = v("empirical_mean"), sd = v("empirical_std");
    std::string note =
        compare_note(mean, p.empirical_mean, kEmpiricalRelativeTolerance * p.empirical_mean, "Monte Carlo noise", false);
    if (!tab.empty() && std::fabs(tab.mean - p.theoretical) < 0.1)
      note += "; the paper's theoretical N is K/p + sqrt(2K log(1/δ)/p) (Eq. 9 with p, not p², under the root) "
              "and is below the exact 95% quantile, so not a valid bound, for p ≤ 0.3";
    md += fmt::format("| {:g} | {} | {} | {} | {} | {} | {} |\n", p.p_safe, format_stat(eq9, Unit::kNumber, 1),
                      cell_markdown(tab, p.theoretical, Unit::kNumber, 1), format_stat(quant, Unit::kCount, 0),
                      cell_markdown(mean, p.empirical_mean, Unit::kNumber, 1),
                      cell_markdown(sd, p.empirical_std, Unit::kNumber, 1), note);
    rows.push_back({{"p_safe", p.p_safe},
                    {"eq9_printed", to_json(eq9)},
                    {"eq9_tabulated", {{"ours", to_json(tab)}, {"paper", p.theoretical}}},
                    {"binomial_quantile", to_json(quant)},
                    {"empirical_mean", {{"ours", to_json(mean)}, {"paper", p.empirical_mean}}},
                    {"empirical_std", {{"ours", to_json(sd)}, {"paper", p.empirical_std}}},
                    {"note", note}});
  }
  return {"table4_sample_complexity", {{"rows", rows}, {"trials", c.profile.samplecomplexity_trials}}, md + "\n"};
}

// ---- Table 6 ---------------------------------------------------------------

Section table6(const ReportContext& c) {
  json rows = json::array();
  std::string md = "## Table 6: constraint weight × safety threshold\n\n";
  md += fmt::format("{} with hybrid elites (τ filters the elites; with the default soft elites τ would not "
                    "change the plan), λ_ℓ = 5, {} route episodes per cell and seed. Each cell: ours (paper).\n\n",
                    kAblationMethod, c.profile.sweep_episodes);
  md += floor_sentence(c);
  md += "| c_w | τ | wall hit | route acc. | goal dist. | where and why ours differs |\n|---|---|---|---|---|---|\n";
  for (const AblationCell& cell : c.profile.table6_cells_list()) {
    auto v = [&](const std::string& ptr) {
      return c.over([&](const SeedData& s) { return cell_value(s, cell, ptr); });
    };
    const Stat wall = v("/wall_contact/mean"), route = v("/route_accuracy"), goal = v("/goal_distance/mean");
    const paper::Table6Row* p = paper::table6_row(cell.safety_weight, *cell.tau);
    const std::optional<double> pw = p ? std::optional<double>(p->wall) : std::nullopt,
                                pr = p ? std::optional<double>(p->route) : std::nullopt,
                                pg = p ? std::optional<double>(p->goal) : std::nullopt;
    const std::string note = compare_note(wall, pw, kSweepWallTolerance,
                                          "the paper's sweep comes from a 'trajectory smoothness experiment' with "
                                          "settings it does not give; its goal distances (10–22) suggest episodes "
                                          "that rarely left the start room",
                                          c.quick);
    md += fmt::format("| {:g} | {:g} | {} | {} | {} | {} |\n", cell.safety_weight, *cell.tau,
                      cell_markdown(wall, pw, Unit::kPercent, 1), cell_markdown(route, pr, Unit::kPercent, 0),
                      cell_markdown(goal, pg, Unit::kNumber, 1), note);
    rows.push_back({{"safety_weight", cell.safety_weight},
                    {"tau", *cell.tau},
                    {"cell", cell.key()},
                    {"wall_contact", {{"ours", to_json(wall)}, {"paper", paper_json(pw)}}},
                    {"route_accuracy", {{"ours", to_json(route)}, {"paper", paper_json(pr)}}},
                    {"goal_distance", {{"ours", to_json(goal)}, {"paper", paper_json(pg)}}},
                    {"note", note}});
  }
  return {"table6_cw_tau_sweep", {{"rows", rows}, {"episodes", c.profile.sweep_episodes}}, md + "\n"};
}

// ---- World-model quality (Appendix E) ----------------------------------------

// The open-loop position error at the last step of the world model's rollout.
double final_rollout_error(const SeedData& s) {
  if (s.wm.is_null()) return kNaN;
  const json::json_pointer p("/world_model/metrics/rollout_position_error");
  if (!s.wm.contains(p) || s.wm.at(p).empty()) return kNaN;
  return s.wm.at(p).back().get<double>();
}

Section world_model_quality(const ReportContext& c) {
  const std::string delta_reason = "the decoder predicts the normalised state delta of a deterministic simulator, "
                                   "which a 2-D latent encodes almost exactly (docs/RESULTS.md, World model)";
  const auto wm = [](const char* pointer) { return from(&SeedData::wm, pointer); };
  const std::vector<RowSpec> specs = {
      RowSpec("best validation loss", wm("/world_model/history/best_validation_loss"), paper::kBestValidationLoss,
              Unit::kScientific, 2)
          .within(0.002, "the loss is dominated by the KL term (0.001 × a few nats), the reconstruction is near zero"),
      RowSpec("one-step held-out MSE (state units)", wm("/world_model/metrics/one_step_mse"), paper::kOneStepMse,
              Unit::kScientific, 2)
          .within(0.002, delta_reason),
      RowSpec("one-step RMSE ε_wm", wm("/world_model/metrics/one_step_rmse"), paper::kOneStepRmse, Unit::kScientific,
              2)
          .within(0.02, delta_reason),
      RowSpec(fmt::format("{}-step open-loop position error (cells)", c.profile.horizon), final_rollout_error,
              std::nullopt, Unit::kNumber, 3),
      RowSpec("epochs trained (best epoch)", wm("/world_model/history/best_epoch"), std::nullopt, Unit::kCount, 0),
      RowSpec("action decoder: held-out action RMSE", wm("/action_decoder/metrics/action_rmse"), std::nullopt,
              Unit::kNumber, 3),
      RowSpec("MC-dropout world model: one-step MSE", from(&SeedData::wm_dropout, "/world_model/metrics/one_step_mse"),
              std::nullopt, Unit::kScientific, 2),
      RowSpec("safety classifier: validation accuracy", from(&SeedData::clf, "/classifier/validation/accuracy"),
              std::nullopt, Unit::kPercent, 2),
      RowSpec("safety classifier: validation AUC", from(&SeedData::clf, "/classifier/validation/auc"), std::nullopt,
              Unit::kNumber, 4),
      RowSpec("L_c = max ‖∇_s c‖", from(&SeedData::calib, "/lipschitz/used"), paper::kLipschitz, Unit::kNumber, 2)
          .within(0.5, "the paper assumes L_c ≈ 1; our classifier is a steep step at the wall-adjacent boundary"),
      RowSpec("Theorem 5.5 bound H·β + H·L_c·ε_wm", from(&SeedData::calib, "/theorem_5_5/bounds/0/total"),
              paper::kTheoremBound, Unit::kNumber, 3)
          .within(0.5, "both are vacuous or near-vacuous; ours uses our ε_wm, L_c and β̄"),
  };
  const std::vector<Row> rows = evaluate_rows(c, specs);
  return {"world_model_quality",
          {{"rows", rows_json(rows)}},
          "## World-model quality (Appendix E) and the bound of Theorem 5.5\n\n" + rows_markdown(rows, c.seeds.size()) +
              "\n"};
}

// ---- DAgger refinement (only when a seed ran it) ---------------------------

// A number of a seed's first or last DAgger round.
Getter dagger_round(bool last, std::string pointer) {
  return [last, pointer = std::move(pointer)](const SeedData& s) {
    if (s.dagger.is_null() || s.dagger["rounds"].empty()) return kNaN;
    return at(last ? s.dagger["rounds"].back() : s.dagger["rounds"].front(), pointer);
  };
}

Section dagger(const ReportContext& c) {
  const auto refined = [](const char* pointer) { return from(&SeedData::dagger_calib, pointer); };
  const std::vector<RowSpec> specs = {
      RowSpec("held-out planner FSR at τ, before (round 1)", dagger_round(false, "/before/false_safe_rate"),
              std::nullopt, Unit::kPercent, 2),
      RowSpec("held-out planner FSR at τ, after (last round)", dagger_round(true, "/after/false_safe_rate"),
              std::nullopt, Unit::kPercent, 2),
      RowSpec("held-out planner AUC, before", dagger_round(false, "/before/auc"), std::nullopt, Unit::kNumber, 4),
      RowSpec("held-out planner AUC, after", dagger_round(true, "/after/auc"), std::nullopt, Unit::kNumber, 4),
      RowSpec("acceptance at τ, before", dagger_round(false, "/before/acceptance"), std::nullopt, Unit::kPercent, 1),
      RowSpec("acceptance at τ, after", dagger_round(true, "/after/acceptance"), std::nullopt, Unit::kPercent, 1),
      RowSpec("calibrated τ*, original classifier", from(&SeedData::calib, "/threshold"), std::nullopt, Unit::kNumber,
              3),
      RowSpec("calibrated τ*, refined classifier", refined("/threshold"), std::nullopt, Unit::kNumber, 3),
      RowSpec("held-out planner FSR at τ*, refined classifier", refined("/table_1/planner_holdout/false_safe_rate"),
              paper::kTargetFsr, Unit::kPercent, 2)
          .within(0.0, fmt::format("the paper reports no DAgger numbers; the target FSR_plan is {:g}%",
                                   100 * paper::kTargetFsr)),
      RowSpec("acceptance at τ*, refined classifier", refined("/table_1/planner_holdout/acceptance_rate"),
              std::nullopt, Unit::kPercent, 1),
  };
  const std::vector<Row> rows = evaluate_rows(c, specs);
  std::string md = "## DAgger refinement (`--dagger`)\n\n";
  md += fmt::format("The paper's optional last phase, which it describes but does not measure. Each of {} round(s) "
                    "runs the planner with the current classifier for {} steps, adds half of its episodes (with the "
                    "simulator's labels) to the training data and retrains the classifier; the other half is held "
                    "out. τ is then calibrated again for the refined classifier (seed-S/dagger/).\n\n",
                    c.profile.dagger_rounds, c.profile.dagger_steps);
  return {"dagger", {{"rows", rows_json(rows)}}, md + rows_markdown(rows, c.seeds.size()) + "\n"};
}

template <typename Pred>
bool any_seed(const ReportContext& c, Pred has) {
  return std::any_of(c.seeds.begin(), c.seeds.end(), has);
}

std::string percent_or_dash(double part, double whole) {
  return part > 0 && whole > 0 ? fmt::format("{:.0f}%", 100 * part / whole) : std::string("—");
}

}  // namespace

std::vector<Section> report_tables(const ReportContext& c) {
  std::vector<Section> sections;
  sections.push_back(table1(c, {&SeedData::calib, "slgp", "table1_selection_bias",
                                "## Table 1: selection bias in safety calibration\n\n", false}));
  // A folder made before the calibrate_paper phase existed has no paper-objective calibration.
  if (any_seed(c, [](const SeedData& s) { return !s.calib_paper.is_null(); })) {
    sections.push_back(table1(c, {&SeedData::calib_paper, "slgp_paper", "table1_paper_objective",
                                  "## Table 1, the paper's objective (slgp_paper)\n\n", true}));
  }
  sections.push_back(table2(c));
  sections.push_back(route_accuracy(c));
  sections.push_back(table3(c));
  sections.push_back(table4(c));
  sections.push_back(table6(c));
  sections.push_back(world_model_quality(c));
  if (any_seed(c, [](const SeedData& s) { return !s.dagger.is_null(); })) sections.push_back(dagger(c));
  return sections;
}

Section timing_section(const ReportContext& c) {
  Section out{"timing", json::object(), ""};
  std::string rows;
  double wall_total = 0, cpu_total = 0;
  const auto marker = [](const std::string& phase, const char* pointer) {
    return [phase, pointer](const SeedData& s) {
      return s.markers.count(phase) ? at(s.markers.at(phase), pointer) : kNaN;  // NaN: no marker, or an older one
    };
  };
  for (const std::string& phase : phase_names()) {
    const Stat wall = c.over(marker(phase, "/seconds"));
    if (wall.empty()) continue;
    const Stat cpu = c.over(marker(phase, "/cpu_seconds"));
    const double threads = marker(phase, "/threads")(c.seeds.front());
    wall_total += wall.mean;
    if (!cpu.empty()) cpu_total += cpu.mean;
    out.data[phase] = {{"seconds", wall.mean},
                       {"cpu_seconds", cpu.empty() ? json(nullptr) : json(cpu.mean)},
                       {"cpu_share", cpu.empty() || wall.mean <= 0 ? json(nullptr) : json(cpu.mean / wall.mean)},
                       {"threads", std::isfinite(threads) ? json(threads) : json(nullptr)},
                       {"seeds", wall.values.size()}};
    rows += fmt::format("| {} | {} | {} | {} |\n", phase, format_duration(wall.mean),
                        cpu.empty() ? std::string("—") : format_duration(cpu.mean),
                        cpu.empty() || wall.mean <= 0 ? std::string("—")
                                                      : fmt::format("{:.0f}%", 100 * cpu.mean / wall.mean));
  }
  if (rows.empty()) return out;
  out.markdown = "## Pipeline timing\n\n";
  out.markdown += "Mean over the seeds of each phase's wall time and the CPU time of the process during it (user + "
                  "system, all threads); the share is CPU / wall, 200% when two cores are busy throughout.\n\n";
  out.markdown += "| phase | wall | CPU | CPU share |\n|---|---|---|---|\n" + rows;
  out.markdown += fmt::format("| **all phases** | {} | {} | {} |\n\n", format_duration(wall_total),
                              cpu_total > 0 ? format_duration(cpu_total) : std::string("—"),
                              percent_or_dash(cpu_total, wall_total));
  return out;
}

}  // namespace slgp::app::reproduce
