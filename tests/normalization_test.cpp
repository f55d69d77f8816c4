// Scaling senses before pass 1 (src/learn/normalization): sentinels, Tukey's fences, the maps,
// and the streaming passes they come from.
#include "learn/normalization.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "critter/learn.hpp"
#include "test_util.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

using detail::apply_scaling;
using detail::find_sentinels;
using detail::robust_scaling;
using detail::scaling_changes_values;
using detail::SenseHistograms;
using detail::SenseRanges;

// One chunk of `steps` steps whose sense c at step t is value(c, t).
template <typename Value>
HistoryChunk chunk_of(std::size_t senses, std::size_t steps, Value value) {
  HistoryChunk chunk;
  chunk.steps = steps;
  chunk.sense_count = senses;
  for (std::size_t t = 0; t < steps; ++t) {
    for (std::size_t c = 0; c < senses; ++c) chunk.senses.push_back(value(c, t));
  }
  return chunk;
}

SenseHistograms histograms_of(const HistoryChunk& chunk) {
  SenseRanges ranges(chunk.sense_count);
  ranges.add(chunk);
  SenseHistograms histograms(ranges);
  histograms.add(chunk);
  return histograms;
}

// The nearest-rank quantile p of a sample.
double nearest_rank(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())));
  return v[std::clamp<std::size_t>(rank, 1, v.size()) - 1];
}

// A laser beam in metres: ordinary ranges 0.3 to 6 m, heavier near, and on every tenth step
// "no return" written as 81.83 with the jitter of a real scanner (81.82 to 81.84), or as 0.
double beam(Rng& rng, std::size_t t, bool zero) {
  if (t % 10 == 3) return zero ? 0.0 : 81.82 + 0.01 * static_cast<double>(t % 3);
  const double u = rng.uniform();
  return 0.3 + 5.7 * u * u;
}

TEST(Normalization, ANoReturnAtTheTopWithJitterIsTheSentinelAndSetsNoScale) {
  Rng rng(3);
  std::vector<double> ordinary;
  const HistoryChunk chunk = chunk_of(1, 2000, [&](std::size_t, std::size_t t) {
    const double v = beam(rng, t, false);
    if (v < 80.0) ordinary.push_back(v);
    return v;
  });
  const SenseHistograms histograms = histograms_of(chunk);
  const auto found = find_sentinels(histograms);
  ASSERT_TRUE(found[0].sentinel);
  EXPECT_DOUBLE_EQ(*found[0].sentinel, 81.84);
  EXPECT_DOUBLE_EQ(found[0].sentinel_share, 0.1);
  EXPECT_EQ(found[0].kind, ScalingKind::none);
  const auto scaling = robust_scaling(histograms, found, 1.5);
  EXPECT_EQ(scaling[0].kind, ScalingKind::robust);
  // Tukey's fences of the ordinary readings, quartiles within a few fine bins (81.54 m / 4096).
  const double q1 = nearest_rank(ordinary, 0.25), q3 = nearest_rank(ordinary, 0.75);
  const double bin = 81.54 / 4096.0;
  EXPECT_NEAR(scaling[0].low,
              std::max(*std::min_element(ordinary.begin(), ordinary.end()), q1 - 1.5 * (q3 - q1)),
              4 * bin);
  EXPECT_NEAR(scaling[0].high,
              std::min(*std::max_element(ordinary.begin(), ordinary.end()), q3 + 1.5 * (q3 - q1)),
              4 * bin);
  EXPECT_LT(scaling[0].high, 6.0);
  // Saturation: the sentinel maps to 1, an ordinary reading inside; missing: NaN.
  HistoryChunk values = chunk_of(1, 3, [](std::size_t, std::size_t t) {
    return std::vector<double>{81.82, 2.0, 0.3}[t];
  });
  HistoryChunk masked = values;
  apply_scaling(scaling, SentinelMode::saturate, values);
  EXPECT_EQ(values.senses[0], 1.0);
  EXPECT_GT(values.senses[1], -1.0);
  EXPECT_LT(values.senses[1], 1.0);
  EXPECT_EQ(values.senses[2], -1.0);  // the lowest reading is at or below the lower fence
  apply_scaling(scaling, SentinelMode::missing, masked);
  EXPECT_TRUE(std::isnan(masked.senses[0]));
  EXPECT_EQ(masked.senses[1], values.senses[1]);
}

TEST(Normalization, ANoReturnWrittenAsZeroIsASentinelAtTheBottom) {
  Rng rng(4);
  const SenseHistograms histograms = histograms_of(
      chunk_of(1, 2000, [&](std::size_t, std::size_t t) { return beam(rng, t, true); }));
  const auto scaling = robust_scaling(histograms, find_sentinels(histograms), 1.5);
  ASSERT_TRUE(scaling[0].sentinel);
  EXPECT_EQ(*scaling[0].sentinel, 0.0);
  EXPECT_DOUBLE_EQ(scaling[0].sentinel_share, 0.1);
  EXPECT_TRUE(scaling[0].is_sentinel(0.0));
  EXPECT_FALSE(scaling[0].is_sentinel(0.3));
  // The lower fence is no lower than the smallest ordinary reading.
  EXPECT_GE(scaling[0].low, 0.3);
}

// A beam with a spike at each end: the robot pressed against a wall (its body's radius, 0.1 m)
// on many steps, and "no return" at 4 m on fewer. The no-return lies apart from the ordinary
// readings and is the sentinel whichever spike is larger, so that neighbouring beams whose
// spikes differ in size get one scale. And the mirror: "no return" written as 0, below a sensor
// that piles up at its range's end. Counting alone would have chosen the other spike of each.
TEST(Normalization, OfTwoSpikesTheOneApartFromTheReadingsIsTheSentinel) {
  Rng rng(6);
  const SenseHistograms histograms =
      histograms_of(chunk_of(2, 4000, [&](std::size_t c, std::size_t t) {
        const double u = rng.uniform();
        if (c == 0) {
          if (t % 4 == 1) return 0.1;  // a quarter of the steps against the wall
          if (t % 8 == 2) return 4.0;  // an eighth with no return
          return 0.1 + 1.2 * u * u;    // ordinary: 0.1 to 1.3 m, heavier near
        }
        if (t % 8 == 2) return 0.0;  // an eighth with no return, as 0
        if (t % 4 == 1) return 5.0;  // a quarter saturated at the range's end
        return 5.0 - 1.5 * u * u;    // ordinary: 3.5 to 5 m, heavier far
      }));
  const auto found = find_sentinels(histograms);
  ASSERT_TRUE(found[0].sentinel);
  EXPECT_EQ(*found[0].sentinel, 4.0);
  EXPECT_DOUBLE_EQ(found[0].sentinel_share, 0.125);
  ASSERT_TRUE(found[1].sentinel);
  EXPECT_EQ(*found[1].sentinel, 0.0);
  EXPECT_DOUBLE_EQ(found[1].sentinel_share, 0.125);
  // The scale is that of the readings without the no-return: the wall's pile is one of them.
  const auto scaling = robust_scaling(histograms, found, 1.5);
  EXPECT_EQ(scaling[0].low, 0.1);
  EXPECT_LT(scaling[0].high, 1.3);
  EXPECT_EQ(scaling[1].high, 5.0);
  EXPECT_GT(scaling[1].low, 3.4);
}

TEST(Normalization, ContinuousSensorsAndSensorsOfFewLevelsHaveNoSentinel) {
  Rng rng(5);
  // 0: continuous; 1: five levels, the top one the most frequent; 2: a bumper, pressed on 5% of
  // the steps; 3: a sensor that never changes.
  const SenseHistograms histograms =
      histograms_of(chunk_of(4, 4000, [&](std::size_t c, std::size_t t) {
        const double u = rng.uniform();
        if (c == 0) return 10.0 * u;
        if (c == 1) return std::min(4.0, std::floor(6.0 * u));
        if (c == 2) return t % 20 == 0 ? 5.0 : 0.0;
        return 7.0;
      }));
  const auto scaling = robust_scaling(histograms, find_sentinels(histograms), 1.5);
  for (std::size_t c = 0; c < 4; ++c) EXPECT_FALSE(scaling[c].sentinel) << c;
  // The bumper's fences enclose nothing: it gets its [min, max].
  EXPECT_EQ(scaling[2].low, 0.0);
  EXPECT_EQ(scaling[2].high, 5.0);
  // The constant sensor has no bins and maps to 0.
  EXPECT_TRUE(histograms.sense(3).bins.empty());
  EXPECT_EQ(scaling[3].low, 7.0);
  EXPECT_EQ(scaling[3].high, 7.0);
  EXPECT_FALSE(histograms.sense(0).bins.empty());
  HistoryChunk constant =
      chunk_of(4, 1, [](std::size_t c, std::size_t) { return c == 3 ? 7.0 : 1.0; });
  apply_scaling(scaling, SentinelMode::saturate, constant);
  EXPECT_EQ(constant.senses[3], 0.0);
  EXPECT_EQ(test::input_error_of([&] { robust_scaling(histograms, {}, -1.0); }),
            "fence must be a number >= 0, got -1");
}

TEST(Normalization, NoneScalingChangesNothingUnlessSentinelsAreMissing) {
  std::vector<SenseScaling> scaling(2);
  EXPECT_FALSE(scaling_changes_values(scaling, SentinelMode::saturate));
  EXPECT_FALSE(scaling_changes_values({}, SentinelMode::missing));
  scaling[1].sentinel = 1.0;
  scaling[1].sentinel_edge = 0.99;
  EXPECT_FALSE(scaling_changes_values(scaling, SentinelMode::saturate));
  EXPECT_TRUE(scaling_changes_values(scaling, SentinelMode::missing));
  HistoryChunk chunk = chunk_of(2, 2, [](std::size_t c, std::size_t t) {
    return t == 0 ? 0.5 : c == 0 ? 1.0 : 0.9;
  });
  const HistoryChunk before = chunk;
  apply_scaling(scaling, SentinelMode::saturate, chunk);
  EXPECT_EQ(chunk.senses, before.senses);
  apply_scaling(scaling, SentinelMode::missing, chunk);
  EXPECT_EQ(chunk.senses[1], 0.5);
  EXPECT_EQ(chunk.senses[2], 1.0);  // sense 0 has no sentinel
  EXPECT_EQ(chunk.senses[3], 0.9);  // below the edge
  // A minmax record maps linearly (no clipping) and a constant sense to 0.
  std::vector<SenseScaling> minmax(2);
  for (auto& m : minmax) m.kind = ScalingKind::minmax;
  minmax[0].low = 0.0;
  minmax[0].high = 4.0;
  minmax[1].low = minmax[1].high = 2.0;
  HistoryChunk units =
      chunk_of(2, 1, [](std::size_t c, std::size_t) { return c == 0 ? 5.0 : 2.0; });
  apply_scaling(minmax, SentinelMode::saturate, units);
  EXPECT_EQ(units.senses, (std::vector<double>{1.5, 0.0}));
  scaling.emplace_back();
  EXPECT_EQ(test::input_error_of([&] { apply_scaling(scaling, SentinelMode::saturate, units); }),
            "3 normalization records for a history of 2 senses");
}

TEST(Normalization, HistogramsOfTwoPartsMergeIntoThoseOfTheWhole) {
  Rng rng(6);
  const HistoryChunk whole =
      chunk_of(3, 1000, [&](std::size_t c, std::size_t t) { return beam(rng, t + c, c == 1); });
  HistoryChunk first = whole, second = whole;
  first.steps = 400;
  first.senses.resize(400 * 3);
  second.steps = 600;
  second.senses.erase(second.senses.begin(), second.senses.begin() + 400 * 3);
  SenseRanges ranges(3), a(3), b(3);
  ranges.add(whole);
  a.add(first);
  b.add(second);
  a.merge(b);
  EXPECT_EQ(a.low(), ranges.low());
  EXPECT_EQ(a.high(), ranges.high());
  SenseHistograms all(ranges), one(ranges), two(ranges);
  all.add(whole);
  one.add(first);
  two.add(second);
  one.merge(two);
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_EQ(one.sense(c).bins, all.sense(c).bins);
    EXPECT_EQ(one.sense(c).top.count, all.sense(c).top.count);
    EXPECT_EQ(one.sense(c).bottom.low, all.sense(c).bottom.low);
    EXPECT_EQ(one.sense(c).inner.high, all.sense(c).inner.high);
  }
  EXPECT_EQ(robust_scaling(one, find_sentinels(one), 1.5),
            robust_scaling(all, find_sentinels(all), 1.5));
}

}  // namespace
}  // namespace critter
