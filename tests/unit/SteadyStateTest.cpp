// The steady-state detector on synthetic throughput series with known answers: a start-up
// step, pure noise (the interval covers the truth), a drift, no steady state, no flow.

#include <gtest/gtest.h>

#include <random>

#include "designer/metrics/SteadyState.hpp"

namespace designer::metrics {
namespace {

std::vector<double> noisy(size_t n, double mean, double sd, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> d(mean, sd);
  std::vector<double> x(n);
  for (auto& v : x) v = d(rng);
  return x;
}

TEST(SteadyState, StartUpStepIsTruncated) {
  // 20 revolutions filling up (0 → 5 g/rev), then 80 steady at 5 ± 0.1.
  auto x = noisy(100, 5.0, 0.1, 1);
  for (size_t i = 0; i < 20; ++i) x[i] = 5.0 * static_cast<double>(i) / 20.0;
  const auto e = estimate_steady(x);
  ASSERT_TRUE(e.steady) << e.reason;
  EXPECT_GE(e.start, 15u);
  EXPECT_LE(e.start, 30u);
  EXPECT_NEAR(e.mean, 5.0, 3 * e.half_width);
  EXPECT_LT(e.relative_half_width(), 0.01);
}

TEST(SteadyState, ShortSeriesKeepsAHeadWithinItsNoise) {
  // The section flux of the main job's 10 deg virgin run, its first 5 turns in quarter turns
  // (g/rev, 2026-12-21): MSER-5 cuts the first 5 samples, whose mean is 0.8 standard errors
  // below the rest; they are kept.
  const std::vector<double> flux{8.72, 7.71, 7.91, 8.58, 8.08, 7.95, 8.17, 8.75, 8.23, 8.17,
                                 8.12, 8.83, 8.27, 8.11, 8.44, 8.81, 8.12, 7.63, 8.58, 8.18};
  EXPECT_EQ(mser5_truncation(flux), 5u);
  const auto e = estimate_steady(flux, 10, 4);
  ASSERT_TRUE(e.steady) << e.reason;
  EXPECT_EQ(e.start, 0u);
  EXPECT_EQ(e.batches, 5);
  // A head 1 g/rev off (5 standard errors) is cut as before.
  auto stepped = flux;
  for (size_t i = 0; i < 5; ++i) stepped[i] -= 1.0;
  EXPECT_EQ(estimate_steady(stepped, 10, 4).start, 5u);
}

TEST(SteadyState, IntervalCoversTheTruthAboutNineteenTimesInTwenty) {
  int covered = 0;
  const int trials = 400;
  for (int k = 0; k < trials; ++k) {
    const auto e = estimate_steady(noisy(200, 4.9, 0.2, 100 + k));
    if (e.steady && std::abs(e.mean - 4.9) <= e.half_width) ++covered;
  }
  // 95 % nominal; a few are flagged as drift by chance, so allow 88–99 %.
  EXPECT_GT(covered, trials * 88 / 100);
  EXPECT_LT(covered, trials * 99 / 100 + 1);
}

TEST(SteadyState, DriftIsNotSteady) {
  auto x = noisy(200, 5.0, 0.05, 3);
  for (size_t i = 0; i < x.size(); ++i) x[i] += 0.005 * static_cast<double>(i);  // +1 g/rev over the run
  const auto e = estimate_steady(x);
  EXPECT_FALSE(e.steady);
  EXPECT_FALSE(e.reason.empty());
}

TEST(SteadyState, RampAfterAStartUpIsADriftNotAValue) {
  // As the full 360 mm section did (2026-12-20): nothing for 4 revolutions, a jump, then a
  // rise of 4 to 6.7 g/rev over the rest, at 4 samples per revolution.
  auto x = noisy(64, 0, 0.4, 7);
  for (size_t i = 0; i < x.size(); ++i) {
    x[i] = i < 16 ? 0 : x[i] + 4 + 2.7 * static_cast<double>(i - 16) / 48;
  }
  const auto e = estimate_steady(x, 10, 4);
  EXPECT_FALSE(e.steady);
  EXPECT_NE(e.reason.find("drift"), std::string::npos) << e.reason;
  EXPECT_GT(e.trend_t, t995(e.batches - 2));
  // The same window without the rise is steady, its trend insignificant.
  auto flat = noisy(64, 0, 0.4, 7);
  for (size_t i = 0; i < flat.size(); ++i) flat[i] = i < 16 ? 0 : flat[i] + 5;
  const auto f = estimate_steady(flat, 10, 4);
  EXPECT_TRUE(f.steady) << f.reason;
  EXPECT_LT(std::abs(f.trend_t), t995(f.batches - 2));
}

TEST(SteadyState, SeriesStillRisingHasNoSteadyState) {
  std::vector<double> x(100);
  for (size_t i = 0; i < x.size(); ++i) x[i] = 1.0 - std::exp(-static_cast<double>(i) / 200.0);
  const auto e = estimate_steady(x);
  EXPECT_FALSE(e.steady);
}

TEST(SteadyState, NoFlowAndTooShortAreNamed) {
  EXPECT_EQ(estimate_steady(std::vector<double>(50, 0.0)).reason, "no flow");
  EXPECT_EQ(estimate_steady({1, 2, 3}).reason, "too short");
}

TEST(SteadyState, StopRuleNeedsSteadinessAndPrecision) {
  const auto e = estimate_steady(noisy(200, 5.0, 0.5, 9));
  ASSERT_TRUE(e.steady);
  EXPECT_TRUE(precise_enough(e, 1.0));
  EXPECT_FALSE(precise_enough(e, 0.001));
}

TEST(SteadyState, IncrementsPerRevolutionOfACumulativeMass) {
  // 2 g/s at 100 rpm (0.6 s per revolution) = 1.2 g per revolution.
  std::vector<double> t, m;
  for (int i = 0; i <= 600; ++i) {
    t.push_back(0.01 * i);
    m.push_back(2.0 * 0.01 * i);
  }
  const auto inc = increments_per_period(t, m, 0.6);
  ASSERT_EQ(inc.size(), 10u);
  for (double v : inc) EXPECT_NEAR(v, 1.2, 1e-9);
}

TEST(SteadyState, BatchMeansOfAKnownSeries) {
  // 2 samples of nothing before the window, then 12 samples in batches of 3: means 1, 2, 3, 4.
  const std::vector<double> x{9, 9, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4};
  const auto b = batch_means(x, 2, 10, 3);
  ASSERT_EQ(b.means.size(), 4u);
  EXPECT_DOUBLE_EQ(b.means[0], 1.0);
  EXPECT_DOUBLE_EQ(b.means[3], 4.0);
  EXPECT_DOUBLE_EQ(b.mean, 2.5);
  // sd of 1..4 is sqrt(5/3); t(3) = 3.182
  EXPECT_NEAR(b.half_width, 3.182 * std::sqrt(5.0 / 3.0) / 2, 1e-9);
  // At most 2 batches: 6 samples each; the oldest remainder is left out.
  const auto two = batch_means(x, 1, 2, 3);
  ASSERT_EQ(two.means.size(), 2u);
  EXPECT_DOUBLE_EQ(two.means[0], (1 + 1 + 1 + 2 + 2 + 2) / 6.0);
  EXPECT_TRUE(batch_means(x, 12, 10, 3).means.empty());  // one sample of a batch left: none
}

TEST(SteadyState, StudentQuantiles) {
  EXPECT_NEAR(t995(3), 5.841, 1e-3);
  EXPECT_NEAR(t995(30), 2.750, 1e-3);
  EXPECT_NEAR(t995(1000), 2.582, 2e-3);
  EXPECT_NEAR(t975(1), 12.706, 1e-3);
  EXPECT_NEAR(t975(9), 2.262, 1e-3);
  EXPECT_NEAR(t975(60), 2.000, 3e-3);
}

}  // namespace
}  // namespace designer::metrics
