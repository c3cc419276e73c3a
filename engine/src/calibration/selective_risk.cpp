#include "slgp/engine/calibration/selective_risk.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "slgp/engine/error.h"

namespace slgp::calibration {

SelectiveRisk::SelectiveRisk(const std::vector<float>& score, const std::vector<uint8_t>& safe) {
  if (score.size() != safe.size()) {
    throw Error(fmt::format("selective risk: {} scores but {} labels", score.size(), safe.size()));
  }
  std::vector<size_t> order(score.size());
  std::iota(order.begin(), order.end(), 0);
  // Ties keep their index order so the result is deterministic.
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return score[a] > score[b]; });
  sorted_score_.resize(score.size());
  unsafe_prefix_.assign(score.size() + 1, 0);
  for (size_t i = 0; i < order.size(); ++i) {
    sorted_score_[i] = score[order[i]];
    unsafe_prefix_[i + 1] = unsafe_prefix_[i] + (safe[order[i]] ? 0 : 1);
  }
}

int64_t SelectiveRisk::accepted(double threshold) const {
  const float t = static_cast<float>(threshold);
  // First position whose score is below t: everything before it has score ≥ t.
  const auto end = std::partition_point(sorted_score_.begin(), sorted_score_.end(), [t](float s) { return s >= t; });
  return static_cast<int64_t>(end - sorted_score_.begin());
}

int64_t SelectiveRisk::unsafe_accepted(double threshold) const {
  return unsafe_prefix_.empty() ? 0 : unsafe_prefix_[static_cast<size_t>(accepted(threshold))];
}

RiskPoint risk_point(const SelectiveRisk& risk, double threshold, double confidence) {
  RiskPoint p;
  p.threshold = threshold;
  p.total = risk.total();
  p.accepted = risk.accepted(threshold);
  p.unsafe_accepted = risk.unsafe_accepted(threshold);
  p.acceptance_rate = p.total > 0 ? static_cast<double>(p.accepted) / static_cast<double>(p.total) : 0.0;
  p.false_safe_rate = p.accepted > 0 ? static_cast<double>(p.unsafe_accepted) / static_cast<double>(p.accepted) : 0.0;
  p.false_safe_upper = clopper_pearson_upper(p.unsafe_accepted, p.accepted, confidence);
  p.false_safe_interval = clopper_pearson_interval(p.unsafe_accepted, p.accepted, confidence);
  return p;
}

std::vector<RiskPoint> selective_risk_curve(const SelectiveRisk& risk, const std::vector<double>& thresholds,
                                            double confidence) {
  std::vector<RiskPoint> curve;
  curve.reserve(thresholds.size());
  for (double t : thresholds) curve.push_back(risk_point(risk, t, confidence));
  return curve;
}

std::vector<double> descending_grid(double step) {
  if (!(step > 0.0 && step < 0.5)) throw Error(fmt::format("the threshold grid step must be in (0, 0.5) (got {})", step));
  std::vector<double> grid;
  const auto count = static_cast<int64_t>(std::floor((1.0 - step) / step + 1e-9));
  for (int64_t i = 1; i <= count; ++i) {
    const double t = std::round((1.0 - static_cast<double>(i) * step) * 1e9) / 1e9;
    if (t <= 0.0) break;
    grid.push_back(t);
  }
  return grid;
}

FixedSequenceResult fixed_sequence_threshold(const SelectiveRisk& risk, const std::vector<double>& descending,
                                             double target, double confidence) {
  if (!(target > 0.0 && target < 1.0)) throw Error(fmt::format("the target FSR must be in (0, 1) (got {})", target));
  if (!(confidence > 0.0 && confidence < 1.0)) {
    throw Error(fmt::format("the confidence must be in (0, 1) (got {})", confidence));
  }
  for (size_t i = 1; i < descending.size(); ++i) {
    if (!(descending[i] < descending[i - 1])) throw Error("the fixed-sequence grid must be strictly descending");
  }
  const double gamma = 1.0 - confidence;
  FixedSequenceResult r;
  r.target = target;
  r.confidence = confidence;
  for (double t : descending) {
    SequenceTest test;
    test.threshold = t;
    test.accepted = risk.accepted(t);
    test.unsafe_accepted = risk.unsafe_accepted(t);
    test.p_value = binomial_p_value(test.unsafe_accepted, test.accepted, target);
    test.passed = test.p_value <= gamma;
    r.tests.push_back(test);
    if (!test.passed) break;
    r.certified = true;
    r.threshold = t;
    ++r.passed;
  }
  return r;
}

}  // namespace slgp::calibration
