#include "critter/formation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "critter/metric.hpp"
#include "critter/sense_statistics.hpp"
#include "report/scoring.hpp"
#include "test_util.hpp"
#include "testing/synthetic.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

std::vector<double> euclidean_matrix(const std::vector<Point>& points) {
  const std::size_t m = points.size();
  std::vector<double> d(m * m);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      d[i * m + j] = std::hypot(points[i][0] - points[j][0], points[i][1] - points[j][1]);
    }
  }
  return d;
}

std::vector<std::size_t> all(std::size_t m) {
  std::vector<std::size_t> out(m);
  std::iota(out.begin(), out.end(), std::size_t{0});
  return out;
}

// The d1 matrix that pass 1 measures on a synthetic array.
std::vector<double> measured_d1(const History& h) {
  SenseStatistics s(h.header.sense_count());
  HistoryChunk chunk;
  chunk.sense_count = h.header.sense_count();
  chunk.steps = h.steps;
  chunk.senses = h.senses;
  s.add(chunk);
  return sensor_distances(s).d1;
}

double largest_distance(const std::vector<Point>& points) {
  const auto d = pairwise_distances(points);
  return *std::max_element(d.begin(), d.end());
}

TEST(Formation, RecoversAKnownConfigurationUpToARigidMotion) {
  // Exact Euclidean distances of a ring of 16 and of a 5 x 5 grid: the layout is the same
  // shape (Procrustes disparity near 0) with largest distance 1.
  for (const auto& truth : {ring_positions(16), grid_positions(5, 5)}) {
    const Formation f = formation(euclidean_matrix(truth), truth.size(), all(truth.size()));
    EXPECT_LT(procrustes_disparity(f.positions, truth), 1e-3);
    EXPECT_NEAR(largest_distance(f.positions), 1.0, 1e-12);
    EXPECT_LT(f.stress, 0.02);
    EXPECT_EQ(f.sensors, all(truth.size()));
  }
}

TEST(Formation, UsesTheGroupsOwnSensorsOfTheFullMatrix) {
  // Sensors 1..16 of an 18-sensor matrix form a ring; 0 and 17 are elsewhere.
  std::vector<Point> points = ring_positions(16);
  points.insert(points.begin(), Point{5, 5});
  points.push_back(Point{-5, 3});
  std::vector<std::size_t> group(16);
  std::iota(group.begin(), group.end(), std::size_t{1});
  const Formation f = formation(euclidean_matrix(points), points.size(), group);
  EXPECT_EQ(f.sensors, group);
  EXPECT_LT(procrustes_disparity(f.positions, ring_positions(16)), 1e-3);
}

TEST(Formation, SimulatedArcsOf90And360BeamsKeepTheirOrder) {
  // A 180-degree fan whose beams read a field with a correlation length of a tenth of the
  // arc's radius: d1 saturates for beams more than about 20 degrees apart.
  for (std::size_t n : {90u, 360u}) {
    const auto truth = arc_positions(n, 180.0);
    const History h = random_field_history(truth, 2000, 0.05, 11);
    const Formation f = formation(measured_d1(h), n, all(n));
    std::vector<bool> inner(n, true);
    inner.front() = inner.back() = false;
    EXPECT_GE(neighbour_score(f.positions, truth, 2, inner), 0.95) << n << " beams";
    EXPECT_GE(spearman(pairwise_distances(f.positions), pairwise_distances(truth)), 0.95);
  }
}

TEST(Formation, SimulatedGridKeepsItsNeighbours) {
  // A 16 x 16 retina over a field with a correlation length of two receptor spacings.
  const auto truth = grid_positions(16, 16);
  const History h = random_field_history(truth, 10000, 2.0, 12);
  const Formation f = formation(measured_d1(h), truth.size(), all(truth.size()));
  std::vector<bool> inner(truth.size());
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const std::size_t x = i % 16, y = i / 16;
    inner[i] = x > 0 && y > 0 && x < 15 && y < 15;
  }
  EXPECT_GE(neighbour_score(f.positions, truth, 4, inner), 0.9);
  EXPECT_LT(procrustes_disparity(f.positions, truth), 0.05);
}

TEST(Formation, SimulatedIrregularArrayKeepsItsShape) {
  // 80 sensors scattered uniformly over a disc of radius 0.5 (no ring, arc or grid), over a
  // field with a correlation length of 0.2.
  Rng rng(5, 0);
  std::vector<Point> truth;
  while (truth.size() < 80) {
    const double x = rng.uniform(-0.5, 0.5), y = rng.uniform(-0.5, 0.5);
    if (x * x + y * y <= 0.25) truth.push_back({x, y});
  }
  const History h = random_field_history(truth, 10000, 0.2, 13);
  const Formation f = formation(measured_d1(h), truth.size(), all(truth.size()));
  EXPECT_GE(spearman(pairwise_distances(f.positions), pairwise_distances(truth)), 0.95);
  EXPECT_LT(procrustes_disparity(f.positions, truth), 0.05);
  // Most sensors keep their nearest neighbour.
  EXPECT_GE(neighbour_score(f.positions, truth, 1), 0.8);
}

TEST(Formation, TheSameLayoutForAnyThreadCount) {
  const auto truth = grid_positions(8, 8);
  const History h = random_field_history(truth, 3000, 2.0, 14);
  const auto d1 = measured_d1(h);
  const Formation a = formation(d1, truth.size(), all(truth.size()), {}, 1);
  const Formation b = formation(d1, truth.size(), all(truth.size()), {}, 4);
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.neighbours, b.neighbours);
  EXPECT_EQ(a.stress, b.stress);
}

TEST(Formation, IsDeterministicAndRandomInitIsSeeded) {
  const auto truth = ring_positions(20);
  const History h = random_field_history(truth, 1500, 0.3, 13);
  const auto d1 = measured_d1(h);
  const Formation a = formation(d1, 20, all(20));
  const Formation b = formation(d1, 20, all(20));
  EXPECT_EQ(a.positions, b.positions);
  FormationOptions random;
  random.init = FormationInit::random;
  random.seed = 4;
  const Formation c = formation(d1, 20, all(20), random);
  EXPECT_EQ(c.positions, formation(d1, 20, all(20), random).positions);
  random.seed = 5;
  EXPECT_NE(c.initial, formation(d1, 20, all(20), random).initial);
}

TEST(Formation, DegenerateGroups) {
  // One sensor: the origin. Identical sensors: evenly on a circle of diameter 1, stress 0.
  const Formation one = formation({0.0}, 1, {0});
  EXPECT_EQ(one.positions, (std::vector<Point>{{0.0, 0.0}}));
  const Formation same = formation(std::vector<double>(16, 0.0), 4, all(4));
  ASSERT_EQ(same.positions.size(), 4u);
  EXPECT_NEAR(largest_distance(same.positions), 1.0, 1e-12);
  EXPECT_EQ(same.stress, 0.0);
  // Two identical sensors among others stay together and nothing is NaN.
  auto points = ring_positions(12);
  points.push_back(points[0]);
  const Formation twins = formation(euclidean_matrix(points), 13, all(13));
  for (const Point& p : twins.positions) EXPECT_TRUE(std::isfinite(p[0]) && std::isfinite(p[1]));
  EXPECT_LT(std::hypot(twins.positions[0][0] - twins.positions[12][0],
                       twins.positions[0][1] - twins.positions[12][1]),
            0.02);
}

TEST(Formation, BadOptionsAreInputErrors) {
  FormationOptions o;
  EXPECT_EQ(test::input_error_of([&] { parse_option(OptionField{"init"}, "spiral", o.init); }),
            "init 'spiral' is not one of: geodesic, random");
  EXPECT_EQ(test::input_error_of([&] {
              formation({0, 1, 1, 0}, 2, {0, 2});
            }),
            "formation: sensor 2 is not below 2");
}

}  // namespace
}  // namespace critter
