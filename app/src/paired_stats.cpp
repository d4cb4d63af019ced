#include "binpick/app/paired_stats.hpp"

#include "binpick/core/error.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace binpick::app {
namespace {

std::size_t draw_index(Rng& rng, std::size_t n) {
  // uniform01 is portable (std::uniform_int_distribution is not); its 53 bits make the bias
  // of the floor negligible for any trial count.
  return std::min(n - 1, static_cast<std::size_t>(uniform01(rng) * static_cast<double>(n)));
}

void require_paired(const std::vector<TrialCount>& a, const std::vector<TrialCount>& b) {
  require_input(!a.empty() && a.size() == b.size(),
                "paired comparison: expected the same number of trials (at least 1) in both "
                "conditions, got " +
                    std::to_string(a.size()) + " and " + std::to_string(b.size()));
}

}  // namespace

double pooled_rate(const std::vector<TrialCount>& trials) {
  double count = 0.0, base = 0.0;
  for (const auto& t : trials) {
    count += t.count;
    base += t.base;
  }
  return base > 0.0 ? count / base : 0.0;
}

double sign_test_p(int positive, int negative) {
  require_input(positive >= 0 && negative >= 0, "sign test: expected non-negative counts");
  const int n = positive + negative;
  if (n == 0) return 1.0;
  const int m = std::min(positive, negative);
  double tail = 0.0;
  if (n <= 1000) {
    // C(n, k) / 2^n by the ratio of consecutive terms: exact in small cases, no underflow (2^-1000).
    double term = std::ldexp(1.0, -n);
    for (int k = 0; k <= m; ++k) {
      tail += term;
      term = term * (n - k) / (k + 1);
    }
  } else {
    // In logs where 2^-n underflows.
    const double log_half_n = -n * std::log(2.0), log_n_fact = std::lgamma(n + 1.0);
    for (int k = 0; k <= m; ++k) tail += std::exp(log_n_fact - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0) + log_half_n);
  }
  return std::min(1.0, 2.0 * tail);
}

SignTest sign_test(const std::vector<TrialCount>& a, const std::vector<TrialCount>& b) {
  require_paired(a, b);
  SignTest s;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].base <= 0.0 || b[i].base <= 0.0) {
      ++s.skipped;
      continue;
    }
    const double ra = a[i].count / a[i].base, rb = b[i].count / b[i].base;
    if (ra > rb)
      ++s.positive;
    else if (ra < rb)
      ++s.negative;
    else
      ++s.ties;
  }
  s.p = sign_test_p(s.positive, s.negative);
  return s;
}

std::vector<double> paired_bootstrap(const std::vector<TrialCount>& a, const std::vector<TrialCount>& b, Rng& rng,
                                     int resamples) {
  require_paired(a, b);
  require_input(resamples >= 1, "bootstrap: expected at least 1 resample, got " + std::to_string(resamples));
  const std::size_t n = a.size();
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(resamples));
  for (int r = 0; r < resamples; ++r) {
    double ca = 0.0, ba = 0.0, cb = 0.0, bb = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t i = draw_index(rng, n);
      ca += a[i].count;
      ba += a[i].base;
      cb += b[i].count;
      bb += b[i].base;
    }
    out.push_back((ba > 0.0 ? ca / ba : 0.0) - (bb > 0.0 ? cb / bb : 0.0));
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<double> bootstrap(const std::vector<TrialCount>& a, Rng& rng, int resamples) {
  const std::vector<TrialCount> zero(a.size());
  return paired_bootstrap(a, zero, rng, resamples);
}

Interval percentile_interval(const std::vector<double>& sorted, double estimate, double level) {
  require_input(!sorted.empty(), "percentile interval: expected a bootstrap distribution, got none");
  require_input(level > 0.0 && level < 1.0, "percentile interval: expected a level in (0, 1), got " + std::to_string(level));
  const double b = static_cast<double>(sorted.size()), alpha = 1.0 - level;
  const auto lo = static_cast<std::size_t>(std::floor(b * alpha / 2.0));
  auto hi = static_cast<std::size_t>(std::ceil(b * (1.0 - alpha / 2.0)));
  hi = hi == 0 ? 0 : hi - 1;
  return {estimate, sorted[std::min(lo, sorted.size() - 1)], sorted[std::min(hi, sorted.size() - 1)]};
}

PairedComparison compare_paired(const std::vector<TrialCount>& a, const std::vector<TrialCount>& b, Rng& rng, int resamples) {
  PairedComparison c;
  c.rate_a = pooled_rate(a);
  c.rate_b = pooled_rate(b);
  c.difference = percentile_interval(paired_bootstrap(a, b, rng, resamples), c.rate_a - c.rate_b);
  c.sign = sign_test(a, b);
  c.pairs = static_cast<int>(a.size());
  return c;
}

RiskComparison compare_risks(long long events_a, long long n_a, long long events_b, long long n_b, double z) {
  require_input(n_a > 0 && n_b > 0 && events_a >= 0 && events_b >= 0 && events_a <= n_a && events_b <= n_b,
                "risk comparison: expected 0 <= events <= n and n > 0, got " + std::to_string(events_a) + "/" +
                    std::to_string(n_a) + " and " + std::to_string(events_b) + "/" + std::to_string(n_b));
  RiskComparison r;
  r.events_a = events_a;
  r.n_a = n_a;
  r.events_b = events_b;
  r.n_b = n_b;
  const double a = static_cast<double>(events_a), na = static_cast<double>(n_a);
  const double b = static_cast<double>(events_b), nb = static_cast<double>(n_b);
  r.risk_a = a / na;
  r.risk_b = b / nb;

  // Newcombe (1998), method 10: the difference's interval from each proportion's Wilson interval.
  const Interval wa = wilson_interval(events_a, n_a, z), wb = wilson_interval(events_b, n_b, z);
  const double d = r.risk_a - r.risk_b;
  r.difference = {d, d - std::sqrt((r.risk_a - wa.low) * (r.risk_a - wa.low) + (wb.high - r.risk_b) * (wb.high - r.risk_b)),
                  d + std::sqrt((wa.high - r.risk_a) * (wa.high - r.risk_a) + (r.risk_b - wb.low) * (r.risk_b - wb.low))};

  // Katz et al. (1978): ln RR is near normal with variance 1/a - 1/n_a + 1/b - 1/n_b.
  double ka = a, kna = na, kb = b, knb = nb;
  if (events_a == 0 || events_b == 0) {
    ka += 0.5;
    kna += 1.0;
    kb += 0.5;
    knb += 1.0;
  }
  const double rr = (ka / kna) / (kb / knb);
  const double se = std::sqrt(1.0 / ka - 1.0 / kna + 1.0 / kb - 1.0 / knb);
  r.ratio = {rr, std::exp(std::log(rr) - z * se), std::exp(std::log(rr) + z * se)};

  const double pooled = (a + b) / (na + nb);
  const double var = pooled * (1.0 - pooled) * (1.0 / na + 1.0 / nb);
  r.z = var > 0.0 ? d / std::sqrt(var) : 0.0;
  r.p = var > 0.0 ? std::erfc(std::abs(r.z) / std::sqrt(2.0)) : 1.0;
  return r;
}

}  // namespace binpick::app
