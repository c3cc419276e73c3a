// The sizes of one `slgp reproduce` run: the *full* profile (the paper's data
// size, epochs and episode counts, Appendix D) and the *quick* profile (a
// small run of every phase for tests and a first look). Every number the
// pipeline uses comes from here, is printed in the report and saved beside
// the outputs (SEED/profile.json), so a resumed run can tell whether the
// folder was made with the same profile.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "slgp/engine/maze.h"

namespace slgp::app::reproduce {

// The method the ablations vary: the paper's objective, so Tables 3 and 6 and
// Figure 7 compare with the paper's own (our objective's defaults were chosen
// from its own measurements, docs/PLANNER.md).
inline constexpr const char* kAblationMethod = "slgp_lang_paper";

// One evaluation cell of the ablations (Table 3, Table 6, Figure 7): kAblationMethod
// on route episodes with one configuration of the planner.
struct AblationCell {
  double safety_weight = 1.0;    // c_w
  double language_weight = 5.0;  // λ_ℓ
  int horizon = 30;              // H
  double alpha = 0.2;            // mixture weight
  std::optional<double> tau;     // explicit τ (Table 6); none: the calibrated τ
  std::string elite_mode = "soft";
  int episodes = 10;

  // A file-name-safe identity, e.g. "cw1_ll5_h30_a0.2_taucal_soft_e10".
  std::string key() const;
  // The planner settings key=value of this cell.
  std::vector<std::string> settings() const;
  nlohmann::ordered_json to_json() const;
};

struct Profile {
  std::string name;  // "quick" or "full"
  // Data and training.
  long long transitions = 1'000'000;
  int wm_epochs = 100, wm_patience = 20, decoder_epochs = 50;
  int dropout_epochs = 100;  // the MC-dropout world model for RCE
  float dropout = 0.1f;
  int clf_epochs = 50, clf_patience = 15;
  int lang_epochs = 300, lang_patience = 30, lang_draws = 16, lang_demos_per_route = 40;
  // Planner, applied to every method that has the parameter (empty: the paper's defaults).
  std::vector<std::string> planner_settings;
  int horizon = 30;
  int max_steps = 0;  // episode step limit; 0: the map's (800 on the bundled maps)
  // The step limit of episodes on `maze`.
  int episode_steps(const maze::Maze& maze) const { return max_steps > 0 ? max_steps : maze.physics().max_steps; }
  // Calibration (Table 1).
  long long calibration_samples = 40'000;
  // Table 2 and route accuracy.
  int episodes = 10;
  int per_route = 3;
  std::vector<std::string> table2_methods = {"random",     "cem",  "rce",        "cem_safety",
                                             "slgp_paper", "slgp", "mpc_oracle", "reference"};
  std::vector<std::string> route_methods = {"random", "cem",           "cem_safety",      "slgp_paper",
                                            "slgp",   "reference_lang", "slgp_lang_paper", "slgp_lang"};
  // Figure 3 (safe mass per iteration; the paper: N = 200, H = 10, 50 iterations).
  int safemass_samples = 200, safemass_horizon = 10, safemass_iterations = 50, safemass_prior_samples = 10'000;
  // Table 4.
  int samplecomplexity_trials = 50;
  // Ablations.
  int ablation_episodes = 10;       // Table 3 and Figure 7 (paper: 10)
  int sweep_episodes = 6;           // Table 6 (paper: 6)
  std::vector<double> table3_safety_weights = {0, 1, 3};
  std::vector<double> table3_language_weights = {0, 0.5, 5};
  std::vector<int> table3_horizons = {10, 30};
  std::vector<double> table3_alphas = {0, 0.2};
  std::vector<std::pair<double, double>> table6_cells = {{0, 0},   {1, 0},    {1, 0.3}, {3, 0}, {3, 0.3},
                                                         {5, 0},   {5, 0.3},  {10, 0},  {10, 0.3}};
  std::vector<double> figure7_safety_weights = {0, 1, 3};
  std::vector<double> figure7_language_weights = {0, 0.5, 5};
  // DAgger refinement (--dagger): planner steps a round (half held out), rounds.
  long long dagger_steps = 20'000;
  int dagger_rounds = 2;
  int threads = 0;  // 0: all cores

  // The default configuration every ablation varies one parameter of.
  AblationCell base_cell() const;
  std::vector<AblationCell> table3_cells() const;
  std::vector<AblationCell> table6_cells_list() const;
  std::vector<AblationCell> figure7_cells() const;
  // Every distinct cell of the three, in a fixed order.
  std::vector<AblationCell> all_cells() const;

  nlohmann::ordered_json to_json() const;
};

Profile quick_profile();
Profile full_profile();
// "quick" or "full"; throws slgp::Error otherwise.
Profile profile_named(const std::string& name);

}  // namespace slgp::app::reproduce
