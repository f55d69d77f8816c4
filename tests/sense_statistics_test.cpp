#include "critter/sense_statistics.hpp"
#include "testing/reference.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <span>

#include "critter/critter_world.hpp"
#include "critter/simulate.hpp"
#include "test_util.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

// A random history of ns sensors: values in [-1, 1], some sensors constant or two-valued.
History random_history(std::size_t steps, std::size_t ns, std::uint64_t seed) {
  History h;
  for (std::size_t c = 0; c < ns; ++c) h.header.senses.push_back("s_" + std::to_string(c));
  h.steps = steps;
  Rng rng(seed);
  for (std::size_t t = 0; t < steps; ++t) {
    for (std::size_t c = 0; c < ns; ++c) {
      double v = rng.uniform(-1.0, 1.0);
      if (c == 0) v = 0.25;                // constant
      if (c == 1) v = v < 0 ? -1.0 : 1.0;  // two values, exactly on the range edges
      h.senses.push_back(v);
    }
  }
  return h;
}

SenseStatistics accumulate(const History& h, std::size_t first, std::size_t last,
                           SenseStatisticsOptions options = {}, std::size_t threads = 0) {
  SenseStatistics s(h.header.sense_count(), options, threads);
  const std::size_t ns = h.header.sense_count();
  for (std::size_t t = first; t < last; ++t) s.add(std::span(h.senses).subspan(t * ns, ns));
  return s;
}

// Pair sums are sums of up to 10^4 terms of at most 2; in double their rounding error is far
// below 1e-9 relative.
void expect_pair_sums_near(const std::vector<double>& a, const std::vector<double>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_NEAR(a[k], b[k], 1e-9 * std::max(1.0, std::abs(b[k]))) << "entry " << k;
  }
}

TEST(SenseStatistics, PairSumsMatchTheNaiveLoop) {
  for (std::size_t ns : {1u, 2u, 7u, 33u}) {
    for (std::size_t steps : {2u, 511u, 512u, 513u, 2000u}) {
      const History h = random_history(steps, ns, ns * 1000 + steps);
      expect_pair_sums_near(accumulate(h, 0, steps).pair_sums(), naive_pair_sums(h));
    }
  }
}

TEST(SenseStatistics, ChunkingDoesNotChangeTheResult) {
  const History h = random_history(3000, 9, 4);
  const SenseStatistics one_by_one = accumulate(h, 0, h.steps);
  SenseStatistics chunked(9);
  HistoryChunk chunk;
  chunk.sense_count = 9;
  for (std::size_t t = 0; t < h.steps; t += 700) {
    chunk.steps = std::min<std::size_t>(700, h.steps - t);
    chunk.senses.assign(h.senses.begin() + static_cast<long>(t * 9),
                        h.senses.begin() + static_cast<long>((t + chunk.steps) * 9));
    chunked.add(chunk);
  }
  EXPECT_EQ(one_by_one.pair_sums(), chunked.pair_sums());  // bit for bit
  for (std::size_t c = 0; c < 9; ++c) {
    EXPECT_TRUE(std::ranges::equal(one_by_one.value_histogram(c), chunked.value_histogram(c)));
  }
}

TEST(SenseStatistics, ThreadCountDoesNotChangeTheResult) {
  // 200 sensors: enough work per block for the threads to be used.
  const History h = random_history(1500, 200, 5);
  const auto a = accumulate(h, 0, h.steps, {}, 1).pair_sums();
  EXPECT_EQ(a, accumulate(h, 0, h.steps, {}, 2).pair_sums());
  EXPECT_EQ(a, accumulate(h, 0, h.steps, {}, 3).pair_sums());
}

TEST(SenseStatistics, MergeOfTwoHalvesEqualsTheWhole) {
  const History h = random_history(2500, 6, 6);
  const SenseStatistics whole = accumulate(h, 0, h.steps);
  for (std::size_t cut : {1u, 700u, 1024u, 2499u}) {
    SenseStatistics merged = accumulate(h, 0, cut);
    merged.merge(accumulate(h, cut, h.steps));
    EXPECT_EQ(merged.steps(), whole.steps());
    expect_pair_sums_near(merged.pair_sums(), whole.pair_sums());
    for (std::size_t c = 0; c < 6; ++c) {
      EXPECT_TRUE(std::ranges::equal(merged.value_histogram(c), whole.value_histogram(c)));
      // Exact, the derivative across the cut included.
      EXPECT_TRUE(std::ranges::equal(merged.delta_histogram(c), whole.delta_histogram(c)))
          << "cut " << cut << " sensor " << c;
      EXPECT_EQ(merged.out_of_range(c), whole.out_of_range(c));
    }
  }
}

// A reset state is a new one: fed after a reset, it packs to the very bytes of a new state fed
// the same steps, whatever it held (a missing reading, another episode, a part-filled block).
TEST(SenseStatistics, AResetStateIsANewOne) {
  const History before = random_history(1300, 6, 8), after = random_history(900, 6, 9);
  for (std::size_t steps : {0u, 300u, 1300u}) {
    SenseStatistics used(6);
    for (std::size_t t = 0; t < steps; ++t) {
      std::vector<double> step(before.senses.begin() + static_cast<std::ptrdiff_t>(t * 6),
                               before.senses.begin() + static_cast<std::ptrdiff_t>(t * 6 + 6));
      if (t == 17) step[3] = std::numeric_limits<double>::quiet_NaN();
      used.add(step, t < 200 ? 0 : 5);
    }
    used.reset();
    const SenseStatistics fresh = accumulate(after, 0, after.steps);
    for (std::size_t t = 0; t < after.steps; ++t)
      used.add(std::span(after.senses).subspan(t * 6, 6));
    std::vector<std::byte> a, b;
    used.pack(a);
    fresh.pack(b);
    EXPECT_TRUE(a == b) << "after " << steps << " steps";
    EXPECT_EQ(used.steps(), after.steps);
  }
}

// Releasing the scratch storage loses nothing: a state released after every step (a no-op while
// steps are buffered, a release at each block's end) packs to the bytes of one never released,
// merges into the same, and reads the same extremes in between.
TEST(SenseStatistics, ReleasingTheScratchLosesNoStep) {
  const History h = random_history(1700, 5, 12);
  SenseStatistics kept(5), released(5);
  for (std::size_t t = 0; t < h.steps; ++t) {
    const auto step = std::span(h.senses).subspan(t * 5, 5);
    kept.add(step, t < 900 ? 0 : 1);
    released.add(step, t < 900 ? 0 : 1);
    released.release_scratch();
    if (t % 97 == 0 || t == 1023 || t == 1024) {
      for (std::size_t c = 0; c < 5; ++c) {
        ASSERT_EQ(released.minimum(c), kept.minimum(c)) << "step " << t;
        ASSERT_EQ(released.maximum(c), kept.maximum(c)) << "step " << t;
      }
    }
  }
  std::vector<std::byte> a, b;
  kept.pack(a);
  released.pack(b);
  EXPECT_TRUE(a == b);
  // Merged as the left side (a whole block: released) and as the right (steps buffered).
  const History next = random_history(700, 5, 13);
  SenseStatistics left = accumulate(h, 0, 1024), right = accumulate(next, 0, next.steps);
  SenseStatistics left_kept = left, right_kept = right;
  left.release_scratch();
  right.release_scratch();
  left.merge(right);
  left_kept.merge(right_kept);
  left.pack(a);
  left_kept.pack(b);
  EXPECT_TRUE(a == b);
  EXPECT_EQ(left.pair_sums(), left_kept.pair_sums());
}

TEST(SenseStatistics, HistogramsBinValuesAndDerivatives) {
  SenseStatisticsOptions o;
  o.bins = 4;  // value bins [-1,-.5) [-.5,0) [0,.5) [.5,1]; delta bins of width 1 over [-2,2]
  SenseStatistics s(1, o);
  for (double v : {-1.0, -0.2, 0.2, 1.0, 1.0, 3.0}) s.add(std::span(&v, 1));
  const auto values = s.value_histogram(0);
  EXPECT_EQ(std::vector<std::uint64_t>(values.begin(), values.end()),
            (std::vector<std::uint64_t>{1, 1, 1, 3}));
  // Derivatives 0.8, 0.4, 0.8, 0, 2.0: bins [0,1) x4... 2.0 is the top edge of the last bin.
  const auto deltas = s.delta_histogram(0);
  EXPECT_EQ(std::vector<std::uint64_t>(deltas.begin(), deltas.end()),
            (std::vector<std::uint64_t>{0, 0, 4, 1}));
  // 3.0 lies outside the value range; its derivative 2.0 does not.
  EXPECT_EQ(s.out_of_range(0), 1u);
  EXPECT_EQ(s.steps(), 6u);
}

TEST(SenseStatistics, HistogramsMatchADirectCountWhateverIsStillBuffered) {
  // 130 sensors: blocks are binned by two threads; the accessors count what is still buffered.
  SenseStatisticsOptions o;
  o.bins = 10;
  for (std::size_t steps : {1u, 511u, 512u, 513u, 1300u}) {
    History h = random_history(steps, 130, steps);
    h.senses[5] = 1.5;  // outside the value range
    const SenseStatistics s = accumulate(h, 0, steps, o, 2);
    for (std::size_t c : {0u, 5u, 64u, 65u, 129u}) {
      std::vector<std::uint64_t> values(10, 0), deltas(10, 0);
      std::uint64_t outside = 0;
      for (std::size_t t = 0; t < steps; ++t) {
        const double v = h.senses[t * 130 + c];
        const auto bin = [&](double position) {
          if (position < 0.0 || position > 10.0) ++outside;
          return std::min<std::size_t>(9, static_cast<std::size_t>(std::max(0.0, position)));
        };
        ++values[bin((v + 1.0) * 5.0)];
        if (t > 0) ++deltas[bin((v - h.senses[(t - 1) * 130 + c] + 2.0) * 2.5)];
      }
      EXPECT_EQ(s.value_histogram(c), values) << steps << " steps, sensor " << c;
      EXPECT_EQ(s.delta_histogram(c), deltas) << steps << " steps, sensor " << c;
      EXPECT_EQ(s.out_of_range(c), outside) << steps << " steps, sensor " << c;
    }
  }
}

// Whatever binning path a step takes (lanes of eight, one by one, still buffered), its bins and
// the count outside are those of the documented rule, here done directly: values on and beyond
// the range's edges, infinite and missing ones, and episodes that begin within a block.
TEST(SenseStatistics, EveryStepIsBinnedByTheSameRule) {
  const std::size_t ns = 3;
  const double low = -1.0, width = 2.0;
  const double inf = std::numeric_limits<double>::infinity();
  const double special[] = {-1.0, 1.0, 1.5, -3.0, inf, -inf, std::nan(""), 0.0, 1e300};
  // 10 bins, and more than are counted in a table of their own.
  for (const auto& [bins_here, steps_here] : {std::pair<std::size_t, std::size_t>{10, 7},
                                              {10, 512},
                                              {10, 1300},
                                              {10, 2100},
                                              {2000, 1300}}) {
    // (Copies: a lambda below uses them, and clang 14 cannot capture a structured binding.)
    const std::size_t bins = bins_here, steps = steps_here;
    SenseStatisticsOptions o;
    o.bins = bins;
    const auto nb = static_cast<double>(bins);
    Rng rng(steps);
    std::vector<double> x(steps * ns);
    std::vector<std::int64_t> episode(steps);
    for (std::size_t t = 0; t < steps; ++t) {
      // Episodes of 97 steps in the first half, then one to the end.
      episode[t] = static_cast<std::int64_t>(t < steps / 2 ? t / 97 : steps);
      for (std::size_t c = 0; c < ns; ++c) {
        const double u = rng.uniform();
        x[t * ns + c] = c > 0 && u < 0.15 ? special[static_cast<std::size_t>(u * 60.0)]
                                          : rng.uniform(-1.0, 1.0);
      }
    }
    SenseStatistics s(ns, o);
    for (std::size_t t = 0; t < steps; ++t) s.add(std::span(x).subspan(t * ns, ns), episode[t]);
    for (std::size_t c = 0; c < ns; ++c) {
      std::vector<std::uint64_t> values(bins, 0), deltas(bins, 0);
      std::uint64_t outside = 0;
      const auto bin = [&](double position) -> std::size_t {
        if (position >= 0.0 && position < nb) return static_cast<std::size_t>(position);
        if (!(position == nb)) ++outside;
        return position < 0.0 ? 0 : bins - 1;
      };
      for (std::size_t t = 0; t < steps; ++t) {
        const double v = x[t * ns + c];
        if (std::isnan(v)) continue;
        ++values[bin((v - low) * (nb / width))];
        const double before = t > 0 ? x[(t - 1) * ns + c] : std::nan("");
        if (t > 0 && episode[t] == episode[t - 1] && !std::isnan(before)) {
          ++deltas[bin((v - before + width) * nb / (2.0 * width))];
        }
      }
      EXPECT_EQ(s.value_histogram(c), values)
          << bins << " bins, " << steps << " steps, sense " << c;
      EXPECT_EQ(s.delta_histogram(c), deltas)
          << bins << " bins, " << steps << " steps, sense " << c;
      EXPECT_EQ(s.out_of_range(c), outside) << bins << " bins, " << steps << " steps, sense " << c;
    }
  }
}

TEST(SenseStatistics, BadOptionsAreInputErrors) {
  SenseStatisticsOptions o;
  o.bins = 0;
  EXPECT_EQ(test::input_error_of([&] { SenseStatistics s(3, o); }), "bins must be at least 1");
  SenseStatistics s(3);
  const double two[2] = {0, 0};
  EXPECT_EQ(test::input_error_of([&] { s.add(std::span(two, 2)); }),
            "a step has 2 senses; these statistics are for 3");
}

// Missing readings (NaN) are counted by no sum: pair sums and joint counts against a direct loop,
// histograms and extremes against a direct count, the same bits for any thread count and split.
TEST(SenseStatistics, MissingReadingsAreCountedByNoStatistic) {
  const std::size_t ns = 5, steps = 1300;
  Rng rng(7);
  History h;
  for (std::size_t c = 0; c < ns; ++c) h.header.senses.push_back("s_" + std::to_string(c));
  h.steps = steps;
  for (std::size_t t = 0; t < steps; ++t) {
    for (std::size_t c = 0; c < ns; ++c) {
      const double v = rng.uniform(-1.0, 1.0);
      // Sense 0 is never missing; the others on a share that grows with c.
      h.senses.push_back(c > 0 && rng.uniform() < 0.1 * static_cast<double>(c)
                             ? std::numeric_limits<double>::quiet_NaN()
                             : v);
    }
  }
  SenseStatistics a(ns, {}, 1), b(ns, {}, 2), first(ns, {}, 1), second(ns, {}, 1);
  for (std::size_t t = 0; t < steps; ++t) {
    const auto row = std::span(h.senses).subspan(t * ns, ns);
    a.add(row);
    b.add(row);
    (t < 700 ? first : second).add(row);
  }
  first.merge(second);
  ASSERT_TRUE(a.has_missing());
  const auto sums = a.pair_sums(), counts = a.pair_counts();
  EXPECT_EQ(sums, b.pair_sums());
  EXPECT_EQ(counts, b.pair_counts());
  EXPECT_EQ(counts, first.pair_counts());
  for (std::size_t i = 0; i < ns; ++i) {
    for (std::size_t j = i + 1; j < ns; ++j) {
      double sum = 0.0, count = 0.0;
      for (std::size_t t = 0; t < steps; ++t) {
        const double x = h.senses[t * ns + i], y = h.senses[t * ns + j];
        if (std::isnan(x) || std::isnan(y)) continue;
        sum += std::abs(x - y);
        count += 1.0;
      }
      EXPECT_NEAR(sums[i * ns + j], sum, 1e-9) << i << " " << j;
      EXPECT_EQ(counts[i * ns + j], count) << i << " " << j;
      EXPECT_EQ(counts[j * ns + i], count) << i << " " << j;
      EXPECT_NEAR(first.pair_sums()[i * ns + j], sum, 1e-9);
    }
  }
  for (std::size_t c = 0; c < ns; ++c) {
    std::uint64_t present = 0, changes = 0;
    double low = 1.0, high = -1.0;
    for (std::size_t t = 0; t < steps; ++t) {
      const double v = h.senses[t * ns + c];
      if (std::isnan(v)) continue;
      ++present;
      low = std::min(low, v);
      high = std::max(high, v);
      changes += t > 0 && !std::isnan(h.senses[(t - 1) * ns + c]) ? 1 : 0;
    }
    const auto values = a.value_histogram(c), deltas = a.delta_histogram(c);
    EXPECT_EQ(std::accumulate(values.begin(), values.end(), std::uint64_t{0}), present) << c;
    EXPECT_EQ(std::accumulate(deltas.begin(), deltas.end(), std::uint64_t{0}), changes) << c;
    EXPECT_EQ(a.minimum(c), low);
    EXPECT_EQ(a.maximum(c), high);
    EXPECT_EQ(first.minimum(c), low);
    EXPECT_EQ(first.maximum(c), high);
    EXPECT_EQ(first.value_histogram(c), values);
    EXPECT_EQ(first.delta_histogram(c), deltas);
  }
  // Without a missing value the joint counts are not kept, and the extremes are exact.
  SenseStatistics full(2);
  full.add(std::vector<double>{0.5, -0.5});
  full.add(std::vector<double>{0.25, -0.5});
  EXPECT_FALSE(full.has_missing());
  EXPECT_TRUE(full.pair_counts().empty());
  EXPECT_EQ(full.minimum(0), 0.25);
  EXPECT_EQ(full.maximum(0), 0.5);
  EXPECT_EQ(full.minimum(1), full.maximum(1));
}

}  // namespace
}  // namespace critter
