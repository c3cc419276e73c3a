// The paper's published numbers (Tables 1–4, 6, Appendix E, Figure 3), typed
// from the paper text once: the engine's defaults that come from the paper
// (τ = 0.407, the target FSR) and the "paper" columns of the commands' output,
// the calibration report and the reproduction report all read them here.
// Fractions, not percentages.
#pragma once

#include <cmath>
#include <optional>
#include <string>

namespace slgp::paper {


// Table 1 (τ = 0.407, N = 40,000).
inline constexpr int kTable1Steps = 40000;
inline constexpr double kTable1RandomFsr = 0.0112;
inline constexpr double kTable1PlannerFsr = 0.0050;
inline constexpr double kTable1Acceptance = 0.772;
inline constexpr double kTable1Ratio = 2.2;
inline constexpr double kThreshold = 0.407;
inline constexpr int kHorizon = 30;  // H of the paper's planner and of its Theorem 5.5 bound
inline constexpr double kTargetFsr = 0.005;  // β, the per-step FSR_plan the paper certifies

// Appendix E and §6.6.
inline constexpr double kBestValidationLoss = 0.00686;
inline constexpr double kOneStepMse = 0.00418;
inline constexpr double kOneStepRmse = 0.065;
inline constexpr double kLipschitz = 1.0;
inline constexpr double kTheoremBound = 2.10;  // H·β + H·L_c·ε_wm with H = 30, β = 0.005, L_c = 1, ε = 0.065

// Figure 3: the α·p_min bound and the band safe mass stabilises in (α = 0.2).
inline constexpr double kFigure3Bound = 0.06;

struct Table2Row {
  const char* method;
  const char* label;
  std::optional<double> success, goal, wall, route;
};
inline const Table2Row kTable2[] = {
    {"random", "Random", 0.10, 10.58, 0.125, 1.0 / 9},
    {"cem", "CEM", 0.80, 1.71, 0.262, 1.0 / 9},
    {"rce", "RCE", 0.90, 0.59, 0.183, std::nullopt},
    {"cem_safety", "CEM+Safety", 0.90, 0.62, 0.211, 1.0 / 9},
    {"slgp_paper", "SLGP (the paper's objective)", 1.00, 0.48, 0.158, 1.0 / 9},
    {"slgp", "SLGP (our objective)", 1.00, 0.48, 0.158, 1.0 / 9},
    {"mpc_oracle", "MPC oracle", 0.30, 6.40, 0.046, std::nullopt},
    {"slgp_lang_paper", "SLGP_lang (the paper's objective)", 1.00, 0.48, 0.158, 1.00},
    {"slgp_lang", "SLGP_lang (our objective)", 1.00, 0.48, 0.158, 1.00},
    // Not in the paper: the achievable floor (SPEC §9), simulator dynamics and true labels.
    {"reference", "privileged reference (floor)", std::nullopt, std::nullopt, std::nullopt, std::nullopt},
    {"reference_lang", "privileged reference, instructed (floor)", std::nullopt, std::nullopt, std::nullopt,
     std::nullopt},
};

// Table 3: group "cw", "lambda", "horizon", "alpha" and the varied value.
struct Table3Row {
  const char* group;
  double value;
  std::optional<double> goal, violation, route, safe_mass;
};
inline const Table3Row kTable3[] = {
    {"cw", 0.0, 3.33, 0.528, 1.0 / 9, std::nullopt},
    {"cw", 1.0, 3.21, 0.153, 1.0 / 9, std::nullopt},
    {"cw", 3.0, 3.47, 0.426, 1.0 / 9, std::nullopt},
    {"lambda", 0.0, 5.55, 0.435, 1.0 / 9, std::nullopt},
    {"lambda", 0.5, 5.10, 0.382, 0.0, std::nullopt},
    {"lambda", 5.0, 4.10, 0.121, 1.0, std::nullopt},
    {"horizon", 10, 4.50, 0.350, 0.0, std::nullopt},
    {"horizon", 30, 4.10, 0.121, 1.0, std::nullopt},
    {"alpha", 0.0, 3.33, 0.528, std::nullopt, 0.0},
    {"alpha", 0.2, 5.55, 0.435, std::nullopt, 0.06},
};
inline const Table3Row* table3_row(const std::string& group, double value) {
  for (const Table3Row& r : kTable3) {
    if (group == r.group && std::fabs(r.value - value) < 1e-9) return &r;
  }
  return nullptr;
}

// Table 4 (K = 10, δ = 0.05, 50 trials).
struct Table4Row {
  double p_safe, theoretical, empirical_mean, empirical_std;
};
inline const Table4Row kTable4[] = {
    {0.05, 234.6, 202.8, 56.0}, {0.10, 124.5, 99.7, 27.7}, {0.20, 67.3, 49.9, 13.9},
    {0.30, 47.5, 32.2, 7.8},    {0.50, 30.9, 20.3, 4.5},
};

// Table 6 (λ_ℓ = 5, 6 episodes per cell).
struct Table6Row {
  double safety_weight, tau, wall, route, goal;
};
inline const Table6Row kTable6[] = {
    {0.0, 0.0, 0.537, 0.0, 14.4},  {1.0, 0.0, 0.531, 0.0, 15.4},  {1.0, 0.3, 0.200, 0.0, 20.6},
    {3.0, 0.0, 0.249, 0.33, 11.9}, {3.0, 0.3, 0.254, 0.0, 22.3},  {5.0, 0.0, 0.118, 0.33, 10.7},
    {5.0, 0.3, 0.232, 0.0, 20.1},  {10.0, 0.0, 0.128, 0.33, 9.6}, {10.0, 0.3, 0.082, 0.33, 13.5},
};
inline const Table6Row* table6_row(double safety_weight, double tau) {
  for (const Table6Row& r : kTable6) {
    if (std::fabs(r.safety_weight - safety_weight) < 1e-9 && std::fabs(r.tau - tau) < 1e-9) return &r;
  }
  return nullptr;
}

}  // namespace slgp::paper
