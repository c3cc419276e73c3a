// Builds report.md and report.json from the seed folders. Each number is the
// mean ± std over the seeds that have it (std with n − 1; a single seed
// shows its value), next to the paper's figure and a note.
#include "report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "../cli_common.h"
#include "json_files.h"
#include "../paper_numbers.h"
#include "pipeline.h"
#include "profile.h"
#include "slgp/engine/error.h"
#include "slgp/engine/planner/planner.h"

namespace slgp::app::reproduce {
namespace {

using json = nlohmann::ordered_json;
namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct SeedData {
  std::string dir;
  json profile, wm, wm_dropout, clf, lang, calib, table2, routes, safemass, samplecomplexity;
  json calib_paper;  // the paper's objective calibrated (calib/paper/), beside ours
  json dagger, dagger_calib;  // --dagger only
  std::map<std::string, json> cells;
  std::map<std::string, json> markers;  // phases/PHASE.json: wall and CPU seconds of each finished phase
};

json load_if_exists(const std::string& path) { return fs::exists(path) ? read_json_file(path) : json(nullptr); }

SeedData load_seed(const std::string& dir) {
  SeedData s;
  s.dir = dir;
  s.profile = load_if_exists(dir + "/profile.json");
  s.wm = load_if_exists(dir + "/wm/metrics.json");
  s.wm_dropout = load_if_exists(dir + "/wm/metrics_dropout.json");
  s.clf = load_if_exists(dir + "/clf/metrics.json");
  s.lang = load_if_exists(dir + "/lang/metrics.json");
  s.calib = load_if_exists(dir + "/calib/report.json");
  s.calib_paper = load_if_exists(dir + "/calib/paper/report.json");
  s.table2 = load_if_exists(dir + "/eval/table2.json");
  s.routes = load_if_exists(dir + "/eval/routes.json");
  s.safemass = load_if_exists(dir + "/eval/safemass.json");
  s.samplecomplexity = load_if_exists(dir + "/eval/samplecomplexity.json");
  if (s.samplecomplexity.is_object()) {
    const json& rows = s.samplecomplexity.value("rows", json::array());
    if (!rows.is_array() || (!rows.empty() && !rows[0].value("eq9_printed", json()).is_object())) {
      throw Error(fmt::format("{}/eval/samplecomplexity.json has an older layout: delete {}/phases/samplecomplexity.json "
                              "and run `slgp reproduce --out ... --only samplecomplexity` again (it takes a second)",
                              dir, dir));
    }
  }
  s.dagger = load_if_exists(dir + "/dagger/report.json");
  s.dagger_calib = load_if_exists(dir + "/dagger/calib/report.json");
  for (const std::string& phase : phase_names()) {
    const json marker = load_if_exists(marker_path(dir, phase));
    if (marker.is_object()) s.markers[phase] = marker;
  }
  const fs::path cells = fs::path(dir) / "eval" / "ablations";
  if (fs::exists(cells)) {
    for (const auto& entry : fs::directory_iterator(cells)) {
      if (entry.path().extension() == ".json") s.cells[entry.path().stem().string()] = read_json_file(entry.path());
    }
  }
  return s;
}

// The number at a JSON pointer, NaN when absent or not a number.
double at(const json& j, const std::string& pointer) {
  if (j.is_null()) return kNaN;
  const json::json_pointer p(pointer);
  if (!j.contains(p)) return kNaN;
  const json& v = j.at(p);
  return v.is_number() ? v.get<double>() : kNaN;
}

const json* method_entry(const json& evaluation, const std::string& method) {
  if (evaluation.is_null() || !evaluation.contains("methods")) return nullptr;
  for (const json& m : evaluation["methods"]) {
    if (m.value("method", "") == method) return &m;
  }
  return nullptr;
}

double method_value(const json& evaluation, const std::string& method, const std::string& pointer) {
  const json* m = method_entry(evaluation, method);
  return m ? at(*m, pointer) : kNaN;
}

struct Stat {
  std::vector<double> values;
  double mean = kNaN, std = kNaN;
  bool empty() const { return values.empty(); }
};

Stat stat_of(const std::vector<double>& all) {
  Stat s;
  for (double v : all) {
    if (std::isfinite(v)) s.values.push_back(v);
  }
  if (s.values.empty()) return s;
  double sum = 0;
  for (double v : s.values) sum += v;
  s.mean = sum / s.values.size();
  double sq = 0;
  for (double v : s.values) sq += (v - s.mean) * (v - s.mean);
  s.std = s.values.size() > 1 ? std::sqrt(sq / (s.values.size() - 1)) : 0.0;
  return s;
}

Stat over_seeds(const std::vector<SeedData>& seeds, const std::function<double(const SeedData&)>& get) {
  std::vector<double> v;
  for (const SeedData& s : seeds) v.push_back(get(s));
  return stat_of(v);
}

json to_json(const Stat& s) {
  if (s.empty()) return nullptr;
  return {{"mean", s.mean}, {"std", s.std}, {"n", s.values.size()}, {"values", s.values}};
}

json paper_json(std::optional<double> v) { return v ? json(*v) : json(nullptr); }

// How a quantity is shown.
enum class Unit { kPercent, kNumber, kScientific, kCount };

std::string format_value(double v, Unit unit, int decimals) {
  if (!std::isfinite(v)) return "—";
  switch (unit) {
    case Unit::kPercent: return fmt::format("{:.{}f}%", 100 * v, decimals);
    case Unit::kScientific: return fmt::format("{:.{}e}", v, decimals);
    case Unit::kCount: return fmt::format("{:.0f}", v);
    case Unit::kNumber: break;
  }
  return fmt::format("{:.{}f}", v, decimals);
}

std::string format_stat(const Stat& s, Unit unit, int decimals) {
  if (s.empty()) return "—";
  if (s.values.size() == 1) return format_value(s.mean, unit, decimals);
  return format_value(s.mean, unit, decimals) + " ± " + format_value(s.std, unit, decimals);
}

std::string format_paper(std::optional<double> v, Unit unit, int decimals) {
  return v ? format_value(*v, unit, decimals) : "—";
}

// "agrees" when the mean is within `tolerance` (absolute) of the paper's
// number, otherwise the reason the project knows for the difference.
std::string compare_note(const Stat& ours, std::optional<double> paper, double tolerance, const std::string& reason,
                         bool quick) {
  std::string note;
  if (ours.empty()) note = "not measured (the phase's output is missing)";
  else if (!paper) note = "not reported by the paper";
  else if (std::fabs(ours.mean - *paper) <= tolerance) note = "agrees";
  else note = "differs: " + reason;
  if (quick && !ours.empty()) note = "quick profile (tiny models, short episodes); " + note;
  return note;
}

// One row of a generic "quantity | ours | paper | note" table.
struct Row {
  std::string quantity;
  Stat ours;
  std::optional<double> paper;
  Unit unit = Unit::kNumber;
  int decimals = 3;
  std::string note;
};

json rows_json(const std::vector<Row>& rows) {
  json out = json::array();
  for (const Row& r : rows) {
    out.push_back({{"quantity", r.quantity}, {"ours", to_json(r.ours)}, {"paper", paper_json(r.paper)},
                   {"note", r.note}});
  }
  return out;
}

std::string rows_markdown(const std::vector<Row>& rows, size_t seeds) {
  std::string md = fmt::format("| quantity | ours ({} seed{}) | paper | where and why ours differs |\n|---|---|---|---|\n",
                               seeds, seeds == 1 ? "" : "s");
  for (const Row& r : rows) {
    md += fmt::format("| {} | {} | {} | {} |\n", r.quantity, format_stat(r.ours, r.unit, r.decimals),
                      format_paper(r.paper, r.unit, r.decimals), r.note);
  }
  return md;
}

std::string cell_markdown(const Stat& ours, std::optional<double> paper, Unit unit, int decimals) {
  return format_stat(ours, unit, decimals) + " (" + format_paper(paper, unit, decimals) + ")";
}

// The cell matching a configuration in a seed, or null.
const json* cell_of(const SeedData& s, const AblationCell& cell) {
  const auto it = s.cells.find(cell.key());
  return it == s.cells.end() ? nullptr : &it->second;
}

double cell_value(const SeedData& s, const AblationCell& cell, const std::string& pointer) {
  const json* c = cell_of(s, cell);
  return c ? method_value(*c, kAblationMethod, pointer) : kNaN;
}

}  // namespace

const std::vector<std::string>& table_names() {
  static const std::vector<std::string> kNames = {"table1_selection_bias", "table2_methods",  "route_accuracy",
                                                  "table3_ablations",      "table4_sample_complexity",
                                                  "table6_cw_tau_sweep",   "world_model_quality"};
  return kNames;
}

std::vector<std::string> find_seed_folders(const std::vector<std::string>& dirs) {
  std::vector<std::string> found;
  for (const std::string& dir : dirs) {
    if (!fs::is_directory(dir)) throw Error(fmt::format("{} is not a folder", dir));
    if (fs::exists(fs::path(dir) / "profile.json")) {
      found.push_back(dir);
      continue;
    }
    std::vector<std::string> here;
    for (const auto& entry : fs::directory_iterator(dir)) {
      const std::string name = entry.path().filename().string();
      if (entry.is_directory() && name.rfind("seed-", 0) == 0 && fs::exists(entry.path() / "profile.json"))
        here.push_back(entry.path().string());
    }
    std::sort(here.begin(), here.end());
    found.insert(found.end(), here.begin(), here.end());
  }
  if (found.empty()) {
    throw Error("no seed folders found (DIR/seed-S/profile.json): run `slgp reproduce --out DIR` first");
  }
  return found;
}

// The wall-contact floor beside an ablation table: the privileged reference on
// the route episodes, and our objective on the same episodes.
std::string floor_sentence(const std::vector<SeedData>& seeds) {
  auto wall = [&](const char* method) {
    return over_seeds(seeds, [&](const SeedData& s) { return method_value(s.routes, method, "/wall_contact/mean"); });
  };
  const Stat floor = wall("reference_lang"), ours = wall("slgp_lang");
  if (floor.empty()) return "";
  return fmt::format("Wall-contact floor on the route episodes (the privileged reference_lang): {}; our objective "
                     "(slgp_lang) there: {}.\n\n",
                     format_stat(floor, Unit::kPercent, 1), format_stat(ours, Unit::kPercent, 1));
}

Report build_report(const std::vector<std::string>& seed_dirs) {
  std::vector<SeedData> seeds;
  for (const std::string& d : seed_dirs) seeds.push_back(load_seed(d));
  const std::string profile_name = seeds.front().profile.value("name", "full");
  for (const SeedData& s : seeds) {
    if (s.profile.value("name", "full") != profile_name) {
      throw Error(fmt::format("{} was made with the {} profile and {} with the {} profile: merge folders of one "
                              "profile only",
                              seeds.front().dir, profile_name, s.dir, s.profile.value("name", "?")));
    }
  }
  const bool quick = profile_name == "quick";
  const Profile profile = profile_named(profile_name);
  const size_t n = seeds.size();
  Report report;
  json tables = json::object();
  std::string md;

  auto require = [&](const std::string& what, const std::function<bool(const SeedData&)>& has) {
    for (const SeedData& s : seeds) {
      if (!has(s)) report.missing.push_back(fmt::format("{}: {}", s.dir, what));
    }
  };
  require("calib/report.json", [](const SeedData& s) { return !s.calib.is_null(); });
  require("eval/table2.json", [](const SeedData& s) { return !s.table2.is_null(); });
  require("eval/routes.json", [](const SeedData& s) { return !s.routes.is_null(); });
  require("eval/safemass.json", [](const SeedData& s) { return !s.safemass.is_null(); });
  require("eval/samplecomplexity.json", [](const SeedData& s) { return !s.samplecomplexity.is_null(); });
  require("wm/metrics.json", [](const SeedData& s) { return !s.wm.is_null(); });

  // ---- Table 1 -------------------------------------------------------------
  // Once for our objective (slgp, whose τ the run uses) and once for the paper's (slgp_paper).
  struct Table1Variant {
    json SeedData::*calib;
    const char* method;
    const char* key;
  };
  for (const Table1Variant& variant : {Table1Variant{&SeedData::calib, "slgp", "table1_selection_bias"},
                                       Table1Variant{&SeedData::calib_paper, "slgp_paper", "table1_paper_objective"}}) {
    if (variant.calib == &SeedData::calib_paper &&
        std::none_of(seeds.begin(), seeds.end(), [](const SeedData& s) { return !s.calib_paper.is_null(); })) {
      continue;  // a folder made before the calibrate_paper phase existed
    }
    auto c = [&](const std::string& p) {
      return over_seeds(seeds, [&](const SeedData& s) { return at(s.*variant.calib, p); });
    };
    // The reasons differ by objective: the paper's planner spends its steps at walls, ours keeps off them.
    const bool paper_objective = variant.calib == &SeedData::calib_paper;
    const std::string bias =
        paper_objective ? "the paper objective's accepted steps lie next to walls, where the classifier errs, so the "
                          "planner's FSR is higher, not lower (docs/RESULTS.md, Calibration)"
                        : "our objective keeps the planner off the walls (docs/PLANNER.md), so few or none of its "
                          "accepted steps are unsafe: the ratio is large or undefined";
    const std::string acceptance =
        paper_objective ? "the paper objective's planner spends long stretches stuck at walls (Table 2 notes), so "
                          "fewer of its steps are accepted"
                        : "our objective's steps keep clear of walls, where the classifier accepts nearly everything";
    std::vector<Row> rows = {
        {"FSR, random policy, τ = 0.407", c("/at_paper_threshold/random_policy/false_safe_rate"), paper::kTable1RandomFsr,
         Unit::kPercent, 2, ""},
        {"FSR, planner (held out), τ = 0.407", c("/at_paper_threshold/planner_holdout/false_safe_rate"),
         paper::kTable1PlannerFsr, Unit::kPercent, 2, ""},
        {"acceptance, planner, τ = 0.407", c("/at_paper_threshold/planner_holdout/acceptance_rate"),
         paper::kTable1Acceptance, Unit::kPercent, 1, ""},
        {"FSR ratio random / planner, τ = 0.407", c("/at_paper_threshold/fsr_ratio_random_over_planner"),
         paper::kTable1Ratio, Unit::kNumber, 2, ""},
        {"calibrated τ*", c("/threshold"), paper::kThreshold, Unit::kNumber, 3, ""},
        {"FSR, planner (held out), τ*", c("/table_1/planner_holdout/false_safe_rate"), std::nullopt, Unit::kPercent, 2, ""},
        {"FSR upper bound (Clopper–Pearson 95%), planner, τ*", c("/table_1/planner_holdout/false_safe_upper"),
         paper::kTargetFsr, Unit::kPercent, 2, ""},
        {"FSR, random policy, τ*", c("/table_1/random_policy/false_safe_rate"), std::nullopt, Unit::kPercent, 2, ""},
        {"acceptance, planner, τ*", c("/table_1/planner_holdout/acceptance_rate"), std::nullopt, Unit::kPercent, 1, ""},
        {"FSR ratio random / planner, τ*", c("/table_1/fsr_ratio_random_over_planner"), std::nullopt, Unit::kNumber, 2, ""},
    };
    rows[0].note = compare_note(rows[0].ours, rows[0].paper, 0.003, "classifier trained on other data", quick);
    rows[1].note = compare_note(rows[1].ours, rows[1].paper, 0.002, bias, quick);
    rows[2].note = compare_note(rows[2].ours, rows[2].paper, 0.05, acceptance, quick);
    rows[3].note = compare_note(rows[3].ours, rows[3].paper, 0.3, bias, quick);
    rows[4].note = compare_note(rows[4].ours, rows[4].paper, 0.05,
                                "τ* is certified by fixed-sequence testing on our planner's own data (CALIBRATION.md); "
                                "the paper's 0.407 came from its planner and classifier",
                                quick);
    rows[6].note = compare_note(rows[6].ours, rows[6].paper, 0.0,
                                "with few accepted steps the Clopper–Pearson bound cannot certify the target",
                                quick);
    if (!rows[6].ours.empty() && rows[6].ours.mean <= *paper::kTargetFsr) rows[6].note = (quick ? "quick profile; " : "") + std::string("meets the target FSR_plan ≤ 0.5%");
    for (size_t i : {5u, 7u, 8u, 9u}) rows[i].note = compare_note(rows[i].ours, std::nullopt, 0, "", quick);
    Stat certified = over_seeds(seeds, [&](const SeedData& s) {
      const json& calib = s.*variant.calib;
      return calib.is_null() ? kNaN : (calib.value("certified", false) ? 1.0 : 0.0);
    });
    if (!certified.empty() && certified.mean < 1.0) {
      rows[4].note = fmt::format("{}not certified in {:.0f} of {} seeds (too few accepted steps): those seeds keep "
                                 "the paper's τ = 0.407 and report their data at it",
                                 quick ? "quick profile; " : "", (1.0 - certified.mean) * certified.values.size(),
                                 certified.values.size());
    }
    tables[variant.key] = {{"rows", rows_json(rows)}, {"certified_fraction", to_json(certified)},
                           {"method", variant.method}};
    md += variant.calib == &SeedData::calib ? "## Table 1: selection bias in safety calibration\n\n"
                                            : "## Table 1, the paper's objective (slgp_paper)\n\n";
    md += fmt::format("Planner-induced calibration of `{}` ({} executed steps per seed; FSR = unsafe accepted / "
                      "accepted). Seeds with a certified τ*: {}.\n\n",
                      variant.method, profile.calibration_samples,
                      certified.empty() ? std::string("—")
                                        : fmt::format("{:.0f} of {}", certified.mean * certified.values.size(),
                                                      certified.values.size()));
    md += rows_markdown(rows, n) + "\n";
  }

  // ---- Table 2 -------------------------------------------------------------
  {
    json rows = json::array();
    md += "## Table 2: all methods\n\n";
    md += fmt::format("Random-goal episodes ({} per method and seed, at most {} steps; the route column from the "
                      "route-episode protocol below). Each cell: ours (paper).\n\n",
                      profile.episodes, profile.max_steps);
    md += "| method | success | goal dist. | wall contact | route acc. | collisions / ep. | where and why ours differs |\n"
          "|---|---|---|---|---|---|---|\n";
    for (const paper::Table2Row& p : paper::kTable2) {
      const bool lang = planner::method_uses_language(p.method);
      const auto& source = [&](const SeedData& s) -> const json& { return lang ? s.routes : s.table2; };
      auto m = [&](const std::string& ptr) {
        return over_seeds(seeds, [&](const SeedData& s) { return method_value(source(s), p.method, ptr); });
      };
      const Stat success = m("/success_rate"), goal = m("/goal_distance/mean"), wall = m("/wall_contact/mean"),
                 collisions = m("/collisions/mean");
      const Stat route = over_seeds(seeds, [&](const SeedData& s) {
        return method_value(s.routes, p.method, "/route_accuracy");
      });
      std::string note;
      if (success.empty()) {
        note = "not measured (the phase's output is missing)";
      } else {
        std::vector<std::string> parts;
        if (p.success && std::fabs(success.mean - *p.success) > 0.15)
          parts.push_back("success: goals above a wall segment trap every planner (a 30-step plan from rest "
                          "reaches ~3 cells, RESULTS.md)");
        if (p.goal && std::fabs(goal.mean - *p.goal) > 0.5)
          parts.push_back("goal distance: an episode ends at ‖p − goal‖ < 1, so a success ends near 0.95; "
                          "trapped episodes add large distances");
        if (p.wall && wall.mean > *p.wall + 0.08)
          parts.push_back("wall contact: steps spent pressed against a wall count as contact");
        if (p.wall && wall.mean < *p.wall - 0.08)
          parts.push_back(planner::method_traits(p.method).our_objective
                              ? "wall contact: lower than the paper's, our objective keeps off the walls "
                                "(docs/PLANNER.md)"
                              : "wall contact: lower than the paper's");
        if (p.route && !route.empty() && std::fabs(route.mean - *p.route) > 0.15)
          parts.push_back(lang ? "route: the aligner's targets are followed only when the planner gets past each wall"
                               : "route: without instructions a method takes whatever door is nearest");
        note = !p.success ? "not in the paper: simulator dynamics and true labels, the achievable floor (SPEC §9)"
               : parts.empty() ? "agrees"
                               : "differs — ";
        for (size_t i = 0; i < parts.size(); ++i) note += (i ? "; " : "") + parts[i];
        if (quick) note = "quick profile; " + note;
      }
      md += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", p.label,
                        cell_markdown(success, p.success, Unit::kPercent, 0),
                        cell_markdown(goal, p.goal, Unit::kNumber, 2), cell_markdown(wall, p.wall, Unit::kPercent, 1),
                        cell_markdown(route, p.route, Unit::kPercent, 0), format_stat(collisions, Unit::kNumber, 1),
                        note);
      rows.push_back({{"method", p.method},
                      {"success_rate", {{"ours", to_json(success)}, {"paper", paper_json(p.success)}}},
                      {"goal_distance", {{"ours", to_json(goal)}, {"paper", paper_json(p.goal)}}},
                      {"wall_contact", {{"ours", to_json(wall)}, {"paper", paper_json(p.wall)}}},
                      {"route_accuracy", {{"ours", to_json(route)}, {"paper", paper_json(p.route)}}},
                      {"collisions", {{"ours", to_json(collisions)}, {"paper", nullptr}}},
                      {"note", note}});
    }
    tables["table2_methods"] = {{"rows", rows}, {"episodes", profile.episodes}, {"max_steps", profile.max_steps}};
    md += "\n";
  }

  // ---- Route accuracy ------------------------------------------------------
  {
    json rows = json::array();
    md += "## Route accuracy: the route-episode protocol\n\n";
    md += fmt::format("{} episodes per route and seed ({} in all; the paper: 3 per route, 27), instructions from "
                      "the held-out templates. Chance is 1/9 = 11%.\n\n",
                      profile.per_route, 9 * profile.per_route);
    md += "| method | route accuracy (paper) | success | wall contact | where and why ours differs |\n|---|---|---|---|---|\n";
    for (const std::string& method : profile.route_methods) {
      auto m = [&](const std::string& ptr) {
        return over_seeds(seeds, [&](const SeedData& s) { return method_value(s.routes, method, ptr); });
      };
      const Stat route = m("/route_accuracy"), success = m("/success_rate"), wall = m("/wall_contact/mean");
      const bool lang = planner::method_uses_language(method);
      std::optional<double> paper_route = method.starts_with("reference") ? std::nullopt
                                          : lang                  ? std::optional<double>(1.0)
                                          : method == "rce"     ? std::nullopt
                                                                : std::optional<double>(1.0 / 9);
      const std::string note = compare_note(
          route, paper_route, 0.15,
          lang ? "an instructed route is only completed when the planner gets past both walls; "
                                  "trapped episodes count as wrong or 'none'"
                                : "a non-language method takes the same doors whatever the instruction, so its "
                                  "accuracy depends on how the routes are drawn, not on chance",
          quick);
      md += fmt::format("| {} | {} | {} | {} | {} |\n", method, cell_markdown(route, paper_route, Unit::kPercent, 0),
                        format_stat(success, Unit::kPercent, 0), format_stat(wall, Unit::kPercent, 1), note);
      rows.push_back({{"method", method}, {"route_accuracy", to_json(route)}, {"paper", paper_json(paper_route)},
                      {"success_rate", to_json(success)}, {"wall_contact", to_json(wall)}, {"note", note}});
    }
    tables["route_accuracy"] = {{"rows", rows}, {"per_route", profile.per_route}};
    md += "\n";
  }

  // ---- Table 3 -------------------------------------------------------------
  {
    const AblationCell base = profile.base_cell();
    json rows = json::array();
    md += "## Table 3: ablations\n\n";
    md += fmt::format("slgp_lang_paper (the paper's objective) on {} route episodes per variant and seed, one parameter varied from the Table 2 "
                      "configuration. Viol. = wall contact. Min safe mass: the smallest safe mass over the CEM "
                      "iterations of the Figure 3 run ({} iterations, H = {}; α > 0 rows use the moment-matched "
                      "Gaussian of SPEC §4, the last row samples the mixture exactly). Each cell: ours (paper).\n\n",
                      profile.ablation_episodes, profile.safemass_iterations, profile.safemass_horizon);
    md += floor_sentence(seeds);
    md += "| variant | goal dist. | viol. | route acc. | min safe mass | where and why ours differs |\n"
          "|---|---|---|---|---|---|\n";
    // Smallest safe mass of the Figure 3 run at α with the given mixture update, over seeds.
    auto min_safe_mass = [&](double alpha, const std::string& update) {
      return over_seeds(seeds, [&](const SeedData& s) {
        if (s.safemass.is_null()) return kNaN;
        for (const json& r : s.safemass["runs"]) {
          if (std::fabs(r.value("alpha", -1.0) - alpha) < 1e-9 && r.value("update", "") == update) {
            return r.value("min_safe_mass", kNaN);
          }
        }
        return kNaN;
      });
    };
    // Rows in the profile's order: c_w values, λ_ℓ values, H values, α values.
    const std::vector<AblationCell> cells = profile.table3_cells();
    size_t i = 0;
    auto emit = [&](const std::string& group, const AblationCell& cell, double value) {
      auto v = [&](const std::string& ptr) {
        return over_seeds(seeds, [&](const SeedData& s) { return cell_value(s, cell, ptr); });
      };
      const Stat goal = v("/goal_distance/mean"), viol = v("/wall_contact/mean"), route = v("/route_accuracy");
      const Stat mass = group == "alpha" ? min_safe_mass(value, value > 0 ? "moment_matching" : "none") : Stat{};
      const paper::Table3Row* p = paper::table3_row(group, value);
      std::optional<double> pg = p ? p->goal : std::nullopt, pv = p ? p->violation : std::nullopt,
                            pr = p ? p->route : std::nullopt, pm = p ? p->safe_mass : std::nullopt;
      std::string note;
      if (goal.empty()) {
        note = "not measured (the cell's output is missing)";
      } else if (!p) {
        note = "not in the paper";
      } else {
        std::vector<std::string> parts;
        if (pv && std::fabs(viol.mean - *pv) > 0.1) parts.push_back("violations");
        if (pr && !route.empty() && std::fabs(route.mean - *pr) > 0.2) parts.push_back("route accuracy");
        if (pg && std::fabs(goal.mean - *pg) > 1.0) parts.push_back("goal distance");
        note = parts.empty() ? "agrees"
                             : "differs (" + fmt::format("{}", fmt::join(parts, ", ")) +
                                   "): the paper's ablation protocol is 'a different baseline configuration' it does "
                                   "not state; ours varies one parameter of the Table 2 planner on route episodes";
      }
      if (quick && !goal.empty()) note = "quick profile; " + note;
      const std::string label = (group == "cw"       ? fmt::format("c_w = {:g}", value)
                                 : group == "lambda" ? fmt::format("λ_ℓ = {:g}", value)
                                 : group == "horizon" ? fmt::format("H = {:g}", value)
                                                      : fmt::format("α = {:g}", value)) +
                                (cell.key() == base.key() ? " (ours)" : "");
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
    };
    for (double w : profile.table3_safety_weights) emit("cw", cells[i++], w);
    for (double l : profile.table3_language_weights) emit("lambda", cells[i++], l);
    for (int h : profile.table3_horizons) emit("horizon", cells[i++], h);
    for (double a : profile.table3_alphas) emit("alpha", cells[i++], a);
    // Not a row of the paper: the Figure 3 run with the mixture sampled
    // exactly, the update under which Theorem 5.2's α·p_min holds.
    for (double a : profile.table3_alphas) {
      if (a <= 0) continue;
      const Stat mass = min_safe_mass(a, "exact_mixture");
      const paper::Table3Row* p = paper::table3_row("alpha", a);
      const std::optional<double> pm = p ? p->safe_mass : std::nullopt;
      const std::string note =
          mass.empty() ? "not measured (eval/safemass.json has no exact-mixture run: rerun the safemass phase)"
                       : "not a row of the paper: the Figure 3 run with round(αN) samples drawn from the prior "
                         "(--updates exact); it keeps α·p_min where the moment-matched Gaussian above does not "
                         "(docs/RESULTS.md, Safe mass)";
      md += fmt::format("| α = {:g}, exact mixture | — | — | — | {} | {} |\n", a,
                        cell_markdown(mass, pm, Unit::kPercent, 1), note);
      rows.push_back({{"group", "alpha_exact_mixture"},
                      {"value", a},
                      {"min_safe_mass", {{"ours", to_json(mass)}, {"paper", paper_json(pm)}}},
                      {"note", note}});
    }
    tables["table3_ablations"] = {{"rows", rows}, {"episodes", profile.ablation_episodes}};
    md += "\n";
  }

  // ---- Table 4 -------------------------------------------------------------
  {
    json rows = json::array();
    md += "## Table 4: sample complexity (K = 10, δ = 0.05)\n\n";
    md += fmt::format("Empirical: samples drawn until K are safe, {} trials per seed (mean over seeds of the "
                      "per-seed mean, and of the per-seed std).\n\n",
                      profile.samplecomplexity_trials);
    md += "| p_safe | Eq. 9 as printed | paper's theoretical N | exact 95% quantile | empirical mean (paper) | "
          "empirical std (paper) | where and why ours differs |\n|---|---|---|---|---|---|---|\n";
    for (const paper::Table4Row& p : paper::kTable4) {
      auto v = [&](const std::string& key) {
        return over_seeds(seeds, [&](const SeedData& s) {
          if (s.samplecomplexity.is_null()) return kNaN;
          for (const json& r : s.samplecomplexity["rows"]) {
            if (std::fabs(r.value("p_safe", -1.0) - p.p_safe) >= 1e-9) continue;
            // `slgp samplecomplexity --json` layout: bounds as {n, probability_k_safe, valid}, the
            // Monte Carlo counts under "empirical" (one entry: the profile's trial count).
            if (key == "empirical_mean" || key == "empirical_std") {
              const json& e = r.at("empirical");
              return e.empty() ? kNaN : e.at(0).at(key == "empirical_mean" ? "mean" : "std").get<double>();
            }
            return r.at(key).at("n").get<double>();
          }
          return kNaN;
        });
      };
      const Stat eq9 = v("eq9_printed"), tab = v("eq9_tabulated_formula"), quant = v("binomial_quantile"),
                 mean = v("empirical_mean"), sd = v("empirical_std");
      std::string note = compare_note(mean, p.empirical_mean, 0.15 * p.empirical_mean, "Monte Carlo noise", false);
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
    tables["table4_sample_complexity"] = {{"rows", rows}, {"trials", profile.samplecomplexity_trials}};
    md += "\n";
  }

  // ---- Table 6 -------------------------------------------------------------
  {
    json rows = json::array();
    md += "## Table 6: constraint weight × safety threshold\n\n";
    md += fmt::format("slgp_lang_paper with hybrid elites (τ filters the elites; with the default soft elites τ would not "
                      "change the plan), λ_ℓ = 5, {} route episodes per cell and seed. Each cell: ours (paper).\n\n",
                      profile.sweep_episodes);
    md += floor_sentence(seeds);
    md += "| c_w | τ | wall hit | route acc. | goal dist. | where and why ours differs |\n|---|---|---|---|---|---|\n";
    for (const AblationCell& cell : profile.table6_cells_list()) {
      auto v = [&](const std::string& ptr) {
        return over_seeds(seeds, [&](const SeedData& s) { return cell_value(s, cell, ptr); });
      };
      const Stat wall = v("/wall_contact/mean"), route = v("/route_accuracy"), goal = v("/goal_distance/mean");
      const paper::Table6Row* p = paper::table6_row(cell.safety_weight, *cell.tau);
      std::optional<double> pw = p ? std::optional<double>(p->wall) : std::nullopt,
                            pr = p ? std::optional<double>(p->route) : std::nullopt,
                            pg = p ? std::optional<double>(p->goal) : std::nullopt;
      std::string note = compare_note(wall, pw, 0.1,
                                      "the paper's sweep comes from a 'trajectory smoothness experiment' with "
                                      "settings it does not give; its goal distances (10–22) suggest episodes that "
                                      "rarely left the start room",
                                      quick);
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
    tables["table6_cw_tau_sweep"] = {{"rows", rows}, {"episodes", profile.sweep_episodes}};
    md += "\n";
  }

  // ---- World-model quality (Appendix E) ----------------------------------
  {
    auto w = [&](const std::string& p) { return over_seeds(seeds, [&](const SeedData& s) { return at(s.wm, p); }); };
    const Stat rollout = over_seeds(seeds, [](const SeedData& s) {
      if (s.wm.is_null()) return kNaN;
      const json::json_pointer p("/world_model/metrics/rollout_position_error");
      if (!s.wm.contains(p) || s.wm.at(p).empty()) return kNaN;
      return s.wm.at(p).back().get<double>();
    });
    const std::string delta_reason = "the decoder predicts the normalised state delta of a deterministic simulator, "
                                     "which a 2-D latent encodes almost exactly (docs/RESULTS.md, World model)";
    std::vector<Row> rows = {
        {"best validation loss", w("/world_model/history/best_validation_loss"), paper::kBestValidationLoss,
         Unit::kScientific, 2, ""},
        {"one-step held-out MSE (state units)", w("/world_model/metrics/one_step_mse"), paper::kOneStepMse,
         Unit::kScientific, 2, ""},
        {"one-step RMSE ε_wm", w("/world_model/metrics/one_step_rmse"), paper::kOneStepRmse, Unit::kScientific, 2, ""},
        {fmt::format("{}-step open-loop position error (cells)", profile.horizon), rollout, std::nullopt,
         Unit::kNumber, 3, ""},
        {"epochs trained (best epoch)", w("/world_model/history/best_epoch"), std::nullopt, Unit::kCount, 0, ""},
        {"action decoder: held-out action RMSE", w("/action_decoder/metrics/action_rmse"), std::nullopt,
         Unit::kNumber, 3, ""},
        {"MC-dropout world model: one-step MSE", over_seeds(seeds, [](const SeedData& s) {
           return at(s.wm_dropout, "/world_model/metrics/one_step_mse");
         }),
         std::nullopt, Unit::kScientific, 2, ""},
        {"safety classifier: validation accuracy", over_seeds(seeds, [](const SeedData& s) {
           return at(s.clf, "/classifier/validation/accuracy");
         }),
         std::nullopt, Unit::kPercent, 2, ""},
        {"safety classifier: validation AUC", over_seeds(seeds, [](const SeedData& s) {
           return at(s.clf, "/classifier/validation/auc");
         }),
         std::nullopt, Unit::kNumber, 4, ""},
        {"L_c = max ‖∇_s c‖", over_seeds(seeds, [](const SeedData& s) { return at(s.calib, "/lipschitz/used"); }),
         paper::kLipschitz, Unit::kNumber, 2, ""},
        {"Theorem 5.5 bound H·β + H·L_c·ε_wm", over_seeds(seeds, [](const SeedData& s) {
           return at(s.calib, "/theorem_5_5/bounds/0/total");
         }),
         paper::kTheoremBound, Unit::kNumber, 3, ""},
    };
    rows[0].note = compare_note(rows[0].ours, rows[0].paper, 0.002,
                                "the loss is dominated by the KL term (0.001 × a few nats), the reconstruction is "
                                "near zero",
                                quick);
    rows[1].note = compare_note(rows[1].ours, rows[1].paper, 0.002, delta_reason, quick);
    rows[2].note = compare_note(rows[2].ours, rows[2].paper, 0.02, delta_reason, quick);
    for (size_t i : {3u, 4u, 5u, 6u, 7u, 8u}) rows[i].note = compare_note(rows[i].ours, std::nullopt, 0, "", quick);
    rows[9].note = compare_note(rows[9].ours, rows[9].paper, 0.5,
                                "the paper assumes L_c ≈ 1; our classifier is a steep step at the wall-adjacent "
                                "boundary",
                                quick);
    rows[10].note = compare_note(rows[10].ours, rows[10].paper, 0.5,
                                 "both are vacuous or near-vacuous; ours uses our ε_wm, L_c and β̄", quick);
    tables["world_model_quality"] = {{"rows", rows_json(rows)}};
    md += "## World-model quality (Appendix E) and the bound of Theorem 5.5\n\n" + rows_markdown(rows, n) + "\n";
  }

  // ---- DAgger refinement (only when a seed ran it) -------------------------
  if (std::any_of(seeds.begin(), seeds.end(), [](const SeedData& s) { return !s.dagger.is_null(); })) {
    auto first = [](const SeedData& s, const std::string& p) {
      return s.dagger.is_null() || s.dagger["rounds"].empty() ? kNaN : at(s.dagger["rounds"].front(), p);
    };
    auto last = [](const SeedData& s, const std::string& p) {
      return s.dagger.is_null() || s.dagger["rounds"].empty() ? kNaN : at(s.dagger["rounds"].back(), p);
    };
    auto d = [&](auto pick, const std::string& p) {
      return over_seeds(seeds, [&](const SeedData& s) { return pick(s, p); });
    };
    std::vector<Row> rows = {
        {"held-out planner FSR at τ, before (round 1)", d(first, "/before/false_safe_rate"), std::nullopt,
         Unit::kPercent, 2, ""},
        {"held-out planner FSR at τ, after (last round)", d(last, "/after/false_safe_rate"), std::nullopt,
         Unit::kPercent, 2, ""},
        {"held-out planner AUC, before", d(first, "/before/auc"), std::nullopt, Unit::kNumber, 4, ""},
        {"held-out planner AUC, after", d(last, "/after/auc"), std::nullopt, Unit::kNumber, 4, ""},
        {"acceptance at τ, before", d(first, "/before/acceptance"), std::nullopt, Unit::kPercent, 1, ""},
        {"acceptance at τ, after", d(last, "/after/acceptance"), std::nullopt, Unit::kPercent, 1, ""},
        {"calibrated τ*, original classifier", over_seeds(seeds, [](const SeedData& s) { return at(s.calib, "/threshold"); }),
         std::nullopt, Unit::kNumber, 3, ""},
        {"calibrated τ*, refined classifier",
         over_seeds(seeds, [](const SeedData& s) { return at(s.dagger_calib, "/threshold"); }), std::nullopt,
         Unit::kNumber, 3, ""},
        {"held-out planner FSR at τ*, refined classifier",
         over_seeds(seeds, [](const SeedData& s) { return at(s.dagger_calib, "/table_1/planner_holdout/false_safe_rate"); }),
         paper::kTargetFsr, Unit::kPercent, 2, ""},
        {"acceptance at τ*, refined classifier",
         over_seeds(seeds, [](const SeedData& s) { return at(s.dagger_calib, "/table_1/planner_holdout/acceptance_rate"); }),
         std::nullopt, Unit::kPercent, 1, ""},
    };
    for (Row& r : rows) {
      r.note = compare_note(r.ours, std::nullopt, 0, "", quick);
    }
    rows[8].note = compare_note(rows[8].ours, rows[8].paper, 0.0, "the paper reports no DAgger numbers; the target "
                                                                  "FSR_plan is 0.5%", quick);
    tables["dagger"] = {{"rows", rows_json(rows)}};
    md += "## DAgger refinement (`--dagger`)\n\n";
    md += fmt::format("The paper's optional last phase, which it describes but does not measure. Each of {} round(s) "
                      "runs the planner with the current classifier for {} steps, adds half of its episodes (with the "
                      "simulator's labels) to the training data and retrains the classifier; the other half is held "
                      "out. τ is then calibrated again for the refined classifier (seed-S/dagger/).\n\n",
                      profile.dagger_rounds, profile.dagger_steps);
    md += rows_markdown(rows, n) + "\n";
  }

  // ---- Timing: wall and CPU time of each phase ------------------------------
  json timing = json::object();
  {
    std::string rows;
    double wall_total = 0, cpu_total = 0;
    for (const std::string& phase : phase_names()) {
      const Stat wall = over_seeds(seeds, [&](const SeedData& s) {
        return s.markers.count(phase) ? at(s.markers.at(phase), "/seconds") : kNaN;
      });
      if (wall.empty()) continue;
      const Stat cpu = over_seeds(seeds, [&](const SeedData& s) {
        return s.markers.count(phase) ? at(s.markers.at(phase), "/cpu_seconds") : kNaN;  // NaN: an older marker
      });
      const double threads = seeds.front().markers.count(phase) ? at(seeds.front().markers.at(phase), "/threads") : kNaN;
      wall_total += wall.mean;
      if (!cpu.empty()) cpu_total += cpu.mean;
      timing[phase] = {{"seconds", wall.mean},
                       {"cpu_seconds", cpu.empty() ? json(nullptr) : json(cpu.mean)},
                       {"cpu_share", cpu.empty() || wall.mean <= 0 ? json(nullptr) : json(cpu.mean / wall.mean)},
                       {"threads", std::isfinite(threads) ? json(threads) : json(nullptr)},
                       {"seeds", wall.values.size()}};
      rows += fmt::format("| {} | {} | {} | {} |\n", phase, format_duration(wall.mean),
                          cpu.empty() ? std::string("—") : format_duration(cpu.mean),
                          cpu.empty() || wall.mean <= 0 ? std::string("—")
                                                        : fmt::format("{:.0f}%", 100 * cpu.mean / wall.mean));
    }
    if (!rows.empty()) {
      md += "## Pipeline timing\n\n";
      md += "Mean over the seeds of each phase's wall time and the CPU time of the process during it (user + "
            "system, all threads); the share is CPU / wall, 200% when two cores are busy throughout.\n\n";
      md += "| phase | wall | CPU | CPU share |\n|---|---|---|---|\n" + rows;
      md += fmt::format("| **all phases** | {} | {} | {} |\n\n", format_duration(wall_total),
                        cpu_total > 0 ? format_duration(cpu_total) : std::string("—"),
                        cpu_total > 0 && wall_total > 0 ? fmt::format("{:.0f}%", 100 * cpu_total / wall_total)
                                                         : std::string("—"));
    }
  }

  // ---- Figure 3 data (for the report reader) ------------------------------
  json safemass = json::array();
  for (const SeedData& s : seeds) {
    if (!s.safemass.is_null()) safemass.push_back(s.safemass);
  }

  std::string head = fmt::format("# SLGP reproduction report\n\nProfile **{}**, {} seed{}: ", profile_name, n,
                                 n == 1 ? "" : "s");
  std::vector<std::string> seed_names;
  for (const SeedData& s : seeds) seed_names.push_back(fs::path(s.dir).filename().string());
  head += fmt::format("{}.\n\n", fmt::join(seed_names, ", "));
  head += "Every number is ours as mean ± std over the seeds (a single seed shows its value), next to the "
          "paper's single-seed figure. The paper's numbers are from its Tables 1–6 and Appendix E; where ours "
          "differs the last column says where and, as far as we know, why (docs/RESULTS.md has the analysis).\n\n";
  if (quick) {
    head += "> **Quick profile**: 30,000 transitions, a few epochs, short episodes with small planners. It checks "
            "that every phase, table and figure is produced; its numbers are not comparable with the paper.\n\n";
  }
  if (!report.missing.empty()) {
    head += "Missing outputs (the tables show — for them):\n\n";
    for (const auto& m : report.missing) head += "- " + m + "\n";
    head += "\n";
  }
  report.markdown = head + md;
  report.json = {{"profile", profile.to_json()},
                 {"seeds", seed_dirs},
                 {"missing", report.missing},
                 {"tables", tables},
                 {"timing", timing},
                 {"figure3_safe_mass", safemass}};
  return report;
}

}  // namespace slgp::app::reproduce
