// Statistics for comparing two conditions run on the same trial seeds: a paired bootstrap and a
// sign test over trials, and the pooled per-pick comparison of two proportions.
#pragma once

#include "binpick/app/stats.hpp"
#include "binpick/core/rng.hpp"

#include <vector>

namespace binpick::app {

/// One trial's measure as a count over its base: collisions over picks, objects picked over
/// objects, or a per-trial count (shakes, bin cleared) over 1. Rates over several trials are
/// pooled (sum of counts over sum of bases), so a trial weighs by its base, as in a per-pick rate.
struct TrialCount {
  double count = 0.0;
  double base = 0.0;
};

/// Sum of counts over sum of bases; 0 when the bases sum to 0.
double pooled_rate(const std::vector<TrialCount>& trials);

struct SignTest {
  int positive = 0;  ///< pairs with a > b
  int negative = 0;  ///< pairs with a < b
  int ties = 0;      ///< pairs with a == b (left out of the test)
  int skipped = 0;   ///< pairs where either trial has base 0 (no rate to compare)
  double p = 1.0;    ///< exact two-sided binomial p of the signs (1 when no pair differs)
};

/// Exact two-sided binomial sign test: p = min(1, 2 P(X <= min(positive, negative))), X ~ B(n, 1/2),
/// n = positive + negative.
double sign_test_p(int positive, int negative);

/// Sign test on the per-trial rates count/base of paired trials (a[i] with b[i]).
SignTest sign_test(const std::vector<TrialCount>& a, const std::vector<TrialCount>& b);

/// The paired bootstrap distribution of pooled_rate(a) - pooled_rate(b): each resample draws
/// trial indices with replacement and takes both conditions' trials at those indices, so the
/// pairing (same drop, same seeds) is kept. Returned sorted ascending, `resamples` values.
/// Throws InputError when a and b differ in length or are empty.
std::vector<double> paired_bootstrap(const std::vector<TrialCount>& a, const std::vector<TrialCount>& b, Rng& rng, int resamples);

/// The same for one condition alone: the bootstrap distribution of pooled_rate(a), sorted.
std::vector<double> bootstrap(const std::vector<TrialCount>& a, Rng& rng, int resamples);

/// Percentile interval of a sorted bootstrap distribution: the values at ranks floor(B·α/2) and
/// ceil(B·(1 - α/2)) - 1 (0-based), α = 1 - level.
Interval percentile_interval(const std::vector<double>& sorted, double estimate, double level = 0.95);

struct PairedComparison {
  double rate_a = 0.0, rate_b = 0.0;  ///< pooled rates
  Interval difference;                ///< rate_a - rate_b with its paired bootstrap interval
  SignTest sign;
  int pairs = 0;
};

/// pooled_rate(a) - pooled_rate(b) with a 95 % paired bootstrap percentile interval (`resamples`
/// resamples drawn from `rng`) and the sign test.
PairedComparison compare_paired(const std::vector<TrialCount>& a, const std::vector<TrialCount>& b, Rng& rng,
                                int resamples = 10000);

/// Events in a of n_a against events in b of n_b, pooled over every pick (picks treated as
/// independent, unlike the paired bootstrap).
struct RiskComparison {
  long long events_a = 0, n_a = 0, events_b = 0, n_b = 0;
  double risk_a = 0.0, risk_b = 0.0;
  /// risk_a - risk_b with Newcombe's hybrid score interval (from the two Wilson intervals).
  Interval difference;
  /// risk_a / risk_b with the Katz log interval exp(ln RR ± z·sqrt(1/a - 1/n_a + 1/b - 1/n_b)); with
  /// a zero count, 0.5 is added to each of the four cells (a, n_a - a, b, n_b - b) first.
  Interval ratio;
  double z = 0.0;  ///< two-proportion z statistic, pooled variance
  double p = 1.0;  ///< two-sided p of z
};

/// Throws InputError when a count is negative, exceeds its n, or an n is 0.
RiskComparison compare_risks(long long events_a, long long n_a, long long events_b, long long n_b, double z = 1.959963984540054);

}  // namespace binpick::app
