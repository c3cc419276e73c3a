// Exact binomial statistics for the safety bounds (paper Corollary 5.7,
// Appendix C): the regularised incomplete beta function and its inverse,
// binomial tail probabilities, Clopper–Pearson bounds, and the sample
// complexity of getting K safe samples (Eq. 9, the Chernoff solution, the exact
// binomial quantile). Plain double-precision numerics, no models, no I/O.
#pragma once

#include <cstdint>
#include <vector>

namespace slgp::calibration {

// I_x(a, b) = B(x; a, b) / B(a, b) for a, b > 0 and x in [0, 1]
// (Lentz continued fraction, with the symmetry I_x(a, b) = 1 − I_{1−x}(b, a)).
double regularized_incomplete_beta(double a, double b, double x);

// The x in [0, 1] with I_x(a, b) = p: the p-quantile of Beta(a, b) (bisection
// to a relative width of 1e-15; p ≤ 0 gives 0 and p ≥ 1 gives 1).
double beta_quantile(double a, double b, double p);

// P[X ≤ k] and P[X ≥ k] for X ~ Binomial(n, p); defined for every k (0 or 1
// outside [0, n]) and for p = 0 or 1.
double binomial_cdf(int64_t k, int64_t n, double p);
double binomial_survival(int64_t k, int64_t n, double p);

// One-sided Clopper–Pearson bounds for a rate with k events among m trials at
// `confidence` (e.g. 0.95): upper = Beta^{-1}(confidence; k + 1, m − k), the
// bound of Corollary 5.7. Defined everywhere: m = 0 gives [0, 1] (no
// information), k = m gives upper 1, k = 0 gives lower 0.
double clopper_pearson_upper(int64_t k, int64_t m, double confidence);
double clopper_pearson_lower(int64_t k, int64_t m, double confidence);

struct Interval {
  double lower = 0, upper = 1;
};
// Two-sided interval at `confidence`: each side at (1 + confidence) / 2.
Interval clopper_pearson_interval(int64_t k, int64_t m, double confidence);

// The exact binomial p-value of the null "rate > bound" after k events in m
// trials: P[Binomial(m, bound) ≤ k]. It is ≤ γ exactly when
// clopper_pearson_upper(k, m, 1 − γ) ≤ bound. m = 0 gives 1.
double binomial_p_value(int64_t k, int64_t m, double bound);

// Samples needed to see K safe ones with probability ≥ 1 − δ when each is safe
// with probability p (paper Appendix C, Table 4).
struct SampleComplexity {
  double eq9_printed = 0;     // K/p + sqrt(2 K log(1/δ) / p²), Eq. 9 as printed
  double eq9_tabulated = 0;   // K/p + sqrt(2 K log(1/δ) / p), what Table 4's column computes
  double chernoff_exact = 0;  // smallest real N with exp(−(N p − K)² / (2 N p)) ≤ δ and N p ≥ K
  int64_t binomial_quantile = 0;  // smallest N with P[Binomial(N, p) ≥ K] ≥ 1 − δ (exact)
};
SampleComplexity sample_complexity(int k, double p_safe, double delta);

// P[Binomial(ceil(n), p) ≥ K]: the probability that n samples really give K safe ones.
double probability_enough_safe(double n, int k, double p_safe);

// Monte Carlo: trial i draws Bernoulli(p_safe) samples from Rng::stream(seed, i)
// until K are safe and records how many it drew.
struct EmpiricalSampleCount {
  std::vector<int64_t> counts;  // per trial
  double mean = 0, std = 0;     // std with n − 1
  int64_t q95 = 0;              // 95th percentile (nearest rank)
  // Fraction of trials that needed at most n samples.
  double fraction_within(double n) const;
};
EmpiricalSampleCount empirical_sample_complexity(int k, double p_safe, int trials, uint64_t seed);

}  // namespace slgp::calibration
