#include "critter/formation.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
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
  EXPECT_TRUE(a == b);
}

// Each candidate layout depends on its index alone: made one by one in reverse order (as the
// ranks of mpirun make them, each its share), they give the formation of the threads. Counted:
// both the candidates and the re-layout of step 4 go through the hook.
TEST(Formation, CandidatesMadeInAnyOrderGiveTheSameFormation) {
  for (const auto& truth : {grid_positions(8, 8), arc_positions(40, 180.0)}) {
    const History h = random_field_history(truth, 3000, 2.0, 14);
    const auto d1 = measured_d1(h);
    std::size_t calls = 0, made = 0;
    const detail::CandidateLayouts backwards =
        [&](std::size_t count, const std::function<Formation(std::size_t)>& one) {
          ++calls;
          std::vector<Formation> trials(count);
          for (std::size_t c = count; c-- > 0;) {
            trials[c] = one(c);
            ++made;
          }
          return trials;
        };
    const Formation a = formation(d1, truth.size(), all(truth.size()), {}, 2);
    const Formation b = detail::formation(d1, truth.size(), all(truth.size()), {}, backwards);
    EXPECT_TRUE(a == b);
    EXPECT_EQ(calls, 2u);
    EXPECT_GE(made, 7u);
  }
}

// A group above screen_above chooses its graph on landmark layouts and lays out only that one
// in full. On a grid, an arc and a ring with gaps the screened choice is the full choice, so the
// formations are equal in every bit. On a scattered disc of 150 the choices differ: no layout
// keeps every sensor's two nearest, and the full layouts of the 4- and 12-neighbour graphs fit
// about equally (normalized stress 0.0116 and 0.0120), so least stress takes 4, which fits the
// truth worse (Procrustes disparity 0.14); the landmark layouts rank 12 first (0.02).
TEST(Formation, ScreenedCandidatesChooseAsTheFullLayoutsDo) {
  std::vector<Point> gapped;
  const auto ring = ring_positions(48);
  for (std::size_t k = 0; k < ring.size(); ++k) {
    if (k % 12 != 5) gapped.push_back(ring[k]);
  }
  const std::vector<std::vector<Point>> arrays = {grid_positions(16, 16), arc_positions(200, 180.0),
                                                  gapped};
  const std::vector<double> lengths = {2.0, 0.05, 0.3};
  FormationOptions screen;
  screen.screen_above = 0;
  for (std::size_t a = 0; a < arrays.size(); ++a) {
    const auto& truth = arrays[a];
    const std::size_t m = truth.size();
    const auto d1 = measured_d1(random_field_history(truth, 3000, lengths[a], 31));
    std::vector<std::size_t> made;  // layouts asked for, call by call
    const detail::CandidateLayouts counted = [&](std::size_t count,
                                                 const std::function<Formation(std::size_t)>& one) {
      made.push_back(count);
      return detail::layouts_on_threads(2)(count, one);
    };
    const Formation full = formation(d1, m, all(m), {}, 2);
    const Formation screened = detail::formation(d1, m, all(m), screen, counted, 2);
    EXPECT_TRUE(full == screened) << "array " << a << ": full " << full.neighbours << " "
                                  << full.graph << ", screened " << screened.neighbours << " "
                                  << screened.graph;
    // The screened candidates, then the chosen graph with both lengths at once, then (for a
    // chain, which keeps every sensor's two nearest) the smaller graphs with d1's lengths.
    ASSERT_GE(made.size(), 2u) << "array " << a;
    EXPECT_GE(made[0], 7u) << "array " << a;
    EXPECT_EQ(made[1], 2u) << "array " << a;
    EXPECT_LE(made.size(), a == 0 ? 2u : 3u) << "array " << a;
    // And the same for any thread count.
    EXPECT_TRUE(formation(d1, m, all(m), screen, 1) == screened) << "array " << a;
  }
  Rng rng(5, 0);
  std::vector<Point> disc;
  while (disc.size() < 150) {
    const double x = rng.uniform(-0.5, 0.5), y = rng.uniform(-0.5, 0.5);
    if (x * x + y * y <= 0.25) disc.push_back({x, y});
  }
  const auto d1 = measured_d1(random_field_history(disc, 3000, 0.2, 31));
  const Formation full = formation(d1, disc.size(), all(disc.size()));
  const Formation screened = formation(d1, disc.size(), all(disc.size()), screen);
  EXPECT_EQ(full.neighbours, 4u);
  EXPECT_EQ(screened.neighbours, 12u);
  EXPECT_GT(procrustes_disparity(full.positions, disc), 0.1);
  EXPECT_LT(procrustes_disparity(screened.positions, disc), 0.05);
}

// Landmark layouts are chosen without regard to the sensors' order: the screened formation of
// the sensors in another order is the same layout in that order.
TEST(Formation, ScreenedFormationFollowsTheSensorsOrder) {
  const auto truth = grid_positions(12, 12);
  const std::size_t m = truth.size();
  const auto d1 = measured_d1(random_field_history(truth, 3000, 2.0, 32));
  std::vector<std::size_t> order(m);
  std::iota(order.begin(), order.end(), std::size_t{0});
  Rng rng(9, 0);
  for (std::size_t i = m; i-- > 1;) {
    std::swap(
        order[i],
        order[static_cast<std::size_t>(rng.uniform() * static_cast<double>(i + 1)) % (i + 1)]);
  }
  std::vector<double> shuffled(m * m);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < m; ++j) shuffled[i * m + j] = d1[order[i] * m + order[j]];
  }
  FormationOptions screen;
  screen.screen_above = 0;
  const Formation a = formation(d1, m, all(m), screen);
  const Formation b = formation(shuffled, m, all(m), screen);
  EXPECT_EQ(a.neighbours, b.neighbours);
  EXPECT_EQ(a.graph, b.graph);
  EXPECT_NEAR(a.stress, b.stress, 1e-9);
  std::vector<Point> back(m);
  for (std::size_t i = 0; i < m; ++i) back[order[i]] = b.positions[i];
  EXPECT_LT(procrustes_disparity(back, a.positions), 1e-9);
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

// Whether points lie about their centroid in index order (either way round), gaps allowed.
bool in_cyclic_order(const std::vector<Point>& positions) {
  const std::size_t m = positions.size();
  double cx = 0.0, cy = 0.0;
  for (const Point& p : positions) {
    cx += p[0] / static_cast<double>(m);
    cy += p[1] / static_cast<double>(m);
  }
  std::vector<std::pair<double, std::size_t>> by_angle;
  for (std::size_t k = 0; k < m; ++k) {
    by_angle.emplace_back(std::atan2(positions[k][1] - cy, positions[k][0] - cx), k);
  }
  std::sort(by_angle.begin(), by_angle.end());
  std::size_t steps_of_one = 0;
  for (std::size_t t = 0; t < m; ++t) {
    const std::size_t a = by_angle[t].second, b = by_angle[(t + 1) % m].second;
    steps_of_one += (a + 1) % m == b || (b + 1) % m == a ? 1 : 0;
  }
  return steps_of_one == m;
}

TEST(Formation, LocalScalingMeasuresEachPairInItsSensorsSpacing) {
  // Four sensors on a line at 0, 1, 3 and 7: their second nearest are 3, 2, 3 and 6 away, so
  // pair (i, j) becomes d / sqrt(scale_i scale_j), then all over the largest, (1, 7): 6/sqrt(12).
  const std::vector<double> x = {0, 1, 3, 7};
  std::vector<double> d(16);
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t j = 0; j < 4; ++j) d[i * 4 + j] = std::abs(x[i] - x[j]);
  }
  const std::vector<double> scale = {3, 2, 3, 6};
  const double largest = 6.0 / std::sqrt(12.0);
  const auto scaled = locally_scaled(d, 4);
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t j = 0; j < 4; ++j) {
      EXPECT_NEAR(scaled[i * 4 + j], d[i * 4 + j] / std::sqrt(scale[i] * scale[j]) / largest, 1e-12)
          << i << ", " << j;
    }
  }
  // Three identical sensors and a fourth: the identical ones take their smallest positive
  // distance as their scale, and nothing is NaN.
  const std::vector<double> same = {0, 0, 0, 2, 0, 0, 0, 2, 0, 0, 0, 2, 2, 2, 2, 0};
  for (double v : locally_scaled(same, 4)) EXPECT_TRUE(std::isfinite(v));
  EXPECT_NEAR(locally_scaled(same, 4)[3], 1.0, 1e-12);
  // Fewer than three sensors: unchanged.
  EXPECT_EQ(locally_scaled({0, 5, 5, 0}, 2), (std::vector<double>{0, 5, 5, 0}));
}

TEST(Formation, KeptNearestCountsTheSensorsWhoseTwoNearestStay) {
  // A ring of 8 laid out as it is keeps all; with sensors 0 and 4 swapped, 0 and 4 lose both
  // their neighbours and 1, 3, 5, 7 one each: only 2 and 6 keep theirs.
  const auto ring = ring_positions(8);
  const auto d = euclidean_matrix(ring);
  EXPECT_EQ(kept_nearest(ring, d), 8u);
  auto swapped = ring;
  std::swap(swapped[0], swapped[4]);
  EXPECT_EQ(kept_nearest(swapped, d), 2u);
  EXPECT_EQ(kept_nearest({Point{0, 0}, Point{1, 0}}, {0, 1, 1, 0}), 2u);
}

TEST(Formation, ARingWithGapsIsLaidOutInItsOrder) {
  // A ring of 24 sensors over a field with a correlation length of 0.3, with sensors 5, 11, 12
  // and 19 missing: over five fields the 20 left keep their cyclic order. Laid out over the
  // ring of their tour where the chosen layout did not follow it (seeds 21, 22, 24), Spearman
  // against the true distances is 0.975-0.992, against 0.958-0.963 before (ring false), at the
  // cost of up to 3 sensors beside the gaps whose two nearest by the scaled distances are both
  // on their own side. With d1 as it is (local_scale false) two of the five break the ring at
  // its double gap into a line (Spearman 0.796).
  const auto full = ring_positions(24);
  std::vector<Point> truth;
  for (std::size_t k = 0; k < 24; ++k) {
    if (k != 5 && k != 11 && k != 12 && k != 19) truth.push_back(full[k]);
  }
  const std::size_t m = truth.size();
  FormationOptions plain, no_ring;
  plain.local_scale = false;
  no_ring.ring = false;
  std::size_t broken_before = 0, tours = 0;
  for (std::uint64_t seed = 21; seed <= 25; ++seed) {
    const auto d1 = measured_d1(random_field_history(truth, 3000, 0.3, seed));
    const Formation f = formation(d1, m, all(m));
    const Formation chain_rule = formation(d1, m, all(m), no_ring);
    EXPECT_TRUE(chain_rule.graph == "d1" || chain_rule.graph == "scaled") << chain_rule.graph;
    EXPECT_GE(chain_rule.kept_nearest, m - 1) << "seed " << seed;
    const double rho = spearman(pairwise_distances(f.positions), pairwise_distances(truth));
    const double rho_before =
        spearman(pairwise_distances(chain_rule.positions), pairwise_distances(truth));
    EXPECT_TRUE(in_cyclic_order(f.positions)) << "seed " << seed;
    EXPECT_GE(rho, 0.96) << "seed " << seed;
    if (f.graph == "tour") {
      ++tours;
      EXPECT_EQ(f.neighbours, 2u);
      EXPECT_GE(f.kept_nearest, m - 3) << "seed " << seed;
      EXPECT_GT(rho, rho_before + 0.01) << "seed " << seed;
    } else {
      EXPECT_EQ(f, chain_rule) << "seed " << seed;
    }
    const Formation before = formation(d1, m, all(m), plain);
    EXPECT_EQ(before.graph, "d1");
    broken_before += in_cyclic_order(before.positions) ? 0 : 1;
  }
  EXPECT_EQ(tours, 3u);
  EXPECT_GE(broken_before, 1u);
}

// The k-nearest-neighbour graph and its geodesics the plain way: each sensor's k nearest by a
// stable sort of its row (ties to the lower index), and Floyd-Warshall.
std::vector<double> naive_geodesics(const std::vector<double>& d, std::size_t m, std::size_t k) {
  const double infinity = std::numeric_limits<double>::infinity();
  std::vector<double> g(m * m, infinity);
  for (std::size_t i = 0; i < m; ++i) {
    g[i * m + i] = 0.0;
    std::vector<std::size_t> order(m);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return d[i * m + a] < d[i * m + b]; });
    std::size_t taken = 0;
    for (std::size_t j : order) {
      if (taken == k) break;
      if (j == i) continue;
      g[i * m + j] = g[j * m + i] = d[i * m + j];
      ++taken;
    }
  }
  for (std::size_t via = 0; via < m; ++via) {
    for (std::size_t i = 0; i < m; ++i) {
      for (std::size_t j = 0; j < m; ++j) {
        g[i * m + j] = std::min(g[i * m + j], g[i * m + via] + g[via * m + j]);
      }
    }
  }
  return g;
}

TEST(Formation, GeodesicsAreThoseOfTheNearestNeighbourGraph) {
  // Whole-number distances from 1 to 6, so sums are exact and most rows have ties: the graph
  // must take the lower index among equally near sensors, and the lengths must be the least sums.
  Rng rng(5, 1);
  for (std::size_t m : {2u, 7u, 40u, 90u}) {
    std::vector<double> d(m * m, 0.0);
    for (std::size_t i = 0; i < m; ++i) {
      for (std::size_t j = i + 1; j < m; ++j) {
        d[i * m + j] = d[j * m + i] = 1.0 + std::floor(6.0 * rng.uniform());
      }
    }
    for (std::size_t k : {1u, 2u, 3u, 6u}) {
      EXPECT_EQ(geodesic_distances(d, m, k), naive_geodesics(d, m, k)) << m << " sensors, k " << k;
    }
  }
  // Two clusters far apart: with one neighbour each, nothing joins them.
  const std::size_t m = 6;
  std::vector<double> d(m * m, 0.0);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      if (i != j) d[i * m + j] = (i < 3) == (j < 3) ? 1.0 + static_cast<double>(i + j) : 100.0;
    }
  }
  const std::vector<double> g = geodesic_distances(d, m, 1);
  EXPECT_EQ(g, naive_geodesics(d, m, 1));
  EXPECT_TRUE(std::isinf(g[0 * m + 5]));
  EXPECT_EQ(g[0 * m + 2], 3.0);  // 0's nearest is 1 (length 2), 2's nearest is 0 (length 3)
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
