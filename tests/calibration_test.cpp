// Calibration and bounds (engine/calibration): the incomplete beta function and
// Clopper–Pearson bounds against reference values, binomial tails, the sample
// complexity of Table 4, the fixed-sequence (Learn-then-Test) choice of τ
// keeping its guarantee over many seeds on a synthetic classifier with a known
// FSR, edge cases without NaN, the analytic ∇_s c against central differences,
// planner data (thread-count independence, soft elites ignoring τ, trajectory
// windows), the calibration rounds, and `slgp calibrate` / `slgp
// samplecomplexity` end to end on the bundled models.
#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "slgp/data/collect.h"
#include "slgp/engine/calibration/calibration.h"
#include "slgp/engine/calibration/statistics.h"
#include "slgp/engine/error.h"
#include "slgp/engine/planner/planner.h"
#include "slgp/engine/planner/threshold_file.h"
#include "slgp/render/assets.h"
#include "test_util.h"

namespace slgp::calibration {
namespace {

// Reference values (mpmath, 40 digits) are checked to this absolute tolerance.
constexpr double kReferenceTolerance = 1e-6;
// Numerical identities (quantile round trips, symmetry) hold to this.
constexpr double kIdentityTolerance = 1e-10;

TEST(IncompleteBeta, ClosedFormsAndSymmetry) {
  // I_x(1/2, 1/2) = (2/π) asin(√x).
  for (double x : {0.01, 0.3, 0.5, 0.9}) {
    EXPECT_NEAR(regularized_incomplete_beta(0.5, 0.5, x), 2.0 / M_PI * std::asin(std::sqrt(x)), kIdentityTolerance);
  }
  // Integer parameters: I_x(a, b) = P[Binomial(a + b − 1, x) ≥ a]; I_0.4(2, 3) = 0.5248.
  EXPECT_NEAR(regularized_incomplete_beta(2, 3, 0.4), 0.5248, kIdentityTolerance);
  EXPECT_NEAR(regularized_incomplete_beta(1, 1, 0.7), 0.7, kIdentityTolerance);
  EXPECT_NEAR(regularized_incomplete_beta(50, 50, 0.5), 0.5, kIdentityTolerance);
  EXPECT_NEAR(regularized_incomplete_beta(2.5, 7.5, 0.2), 0.40123869824719163, kReferenceTolerance);
  EXPECT_NEAR(regularized_incomplete_beta(3, 7, 0.25) + regularized_incomplete_beta(7, 3, 0.75), 1.0,
              kIdentityTolerance);
  EXPECT_EQ(regularized_incomplete_beta(2, 3, 0.0), 0.0);
  EXPECT_EQ(regularized_incomplete_beta(2, 3, 1.0), 1.0);
}

TEST(IncompleteBeta, QuantileInvertsIt) {
  for (auto [a, b] : {std::pair{1.0, 99.0}, {6.0, 995.0}, {201.0, 39800.0}, {0.5, 0.5}, {30.0, 5.0}}) {
    for (double p : {1e-6, 0.05, 0.5, 0.95, 0.999999}) {
      const double x = beta_quantile(a, b, p);
      EXPECT_NEAR(regularized_incomplete_beta(a, b, x), p, 1e-9) << a << " " << b << " " << p;
    }
  }
  EXPECT_EQ(beta_quantile(2, 3, 0.0), 0.0);
  EXPECT_EQ(beta_quantile(2, 3, 1.0), 1.0);
}

TEST(Binomial, TailsMatchDirectSumsAndReferences) {
  for (int n : {1, 7, 30}) {
    for (double p : {0.01, 0.3, 0.77}) {
      double cdf = 0;
      for (int k = 0; k <= n; ++k) {
        cdf += std::exp(std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0) + k * std::log(p) +
                        (n - k) * std::log1p(-p));
        EXPECT_NEAR(binomial_cdf(k, n, p), std::min(cdf, 1.0), 1e-12) << n << " " << p << " " << k;
        EXPECT_NEAR(binomial_survival(k + 1, n, p), std::max(0.0, 1.0 - cdf), 1e-12);
      }
    }
  }
  EXPECT_NEAR(binomial_cdf(0, 100, 0.03), 0.047552507925405767, kReferenceTolerance);
  EXPECT_NEAR(binomial_cdf(5, 1000, 0.005), 0.61596102222645492, kReferenceTolerance);
  EXPECT_NEAR(binomial_cdf(200, 40000, 0.005), 0.51879436871906008, kReferenceTolerance);
  // Outside the support and at the ends of p.
  EXPECT_EQ(binomial_cdf(-1, 10, 0.5), 0.0);
  EXPECT_EQ(binomial_cdf(10, 10, 0.5), 1.0);
  EXPECT_EQ(binomial_cdf(3, 10, 0.0), 1.0);
  EXPECT_EQ(binomial_cdf(3, 10, 1.0), 0.0);
  EXPECT_EQ(binomial_survival(0, 10, 0.5), 1.0);
  EXPECT_EQ(binomial_survival(11, 10, 0.5), 0.0);
}

struct ClopperPearsonCase {
  int64_t k, m;
  double upper95, lower95;  // one-sided 95% bounds
};

TEST(ClopperPearson, MatchesReferenceValues) {
  // mpmath, 40 digits: upper = Beta^{-1}(0.95; k + 1, m − k), lower = Beta^{-1}(0.05; k, m − k + 1).
  const ClopperPearsonCase cases[] = {
      {0, 100, 0.0295130496070399, 0.0},
      {5, 1000, 0.0104840769114157, 0.00197215314180525},
      {200, 40000, 0.00562010900650296, 0.0044342152566976},
      {3, 10, 0.606624216105413, 0.0872644339141503},
      {50, 100, 0.586378285369088, 0.413621714630912},
      {0, 40000, 7.48905024051567e-5, 0.0},
      {123, 30888, 0.00462383417375187, 0.00341142431245078},
      {9, 10, 0.994883803108176, 0.605836697563495},
      {0, 5, 0.450719728346941, 0.0},
  };
  for (const auto& c : cases) {
    EXPECT_NEAR(clopper_pearson_upper(c.k, c.m, 0.95), c.upper95, kReferenceTolerance) << c.k << "/" << c.m;
    EXPECT_NEAR(clopper_pearson_lower(c.k, c.m, 0.95), c.lower95, kReferenceTolerance) << c.k << "/" << c.m;
  }
  // Two-sided 95% = one-sided 97.5% on each side.
  const Interval i = clopper_pearson_interval(5, 1000, 0.95);
  EXPECT_NEAR(i.lower, 0.00162541951756276, kReferenceTolerance);
  EXPECT_NEAR(i.upper, 0.0116294705598121, kReferenceTolerance);
  // The p-value of "rate > bound" is exactly γ at the upper bound.
  for (const auto& c : cases) {
    if (c.k == c.m) continue;
    EXPECT_NEAR(binomial_p_value(c.k, c.m, clopper_pearson_upper(c.k, c.m, 0.95)), 0.05, 1e-9);
  }
}

TEST(ClopperPearson, EdgeCasesAreDefined) {
  EXPECT_EQ(clopper_pearson_upper(0, 0, 0.95), 1.0);  // nothing accepted: no information
  EXPECT_EQ(clopper_pearson_lower(0, 0, 0.95), 0.0);
  EXPECT_EQ(clopper_pearson_upper(7, 7, 0.95), 1.0);  // k = m
  EXPECT_NEAR(clopper_pearson_lower(7, 7, 0.95), std::pow(0.05, 1.0 / 7), kIdentityTolerance);
  EXPECT_NEAR(clopper_pearson_upper(0, 1, 0.95), 0.95, kIdentityTolerance);
  EXPECT_EQ(binomial_p_value(0, 0, 0.005), 1.0);
  EXPECT_THROW(clopper_pearson_upper(3, 2, 0.95), Error);
  EXPECT_THROW(clopper_pearson_upper(1, 2, 1.0), Error);
  EXPECT_THROW(clopper_pearson_upper(1, 2, 0.0), Error);
}

TEST(SampleComplexity, Table4Formulas) {
  // The paper's "theoretical N" column is K/p + sqrt(2 K log(1/δ) / p), not Eq. 9 as printed.
  const double paper[] = {234.6, 124.5, 67.3, 47.5, 30.9};
  const double p_safe[] = {0.05, 0.1, 0.2, 0.3, 0.5};
  const int64_t quantile[] = {311, 154, 76, 49, 28};
  for (int i = 0; i < 5; ++i) {
    const SampleComplexity s = sample_complexity(10, p_safe[i], 0.05);
    EXPECT_NEAR(s.eq9_tabulated, paper[i], 0.05) << p_safe[i];
    EXPECT_EQ(s.binomial_quantile, quantile[i]) << p_safe[i];
    // The exact quantile is the smallest valid N.
    EXPECT_GE(probability_enough_safe(static_cast<double>(s.binomial_quantile), 10, p_safe[i]), 0.95);
    EXPECT_LT(probability_enough_safe(static_cast<double>(s.binomial_quantile - 1), 10, p_safe[i]), 0.95);
    // Eq. 9 as printed and the exact Chernoff solution are valid (conservative) bounds.
    EXPECT_GE(s.eq9_printed, static_cast<double>(s.binomial_quantile));
    EXPECT_GE(s.chernoff_exact, static_cast<double>(s.binomial_quantile));
    // The Chernoff solution makes the Chernoff bound exactly δ.
    const double u = s.chernoff_exact * p_safe[i];
    EXPECT_NEAR(std::exp(-(u - 10) * (u - 10) / (2 * u)), 0.05, 1e-9);
  }
  EXPECT_NEAR(sample_complexity(10, 0.05, 0.05).eq9_printed, 354.81, 0.01);
  // The tabulated N at p = 0.05 gives 10 safe samples only ~74% of the time.
  EXPECT_NEAR(probability_enough_safe(234.6, 10, 0.05), 0.74163809613048423, kReferenceTolerance);
}

TEST(SampleComplexity, MonteCarloMatchesTheNegativeBinomial) {
  const EmpiricalSampleCount e = empirical_sample_complexity(10, 0.2, 10000, 7);
  EXPECT_EQ(e.counts.size(), 10000u);
  // Mean K/p = 50, std sqrt(K (1 − p)) / p ≈ 14.1; standard error of the mean 0.14.
  EXPECT_NEAR(e.mean, 50.0, 0.6);
  EXPECT_NEAR(e.std, std::sqrt(10 * 0.8) / 0.2, 0.6);
  EXPECT_NEAR(static_cast<double>(e.q95), 76.0, 3.0);
  EXPECT_NEAR(e.fraction_within(76.0), 0.955, 0.01);
  // Deterministic per seed.
  EXPECT_EQ(empirical_sample_complexity(10, 0.2, 50, 7).counts, empirical_sample_complexity(10, 0.2, 50, 7).counts);
}

TEST(SelectiveRisk, CountsAndEdgeCases) {
  const std::vector<float> score = {0.9f, 0.2f, 0.6f, 0.6f, 0.99f, 0.1f};
  const std::vector<uint8_t> safe = {1, 0, 0, 1, 1, 0};
  const SelectiveRisk risk(score, safe);
  EXPECT_EQ(risk.total(), 6);
  EXPECT_EQ(risk.unsafe_total(), 3);
  EXPECT_EQ(risk.accepted(0.6), 4);
  EXPECT_EQ(risk.unsafe_accepted(0.6), 1);
  EXPECT_EQ(risk.accepted(0.995), 0);
  const RiskPoint p = risk_point(risk, 0.6, 0.95);
  EXPECT_DOUBLE_EQ(p.false_safe_rate, 0.25);
  EXPECT_DOUBLE_EQ(p.acceptance_rate, 4.0 / 6.0);
  // Nothing accepted, everything accepted, all accepted unsafe: defined, no NaN.
  const RiskPoint none = risk_point(risk, 0.999, 0.95);
  EXPECT_EQ(none.accepted, 0);
  EXPECT_EQ(none.false_safe_rate, 0.0);
  EXPECT_EQ(none.false_safe_upper, 1.0);
  EXPECT_EQ(none.false_safe_interval.lower, 0.0);
  const RiskPoint all = risk_point(risk, 0.0, 0.95);
  EXPECT_EQ(all.accepted, 6);
  EXPECT_DOUBLE_EQ(all.acceptance_rate, 1.0);
  EXPECT_DOUBLE_EQ(all.false_safe_rate, 0.5);
  const SelectiveRisk bad({0.9f, 0.8f}, {0, 0});
  const RiskPoint k_equals_m = risk_point(bad, 0.5, 0.95);
  EXPECT_DOUBLE_EQ(k_equals_m.false_safe_rate, 1.0);
  EXPECT_EQ(k_equals_m.false_safe_upper, 1.0);
  EXPECT_FALSE(std::isnan(k_equals_m.false_safe_interval.lower));
  const SelectiveRisk empty({}, {});
  const RiskPoint e = risk_point(empty, 0.5, 0.95);
  EXPECT_EQ(e.total, 0);
  EXPECT_EQ(e.acceptance_rate, 0.0);
  EXPECT_EQ(e.false_safe_upper, 1.0);
  const FixedSequenceResult nothing = fixed_sequence_threshold(empty, descending_grid(0.1), 0.01, 0.95);
  EXPECT_FALSE(nothing.certified);
  ASSERT_EQ(nothing.tests.size(), 1u);
  EXPECT_EQ(nothing.tests[0].p_value, 1.0);
  EXPECT_THROW(SelectiveRisk({0.5f}, {}), Error);
}

TEST(FixedSequence, GridAndStoppingRule) {
  const std::vector<double> grid = descending_grid(0.001);
  ASSERT_EQ(grid.size(), 999u);
  EXPECT_DOUBLE_EQ(grid.front(), 0.999);
  EXPECT_DOUBLE_EQ(grid.back(), 0.001);
  EXPECT_DOUBLE_EQ(grid[592], 0.407);
  EXPECT_THROW(descending_grid(0.0), Error);
  // 1000 steps at every score 0.95, 0.85, …, 0.05; unsafe: none above 0.7, then
  // 1 in 10 at 0.65 (the test stops there although lower ones are clean again).
  std::vector<float> score;
  std::vector<uint8_t> safe;
  for (int level = 0; level < 10; ++level) {
    for (int i = 0; i < 1000; ++i) {
      score.push_back(static_cast<float>(0.95 - 0.1 * level));
      safe.push_back(level == 3 && i % 10 == 0 ? 0 : 1);
    }
  }
  const SelectiveRisk risk(score, safe);
  const FixedSequenceResult r = fixed_sequence_threshold(risk, descending_grid(0.05), 0.005, 0.95);
  ASSERT_TRUE(r.certified);
  EXPECT_NEAR(r.threshold, 0.7, 1e-12);
  EXPECT_FALSE(r.tests.back().passed);
  EXPECT_NEAR(r.tests.back().threshold, 0.65, 1e-12);
  EXPECT_EQ(r.passed, static_cast<int>(r.tests.size()) - 1);
  for (const SequenceTest& t : r.tests) {
    EXPECT_EQ(t.passed, t.p_value <= 0.05);
    EXPECT_EQ(t.passed, clopper_pearson_upper(t.unsafe_accepted, t.accepted, 0.95) <= 0.005);
  }
}

// A synthetic classifier with a known FSR: c ~ U(0, 1), P[unsafe | c] = a (1 − c)²,
// so FSR(τ) = a (1 − τ)² / 3 and FSR(τ) ≤ β exactly when τ ≥ 1 − sqrt(3 β / a).
constexpr double kSyntheticA = 0.12;
struct SyntheticScores {
  std::vector<float> score;
  std::vector<uint8_t> safe;
};
SyntheticScores synthetic_scores(int n, uint64_t seed) {
  Rng rng(seed);
  SyntheticScores s;
  for (int i = 0; i < n; ++i) {
    const double c = rng.uniform();
    s.score.push_back(static_cast<float>(c));
    s.safe.push_back(rng.uniform() < kSyntheticA * (1.0 - c) * (1.0 - c) ? 0 : 1);
  }
  return s;
}

// A data-independent grid 0.95, 0.945, …, 0.005 (a U(0, 1) score leaves too few
// samples above 0.995 to certify anything there).
std::vector<double> synthetic_grid() {
  std::vector<double> grid;
  for (int i = 190; i >= 1; --i) grid.push_back(i * 0.005);
  return grid;
}

TEST(FixedSequence, KeepsItsGuaranteeOverManySeeds) {
  constexpr double kTarget = 0.005, kConfidence = 0.95;
  const double boundary = 1.0 - std::sqrt(3.0 * kTarget / kSyntheticA);  // 0.6464
  constexpr int kSeeds = 1000, kSamples = 20000;
  const std::vector<double> grid = synthetic_grid();
  int violations = 0, naive_violations = 0, certified = 0;
  std::vector<double> chosen;
  for (int seed = 0; seed < kSeeds; ++seed) {
    const SyntheticScores s = synthetic_scores(kSamples, static_cast<uint64_t>(seed));
    const SelectiveRisk risk(s.score, s.safe);
    const FixedSequenceResult r = fixed_sequence_threshold(risk, grid, kTarget, kConfidence);
    if (r.certified) {
      ++certified;
      chosen.push_back(r.threshold);
      // A violation: the certified τ has true FSR above the target (thresholds
      // compare in float, as the selection does).
      violations += static_cast<float>(r.threshold) < static_cast<float>(boundary);
    }
    // Naive choice on the same data: the lowest τ whose empirical FSR is below the target.
    double naive = 1.0;
    for (double t : grid) {
      const int64_t accepted = risk.accepted(t);
      if (accepted > 0 && static_cast<double>(risk.unsafe_accepted(t)) <= kTarget * static_cast<double>(accepted)) {
        naive = t;
      }
    }
    naive_violations += static_cast<float>(naive) < static_cast<float>(boundary);
  }
  RecordProperty("violations", violations);
  RecordProperty("naive_violations", naive_violations);
  RecordProperty("certified", certified);
  const double rate = static_cast<double>(violations) / kSeeds;
  // γ = 0.05 plus three Monte Carlo standard errors (sqrt(0.05 · 0.95 / 1000) ≈ 0.007).
  EXPECT_LE(rate, 0.05 + 3 * 0.0069) << violations << " violations in " << kSeeds << " seeds";
  // Without the test, choosing on the same data violates the target far more often.
  EXPECT_GE(static_cast<double>(naive_violations) / kSeeds, 0.3) << naive_violations;
  // And the test is not trivially conservative: it nearly always certifies
  // something, and usually gets within 0.1 of the boundary.
  EXPECT_GE(certified, kSeeds * 95 / 100);
  std::sort(chosen.begin(), chosen.end());
  ASSERT_FALSE(chosen.empty());
  RecordProperty("median_threshold", std::to_string(chosen[chosen.size() / 2]));
  EXPECT_LT(chosen[chosen.size() / 2], boundary + 0.1);
}

TEST(Bounds, TheoremAndCorollary) {
  // The paper's arithmetic (§6.6): 30 × 0.005 + 30 × 1 × 0.065 = 2.10.
  const BoundTerms b = theorem_5_5("paper", 30, 0.005, 1.0, 0.065);
  EXPECT_NEAR(b.fsr_term, 0.15, 1e-12);
  EXPECT_NEAR(b.model_term, 1.95, 1e-12);
  EXPECT_NEAR(b.total, 2.10, 1e-12);
  const Corollary56 ok = corollary_5_6(0.5, 30, 2.0, 0.001);
  EXPECT_TRUE(ok.feasible);
  EXPECT_NEAR(ok.target_fsr, (0.5 - 30 * 2.0 * 0.001) / 30, 1e-15);
  const Corollary56 bad = corollary_5_6(0.05, 30, 24.0, 0.001);
  EXPECT_FALSE(bad.feasible);
  EXPECT_NE(bad.message.find("the world model must be improved"), std::string::npos);
  EXPECT_THROW(corollary_5_6(1.5, 30, 1, 1), Error);
  const MeasuredRate none = measured_rate(0, 0, 0.95);
  EXPECT_EQ(none.rate, 0.0);
  EXPECT_EQ(none.upper, 1.0);
}

// A classifier with random weights on a normaliser with unequal scales.
models::SafetyClassifier random_classifier(uint64_t seed) {
  nn::Matrix mean(4, 1), scale(4, 1);
  mean << 9.5f, 9.5f, 0.0f, 0.0f;
  scale << 5.0f, 4.0f, 1.2f, 0.8f;
  models::StateInput input;
  input.set_normalizer({mean, scale});
  models::StateLatentNetwork network(2, 16, 1, input);
  Rng rng(seed);
  network.net().init(rng);
  return models::SafetyClassifier(std::move(network));
}

TEST(Lipschitz, AnalyticGradientMatchesCentralDifferences) {
  models::SafetyClassifier clf = random_classifier(3);
  constexpr int kPairs = 40;
  Rng rng(11);
  std::vector<float> state, latent;
  for (int i = 0; i < kPairs; ++i) {
    state.insert(state.end(), {rng.uniform(1.0f, 18.0f), rng.uniform(1.0f, 18.0f), rng.uniform(-2.0f, 2.0f),
                               rng.uniform(-2.0f, 2.0f)});
    latent.insert(latent.end(), {rng.normal(), rng.normal()});
  }
  std::vector<float> position;
  const std::vector<float> norms =
      classifier_state_gradient_norms(clf, state.data(), latent.data(), kPairs, &position);
  ASSERT_EQ(norms.size(), static_cast<size_t>(kPairs));
  // Central differences at two steps; where they disagree a ReLU kink lies
  // within the step and the point is skipped.
  auto central = [&](int i, int k, float step) {
    Eigen::Vector4f plus = Eigen::Map<const Eigen::Vector4f>(state.data() + 4 * i);
    Eigen::Vector4f minus = plus;
    plus(k) += step;
    minus(k) -= step;
    const Eigen::Map<const nn::Matrix> z(latent.data() + 2 * i, 2, 1);
    nn::Matrix cp(1, 1), cm(1, 1);
    clf.probability_safe(cp, plus, z);
    clf.probability_safe(cm, minus, z);
    return (static_cast<double>(cp(0, 0)) - cm(0, 0)) / (2.0 * step);
  };
  int checked = 0;
  for (int i = 0; i < kPairs; ++i) {
    double sum = 0, pos = 0;
    bool kink = false;
    for (int k = 0; k < 4; ++k) {
      const double g = central(i, k, 2e-3f), g_half = central(i, k, 1e-3f);
      kink = kink || std::fabs(g - g_half) > 2e-3 * std::fabs(g) + 1e-4;
      sum += g * g;
      if (k < 2) pos += g * g;
    }
    if (kink) continue;
    ++checked;
    EXPECT_NEAR(norms[static_cast<size_t>(i)], std::sqrt(sum), 5e-3 * std::sqrt(sum) + 1e-4) << i;
    EXPECT_NEAR(position[static_cast<size_t>(i)], std::sqrt(pos), 5e-3 * std::sqrt(pos) + 1e-4) << i;
  }
  EXPECT_GE(checked, kPairs * 3 / 4);
  const GradientNormSummary s = summarize_norms(norms);
  EXPECT_EQ(s.samples, kPairs);
  EXPECT_GE(s.max, s.q99);
  EXPECT_GE(s.q99, s.median);
  EXPECT_EQ(summarize_norms({}).max, 0.0);
}

TEST(PlannerData, TrajectoryWindows) {
  PlannerSteps steps;
  // Episode 0: 7 steps (two windows of 3, the tail dropped); episode 1: 3 steps.
  steps.episode = {0, 0, 0, 0, 0, 0, 0, 1, 1, 1};
  steps.score = {0.9f, 0.9f, 0.9f, 0.9f, 0.2f, 0.9f, 0.9f, 0.8f, 0.8f, 0.8f};
  steps.safe = {1, 1, 1, 1, 1, 0, 1, 1, 0, 1};
  const WindowCounts w = trajectory_windows(steps, 3, 0.5);
  EXPECT_EQ(w.windows, 3);
  EXPECT_EQ(w.accepted, 2);         // the second window has a rejected step
  EXPECT_EQ(w.unsafe_accepted, 1);  // episode 1's window
  EXPECT_EQ(w.unsafe, 2);
  EXPECT_TRUE(is_holdout_episode(1, 0.5));
  EXPECT_FALSE(is_holdout_episode(0, 0.5));
  int held = 0;
  for (uint32_t e = 0; e < 100; ++e) held += is_holdout_episode(e, 0.3);
  EXPECT_EQ(held, 30);
}

// threshold.json v2: τ with the hashes of the checkpoints it was certified for.
TEST(ThresholdFile, ParsesVersionTwoAndRefusesDamage) {
  const std::string good = R"({"version": 2, "threshold": 0.25, "method": "slgp", "models":
      {"world_model": "xxh3:01", "action_decoder": "xxh3:02", "classifier": "xxh3:03"}})";
  const planner::ThresholdFile f = planner::parse_threshold_file(good, "t.json");
  EXPECT_FLOAT_EQ(f.threshold, 0.25f);
  EXPECT_EQ(f.method, "slgp");
  ASSERT_TRUE(f.models.has_value());
  EXPECT_EQ(f.models->classifier, "xxh3:03");
  for (const std::string& bad : {std::string("not json"), std::string("[1, 2]"), std::string(R"({"threshold": "x"})"),
                                 std::string(R"({"threshold": 1.5})"), std::string(R"({"threshold": -0.1})"),
                                 std::string(R"({"threshold": 0.5, "models": 3})"),
                                 std::string(R"({"threshold": 0.5, "models": {"world_model": "a"}})"), std::string()}) {
    EXPECT_THROW(planner::parse_threshold_file(bad, "t.json"), Error) << bad;
  }
  EXPECT_FALSE(planner::parse_threshold_file(R"({"threshold": 0.5})", "t.json").models.has_value());
}

TEST(ThresholdFile, MismatchNamesTheModelThatDiffers) {
  planner::ThresholdFile f;
  f.models = planner::ModelHashes{"xxh3:w", "xxh3:d", "xxh3:c"};
  EXPECT_FALSE(planner::threshold_mismatch(f, "t.json", {"xxh3:w", "xxh3:d", "xxh3:c"}).has_value());
  const auto clf = planner::threshold_mismatch(f, "t.json", {"xxh3:w", "xxh3:d", "xxh3:X"});
  ASSERT_TRUE(clf.has_value());
  EXPECT_NE(clf->find("another classifier (xxh3:c there, xxh3:X loaded)"), std::string::npos) << *clf;
  EXPECT_EQ(clf->find("world model"), std::string::npos) << *clf;
  const auto wm = planner::threshold_mismatch(f, "t.json", {"xxh3:W", "xxh3:d", "xxh3:c"});
  ASSERT_TRUE(wm.has_value());
  EXPECT_NE(wm->find("world model"), std::string::npos);
  f.models.reset();
  EXPECT_TRUE(planner::threshold_mismatch(f, "t.json", {"a", "b", "c"}).has_value());
}

TEST(ThresholdFile, FileHashFollowsTheBytes) {
  test::TempDir dir;
  std::ofstream(dir.file("a")) << "abc";
  std::ofstream(dir.file("b")) << "abd";
  EXPECT_EQ(planner::file_hash(dir.file("a")), planner::file_hash(dir.file("a")));
  EXPECT_NE(planner::file_hash(dir.file("a")), planner::file_hash(dir.file("b")));
  EXPECT_EQ(planner::file_hash(dir.file("a")).rfind("xxh3:", 0), 0u);
  EXPECT_EQ(planner::file_hash(dir.file("a")).size(), 5u + 16u);
  EXPECT_THROW(planner::file_hash(dir.file("missing")), Error);
}

// The loader refuses a calibration of other models unless asked for a starting point only.
TEST(ThresholdFile, LoaderBindsTauToTheModels) {
  test::TempDir dir;
  const std::string wm = render::find_asset("models/wm/world_model.ckpt").parent_path().string();
  const std::string clf = render::find_asset("models/clf/safety_classifier.ckpt").parent_path().string();
  std::filesystem::create_directories(dir.path() / "calib");
  std::ofstream(dir.file("calib/threshold.json")) << R"({"version": 2, "threshold": 0.3, "models":
      {"world_model": "xxh3:1", "action_decoder": "xxh3:2", "classifier": "xxh3:3"}})";
  EXPECT_THROW(planner::load_planning_models(wm, clf, dir.file("calib")), planner::CalibrationError);
  const auto start = planner::load_planning_models(wm, clf, dir.file("calib"), planner::CalibrationUse::kStartingPoint);
  EXPECT_FALSE(start.calibrated);
  EXPECT_FLOAT_EQ(start.threshold, planner::kPaperThreshold);
  const auto none = planner::load_planning_models(wm, clf, dir.file("calib"), planner::CalibrationUse::kUncalibrated);
  EXPECT_FALSE(none.calibrated);
  // With the loaded models' own hashes it is accepted.
  nlohmann::json j = {{"threshold", 0.3}, {"models", planner::to_json(none.hashes)}};
  std::ofstream(dir.file("calib/threshold.json")) << j.dump();
  const auto ok = planner::load_planning_models(wm, clf, dir.file("calib"));
  EXPECT_TRUE(ok.calibrated);
  EXPECT_FLOAT_EQ(ok.threshold, 0.3f);
  // No threshold.json: an error when required, the paper's τ when only present-if-any.
  std::filesystem::remove(dir.file("calib/threshold.json"));
  EXPECT_THROW(planner::load_planning_models(wm, clf, dir.file("calib")), planner::CalibrationError);
  EXPECT_FALSE(planner::load_planning_models(wm, clf, dir.file("calib"), planner::CalibrationUse::kIfPresent).calibrated);
  EXPECT_THROW(planner::load_planning_models(wm, clf, dir.file("nowhere"), planner::CalibrationUse::kIfPresent),
               planner::CalibrationError);
}

planner::PlanningModels bundled_models() {
  const std::string wm = render::find_asset("models/wm/world_model.ckpt").parent_path().string();
  const std::string clf = render::find_asset("models/clf/safety_classifier.ckpt").parent_path().string();
  return planner::load_planning_models(wm, clf, "", planner::CalibrationUse::kUncalibrated);
}

std::unique_ptr<planner::Planner> tiny_planner(const planner::PlanningModels& models, const std::string& mode,
                                               double tau) {
  auto p = planner::make_planner("slgp", models);
  for (const char* s : {"samples=16", "elites=4", "iterations=2", "horizon=5"}) p->params().set_assignment(s);
  p->params().set("elite_mode", mode);
  p->params().set("tau", std::to_string(tau));
  p->validate();
  return p;
}

CollectionConfig tiny_collection(int threads) {
  CollectionConfig c;
  c.samples = 120;
  c.max_steps = 40;
  c.seed = 5;
  c.threads = threads;
  return c;
}

TEST(PlannerData, SameDataAtAnyThreadCountAndWholeEpisodes) {
  const planner::PlanningModels models = bundled_models();
  auto p = tiny_planner(models, "soft", 0.407);
  const PlannerSteps one = collect_planner_steps(*p, models, tiny_collection(1));
  const PlannerSteps two = collect_planner_steps(*p, models, tiny_collection(2));
  EXPECT_GE(one.size(), 120);
  EXPECT_EQ(one.horizon, 5);
  EXPECT_EQ(one.state, two.state);
  EXPECT_EQ(one.latent_action, two.latent_action);
  EXPECT_EQ(one.safe, two.safe);
  EXPECT_EQ(one.open_loop_unsafe, two.open_loop_unsafe);
  // Whole episodes, a prefix in index order; the last one reaches the sample count.
  int64_t total = 0;
  for (size_t k = 0; k < one.episode_index.size(); ++k) {
    EXPECT_EQ(one.episode_index[k], k);
    total += one.episode_steps[k];
  }
  EXPECT_EQ(total, one.size());
  EXPECT_LT(total - one.episode_steps.back(), 120);
  ASSERT_EQ(one.open_loop_unsafe.size(), one.safe.size());
  // The executed step is the first open-loop step, so an unsafe step makes its plan unsafe.
  for (int64_t i = 0; i < one.size(); ++i) {
    if (!one.safe[static_cast<size_t>(i)]) {
      EXPECT_TRUE(one.open_loop_unsafe[static_cast<size_t>(i)]);
    }
  }
  PlannerSteps scored = one;
  models::SafetyClassifier clf = models.classifier;
  score_steps(scored, clf);
  ASSERT_EQ(scored.score.size(), scored.safe.size());
  for (float c : scored.score) {
    EXPECT_GE(c, 0.0f);
    EXPECT_LE(c, 1.0f);
  }
  const PlannerSteps odd = select_episodes(scored, [](uint32_t e) { return e % 2 == 1; });
  for (uint32_t e : odd.episode) EXPECT_EQ(e % 2, 1u);
  EXPECT_EQ(odd.score.size(), odd.safe.size());
}

// The one-round shortcut for soft elites rests on this: the planner's data do
// not depend on τ. With hard elites they do.
TEST(PlannerData, SoftElitesIgnoreTauHardElitesDoNot) {
  const planner::PlanningModels models = bundled_models();
  const PlannerSteps soft_low = collect_planner_steps(*tiny_planner(models, "soft", 0.05), models, tiny_collection(2));
  const PlannerSteps soft_high = collect_planner_steps(*tiny_planner(models, "soft", 0.95), models, tiny_collection(2));
  EXPECT_EQ(soft_low.state, soft_high.state);
  EXPECT_EQ(soft_low.latent_action, soft_high.latent_action);
  const PlannerSteps hard_low = collect_planner_steps(*tiny_planner(models, "hard", 0.05), models, tiny_collection(2));
  // τ near 1: most samples leave the safe set even where the route field keeps plans off the walls.
  const PlannerSteps hard_high = collect_planner_steps(*tiny_planner(models, "hard", 0.9999), models, tiny_collection(2));
  EXPECT_NE(hard_low.latent_action, hard_high.latent_action);
}

// Rounds on a synthetic collector: round k returns synthetic scores with a
// fresh seed; the planner "reads τ" or not.
PlannerSteps synthetic_round(int round, int n, uint64_t seed = 100) {
  const SyntheticScores s = synthetic_scores(n, seed + static_cast<uint64_t>(round));
  PlannerSteps steps;
  steps.score = s.score;
  steps.safe = s.safe;
  for (int i = 0; i < n; ++i) {
    const auto e = static_cast<uint32_t>(i / 50);
    steps.episode.push_back(e);
    if (i % 50 == 0) {
      steps.episode_index.push_back(e);
      steps.episode_success.push_back(1);
      steps.episode_steps.push_back(50);
    }
  }
  return steps;
}

TEST(Rounds, OneRoundWhenThePlannerIgnoresTau) {
  CalibrationConfig config;
  config.grid_step = 0.05;  // the grid starts at 0.95, where U(0, 1) scores leave enough samples
  int calls = 0;
  const RoundsResult r = calibrate_rounds(
      [&](double, int round) {
        ++calls;
        return synthetic_round(round, 40000);
      },
      0.407, false, config);
  EXPECT_EQ(calls, 1);
  EXPECT_TRUE(r.certified);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.final_round, 1);
  EXPECT_EQ(r.threshold, r.rounds[0].selection.threshold);
  EXPECT_GT(r.threshold, 0.6);
  EXPECT_EQ(r.rounds[0].calibration_steps + r.rounds[0].holdout_steps, 40000);
}

TEST(Rounds, IterateUntilStableAndDeployTheTauTheLastRoundRanAt) {
  CalibrationConfig config;
  config.grid_step = 0.05;
  config.tolerance = 0.06;  // adjacent grid points count as stable
  std::vector<double> collected_at;
  const RoundsResult r = calibrate_rounds(
      [&](double tau, int round) {
        collected_at.push_back(tau);
        return synthetic_round(round, 40000);
      },
      0.2, true, config);
  ASSERT_GE(r.rounds.size(), 2u);
  EXPECT_DOUBLE_EQ(collected_at[0], 0.2);
  EXPECT_FALSE(r.rounds[0].self_certified);  // 0.2 is far below the boundary 0.646
  // Round k ran at the τ chosen in round k − 1.
  for (size_t k = 1; k < r.rounds.size(); ++k) {
    EXPECT_DOUBLE_EQ(r.rounds[k].collected_at, r.rounds[k - 1].selection.threshold);
  }
  // τ* is the τ the last round ran at, certified on that round's own calibration episodes.
  EXPECT_TRUE(r.certified);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.final_round, static_cast<int>(r.rounds.size()));
  EXPECT_TRUE(r.rounds.back().self_certified);
  EXPECT_DOUBLE_EQ(r.threshold, r.rounds.back().collected_at);
  EXPECT_DOUBLE_EQ(r.final_steps.threshold, r.threshold);
  EXPECT_GT(r.threshold, 0.6);
  // A single round of a τ-dependent planner at an uncertifiable τ certifies nothing.
  config.max_rounds = 1;
  const RoundsResult one = calibrate_rounds([&](double, int round) { return synthetic_round(round, 40000); }, 0.2,
                                            true, config);
  EXPECT_FALSE(one.certified);
  EXPECT_FALSE(one.converged);
  // Too few samples: nothing certified, no NaN, the reason in the note.
  const RoundsResult tiny = calibrate_rounds([&](double, int round) { return synthetic_round(round, 100); }, 0.2,
                                             true, config);
  EXPECT_FALSE(tiny.certified);
  EXPECT_NE(tiny.note.find("could not certify any"), std::string::npos) << tiny.note;
}

TEST(Rounds, FallBackToTheLastSelfCertifiedRound) {
  CalibrationConfig config;
  config.grid_step = 0.05;
  config.tolerance = 0.06;
  config.max_rounds = 2;
  // Round 1 at τ = 0.9 certifies 0.9 and moves far below it; the planner at
  // that lower τ is much less safe, so round 2 certifies only high τ again.
  const RoundsResult r = calibrate_rounds(
      [&](double tau, int round) {
        PlannerSteps steps = synthetic_round(round, 40000, 200);
        if (tau < 0.8) {
          for (size_t i = 0; i < steps.safe.size(); ++i) {
            if (steps.score[i] < 0.9f && i % 20 == 0) steps.safe[i] = 0;
          }
        }
        return steps;
      },
      0.9, true, config);
  ASSERT_EQ(r.rounds.size(), 2u) << r.note << " chose " << r.rounds[0].selection.threshold;
  EXPECT_TRUE(r.rounds[0].self_certified);
  EXPECT_LT(r.rounds[0].selection.threshold, 0.8);
  EXPECT_FALSE(r.rounds[1].self_certified);
  EXPECT_TRUE(r.certified);
  EXPECT_FALSE(r.converged);
  EXPECT_EQ(r.final_round, 1);
  EXPECT_DOUBLE_EQ(r.threshold, 0.9);
  EXPECT_DOUBLE_EQ(r.final_steps.threshold, 0.9);
  EXPECT_NE(r.note.find("not stable"), std::string::npos) << r.note;
}

// ---- The commands end to end on the bundled models and a small dataset.

TEST(CliCalibrate, WritesTheReportAndAThresholdThePlannerLoads) {
  test::TempDir dir;
  const std::string data = dir.file("data.bin");
  ASSERT_EQ(test::run_slgp("collect --transitions 3000 --seed 2 --out '" + data + "'").exit_code, 0);
  const std::string out = dir.file("calib");
  const std::string args = "calibrate --data '" + data + "' --out '" + out +
                           "' --set samples=16 --set elites=4 --set iterations=1 --set horizon=5 --samples 160 "
                           "--max-steps 40 --target-fsr 0.3 --grid-step 0.05";
  const auto r = test::run_slgp(args + " --threads 2 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json report = nlohmann::json::parse(r.output);
  EXPECT_TRUE(report["certified"].get<bool>());
  EXPECT_EQ(report["rounds"]["count"], 1);
  EXPECT_FALSE(report["rounds"]["planner_reads_threshold"].get<bool>());
  const double tau = report["threshold"].get<double>();
  EXPECT_GT(tau, 0.0);
  EXPECT_LT(tau, 1.0);
  EXPECT_EQ(report["selective_risk"]["planner_holdout"].size(), curve_thresholds().size());
  EXPECT_EQ(report["theorem_5_5"]["paper"]["total"], 2.10);
  EXPECT_GT(report["lipschitz"]["used"].get<double>(), 0.0);
  for (const char* f : {"report.json", "report.md", "threshold.json"}) {
    EXPECT_TRUE(std::filesystem::exists(std::filesystem::path(out) / f)) << f;
  }
  // load_planning_models reads τ from threshold.json.
  const std::string wm = render::find_asset("models/wm/world_model.ckpt").parent_path().string();
  const std::string clf = render::find_asset("models/clf/safety_classifier.ckpt").parent_path().string();
  const planner::PlanningModels loaded = planner::load_planning_models(wm, clf, out);
  EXPECT_FLOAT_EQ(loaded.threshold, static_cast<float>(tau));
  // The same run at another thread count gives the same report numbers.
  const auto again = test::run_slgp(args + " --threads 1 --json");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const nlohmann::json other = nlohmann::json::parse(again.output);
  EXPECT_EQ(other["threshold"], report["threshold"]);
  EXPECT_EQ(other["table_1"], report["table_1"]);
}

TEST(CliCalibrate, ClearErrors) {
  test::TempDir dir;
  const std::string data = dir.file("data.bin");
  ASSERT_EQ(test::run_slgp("collect --transitions 2000 --seed 2 --out '" + data + "'").exit_code, 0);
  const std::string base = "calibrate --data '" + data + "' --out '" + dir.file("calib") +
                           "' --set samples=8 --set elites=2 --set iterations=1 --set horizon=3 --samples 40 "
                           "--max-steps 20 --threads 2";
  // Corollary 5.6: with a tiny δ the world-model term already exceeds it.
  const auto delta = test::run_slgp(base + " --delta 0.0001");
  EXPECT_EQ(delta.exit_code, 1);
  EXPECT_NE(delta.output.find("the world model must be improved first"), std::string::npos) << delta.output;
  // An unreachable target: the report is written, threshold.json is not.
  const auto strict = test::run_slgp(base + " --target-fsr 0.000001");
  EXPECT_EQ(strict.exit_code, 1);
  EXPECT_NE(strict.output.find("no threshold was certified"), std::string::npos) << strict.output;
  EXPECT_TRUE(std::filesystem::exists(dir.file("calib") + "/report.json"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("calib") + "/threshold.json"));
  const auto both = test::run_slgp(base + " --delta 0.1 --target-fsr 0.01");
  EXPECT_EQ(both.exit_code, 1) << both.output;  // CLI11: --delta excludes --target-fsr
  const auto oracle = test::run_slgp(base + " --method mpc_oracle");
  EXPECT_EQ(oracle.exit_code, 1);
  const auto eps = test::run_slgp(base + " --delta 0.1 --epsilon bogus");
  EXPECT_EQ(eps.exit_code, 1);
}

TEST(CliSampleComplexity, Table4) {
  const auto r = test::run_slgp("samplecomplexity --trials 50,2000 --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j["rows"].size(), 5u);
  const nlohmann::json& first = j["rows"][0];
  EXPECT_EQ(first["binomial_quantile"]["n"], 311.0);
  EXPECT_TRUE(first["binomial_quantile"]["valid"].get<bool>());
  EXPECT_FALSE(first["paper"]["theoretical"]["valid"].get<bool>());
  EXPECT_TRUE(first["eq9_printed"]["valid"].get<bool>());
  EXPECT_EQ(first["empirical"].size(), 2u);
  const auto human = test::run_slgp("samplecomplexity");
  EXPECT_EQ(human.exit_code, 0);
  EXPECT_NE(human.output.find("NOT a 1 - delta bound"), std::string::npos);
  EXPECT_EQ(test::run_slgp("samplecomplexity --p-safe 0,x").exit_code, 1);
}

}  // namespace
}  // namespace slgp::calibration
