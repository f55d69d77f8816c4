#include "critter/grouping.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "critter/metric.hpp"
#include "test_util.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

// Five sensors: a chain 0-1-2 (neighbours 0.1 apart, ends 0.5), a pair 3-4 at 0.2, and the two
// clusters 0.9 apart.
std::vector<double> chain_and_pair() {
  const double x = 0.9;
  return {0.0, 0.1, 0.5, x,   x,    //
          0.1, 0.0, 0.1, x,   x,    //
          0.5, 0.1, 0.0, x,   x,    //
          x,   x,   x,   0.0, 0.2,  //
          x,   x,   x,   0.2, 0.0};
}

// The sweep against its definition: in every interval (from, to] the closure of mcrt is the
// interval's groups, and the intervals tile [low, high) with groups that change from each to the
// next; over distances with many ties, 0 and -0 among them.
TEST(Grouping, TheSweepIsTheClosuresOfEveryThreshold) {
  Rng rng(11);
  for (const std::size_t n : {std::size_t{2}, std::size_t{9}, std::size_t{40}}) {
    std::vector<double> d(n * n, 0.0);
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        const auto pick = static_cast<int>(rng.uniform() * 12.0);
        // (Of magnitudes far apart too, so that every digit of the sort's keys varies.)
        const double v = pick == 0  ? -0.0
                         : pick < 6 ? 0.25 * pick
                         : pick < 9 ? rng.uniform(0.0, 1.5)
                                    : std::exp(rng.uniform(-9.0, 7.0));
        d[i * n + j] = d[j * n + i] = v;
      }
    }
    const double low = 0.1, high = 1.2;
    const auto sweep = threshold_sweep(d, n, low, high);
    ASSERT_FALSE(sweep.empty()) << n;
    EXPECT_EQ(sweep.front().from, low) << n;
    EXPECT_EQ(sweep.back().to, high) << n;
    for (std::size_t k = 0; k < sweep.size(); ++k) {
      const SweepInterval& s = sweep[k];
      EXPECT_LT(s.from, s.to) << n;
      if (k > 0) {
        EXPECT_EQ(s.from, sweep[k - 1].to) << n;
        EXPECT_NE(s.groups, sweep[k - 1].groups) << n;
      }
      for (const double th : {s.to, 0.5 * (s.from + s.to)}) {
        EXPECT_EQ(closure(mcrt(d, n, th)), s.groups) << n << " at " << th;
      }
    }
  }
}

TEST(Grouping, McrtThresholdsAndClosureJoinsTransitively) {
  const auto d = chain_and_pair();
  const Groups related = mcrt(d, 5, 0.15);
  EXPECT_EQ(related, (Groups{{0, 1}, {0, 1, 2}, {1, 2}, {3}, {4}}));
  // 0 and 2 are not related (0.5) but their closure joins them through 1.
  EXPECT_EQ(closure(related), (Groups{{0, 1, 2}, {3}, {4}}));
  EXPECT_EQ(closure(mcrt(d, 5, 0.3)), (Groups{{0, 1, 2}, {3, 4}}));
  EXPECT_EQ(closure(mcrt(d, 5, 0.1)), (Groups{{0}, {1}, {2}, {3}, {4}}));  // strict <
  EXPECT_EQ(closure(mcrt(d, 5, 1.0)), (Groups{{0, 1, 2, 3, 4}}));
}

TEST(Grouping, SweepListsTheStableIntervals) {
  const auto sweep = threshold_sweep(chain_and_pair(), 5, 0.0, 1.5);
  ASSERT_EQ(sweep.size(), 4u);
  EXPECT_EQ(sweep[0].from, 0.0);
  EXPECT_EQ(sweep[0].to, 0.1);
  EXPECT_EQ(sweep[0].groups.size(), 5u);
  EXPECT_EQ(sweep[1].to, 0.2);
  EXPECT_EQ(sweep[1].groups, (Groups{{0, 1, 2}, {3}, {4}}));
  EXPECT_EQ(sweep[2].from, 0.2);
  EXPECT_EQ(sweep[2].to, 0.9);
  EXPECT_EQ(sweep[2].groups, (Groups{{0, 1, 2}, {3, 4}}));
  EXPECT_EQ(sweep[3].to, 1.5);
  EXPECT_EQ(sweep[3].largest, 5u);
  // Every interval's groups are the closure at its middle.
  for (const auto& s : sweep) {
    EXPECT_EQ(s.groups, closure(mcrt(chain_and_pair(), 5, 0.5 * (s.from + s.to))));
  }
}

TEST(Grouping, AutoThresholdTakesTheWidestIntervalWithABigEnoughGroup) {
  // The chain {0, 1, 2} holds from 0.1 to 0.9, and the pair joining at 0.2, a group smaller than
  // min_group = 3, does not end its stable interval: [0.1, 0.9), log width 2.20, against the
  // one group of all from 0.9 up to the diameter 0.9: 0. The threshold, 0.5, lies in the
  // sweep's interval [0.2, 0.9).
  const auto sweep = threshold_sweep(chain_and_pair(), 5, 0.0, 1.5);
  const ThresholdChoice choice = choose_threshold(sweep, 5, 3, 0.9);
  EXPECT_EQ(choice.interval, 2u);
  EXPECT_DOUBLE_EQ(choice.threshold, 0.5);
  EXPECT_NE(choice.reason.find("middle of [0.1000, 0.9000)"), std::string::npos) << choice.reason;
  // With min_group = 2 the pair is large too, and its joining ends the chain's interval: then
  // [0.2, 0.9) (1.50) is wider than [0.1, 0.2) (0.69).
  const ThresholdChoice pairs = choose_threshold(sweep, 5, 2, 0.9);
  EXPECT_EQ(pairs.interval, 2u);
  EXPECT_DOUBLE_EQ(pairs.threshold, 0.55);
  // Only the all-in-one interval has a group of 4 or more: it is taken, and said so. Its
  // threshold lies inside it, above the last merge.
  const ThresholdChoice all = choose_threshold(sweep, 5, 4, 0.9);
  EXPECT_EQ(all.interval, 3u);
  EXPECT_GT(all.threshold, 0.9);
  EXPECT_EQ(closure(mcrt(chain_and_pair(), 5, all.threshold)).size(), 1u);
  EXPECT_NE(all.reason.find("one group of all sensors"), std::string::npos) << all.reason;
  // No group can reach 6: the widest interval of all, which is the one of single sensors from
  // 0 (infinitely wide on the log scale), and the reason says so.
  const ThresholdChoice none = choose_threshold(sweep, 5, 6, 0.9);
  EXPECT_EQ(none.interval, 0u);
  EXPECT_NE(none.reason.find("no threshold gives a group of min_group = 6"), std::string::npos);
}

// A ring of 12 sensors (neighbours 0.3 to 0.425 apart, across 0.8 to 0.9), whole from 0.4125
// to 0.85, and 4 other sensors that pair off inside that range (at 0.5 and 0.6, then all four at
// 0.7) and join the ring at 0.85; the last sensor joins at 1.2, diameter 1.6. So robust scaling
// places the critter's smell, x and y when one sense is in units of its own. Counting every
// merge as the end of a stable interval, the ring's widest is [0.7, 0.85) (log width 0.19), and
// the ring with the four others, [0.85, 1.2) (0.34), is taken; but the ring itself is stable
// over [0.4125, 0.85) (0.72).
TEST(Grouping, MergesOfSmallGroupsDoNotEndTheStableIntervalOfALargeOne) {
  const std::size_t ring = 12, n = 17;
  std::vector<double> d(n * n, 0.0);
  const auto set = [&](std::size_t i, std::size_t j, double v) { d[i * n + j] = d[j * n + i] = v; };
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) set(i, j, 1.3);
  }
  for (std::size_t i = 0; i < ring; ++i) {
    for (std::size_t j = i + 1; j < ring; ++j) {
      const std::size_t steps = std::min(j - i, ring - (j - i));
      set(i, j,
          steps == 1 ? 0.3 + 0.15 * static_cast<double>(i) / ring
                     : 0.8 + 0.1 * static_cast<double>(steps) / 6.0);
    }
  }
  set(12, 13, 0.5);
  set(14, 15, 0.6);
  set(13, 14, 0.7);
  set(0, 12, 0.85);
  set(0, 16, 1.2);
  set(1, 16, 1.6);
  const auto sweep = threshold_sweep(d, n, 0.0, 1.7);
  const ThresholdChoice choice = choose_threshold(sweep, n, 10, 1.6);
  const Groups groups = closure(mcrt(d, n, choice.threshold));
  ASSERT_FALSE(groups.empty());
  EXPECT_EQ(groups.front(), (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}))
      << choice.reason;
  EXPECT_EQ(groups.back(), (std::vector<std::size_t>{16})) << choice.reason;
  EXPECT_NE(choice.reason.find("middle of [0.4125, 0.8500)"), std::string::npos) << choice.reason;
  // Where no group reaches min_group, every merge still ends an interval: the singles' [0, 0.3).
  const ThresholdChoice none = choose_threshold(sweep, n, 20, 1.6);
  EXPECT_EQ(none.interval, 0u);
}

TEST(Grouping, SensorsThatChainFarBelowTheirDiameterAreOneGroup) {
  // 12 sensors on a line, d = |i - j| / 11: every merge happens at 1/11, far below the
  // diameter 1, as in a retina or a laser fan. Noise makes the merges 1/11 +- 0.004, so that
  // partial chains have short stable intervals of their own.
  const std::size_t n = 12;
  std::vector<double> d(n * n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const double gap = std::abs(double(i) - double(j));
      const double wobble = gap == 1.0 ? 0.004 * std::sin(3.0 * double(i + j)) : 0.0;
      d[i * n + j] = gap / 11.0 + wobble;
    }
  }
  const auto sweep = threshold_sweep(d, n, 0.0, 1.5);
  const ThresholdChoice choice = choose_threshold(sweep, n, 10, 1.0);
  EXPECT_EQ(sweep[choice.interval].largest, n);
  EXPECT_EQ(closure(mcrt(d, n, choice.threshold)).size(), 1u);
  EXPECT_NE(choice.reason.find("up to the largest distance, 1.0000"), std::string::npos)
      << choice.reason;
}

TEST(Metric, NormalizationAndDegenerateMatrices) {
  std::vector<double> m = {0, 2, 4, 0};
  normalize_to_unit_max(m);
  EXPECT_EQ(m, (std::vector<double>{0, 0.5, 1, 0}));
  std::vector<double> zero(4, 0.0);
  normalize_to_unit_max(zero);
  EXPECT_EQ(zero, std::vector<double>(4, 0.0));
}

TEST(Metric, IdenticalAndConstantSensors) {
  // Sensors 0 and 1 identical, 2 constant, 3 the negation of 0.
  SenseStatistics s(4);
  for (int t = 0; t < 100; ++t) {
    const double v = std::sin(2.0 * 3.141592653589793 * t / 100.0);
    const double step[4] = {v, v, 0.5, -v};
    s.add(std::span(step, 4));
  }
  const SensorDistances d = sensor_distances(s);
  EXPECT_EQ(d(d.d, 0, 1), 0.0);
  EXPECT_EQ(d(d.d1, 0, 3), 1.0);  // the largest sum of differences
  for (const auto* m : {&d.d1, &d.d2, &d.d3, &d.d}) {
    for (double v : *m) EXPECT_TRUE(std::isfinite(v) && v >= 0.0);
  }
  EXPECT_GT(d(d.d2, 0, 2), 0.0);
  // Over whole periods sin takes each value and its negation equally often: 0 and its
  // negation have the same value distribution, up to values on bin edges.
  EXPECT_LT(d(d.d2, 0, 3), 0.05);
}

// The histogram distances are shared out among threads by rows: any count gives the same bits,
// and each pair is the sum over bins of its two histograms' differences (checked for a few pairs
// against that sum, scaled by the largest pair).
TEST(Metric, TheSameDistancesForAnyThreadCount) {
  const std::size_t n = 300;
  SenseStatistics s(n);
  Rng rng(3, 0);
  std::vector<double> step(n);
  for (int t = 0; t < 2000; ++t) {
    for (std::size_t c = 0; c < n; ++c) {
      step[c] = std::pow(rng.uniform(), 1.0 + static_cast<double>(c % 7));
    }
    s.add(std::span(step.data(), n));
  }
  const SensorDistances one = sensor_distances(s, {}, {}, 1);
  for (std::size_t threads : {2u, 3u, 0u}) {
    EXPECT_TRUE(sensor_distances(s, {}, {}, threads) == one) << threads << " threads";
  }
  std::vector<double> raw(n * n, 0.0);
  double largest = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto hi = s.value_histogram(i);
    for (std::size_t j = 0; j < n; ++j) {
      const auto hj = s.value_histogram(j);
      double sum = 0.0;
      for (std::size_t x = 0; x < hi.size(); ++x) {
        sum += std::abs(static_cast<double>(hi[x]) - static_cast<double>(hj[x]));
      }
      raw[i * n + j] = sum;
      largest = std::max(largest, sum);
    }
  }
  for (std::size_t i : {0u, 7u, 150u, 299u}) {
    for (std::size_t j : {1u, 8u, 298u}) {
      EXPECT_NEAR(one(one.d2, i, j), raw[i * n + j] / largest, 1e-12) << i << " " << j;
    }
  }
  EXPECT_GT(one(one.d2, 0, 1), 0.1);
}

TEST(Metric, AbsoluteHistogramScaleIsTotalVariation) {
  // Sensor 0 is 0.25 half the time and 0.75 the other half; sensor 1 is 0.25 always; sensor 2
  // is sensor 0 shifted by half a period, so it has sensor 0's distributions exactly.
  SenseStatistics s(3);
  for (int t = 0; t < 400; ++t) {
    const double a = (t / 4) % 2 == 0 ? 0.25 : 0.75;
    const double b = (t / 4) % 2 == 0 ? 0.75 : 0.25;
    const double step[3] = {a, 0.25, b};
    s.add(std::span(step, 3));
  }
  const SensorDistances relative = sensor_distances(s);
  const SensorDistances absolute = sensor_distances(s, MetricOptions{HistogramScale::absolute});
  // Value distributions: {1/2, 1/2} against {1}: total variation 1/2. Relative scaling makes
  // the largest pair 1.
  EXPECT_DOUBLE_EQ(absolute(absolute.d2, 0, 1), 0.5);
  EXPECT_DOUBLE_EQ(relative(relative.d2, 0, 1), 1.0);
  EXPECT_EQ(absolute(absolute.d2, 0, 2), 0.0);
  // d1 is scaled the same either way.
  EXPECT_EQ(absolute.d1, relative.d1);
  MetricOptions loud;
  EXPECT_EQ(test::input_error_of([&] {
              parse_option(OptionField{"histogram_scale"}, "loud", loud.histogram_scale);
            }),
            "histogram_scale 'loud' is not one of: absolute, relative");
}

}  // namespace
}  // namespace critter
