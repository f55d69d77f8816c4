#include "critter/motion.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <vector>

#include "actions/motion_lanes.hpp"
#include "test_util.hpp"
#include "testing/synthetic.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

// Eleven units on a line, 0.1 apart along x.
Formation line() {
  Formation f;
  for (std::size_t i = 0; i < 11; ++i) {
    f.sensors.push_back(i);
    f.positions.push_back({0.1 * static_cast<double>(i), 0.0});
  }
  return f;
}

TEST(Motion, APatternShiftedAlongALineMovesThatWay) {
  MotionDetectors detectors(line(), {0.15, 8, SpatialGradient::average});
  EXPECT_EQ(detectors.isolated(), 0u);
  // A ramp with an edge, shifted by one unit towards +x.
  std::vector<double> before(11), after(11), field(22);
  for (std::size_t i = 0; i < 11; ++i) {
    before[i] = std::tanh(static_cast<double>(i) - 5.0);
    after[i] = std::tanh(static_cast<double>(i) - 6.0);
  }
  detectors.field(before, after, field);
  // Unit 5, at the edge: E_t < 0 and E_x > 0, so v = -E_t E_x > 0: motion towards +x. Neighbours
  // 4 and 6 are 0.1 away, weights 1/2 each.
  const double et = after[5] - before[5];
  const double ex_right = 0.5 * ((after[6] - after[5]) + (before[6] - before[5])) / 0.1;
  const double ex_left = 0.5 * ((after[4] - after[5]) + (before[4] - before[5])) / 0.1;
  const double expected = 0.5 * (-et * ex_right) * 1.0 + 0.5 * (-et * ex_left) * -1.0;
  EXPECT_NEAR(field[10], expected, 1e-12);
  EXPECT_GT(field[10], 0.0);
  EXPECT_EQ(field[11], 0.0);  // no motion across the line
  // Every unit sees motion towards +x or none; shifting back reverses every vector.
  std::vector<double> back(22);
  detectors.field(after, before, back);
  for (std::size_t i = 0; i < 11; ++i) {
    EXPECT_GE(field[2 * i], 0.0) << "unit " << i;
    EXPECT_NEAR(back[2 * i], -field[2 * i], 1e-12) << "unit " << i;
  }
}

TEST(Motion, TheCurrentFrameGradientIsNotOddInTheDirectionOfMotion) {
  // The paper's E_x from frame t alone: shifting forward and back do not give opposite fields.
  MotionDetectors detectors(line(), {0.15, 8, SpatialGradient::current});
  std::vector<double> before(11), after(11), forward(22), back(22);
  for (std::size_t i = 0; i < 11; ++i) {
    before[i] = std::tanh(static_cast<double>(i) - 5.0);
    after[i] = std::tanh(static_cast<double>(i) - 6.0);
  }
  detectors.field(before, after, forward);
  detectors.field(after, before, back);
  double sum = 0.0;
  for (std::size_t k = 0; k < 22; ++k) sum += std::abs(forward[k] + back[k]);
  EXPECT_GT(sum, 1e-3);
}

TEST(Motion, ARotatingRingGivesTangentVectors) {
  // 16 units on a ring; a pattern around the ring turned by one unit counterclockwise.
  Formation ring;
  ring.positions = ring_positions(16);
  for (std::size_t i = 0; i < 16; ++i) ring.sensors.push_back(i);
  MotionDetectors detectors(ring, {0.3, 8, SpatialGradient::average});
  std::vector<double> before(16), after(16), field(32);
  for (std::size_t i = 0; i < 16; ++i) {
    const double a = 2.0 * std::numbers::pi * static_cast<double>(i) / 16.0;
    before[i] = std::sin(a) + 0.5 * std::cos(3 * a);
    const double b = a - 2.0 * std::numbers::pi / 16.0;
    after[i] = std::sin(b) + 0.5 * std::cos(3 * b);
  }
  detectors.field(before, after, field);
  // Each unit's vector points counterclockwise along the ring (chords to its two neighbours
  // lean inwards, so a unit whose two flows differ shows some radial part); summed over the
  // units, the tangential parts make up most of the vectors' lengths.
  double along = 0.0, length = 0.0;
  for (std::size_t i = 0; i < 16; ++i) {
    const auto& p = ring.positions[i];
    const double tangential = -field[2 * i] * p[1] + field[2 * i + 1] * p[0];
    EXPECT_GE(tangential, -1e-12) << "unit " << i;
    along += tangential / std::hypot(p[0], p[1]);
    length += std::hypot(field[2 * i], field[2 * i + 1]);
  }
  EXPECT_GT(along / length, 0.9);
}

// 257 units on a line, 1/256 apart, seeing bands of edges 24 units apart, shifted by `shift`
// units towards +x; the mean x component of the field over the middle units.
double mean_flow_along_a_line(double shift, std::size_t levels) {
  Formation f;
  const std::size_t n = 257;
  for (std::size_t i = 0; i < n; ++i) {
    f.sensors.push_back(i);
    f.positions.push_back({static_cast<double>(i) / 256.0, 0.0});
  }
  MotionOptions options;
  options.levels = levels;
  const MotionDetectors detectors(f, options);
  const auto pattern = [](double x) {
    return std::tanh(3.0 * std::sin(2.0 * std::numbers::pi * x / 48.0));
  };
  std::vector<double> before(n), after(n), field(2 * n);
  for (std::size_t i = 0; i < n; ++i) {
    before[i] = pattern(static_cast<double>(i));
    after[i] = pattern(static_cast<double>(i) - shift);
  }
  detectors.field(before, after, field);
  double sum = 0.0;
  for (std::size_t i = 64; i < n - 64; ++i) sum += field[2 * i];
  return sum / static_cast<double>(n - 128);
}

TEST(Motion, CoarserLevelsStillMeasureShiftsOfManySpacings) {
  // The paper's detectors alone saturate once the shift passes a few spacings (at 12 units they
  // measure 1.3 times what they do at 4); with 5 levels the measure grows with every shift up to
  // a quarter of the pattern's period (1.7 times from 4 to 12).
  double last = 0.0;
  for (double shift : {1.0, 2.0, 4.0, 8.0, 12.0}) {
    const double flow = mean_flow_along_a_line(shift, 5);
    EXPECT_GT(flow, 1.1 * last) << shift;
    EXPECT_GT(mean_flow_along_a_line(shift, 1), 0.0) << shift;
    last = flow;
  }
  EXPECT_LT(mean_flow_along_a_line(12, 1) / mean_flow_along_a_line(4, 1), 1.4);
  EXPECT_GT(mean_flow_along_a_line(12, 5) / mean_flow_along_a_line(4, 5), 1.6);
  // Level 1 is the paper's detectors: the same field as the default options give.
  Formation f = line();
  std::vector<double> before(11), after(11), one(22), plain(22);
  for (std::size_t i = 0; i < 11; ++i) {
    before[i] = std::sin(static_cast<double>(i));
    after[i] = std::sin(static_cast<double>(i) - 0.5);
  }
  MotionOptions options;
  options.radius = 0.15;
  MotionDetectors(f, options).field(before, after, plain);
  options.levels = 1;
  MotionDetectors(f, options).field(before, after, one);
  EXPECT_EQ(one, plain);
  EXPECT_NE(test::input_error_of([&] { MotionDetectors(f, options, 9); }).find("at most 8"),
            std::string::npos);
}

TEST(Motion, IsolatedUnitsSeeNothing) {
  Formation f;
  f.sensors = {0, 1, 2};
  f.positions = {{0, 0}, {0.1, 0}, {1, 0}};
  MotionDetectors detectors(f, {0.3, 8, SpatialGradient::average});
  EXPECT_EQ(detectors.isolated(), 1u);
  std::vector<double> field(6);
  detectors.field(std::vector<double>{0, 1, 0}, std::vector<double>{1, 0, 1}, field);
  EXPECT_EQ(field[4], 0.0);
  EXPECT_EQ(field[5], 0.0);
}

// Each step's field from the readings of a block (previous, then rows of ns senses).
std::vector<double> field_at(const MotionDetectors& d, const std::vector<double>& previous,
                             const std::vector<double>& rows, std::size_t ns, std::size_t t) {
  const auto row = [&](std::size_t r) { return std::span(rows).subspan(r * ns, ns); };
  std::vector<double> field(2 * d.size());
  d.field(t == 0 ? std::span<const double>(previous) : row(t - 1), row(t), field);
  return field;
}

// The lane counts of this processor, tried in turn; the widest again afterwards.
template <class Test>
void on_every_lane_count(Test&& test) {
  for (std::size_t lanes : {2u, 4u, 8u}) {
    if (!detail::motion_lanes_available(lanes)) continue;
    detail::use_motion_lanes(lanes);
    SCOPED_TRACE(lanes);
    test();
  }
  detail::use_motion_lanes(0);
}

TEST(Motion, TheFieldsOfABlockAreEachStepsFieldToTheBit) {
  // 40 units scattered in the unit square, and one far from them all; their senses are among 50,
  // in another order.
  Rng rng(7);
  Formation f;
  for (std::size_t i = 0; i < 40; ++i) {
    f.sensors.push_back(49 - i);
    f.positions.push_back({rng.uniform(), rng.uniform()});
  }
  f.sensors.push_back(3);
  f.positions.push_back({5.0, 5.0});
  const std::size_t ns = 50;
  for (std::size_t levels : {1u, 3u}) {
    for (SpatialGradient gradient : {SpatialGradient::average, SpatialGradient::current}) {
      const MotionDetectors d(f, {0.3, 6, gradient}, levels);
      EXPECT_EQ(d.isolated(), 1u);
      for (std::size_t steps : {1u, 8u, 37u, 256u}) {
        SCOPED_TRACE(testing::Message() << levels << " levels, " << steps << " steps");
        std::vector<double> previous(ns), rows(steps * ns);
        for (double& v : previous) v = rng.uniform(-1, 1);
        for (double& v : rows) v = rng.uniform(-1, 1);
        on_every_lane_count([&] {
          MotionDetectors::Fields out;
          ASSERT_TRUE(d.fields(previous, rows, ns, steps, out));
          ASSERT_EQ(out.steps, steps);
          std::size_t differ = 0;
          for (std::size_t t = 0; t < steps; ++t) {
            const std::vector<double> one = field_at(d, previous, rows, ns, t);
            for (std::size_t k = 0; k < one.size(); ++k) {
              differ += std::bit_cast<std::uint64_t>(out.at(k, t)) !=
                        std::bit_cast<std::uint64_t>(one[k]);
            }
          }
          EXPECT_EQ(differ, 0u);
        });
      }
    }
  }
}

TEST(Motion, ABlockWithAReadingThatIsNotFiniteIsLeftToField) {
  // The line, and sense 11 far from it: no links, but a change that must be finite.
  Formation f = line();
  f.sensors.push_back(11);
  f.positions.push_back({5.0, 5.0});
  const MotionDetectors d(f, {0.15, 8, SpatialGradient::average}, 2);
  ASSERT_EQ(d.isolated(), 1u);
  const std::size_t ns = 13, steps = 20;  // sense 12 is not the sensorium's
  std::vector<double> previous(ns), rows(steps * ns);
  for (std::size_t k = 0; k < rows.size(); ++k) rows[k] = std::sin(0.1 * static_cast<double>(k));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  on_every_lane_count([&] {
    MotionDetectors::Fields out;
    EXPECT_TRUE(d.fields(previous, rows, ns, steps, out));
    // Where the sensorium does not look, anything goes.
    std::vector<double> elsewhere = rows;
    elsewhere[5 * ns + 12] = nan;
    EXPECT_TRUE(d.fields(previous, elsewhere, ns, steps, out));
    for (const double bad : {nan, inf, -inf}) {
      std::vector<double> in_last = rows, in_previous = previous;
      in_last[(steps - 1) * ns + 10] = bad;
      in_previous[0] = bad;
      EXPECT_FALSE(d.fields(previous, in_last, ns, steps, out)) << bad;
      EXPECT_FALSE(d.fields(in_previous, rows, ns, steps, out)) << bad;
      std::vector<double> isolated = rows;
      isolated[7 * ns + 11] = bad;
      EXPECT_FALSE(d.fields(previous, isolated, ns, steps, out)) << bad;
    }
    // Finite readings whose changes are not.
    std::vector<double> huge = rows;
    huge[3 * ns + 4] = 1.7e308;
    huge[4 * ns + 4] = -1.7e308;
    EXPECT_FALSE(d.fields(previous, huge, ns, steps, out));
  });
}

TEST(Motion, BadOptionsAreInputErrors) {
  EXPECT_EQ(test::input_error_of([] {
              MotionDetectors d(line(), {0.0, 8, SpatialGradient::average});
            }),
            "motion radius must be positive, got 0");
  MotionOptions o;
  EXPECT_EQ(test::input_error_of([&] {
              parse_option(OptionField{"spatial_gradient"}, "sideways", o.spatial_gradient);
            }),
            "spatial_gradient 'sideways' is not one of: average, current");
}

}  // namespace
}  // namespace critter
