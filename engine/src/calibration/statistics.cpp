#include "slgp/engine/calibration/statistics.h"

#include <math.h>  // lgamma_r: std::lgamma writes the global signgam (a data race)

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "slgp/engine/error.h"
#include "slgp/engine/rng.h"

namespace slgp::calibration {
namespace {

double log_gamma(double x) {
  int sign = 0;
  return ::lgamma_r(x, &sign);
}

double log_beta(double a, double b) { return log_gamma(a) + log_gamma(b) - log_gamma(a + b); }

// The continued fraction of I_x(a, b) (modified Lentz), which converges fast
// for x < (a + 1) / (a + b + 2): about sqrt(max(a, b)) terms.
double beta_continued_fraction(double a, double b, double x) {
  constexpr int kMaxTerms = 1'000'000;
  constexpr double kEpsilon = 1e-16;
  constexpr double kTiny = 1e-300;
  const double qab = a + b, qap = a + 1.0, qam = a - 1.0;
  double c = 1.0;
  double d = 1.0 - qab * x / qap;
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= kMaxTerms; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((qam + m2) * (a + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    h *= d * c;
    aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
    d = 1.0 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double step = d * c;
    h *= step;
    if (std::fabs(step - 1.0) < kEpsilon) return h;
  }
  assert(false && "incomplete beta continued fraction did not converge");
  return h;
}

// I_x(a, b) or, with `complement`, 1 − I_x(a, b), each computed on the side
// where the continued fraction converges so that small tails keep their
// relative accuracy.
double incomplete_beta(double a, double b, double x, bool complement) {
  assert(a > 0 && b > 0);
  if (x <= 0.0) return complement ? 1.0 : 0.0;
  if (x >= 1.0) return complement ? 0.0 : 1.0;
  const double log_front = a * std::log(x) + b * std::log1p(-x) - log_beta(a, b);
  const double front = std::exp(log_front);
  if (x < (a + 1.0) / (a + b + 2.0)) {
    const double value = std::min(1.0, front * beta_continued_fraction(a, b, x) / a);
    return complement ? 1.0 - value : value;
  }
  const double tail = std::min(1.0, front * beta_continued_fraction(b, a, 1.0 - x) / b);  // 1 − I_x(a, b)
  return complement ? tail : 1.0 - tail;
}

void check_confidence(double confidence) {
  if (!(confidence > 0.0 && confidence < 1.0)) {
    throw Error(fmt::format("a confidence level must be strictly between 0 and 1 (got {})", confidence));
  }
}

void check_counts(int64_t k, int64_t m) {
  if (m < 0 || k < 0 || k > m) {
    throw Error(fmt::format("a binomial count needs 0 <= k <= m (got k = {}, m = {})", k, m));
  }
}

}  // namespace

double regularized_incomplete_beta(double a, double b, double x) { return incomplete_beta(a, b, x, false); }

double beta_quantile(double a, double b, double p) {
  assert(a > 0 && b > 0);
  if (p <= 0.0) return 0.0;
  if (p >= 1.0) return 1.0;
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 4000 && hi - lo > 1e-15 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    if (regularized_incomplete_beta(a, b, mid) < p) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

double binomial_cdf(int64_t k, int64_t n, double p) {
  if (k < 0) return 0.0;
  if (k >= n) return 1.0;
  if (p <= 0.0) return 1.0;
  if (p >= 1.0) return 0.0;
  // P[X ≤ k] = 1 − I_p(k + 1, n − k).
  return incomplete_beta(static_cast<double>(k + 1), static_cast<double>(n - k), p, true);
}

double binomial_survival(int64_t k, int64_t n, double p) {
  if (k <= 0) return 1.0;
  if (k > n) return 0.0;
  if (p <= 0.0) return 0.0;
  if (p >= 1.0) return 1.0;
  // P[X ≥ k] = I_p(k, n − k + 1).
  return incomplete_beta(static_cast<double>(k), static_cast<double>(n - k + 1), p, false);
}

double clopper_pearson_upper(int64_t k, int64_t m, double confidence) {
  check_confidence(confidence);
  check_counts(k, m);
  if (m == 0 || k == m) return 1.0;
  if (k == 0) return -std::expm1(std::log1p(-confidence) / static_cast<double>(m));  // 1 − (1 − c)^(1/m)
  return beta_quantile(static_cast<double>(k + 1), static_cast<double>(m - k), confidence);
}

double clopper_pearson_lower(int64_t k, int64_t m, double confidence) {
  check_confidence(confidence);
  check_counts(k, m);
  if (m == 0 || k == 0) return 0.0;
  if (k == m) return std::exp(std::log1p(-confidence) / static_cast<double>(m));  // (1 − c)^(1/m)
  return beta_quantile(static_cast<double>(k), static_cast<double>(m - k + 1), 1.0 - confidence);
}

Interval clopper_pearson_interval(int64_t k, int64_t m, double confidence) {
  check_confidence(confidence);
  const double side = 0.5 * (1.0 + confidence);
  return {clopper_pearson_lower(k, m, side), clopper_pearson_upper(k, m, side)};
}

double binomial_p_value(int64_t k, int64_t m, double bound) {
  check_counts(k, m);
  if (m == 0) return 1.0;
  return binomial_cdf(k, m, bound);
}

SampleComplexity sample_complexity(int k, double p_safe, double delta) {
  if (k < 1) throw Error(fmt::format("K must be at least 1 (got {})", k));
  if (!(p_safe > 0.0 && p_safe <= 1.0)) throw Error(fmt::format("p_safe must be in (0, 1] (got {})", p_safe));
  if (!(delta > 0.0 && delta < 1.0)) throw Error(fmt::format("delta must be in (0, 1) (got {})", delta));
  const double log_inv_delta = std::log(1.0 / delta);
  SampleComplexity s;
  s.eq9_printed = k / p_safe + std::sqrt(2.0 * k * log_inv_delta / (p_safe * p_safe));
  s.eq9_tabulated = k / p_safe + std::sqrt(2.0 * k * log_inv_delta / p_safe);
  // (N p − K)² ≥ 2 N p log(1/δ) with N p ≥ K: u = N p ≥ K + L + sqrt(L² + 2 K L).
  s.chernoff_exact =
      (k + log_inv_delta + std::sqrt(log_inv_delta * log_inv_delta + 2.0 * k * log_inv_delta)) / p_safe;
  // P[Binomial(N, p) ≥ K] grows with N; the Chernoff solution is a valid upper end.
  int64_t lo = k, hi = std::max<int64_t>(k, static_cast<int64_t>(std::ceil(s.chernoff_exact)));
  while (binomial_survival(k, hi, p_safe) < 1.0 - delta) hi *= 2;
  while (lo < hi) {
    const int64_t mid = lo + (hi - lo) / 2;
    if (binomial_survival(k, mid, p_safe) >= 1.0 - delta) hi = mid;
    else lo = mid + 1;
  }
  s.binomial_quantile = lo;
  return s;
}

double probability_enough_safe(double n, int k, double p_safe) {
  return binomial_survival(k, static_cast<int64_t>(std::ceil(n)), p_safe);
}

double EmpiricalSampleCount::fraction_within(double n) const {
  if (counts.empty()) return 0.0;
  int64_t within = 0;
  for (int64_t c : counts) within += static_cast<double>(c) <= n;
  return static_cast<double>(within) / static_cast<double>(counts.size());
}

EmpiricalSampleCount empirical_sample_complexity(int k, double p_safe, int trials, uint64_t seed) {
  if (k < 1) throw Error(fmt::format("K must be at least 1 (got {})", k));
  if (!(p_safe > 0.0 && p_safe <= 1.0)) throw Error(fmt::format("p_safe must be in (0, 1] (got {})", p_safe));
  if (trials < 1) throw Error(fmt::format("trials must be at least 1 (got {})", trials));
  EmpiricalSampleCount e;
  e.counts.resize(static_cast<size_t>(trials));
  for (int i = 0; i < trials; ++i) {
    Rng rng = Rng::stream(seed, static_cast<uint64_t>(i));
    // Draws until the K-th safe one: a sum of K geometric counts, each drawn by
    // inversion, so a tiny p_safe costs K draws rather than K / p_safe.
    int64_t drawn = 0;
    for (int safe = 0; safe < k; ++safe) {
      if (p_safe >= 1.0) {
        drawn += 1;
        continue;
      }
      const double u = 1.0 - rng.uniform();  // (0, 1]
      const double g = std::ceil(std::log(u) / std::log1p(-p_safe));
      drawn += std::max<int64_t>(1, static_cast<int64_t>(std::min(g, 1e18)));
    }
    e.counts[static_cast<size_t>(i)] = drawn;
  }
  double sum = 0;
  for (int64_t c : e.counts) sum += static_cast<double>(c);
  e.mean = sum / trials;
  double sq = 0;
  for (int64_t c : e.counts) sq += (static_cast<double>(c) - e.mean) * (static_cast<double>(c) - e.mean);
  e.std = trials > 1 ? std::sqrt(sq / (trials - 1)) : 0.0;
  std::vector<int64_t> sorted = e.counts;
  std::sort(sorted.begin(), sorted.end());
  const auto rank = static_cast<size_t>(std::ceil(0.95 * trials));
  e.q95 = sorted[rank == 0 ? 0 : rank - 1];
  return e;
}

}  // namespace slgp::calibration
