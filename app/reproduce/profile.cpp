// The quick and full profiles and the ablation cells they evaluate.
#include "profile.h"

#include <set>

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::app::reproduce {

using json = nlohmann::ordered_json;

std::string AblationCell::key() const {
  return fmt::format("cw{:g}_ll{:g}_h{}_a{:g}_tau{}_{}_e{}", safety_weight, language_weight, horizon, alpha,
                     tau ? fmt::format("{:g}", *tau) : std::string("cal"), elite_mode, episodes);
}

std::vector<std::string> AblationCell::settings() const {
  std::vector<std::string> s = {fmt::format("safety_weight={:g}", safety_weight),
                                fmt::format("language_weight={:g}", language_weight),
                                fmt::format("horizon={}", horizon), fmt::format("alpha={:g}", alpha),
                                "elite_mode=" + elite_mode};
  if (tau) s.push_back(fmt::format("tau={:g}", *tau));
  return s;
}

json AblationCell::to_json() const {
  return {{"key", key()},
          {"safety_weight", safety_weight},
          {"language_weight", language_weight},
          {"horizon", horizon},
          {"alpha", alpha},
          {"tau", tau ? json(*tau) : json("calibrated")},
          {"elite_mode", elite_mode},
          {"episodes", episodes}};
}

AblationCell Profile::base_cell() const {
  AblationCell c;
  c.horizon = horizon;
  c.episodes = ablation_episodes;
  return c;
}

namespace {

// The base cell with one field set to each of `values`, appended to `cells`.
template <typename Field, typename Value>
void vary(std::vector<AblationCell>& cells, const AblationCell& base, Field AblationCell::*field,
          const std::vector<Value>& values) {
  for (const Value& v : values) {
    AblationCell c = base;
    c.*field = v;
    cells.push_back(c);
  }
}

}  // namespace

std::vector<AblationCell> Profile::table3_cells() const {
  std::vector<AblationCell> cells;
  vary(cells, base_cell(), &AblationCell::safety_weight, table3_safety_weights);
  vary(cells, base_cell(), &AblationCell::language_weight, table3_language_weights);
  vary(cells, base_cell(), &AblationCell::horizon, table3_horizons);
  vary(cells, base_cell(), &AblationCell::alpha, table3_alphas);
  return cells;
}

std::vector<AblationCell> Profile::table6_cells_list() const {
  // τ only changes what a planner does when the elites read it: the sweep
  // uses hybrid elites (hard filter, filled by the soft cost).
  std::vector<AblationCell> cells;
  for (const auto& [w, t] : table6_cells) {
    AblationCell c = base_cell();
    c.safety_weight = w;
    c.tau = t;
    c.elite_mode = "hybrid";
    c.episodes = sweep_episodes;
    cells.push_back(c);
  }
  return cells;
}

std::vector<AblationCell> Profile::figure7_cells() const {
  std::vector<AblationCell> cells;
  for (double w : figure7_safety_weights) {
    for (double l : figure7_language_weights) {
      AblationCell c = base_cell();
      c.safety_weight = w;
      c.language_weight = l;
      cells.push_back(c);
    }
  }
  return cells;
}

std::vector<AblationCell> Profile::all_cells() const {
  std::vector<AblationCell> all;
  std::set<std::string> seen;
  for (const auto& list : {table3_cells(), table6_cells_list(), figure7_cells()}) {
    for (const AblationCell& c : list) {
      if (seen.insert(c.key()).second) all.push_back(c);
    }
  }
  return all;
}

json Profile::to_json() const {
  json cells = json::array();
  for (const AblationCell& c : all_cells()) cells.push_back(c.to_json());
  return {{"name", name},
          {"transitions", transitions},
          {"wm_epochs", wm_epochs},
          {"wm_patience", wm_patience},
          {"decoder_epochs", decoder_epochs},
          {"dropout_epochs", dropout_epochs},
          {"dropout", dropout},
          {"clf_epochs", clf_epochs},
          {"clf_patience", clf_patience},
          {"lang_epochs", lang_epochs},
          {"lang_patience", lang_patience},
          {"lang_draws", lang_draws},
          {"lang_demos_per_route", lang_demos_per_route},
          {"planner_settings", planner_settings},
          {"horizon", horizon},
          {"max_steps", max_steps},
          {"calibration_samples", calibration_samples},
          {"dagger", {{"steps", dagger_steps}, {"rounds", dagger_rounds}}},
          {"episodes", episodes},
          {"per_route", per_route},
          {"table2_methods", table2_methods},
          {"route_methods", route_methods},
          {"safemass",
           {{"samples", safemass_samples},
            {"horizon", safemass_horizon},
            {"iterations", safemass_iterations},
            {"prior_samples", safemass_prior_samples}}},
          {"samplecomplexity_trials", samplecomplexity_trials},
          {"ablation_episodes", ablation_episodes},
          {"sweep_episodes", sweep_episodes},
          {"ablation_cells", cells}};
}

Profile full_profile() {
  Profile p;
  p.name = "full";
  return p;
}

Profile quick_profile() {
  Profile p;
  p.name = "quick";
  p.transitions = 30'000;
  p.wm_epochs = 4;
  p.wm_patience = 4;
  p.decoder_epochs = 5;
  p.dropout_epochs = 2;
  p.clf_epochs = 3;
  p.clf_patience = 3;
  p.lang_epochs = 150;
  p.lang_patience = 30;
  p.lang_draws = 8;
  p.lang_demos_per_route = 10;
  p.horizon = 15;
  // No dropout_masks here: a setting applies to every CEM method, and masks on cem make it rce.
  p.planner_settings = {"samples=32", "elites=4", "iterations=2", "horizon=15"};
  p.max_steps = 50;
  p.calibration_samples = 300;
  p.dagger_steps = 300;
  p.dagger_rounds = 1;
  p.episodes = 3;
  p.per_route = 1;
  p.safemass_samples = 64;
  p.safemass_iterations = 20;
  p.safemass_prior_samples = 1000;
  p.ablation_episodes = 3;
  p.sweep_episodes = 3;
  p.table3_safety_weights = {0, 1};
  p.table3_language_weights = {0, 5};
  p.table3_horizons = {10, 15};
  p.table3_alphas = {0, 0.2};
  p.table6_cells = {{0, 0}, {1, 0}, {1, 0.3}};
  p.figure7_safety_weights = {0, 1};
  p.figure7_language_weights = {0, 5};
  return p;
}

Profile profile_named(const std::string& name) {
  if (name == "quick") return quick_profile();
  if (name == "full") return full_profile();
  throw Error(fmt::format("unknown profile '{}': use quick or full", name));
}

}  // namespace slgp::app::reproduce
