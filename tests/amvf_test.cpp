#include "critter/amvf.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <map>
#include <span>
#include <vector>

#include "actions/motion_lanes.hpp"
#include "critter/action_space.hpp"
#include "test_util.hpp"
#include "util/pack.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

TEST(ActionBoxes, CentresAndBoxesOfTheActionSquare) {
  const ActionBoxes boxes(2, 11);
  EXPECT_EQ(boxes.count(), 121u);
  EXPECT_NEAR(boxes.center(0)[0], -10.0 / 11.0, 1e-15);
  EXPECT_NEAR(boxes.center(120)[1], 10.0 / 11.0, 1e-15);
  EXPECT_NEAR(boxes.center(5 * 11 + 10)[0], 0.0, 1e-15);
  EXPECT_NEAR(boxes.center(5 * 11 + 10)[1], 10.0 / 11.0, 1e-15);
  const double corner[2] = {-1.0, 1.0}, middle[2] = {0.0, 0.05}, edge[2] = {1.0, -1.0};
  EXPECT_EQ(boxes.box_of(corner), 10u);
  EXPECT_EQ(boxes.box_of(middle), 5u * 11 + 5);
  EXPECT_EQ(boxes.box_of(edge), 10u * 11);
  EXPECT_EQ(ActionBoxes(3, 11).count(), 1331u);
  EXPECT_EQ(test::input_error_of([] { ActionBoxes b(7, 11); }),
            "7 action components with 11 boxes each make more than 10^7 boxes; use fewer boxes "
            "per component");
}

// Eleven units on a line looking at a blurred edge. Action component 0 moves the edge by one
// unit per step times its value; component 1 does nothing.
struct LineWorld {
  Formation formation;
  MotionDetectors detectors;
  LineWorld() : formation(make()), detectors(formation, {0.15, 8, SpatialGradient::average}) {}
  static Formation make() {
    Formation f;
    for (std::size_t i = 0; i < 11; ++i) {
      f.sensors.push_back(i);
      f.positions.push_back({0.1 * static_cast<double>(i), 0.0});
    }
    return f;
  }
  // steps of (senses, action), the edge starting at position 5.
  std::vector<std::pair<std::vector<double>, std::vector<double>>> history(std::size_t steps,
                                                                           std::uint64_t seed) {
    Rng rng(seed);
    double edge = 5.0;
    std::vector<std::pair<std::vector<double>, std::vector<double>>> out;
    for (std::size_t t = 0; t < steps; ++t) {
      std::vector<double> senses(11);
      for (std::size_t i = 0; i < 11; ++i) senses[i] = std::tanh(static_cast<double>(i) - edge);
      std::vector<double> action = {rng.uniform(-1, 1), rng.uniform(-1, 1)};
      out.emplace_back(senses, action);
      edge += action[0];
      if (edge < 2 || edge > 8) edge = 5.0;  // keep the edge in view
    }
    return out;
  }
};

double mean_x(const std::vector<double>& field) {
  double sum = 0.0;
  for (std::size_t i = 0; i < field.size(); i += 2) sum += field[i];
  return sum;
}

TEST(ActionBoxes, BoxesOverARangeSpanIt) {
  const ActionBoxes boxes(2, 11, {0.5, 1.0});
  EXPECT_DOUBLE_EQ(boxes.center(0)[0], -0.5 * 10.0 / 11.0);
  EXPECT_EQ(boxes.center(0)[1], ActionBoxes(2, 11).center(0)[1]);
  EXPECT_DOUBLE_EQ(boxes.width(0), 1.0 / 11.0);
  EXPECT_EQ(boxes.ranges(), (std::vector<double>{0.5, 1.0}));
  EXPECT_EQ(ActionBoxes(2, 11).ranges(), (std::vector<double>{1.0, 1.0}));
  // Beyond the range: the end interval.
  const double beyond[2] = {0.8, 0.0}, inside[2] = {0.24, 0.0};
  EXPECT_EQ(boxes.intervals(boxes.box_of(beyond)), (std::vector<std::size_t>{10, 5}));
  EXPECT_EQ(boxes.intervals(boxes.box_of(inside)), (std::vector<std::size_t>{8, 5}));
  // Every box's centre lies in it.
  for (std::size_t b = 0; b < boxes.count(); ++b) EXPECT_EQ(boxes.box_of(boxes.center(b)), b);
  EXPECT_EQ(test::input_error_of([] { ActionBoxes b(2, 11, {0.5}); }),
            "1 box ranges for 2 action components");
  EXPECT_EQ(test::input_error_of([] { ActionBoxes b(1, 11, {0.0}); }),
            "box range 0 is not in (0, 1]");
}

// The box ranges of AmvfOptions::box_range auto: the paper's [-1, 1] when 2% of the steps reach
// the last box, else the 98th percentile of |a|; the last step's action never counts, and the
// magnitudes of two parts merge into those of the whole.
TEST(ActionMagnitudes, BoxesSpanWhatTheRobotDid) {
  Rng rng(9);
  HistoryChunk chunk;
  chunk.steps = 5000;
  chunk.sense_count = 0;
  chunk.action_count = 3;
  std::vector<double> small;
  for (std::size_t t = 0; t < chunk.steps; ++t) {
    const double u = rng.uniform(-1.0, 1.0);
    // 0: uniform in [-1, 1]; 1: the same shrunk to [-0.3, 0.3]; 2: 0.85 on 2.5% of the steps.
    const double s = 0.3 * rng.uniform(-1.0, 1.0);
    if (t + 1 < chunk.steps) small.push_back(std::abs(s));
    chunk.actions.insert(chunk.actions.end(), {u, s, t % 40 == 0 ? 0.85 : 0.1 * u});
  }
  ActionMagnitudes magnitudes(3);
  magnitudes.add(chunk);
  const auto ranges = magnitudes.box_ranges(11);
  EXPECT_EQ(ranges[0], 1.0);
  EXPECT_EQ(ranges[2], 1.0);
  std::sort(small.begin(), small.end());
  const double q98 =
      small[static_cast<std::size_t>(std::ceil(0.98 * static_cast<double>(small.size()))) - 1];
  // The upper edge of the 1/4096 bin that holds it.
  EXPECT_GE(ranges[1], q98);
  EXPECT_LT(ranges[1], q98 + 1.0 / 4096.0);
  EXPECT_LT(ranges[1], 0.3);
  // Two parts, merged.
  HistoryChunk first = chunk, second = chunk;
  first.steps = 1234;
  first.actions.resize(1234 * 3);
  second.steps = chunk.steps - 1234;
  second.actions.erase(second.actions.begin(), second.actions.begin() + 1234 * 3);
  ActionMagnitudes a(3), b(3);
  a.add(first);
  b.add(second);
  a.merge(b);
  EXPECT_EQ(a.box_ranges(11), ranges);
  // The last step's action produced nothing: two steps, 0.1 then 1, span 0.1 (its bin's edge).
  HistoryChunk two;
  two.steps = 2;
  two.action_count = 1;
  two.actions = {0.1, 1.0};
  ActionMagnitudes last(1);
  last.add(two);
  EXPECT_DOUBLE_EQ(last.box_ranges(11)[0], std::ceil(0.1 * 4096.0) / 4096.0);
}

// Every action but the last is counted in its magnitude's bin and in its box of each grid, as
// ActionBoxes::box_of puts it: on the edges of bins and boxes, at -1, 0 and 1, for one to five
// components, whatever the chunks.
TEST(ActionMagnitudes, CountsEachActionInTheBinsAndBoxesOfTheDefinition) {
  std::vector<double> edges = {
      -1.0, 1.0, 0.0, -0.0, std::nextafter(1.0, 0.0), std::nextafter(-1.0, 0.0)};
  for (const double per : {11.0, 9.0, 7.0}) {
    for (double k = 0; k <= per; ++k) {
      const double edge = -1.0 + 2.0 * k / per;
      edges.insert(edges.end(), {edge, std::nextafter(edge, -2.0), std::nextafter(edge, 2.0)});
    }
  }
  for (double b : {1.0, 2047.0, 4095.0}) {
    edges.insert(edges.end(), {b / 4096.0, std::nextafter(b / 4096.0, 0.0), -b / 4096.0});
  }
  Rng rng(21);
  for (std::size_t na = 1; na <= 5; ++na) {
    std::vector<double> actions;
    const std::size_t steps = 3000;
    for (std::size_t k = 0; k < steps * na; ++k) {
      const double e =
          edges[static_cast<std::size_t>(rng.uniform(0.0, static_cast<double>(edges.size())))];
      actions.push_back(std::clamp(k % 3 == 0 ? rng.uniform(-1.0, 1.0) : e, -1.0, 1.0));
    }
    // What the definition counts, packed as ActionMagnitudes packs its state.
    std::vector<std::uint64_t> bins(na * ActionMagnitudes::kBins, 0);
    std::vector<std::vector<std::uint64_t>> grids;
    std::vector<ActionBoxes> boxes;
    if (na <= 4) {
      for (std::size_t per : {11u, 9u, 7u}) {
        boxes.emplace_back(na, per);
        grids.emplace_back(boxes.back().count(), 0);
      }
    }
    for (std::size_t t = 0; t + 1 < steps; ++t) {
      const std::span<const double> a(actions.data() + t * na, na);
      for (std::size_t k = 0; k < na; ++k) {
        const double position = std::abs(a[k]) * static_cast<double>(ActionMagnitudes::kBins);
        ++bins[k * ActionMagnitudes::kBins +
               std::min(ActionMagnitudes::kBins - 1, static_cast<std::size_t>(position))];
      }
      for (std::size_t g = 0; g < boxes.size(); ++g) ++grids[g][boxes[g].box_of(a)];
    }
    std::vector<std::byte> expected;
    detail::Packer p(expected);
    p.put(bins);
    p.put(std::vector<double>(actions.end() - static_cast<long>(na), actions.end()));
    for (const auto& counts : grids) p.put(counts);
    // In chunks of 1, 2, 7, 300 and 1000 steps.
    ActionMagnitudes magnitudes(na);
    const std::size_t sizes[] = {1, 2, 7, 300, 1000};
    for (std::size_t t = 0, k = 0; t < steps; ++k) {
      HistoryChunk chunk;
      chunk.steps = std::min(sizes[k % 5], steps - t);
      chunk.action_count = na;
      chunk.actions.assign(actions.begin() + static_cast<long>(t * na),
                           actions.begin() + static_cast<long>((t + chunk.steps) * na));
      magnitudes.add(chunk);
      t += chunk.steps;
    }
    std::vector<std::byte> bytes;
    magnitudes.pack(bytes);
    EXPECT_TRUE(bytes == expected) << na << " components";
  }
}

// The boxes per component learn takes by default: coarser ones only for a short history of
// actions spread over the whole action space.
TEST(ActionMagnitudes, CoarserBoxesOnlyForShortHistoriesThatFillEveryBox) {
  // steps uniform actions of `components` components, or (forward) a robot that drives forward
  // with small turns: turn in [-0.3, 0.3], advance in [0.4, 1].
  const auto choice = [](std::size_t steps, std::size_t components, bool forward = false) {
    Rng rng(3);
    HistoryChunk chunk;
    chunk.steps = steps;
    chunk.action_count = components;
    for (std::size_t t = 0; t < steps; ++t) {
      for (std::size_t c = 0; c < components; ++c) {
        const double u = rng.uniform(-1.0, 1.0);
        chunk.actions.push_back(!forward ? u : c == 0 ? 0.3 * u : 0.7 + 0.3 * u);
      }
    }
    ActionMagnitudes magnitudes(components);
    magnitudes.add(chunk);
    return magnitudes.boxes_per_component();
  };
  // 2 000 steps over 121 boxes are 16.5 a box, over 81 24.7, over 49 40.8: 7.
  EXPECT_EQ(choice(2000, 2), 7u);
  EXPECT_EQ(choice(3500, 2), 9u);   // 28.9 and 43.2 a box
  EXPECT_EQ(choice(5000, 2), 11u);  // 41.3
  EXPECT_EQ(choice(20000, 3), 7u);  // the eye: 15.0, 27.4 and 58.3 a box
  EXPECT_EQ(choice(80000, 3), 11u);
  EXPECT_EQ(choice(500, 2), 7u);  // no grid has 40 a box: the coarsest
  // A robot whose actions fill a fifth of the boxes keeps the paper's, however short.
  EXPECT_EQ(choice(2000, 2, true), 11u);
  EXPECT_EQ(choice(800, 2, true), 11u);
  // More than four components: the paper's.
  EXPECT_EQ(choice(2000, 5), 11u);
  // Two parts merged, and packed and unpacked, choose as the whole.
  Rng rng(8);
  HistoryChunk a, b;
  a.action_count = b.action_count = 2;
  a.steps = 1500;
  b.steps = 2000;
  for (HistoryChunk* c : {&a, &b}) {
    for (std::size_t k = 0; k < 2 * c->steps; ++k) c->actions.push_back(rng.uniform(-1.0, 1.0));
  }
  ActionMagnitudes first(2), second(2), packed(2);
  first.add(a);
  second.add(b);
  EXPECT_EQ(first.boxes_per_component(), 7u);
  first.merge(second);
  EXPECT_EQ(first.boxes_per_component(), 9u);
  std::vector<std::byte> bytes;
  first.pack(bytes);
  packed.unpack(bytes);
  EXPECT_EQ(packed.boxes_per_component(), 9u);
}

// A unit whose reading is missing (NaN, a sentinel made missing) sees a missing motion, and the
// amvf of a box averages each unit over the steps it saw.
TEST(Amvf, MissingMotionsAreLeftOutOfTheirUnitsMean) {
  LineWorld world;
  const auto h = world.history(3000, 3);
  AmvfAccumulator whole(world.detectors, 2), holes(world.detectors, 2);
  for (std::size_t t = 0; t < h.size(); ++t) {
    whole.add(h[t].first, h[t].second);
    std::vector<double> senses = h[t].first;
    if (t % 7 == 0) senses[4] = std::nan("");
    holes.add(senses, h[t].second);
  }
  std::vector<double> field(2 * 11);
  std::vector<double> previous = h[0].first, current = h[1].first;
  previous[4] = std::nan("");
  world.detectors.field(previous, current, field);
  EXPECT_TRUE(std::isnan(field[8]) && std::isnan(field[9]));
  EXPECT_FALSE(std::isnan(field[6]) || std::isnan(field[10]));
  EXPECT_EQ(holes.transitions(), whole.transitions());
  const double right[2] = {0.9, 0.0};
  const auto box = holes.boxes().box_of(right);
  const auto with = whole.mean_field(box), without = holes.mean_field(box);
  for (double v : without) EXPECT_FALSE(std::isnan(v));
  // Unit 0, far from the holes, is the same; unit 4 still sees the edge move towards +x.
  EXPECT_NEAR(without[0], with[0], 1e-12);
  EXPECT_GT(without[8], 0.0);
  EXPECT_FALSE(holes.sums().at(box).missing.empty());
  EXPECT_TRUE(whole.sums().at(box).missing.empty());
}

TEST(Amvf, EachChangeIsCreditedToTheActionThatProducedIt) {
  LineWorld world;
  AmvfAccumulator amvf(world.detectors, 2);
  for (const auto& [senses, action] : world.history(4000, 1)) amvf.add(senses, action);
  EXPECT_EQ(amvf.transitions(), 3999u);
  // Boxes that move the edge towards +x see motion towards +x, and the reverse.
  const double right[2] = {0.9, 0.0}, left[2] = {-0.9, 0.0}, still[2] = {0.0, 0.9};
  const double r = mean_x(amvf.mean_field(amvf.boxes().box_of(right)));
  const double l = mean_x(amvf.mean_field(amvf.boxes().box_of(left)));
  const double s = mean_x(amvf.mean_field(amvf.boxes().box_of(still)));
  EXPECT_GT(r, 0.0);
  EXPECT_LT(l, 0.0);
  EXPECT_LT(std::abs(s), 0.1 * r);
  // Crediting each change to the action of the same row instead (one row off) loses the signal:
  // that action has not happened yet.
  AmvfAccumulator off(world.detectors, 2);
  const auto h = world.history(4000, 1);
  for (std::size_t t = 0; t + 1 < h.size(); ++t) off.add(h[t].first, h[t + 1].second);
  const double r_off = mean_x(off.mean_field(off.boxes().box_of(right)));
  EXPECT_LT(std::abs(r_off), 0.2 * r);
}

// The same boxes and counts, and sums equal up to rounding.
void expect_same_sums(const AmvfAccumulator& a, const AmvfAccumulator& whole) {
  EXPECT_EQ(a.transitions(), whole.transitions());
  ASSERT_EQ(a.sums().size(), whole.sums().size());
  for (const auto& [id, box] : whole.sums()) {
    const auto& part = a.sums().at(id);
    EXPECT_EQ(part.count, box.count);
    for (std::size_t k = 0; k < box.sum.size(); ++k) {
      EXPECT_NEAR(part.sum[k], box.sum[k], 1e-9 * (1.0 + std::abs(box.sum[k])));
    }
  }
}

// Chunks of any size give the bits of the same steps added one by one, with missing readings and
// episodes among them, on every lane count of this processor: for the line, and for a 3 x 3
// grid of units with random readings, whose 18 values are not a multiple of the 8 lanes.
using Steps = std::vector<std::pair<std::vector<double>, std::vector<double>>>;

void expect_chunks_credit_the_bits_of_steps(const MotionDetectors& detectors, const Steps& h,
                                            AmvfAccumulator& steps) {
  const std::size_t ns = h[0].first.size();
  const auto episode = [](std::size_t t) { return static_cast<std::int64_t>(t / 777); };
  for (std::size_t t = 0; t < h.size(); ++t) steps.add(h[t].first, h[t].second, episode(t));
  const auto bits = [](const std::vector<double>& v) {
    std::vector<std::uint64_t> out;
    for (double x : v) out.push_back(std::bit_cast<std::uint64_t>(x));
    return out;
  };
  for (std::size_t lanes : {2u, 4u, 8u}) {
    if (!detail::motion_lanes_available(lanes)) continue;
    detail::use_motion_lanes(lanes);
    AmvfAccumulator chunks(detectors, 2);
    const std::size_t sizes[] = {1, 7, 300, 1000, 2, 3000};
    for (std::size_t t = 0, k = 0; t < h.size(); ++k) {
      HistoryChunk chunk{t, std::min(sizes[k % 6], h.size() - t), ns, 2, {}, {}, {}};
      for (std::size_t r = t; r < t + chunk.steps; ++r) {
        chunk.senses.insert(chunk.senses.end(), h[r].first.begin(), h[r].first.end());
        chunk.actions.insert(chunk.actions.end(), h[r].second.begin(), h[r].second.end());
        chunk.episodes.push_back(episode(r));
      }
      chunks.add(chunk);
      t += chunk.steps;
    }
    EXPECT_EQ(chunks.transitions(), steps.transitions()) << lanes;
    ASSERT_EQ(chunks.sums().size(), steps.sums().size()) << lanes;
    for (const auto& [id, box] : steps.sums()) {
      const auto& other = chunks.sums().at(id);
      EXPECT_EQ(other.count, box.count) << lanes;
      EXPECT_EQ(bits(other.sum), bits(box.sum)) << lanes;
      EXPECT_EQ(std::bit_cast<std::uint64_t>(other.squared_norms),
                std::bit_cast<std::uint64_t>(box.squared_norms))
          << lanes;
      EXPECT_EQ(other.missing, box.missing) << lanes;
    }
  }
  detail::use_motion_lanes(0);
}

TEST(Amvf, ChunksCreditTheSameBitsAsSteps) {
  LineWorld world;
  auto h = world.history(5000, 5);
  for (std::size_t t = 5; t < h.size(); t += 613) h[t].first[3] = std::nan("");
  AmvfAccumulator steps(world.detectors, 2);
  expect_chunks_credit_the_bits_of_steps(world.detectors, h, steps);
  // The grid, its readings random in [-1, 1].
  Formation grid;
  for (std::size_t i = 0; i < 9; ++i) {
    grid.sensors.push_back(i);
    grid.positions.push_back({0.1 * static_cast<double>(i % 3), 0.1 * static_cast<double>(i / 3)});
  }
  const MotionDetectors detectors(grid, {0.15, 8, SpatialGradient::average});
  Rng rng(12);
  Steps random(4000);
  for (auto& [senses, action] : random) {
    for (std::size_t i = 0; i < 9; ++i) senses.push_back(rng.uniform(-1.0, 1.0));
    action = {rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)};
  }
  AmvfAccumulator grid_steps(detectors, 2);
  expect_chunks_credit_the_bits_of_steps(detectors, random, grid_steps);
  // Some box saw a missing motion; a chunk of another action count is an error, as a step is.
  EXPECT_TRUE(std::any_of(steps.sums().begin(), steps.sums().end(),
                          [](const auto& box) { return !box.second.missing.empty(); }));
  AmvfAccumulator three(world.detectors, 3);
  const HistoryChunk two{0, 1, 11, 2, std::vector<double>(11, 0.0), {0.0, 0.0}, {}};
  EXPECT_EQ(test::input_error_of([&] { three.add(two); }),
            "a step has 2 action components; the boxes are for 3");
}

TEST(Amvf, MergeOfTwoPartsEqualsTheWhole) {
  LineWorld world;
  const auto h = world.history(3000, 2);
  AmvfAccumulator whole(world.detectors, 2), first(world.detectors, 2), second(world.detectors, 2);
  for (std::size_t t = 0; t < h.size(); ++t) {
    whole.add(h[t].first, h[t].second);
    (t < 1234 ? first : second).add(h[t].first, h[t].second);
  }
  first.merge(second);
  expect_same_sums(first, whole);
}

TEST(Amvf, SegmentedPassTwoEqualsOneAccumulatorForAnyThreadCount) {
  // 100 000 steps of 13 values make three segments of 2^19 / 13 = 40 329 steps; reads of at most
  // 3 000 steps fill each segment in several parts.
  LineWorld world;
  const auto h = world.history(100000, 4);
  AmvfAccumulator whole(world.detectors, 2);
  for (const auto& [senses, action] : h) whole.add(senses, action);
  const std::vector<MotionDetectors> sets = {world.detectors, world.detectors};
  std::vector<std::map<std::size_t, AmvfAccumulator::Box>> results;
  for (std::size_t threads : {1u, 2u, 3u}) {
    AmvfOptions o;
    std::size_t next = 0;
    const auto amvfs = accumulate_amvf(
        sets, 11, 2, o,
        [&](HistoryChunk& chunk, std::size_t most) {
          if (next == h.size()) return false;
          chunk = {next, std::min<std::size_t>({3000, most, h.size() - next}), 11, 2, {}, {}, {}};
          for (std::size_t t = next; t < next + chunk.steps; ++t) {
            chunk.senses.insert(chunk.senses.end(), h[t].first.begin(), h[t].first.end());
            chunk.actions.insert(chunk.actions.end(), h[t].second.begin(), h[t].second.end());
          }
          next += chunk.steps;
          return true;
        },
        threads);
    ASSERT_EQ(amvfs.size(), 2u);
    for (const auto& amvf : amvfs) expect_same_sums(amvf, whole);
    results.push_back(amvfs[0].sums());
  }
  // Bit for bit the same for every thread count.
  for (std::size_t r = 1; r < results.size(); ++r) {
    for (const auto& [id, box] : results[0]) {
      EXPECT_EQ(results[r].at(id).sum, box.sum);
      EXPECT_EQ(results[r].at(id).squared_norms, box.squared_norms);
    }
  }
}

TEST(Amvf, SegmentedPassTwoRejectsAChunkOfAnotherWidth) {
  LineWorld world;
  const std::vector<MotionDetectors> sets = {world.detectors};
  bool given = false;
  EXPECT_EQ(test::input_error_of([&] {
              accumulate_amvf(sets, 11, 2, {}, [&](HistoryChunk& chunk, std::size_t) {
                if (given) return false;
                chunk = {0, 1, 12, 2, std::vector<double>(12, 0.0), {0.0, 0.0}, {}};
                return given = true;
              });
            }),
            "a chunk has 12 senses and 2 action components; the detectors are for 11 and 2");
}

TEST(ActionSpace, OneDegreeOfFreedomWithItsTwoPrimitives) {
  // Only component 0 does anything: one principal field, the shift, produced by +0.91 and by
  // -0.91 in component 0 (component 1 is irrelevant: any of its boxes may be taken).
  LineWorld world;
  AmvfAccumulator amvf(world.detectors, 2);
  for (const auto& [senses, action] : world.history(20000, 3)) amvf.add(senses, action);
  const ActionSpace space = action_space(amvf);
  EXPECT_EQ(space.dof, 1u);
  EXPECT_GT(space.components[0].variance_fraction, 0.9);
  ASSERT_EQ(space.primitives.size(), 2u);
  for (const Primitive& p : space.primitives) {
    EXPECT_EQ(p.component, 0u);
    EXPECT_NEAR(std::abs(p.action[0]), 10.0 / 11.0, 1e-12);
    EXPECT_GT(p.cosine, 0.9);
  }
  EXPECT_EQ(space.primitives[0].action[0], -space.primitives[1].action[0]);
  // The one component explains the fields of the boxes that move the edge far.
  for (const auto& b : space.amvf) {
    if (b.used && std::abs(b.center[0]) > 0.5) {
      EXPECT_GT(b.explained, 0.8) << b.center[0] << "," << b.center[1];
    }
  }
}

TEST(ActionSpace, TooFewFilledBoxesIsAnInputError) {
  LineWorld world;
  AmvfAccumulator amvf(world.detectors, 2);
  for (const auto& [senses, action] : world.history(3, 4)) amvf.add(senses, action);
  EXPECT_EQ(test::input_error_of([&] { action_space(amvf); }),
            "only 0 action boxes have min_count = 5 steps; the action space needs 2 or more (a "
            "longer history, or fewer boxes)");
}

}  // namespace
}  // namespace critter
