#include "binpick/app/paired_stats.hpp"

#include "binpick/core/error.hpp"

#include <gtest/gtest.h>

#include <algorithm>

namespace binpick::app {
namespace {

std::vector<TrialCount> per_trial(std::initializer_list<double> counts) {
  std::vector<TrialCount> v;
  for (double c : counts) v.push_back({c, 1.0});
  return v;
}

TEST(PairedStatsTest, SignTestPIsTheExactBinomialTail) {
  // 8 against 2 of 10: 2 (C(10,0) + C(10,1) + C(10,2)) / 2^10 = 112 / 1024.
  EXPECT_DOUBLE_EQ(sign_test_p(8, 2), 112.0 / 1024.0);
  EXPECT_DOUBLE_EQ(sign_test_p(2, 8), 112.0 / 1024.0);
  // 5 of 5 one way: 2 / 32.
  EXPECT_DOUBLE_EQ(sign_test_p(5, 0), 2.0 / 32.0);
  EXPECT_DOUBLE_EQ(sign_test_p(3, 3), 1.0);
  EXPECT_DOUBLE_EQ(sign_test_p(0, 0), 1.0);
  // 37 against 15: 2 sum_{k<=15} C(52, k) / 2^52 = 0.0031852534 (summed in integers).
  EXPECT_NEAR(sign_test_p(37, 15), 0.003185253447776759, 1e-12);
}

TEST(PairedStatsTest, SignTestComparesPerTrialRatesAndSkipsEmptyTrials) {
  // Rates a: 1/10, 0/5, 2/4, -, 1/2; b: 0/10, 0/5, 1/4, 1/3, 3/6 -> +, tie, +, skipped, tie.
  const std::vector<TrialCount> a = {{1, 10}, {0, 5}, {2, 4}, {0, 0}, {1, 2}};
  const std::vector<TrialCount> b = {{0, 10}, {0, 5}, {1, 4}, {1, 3}, {3, 6}};
  const SignTest s = sign_test(a, b);
  EXPECT_EQ(s.positive, 2);
  EXPECT_EQ(s.negative, 0);
  EXPECT_EQ(s.ties, 2);
  EXPECT_EQ(s.skipped, 1);
  EXPECT_DOUBLE_EQ(s.p, 0.5);  // 2 of 2: 2 / 4
}

TEST(PairedStatsTest, PooledRateWeighsTrialsByTheirBase) {
  // 1 collision in 10 picks and none in 30: 1/40, not the mean of the trials' rates (1/20).
  EXPECT_DOUBLE_EQ(pooled_rate({{1, 10}, {0, 30}}), 0.025);
  EXPECT_DOUBLE_EQ(pooled_rate({{0, 0}}), 0.0);
}

TEST(PairedStatsTest, BootstrapOfTwoTrialsHasItsThreeValuesInTheirProportions) {
  // Per-trial differences 2 and 0: a resample of two is {2,2} (1/4), {2,0} or {0,2} (1/2) or
  // {0,0} (1/4), so the resampled mean is 2, 1 or 0 with those probabilities.
  Rng rng = make_rng(7, 0, "bootstrap-test");
  const auto dist = paired_bootstrap(per_trial({2, 0}), per_trial({0, 0}), rng, 40000);
  ASSERT_EQ(dist.size(), 40000u);
  EXPECT_TRUE(std::is_sorted(dist.begin(), dist.end()));
  const auto n0 = std::count(dist.begin(), dist.end(), 0.0), n1 = std::count(dist.begin(), dist.end(), 1.0),
             n2 = std::count(dist.begin(), dist.end(), 2.0);
  EXPECT_EQ(n0 + n1 + n2, 40000);
  // Binomial standard deviations: sqrt(40000 · 1/4 · 3/4) ≈ 87, sqrt(40000 / 4) = 100; 4 sd.
  EXPECT_NEAR(static_cast<double>(n0), 10000, 350);
  EXPECT_NEAR(static_cast<double>(n1), 20000, 400);
  EXPECT_NEAR(static_cast<double>(n2), 10000, 350);
  const Interval i = percentile_interval(dist, 1.0);
  EXPECT_EQ(i.estimate, 1.0);
  EXPECT_EQ(i.low, 0.0);
  EXPECT_EQ(i.high, 2.0);
}

TEST(PairedStatsTest, BootstrapKeepsThePairs) {
  // b = a + 1 trial by trial: every paired resample differs by exactly -1, however the trials vary.
  Rng rng = make_rng(7, 0, "bootstrap-test");
  const auto dist = paired_bootstrap(per_trial({0, 3, 7, 1}), per_trial({1, 4, 8, 2}), rng, 1000);
  EXPECT_EQ(dist.front(), -1.0);
  EXPECT_EQ(dist.back(), -1.0);
}

TEST(PairedStatsTest, BootstrapIsDeterministicPerSeed) {
  const auto a = per_trial({0, 1, 4, 2, 0, 3}), b = per_trial({1, 1, 2, 0, 0, 1});
  Rng r1 = make_rng(11, 0, "bootstrap"), r2 = make_rng(11, 0, "bootstrap"), r3 = make_rng(12, 0, "bootstrap");
  const auto d1 = paired_bootstrap(a, b, r1, 500), d2 = paired_bootstrap(a, b, r2, 500), d3 = paired_bootstrap(a, b, r3, 500);
  EXPECT_EQ(d1, d2);
  EXPECT_NE(d1, d3);
}

TEST(PairedStatsTest, PercentileIntervalRanks) {
  // B = 200 at 95 %: ranks floor(200 · 0.025) = 5 and ceil(200 · 0.975) - 1 = 194.
  std::vector<double> v(200);
  for (int i = 0; i < 200; ++i) v[static_cast<std::size_t>(i)] = i;
  const Interval i = percentile_interval(v, 99.5);
  EXPECT_EQ(i.low, 5.0);
  EXPECT_EQ(i.high, 194.0);
  EXPECT_THROW((void)percentile_interval({}, 0.0), InputError);
}

TEST(PairedStatsTest, ComparePairedReportsPooledDifference) {
  Rng rng = make_rng(1, 0, "bootstrap");
  // Collisions over picks: a 3/30, b 1/28.
  const PairedComparison c = compare_paired({{1, 10}, {2, 10}, {0, 10}}, {{0, 9}, {1, 10}, {0, 9}}, rng, 2000);
  EXPECT_DOUBLE_EQ(c.rate_a, 0.1);
  EXPECT_DOUBLE_EQ(c.rate_b, 1.0 / 28.0);
  EXPECT_DOUBLE_EQ(c.difference.estimate, 0.1 - 1.0 / 28.0);
  EXPECT_LE(c.difference.low, c.difference.estimate);
  EXPECT_GE(c.difference.high, c.difference.estimate);
  EXPECT_EQ(c.sign.positive, 2);
  EXPECT_EQ(c.sign.ties, 1);
  EXPECT_EQ(c.pairs, 3);
  EXPECT_THROW((void)compare_paired({{1, 1}}, {}, rng), InputError);
}

TEST(PairedStatsTest, RiskRatioKatzInterval) {
  // 10/100 against 20/100: RR 0.5, ln RR ± 1.96 sqrt(1/10 - 1/100 + 1/20 - 1/100) = ± 1.96 · 0.36056.
  const RiskComparison r = compare_risks(10, 100, 20, 100);
  EXPECT_DOUBLE_EQ(r.ratio.estimate, 0.5);
  EXPECT_NEAR(r.ratio.low, 0.24664080168294558, 1e-12);
  EXPECT_NEAR(r.ratio.high, 1.013619799701157, 1e-12);
  // A zero count: 0.5 added to each cell, (0.5/51) / (5.5/51) = 1/11.
  const RiskComparison zero = compare_risks(0, 50, 5, 50);
  EXPECT_NEAR(zero.ratio.estimate, 1.0 / 11.0, 1e-15);
  EXPECT_NEAR(zero.ratio.low, 0.005160002133539392, 1e-12);
  EXPECT_NEAR(zero.ratio.high, 1.601639417200884, 1e-12);
}

TEST(PairedStatsTest, RiskDifferenceNewcombeInterval) {
  // Newcombe's (1998) worked example, 56/70 against 48/80: 0.2000 [0.0524, 0.3339].
  const RiskComparison r = compare_risks(56, 70, 48, 80);
  EXPECT_NEAR(r.difference.estimate, 0.2, 1e-12);
  EXPECT_NEAR(r.difference.low, 0.052431472402365065, 1e-12);
  EXPECT_NEAR(r.difference.high, 0.333872654036906, 1e-12);
}

TEST(PairedStatsTest, TwoProportionZTest) {
  // 76/2069 against 37/1987: pooled 113/4056, z = 3.5038, two-sided p = 4.587e-4.
  const RiskComparison r = compare_risks(76, 2069, 37, 1987);
  EXPECT_NEAR(r.z, 3.503760266009417, 1e-9);
  EXPECT_NEAR(r.p, 0.00045873813423912376, 1e-12);
  const RiskComparison none = compare_risks(0, 10, 0, 10);
  EXPECT_EQ(none.p, 1.0);
  EXPECT_THROW((void)compare_risks(3, 2, 0, 10), InputError);
  EXPECT_THROW((void)compare_risks(0, 0, 0, 10), InputError);
}

}  // namespace
}  // namespace binpick::app
