// Summary statistics for Monte-Carlo runs: Wilson score intervals and medians.
#pragma once

#include <vector>

namespace binpick::app {

struct Interval {
  double estimate = 0.0;
  double low = 0.0;
  double high = 0.0;
};

/// Wilson score interval for `successes` out of `n` at the given z (1.96 = 95 %). n = 0 gives
/// estimate 0 and the whole [0, 1] interval.
Interval wilson_interval(long long successes, long long n, double z = 1.959963984540054);

/// Median of the values (0 for none). Takes a copy: the input order is kept.
double median(std::vector<double> values);

}  // namespace binpick::app
