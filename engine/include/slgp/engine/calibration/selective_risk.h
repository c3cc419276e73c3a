// Selective prediction on scored steps (paper Definitions 5.3–5.4): a step is
// *accepted* at threshold τ when its classifier score c ≥ τ, and the
// false-safe rate FSR(τ) = unsafe accepted / accepted. This file holds the
// counts at any τ, the selective-risk curve (FSR against acceptance rate), and
// the choice of τ by fixed-sequence testing over a descending grid with exact
// binomial p-values (Learn-then-Test), which keeps its guarantee although τ
// is chosen on the same data. No models: scores and labels only.
#pragma once

#include <cstdint>
#include <vector>

#include "slgp/engine/calibration/statistics.h"

namespace slgp::calibration {

// Scores and safety labels sorted once by decreasing score, so the counts at
// any threshold are one binary search away. Thresholds are compared in float,
// as the planner compares min_t c ≥ τ.
class SelectiveRisk {
 public:
  SelectiveRisk() = default;
  // score[i] = c of step i, safe[i] = its label (1 = safe).
  SelectiveRisk(const std::vector<float>& score, const std::vector<uint8_t>& safe);

  int64_t total() const { return static_cast<int64_t>(sorted_score_.size()); }
  int64_t unsafe_total() const { return unsafe_prefix_.empty() ? 0 : unsafe_prefix_.back(); }
  // Steps with score ≥ threshold, and the unsafe ones among them.
  int64_t accepted(double threshold) const;
  int64_t unsafe_accepted(double threshold) const;

 private:
  std::vector<float> sorted_score_;     // decreasing
  std::vector<int64_t> unsafe_prefix_;  // [i]: unsafe among the first i sorted steps (size total + 1)
};

// Everything reported about one threshold.
struct RiskPoint {
  double threshold = 0;
  int64_t total = 0, accepted = 0, unsafe_accepted = 0;
  double acceptance_rate = 0;   // accepted / total; 0 when total = 0
  double false_safe_rate = 0;   // unsafe accepted / accepted (FSR); 0 when nothing is accepted
  double false_safe_upper = 1;  // one-sided Clopper–Pearson upper bound at `confidence` (Corollary 5.7)
  Interval false_safe_interval; // two-sided Clopper–Pearson interval at `confidence`
};
RiskPoint risk_point(const SelectiveRisk& risk, double threshold, double confidence);
std::vector<RiskPoint> selective_risk_curve(const SelectiveRisk& risk, const std::vector<double>& thresholds,
                                            double confidence);

// 1 − step, 1 − 2·step, …, down to step: the data-independent order of the
// fixed-sequence test (rounded to 1e-9 so the values print cleanly).
std::vector<double> descending_grid(double step);

struct SequenceTest {
  double threshold = 0;
  int64_t accepted = 0, unsafe_accepted = 0;
  double p_value = 1;     // P[Binomial(accepted, target) ≤ unsafe accepted]
  bool passed = false;    // p_value ≤ γ: "FSR(τ) > target" rejected
};

struct FixedSequenceResult {
  double target = 0;        // β, the FSR bound being certified
  double confidence = 0;    // 1 − γ
  bool certified = false;   // at least the first grid point passed
  double threshold = 1;     // the lowest grid point reached before the first failure; not usable when !certified
  int passed = 0;           // grid points certified (a prefix of the grid)
  std::vector<SequenceTest> tests;  // every test run, in order; the last one failed unless the grid ran out
};

// Tests H_j: FSR(τ_j) > target for τ_1 > τ_2 > … in order at level γ = 1 −
// confidence, stopping at the first that is not rejected; returns the last
// rejected τ. With probability ≥ 1 − γ every certified τ has FSR ≤ target
// (fixed-sequence testing controls the family-wise error without any
// correction, because the order is fixed before seeing the data).
FixedSequenceResult fixed_sequence_threshold(const SelectiveRisk& risk, const std::vector<double>& descending,
                                             double target, double confidence);

}  // namespace slgp::calibration
