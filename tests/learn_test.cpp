#include "critter/learn.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "critter/critter_world.hpp"
#include "critter/model_io.hpp"
#include "critter/motion.hpp"
#include "critter/simulate.hpp"
#include "learn/ceilings.hpp"
#include "learn/progress.hpp"
#include "report/scoring.hpp"
#include "test_util.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

using test::TempDir;

// A critter-world history in memory: the paper's random wander.
History critter_history(std::size_t steps, std::uint64_t seed) {
  CritterWorld world;
  SimulateOptions o;
  o.steps = steps;
  o.seed = seed;
  return simulate(world, o);
}

std::vector<std::size_t> sonars() {
  std::vector<std::size_t> out(16);
  std::iota(out.begin(), out.end(), std::size_t{1});
  return out;
}

// The fraction of sonars whose two nearest sonars in the formation are their ring neighbours
// (other sensors of the formation left out).
double ring_score(const Formation& f) {
  std::vector<Point> truth, laid;
  for (std::size_t k = 0; k < f.sensors.size(); ++k) {
    const std::size_t s = f.sensors[k];
    if (s < 1 || s > 16) continue;
    const double a = -2.0 * 3.141592653589793 * static_cast<double>(s - 1) / 16.0;
    truth.push_back({std::cos(a), std::sin(a)});
    laid.push_back(f.positions[k]);
  }
  return neighbour_score(laid, truth, 2);
}

TEST(Learn, CritterSonarsFormOneRingOverFiveSeeds) {
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Model model = learn(critter_history(20000, seed));
    ASSERT_EQ(model.sensoria.size(), 1u) << "seed " << seed;
    EXPECT_EQ(model.sensoria[0].formation.sensors, sonars()) << "seed " << seed;
    EXPECT_EQ(ring_score(model.sensoria[0].formation), 1.0) << "seed " << seed;
    // Every other component is a group of its own.
    EXPECT_EQ(model.groups.size(), 6u) << "seed " << seed;
  }
}

// A robot's senses in units of their own: one sense outside [-1, 1] makes every sense scaled
// by its fences (docs/method.md, "Scaling senses"), which stretches the smell over [-1, 1] and
// brings it near y; their merges, and x's, fall inside the sonars' stable interval. Before
// 2026-12-23 each such merge ended that interval, and the one group of all was taken on 8 of 10
// seeds at 5 000 steps (and 4 of 10 at 2 000, 4 of 5 at 20 000).
TEST(Learn, SensesInUnitsOfTheirOwnKeepTheSonarRing) {
  struct Units {
    const char* what;
    std::vector<std::size_t> columns;
    double factor;
  };
  const std::vector<Units> units = {{"y times 7", {19}, 7.0},
                                    {"the compass in degrees", {20}, 180.0},
                                    {"sonars in decimetres", sonars(), 10.0},
                                    {"x and y times 50", {18, 19}, 50.0}};
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const History raw = critter_history(5000, seed);
    for (const Units& u : units) {
      History h = raw;
      const std::size_t ns = h.header.sense_count();
      for (std::size_t t = 0; t < h.steps; ++t) {
        for (std::size_t c : u.columns) h.senses[t * ns + c] *= u.factor;
      }
      const Model model = learn(h);
      ASSERT_EQ(model.sensoria.size(), 1u) << u.what << ", seed " << seed;
      EXPECT_EQ(model.normalization.at(1).kind, ScalingKind::robust) << u.what;
      EXPECT_EQ(model.sensoria[0].formation.sensors, sonars()) << u.what << ", seed " << seed;
      EXPECT_EQ(ring_score(model.sensoria[0].formation), 1.0) << u.what << ", seed " << seed;
    }
  }
}

TEST(Learn, FewestStepsForTheRingHoldForFiveSeeds) {
  // 1500 steps is the fewest (of 700, 1000, 1500, 2000) at which all five seeds give the ring.
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Model model = learn(critter_history(1500, seed));
    ASSERT_EQ(model.sensoria.size(), 1u) << "seed " << seed;
    EXPECT_EQ(model.sensoria[0].formation.sensors, sonars()) << "seed " << seed;
    EXPECT_EQ(ring_score(model.sensoria[0].formation), 1.0) << "seed " << seed;
  }
}

// A tank-drive history ((left, right) track speeds) in memory.
History tank_history(std::size_t steps, std::uint64_t seed) {
  CritterWorldOptions w;
  w.motor = Motor::tank;
  CritterWorld world(w);
  SimulateOptions o;
  o.steps = steps;
  o.seed = seed;
  return simulate(world, o);
}

TEST(Learn, TheTanksSonarRingIsExactOverFiveSeeds) {
  // Driving back and forth, the tank's front and back sonars change most, so that d1 puts side
  // sonars two apart (0.24) nearer than front sonars one apart (0.27). Scaled by each sonar's
  // own spacing, every sonar's two nearest are its ring neighbours on 5 seeds of 5; with d1 as
  // it is (local_scale false, the formation before) on none (measured 0.75 to 0.94).
  // The group is the 16 sonars on 4 seeds of 5; on seed 1 the smell joins it (at d = 0.546,
  // the sonars' last link being 0.363; docs/method.md, "Threshold"), and the sonars among
  // themselves are still the ring.
  std::size_t exact_before = 0, exact_groups = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const History h = tank_history(20000, seed);
    const Model model = learn(h);
    ASSERT_EQ(model.sensoria.size(), 1u) << "seed " << seed;
    const Formation& f = model.sensoria[0].formation;
    std::vector<std::size_t> with_smell = sonars();
    with_smell.push_back(17);
    EXPECT_TRUE(f.sensors == sonars() || f.sensors == with_smell) << "seed " << seed;
    exact_groups += f.sensors == sonars() ? 1 : 0;
    EXPECT_EQ(ring_score(f), 1.0) << "seed " << seed;
    EXPECT_GE(f.kept_nearest, 16u) << "seed " << seed;
    LearnOptions plain;
    plain.formation.local_scale = false;
    const Model before = learn(h, plain);
    EXPECT_EQ(before.sensoria.at(0).formation.graph, "d1");
    exact_before += ring_score(before.sensoria.at(0).formation) == 1.0 ? 1 : 0;
  }
  EXPECT_GE(exact_groups, 4u);
  EXPECT_EQ(exact_before, 0u);
}

// Whether the sensors of a formation lie about its centroid in the cyclic order `ring` (either
// way round): a ring, gaps allowed.
bool in_ring_order(const Formation& f, const std::vector<std::size_t>& ring) {
  double cx = 0.0, cy = 0.0;
  for (const Point& p : f.positions) {
    cx += p[0] / static_cast<double>(f.positions.size());
    cy += p[1] / static_cast<double>(f.positions.size());
  }
  std::vector<std::pair<double, std::size_t>> by_angle;
  for (std::size_t k = 0; k < f.sensors.size(); ++k) {
    by_angle.emplace_back(std::atan2(f.positions[k][1] - cy, f.positions[k][0] - cx), f.sensors[k]);
  }
  std::sort(by_angle.begin(), by_angle.end());
  const std::size_t n = ring.size();
  if (by_angle.size() != n) return false;
  const std::size_t start = static_cast<std::size_t>(
      std::find(ring.begin(), ring.end(), by_angle[0].second) - ring.begin());
  bool forward = start < n, backward = start < n;
  for (std::size_t t = 0; t < n && start < n; ++t) {
    forward = forward && by_angle[t].second == ring[(start + t) % n];
    backward = backward && by_angle[t].second == ring[(start + n - t) % n];
  }
  return forward || backward;
}

TEST(Learn, ThreeDeadSonarsLeaveARingWithGaps) {
  // Sonars 4, 9 and 13 (senses 5, 10, 14) read one value throughout. The 13 live sonars are one
  // group, laid out in their order around the ring with the gaps where the dead ones were
  // (Spearman of layout distance against true angle measured 0.959 to 0.965). With d1 as it is
  // (local_scale false) seeds 1 and 2 fold the ring (Spearman 0.75).
  const std::vector<std::size_t> dead = {5, 10, 14};
  std::vector<std::size_t> live;
  for (std::size_t s : sonars()) {
    if (std::find(dead.begin(), dead.end(), s) == dead.end()) live.push_back(s);
  }
  std::size_t folded_before = 0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    History h = critter_history(20000, seed);
    const std::size_t n = h.header.sense_count();
    for (std::size_t t = 0; t < h.steps; ++t) {
      for (std::size_t s : dead) h.senses[t * n + s] = h.senses[s];
    }
    const Model model = learn(h);
    ASSERT_EQ(model.sensoria.size(), 1u) << "seed " << seed;
    const Formation& f = model.sensoria[0].formation;
    EXPECT_EQ(f.sensors, live) << "seed " << seed;
    EXPECT_TRUE(in_ring_order(f, live)) << "seed " << seed;
    std::vector<Point> truth;
    for (std::size_t s : f.sensors) {
      const double a = -2.0 * 3.141592653589793 * static_cast<double>(s - 1) / 16.0;
      truth.push_back({std::cos(a), std::sin(a)});
    }
    EXPECT_GE(spearman(pairwise_distances(f.positions), pairwise_distances(truth)), 0.9)
        << "seed " << seed;
    LearnOptions plain;
    plain.formation.local_scale = false;
    folded_before += in_ring_order(learn(h, plain).sensoria.at(0).formation, live) ? 0 : 1;
  }
  EXPECT_GE(folded_before, 1u);
}

TEST(Learn, DeadSonarsAnywhereLeaveARingWithGaps) {
  // Dead sonars (reading one value throughout) where the choice by kept two-nearest broke the
  // ring open into a line or pulled its gaps shut (Spearman against the true angles 0.70 to
  // 0.89, ring false): 8 of the 22 misses among 40 sets of three drawn at random, a double gap
  // beside a single one, and four gaps. Laid out over the ring of d1's tour, each comes out
  // at 0.9 or more.
  const std::vector<std::vector<std::size_t>> sets = {
      {1, 8, 14}, {0, 1, 6}, {1, 7, 8}, {0, 13, 15}, {0, 3, 12},
      {1, 8, 13}, {1, 4, 8}, {0, 5, 8}, {0, 8, 15},  {0, 4, 8, 12}};
  const History intact = critter_history(20000, 1);
  const std::size_t n = intact.header.sense_count();
  LearnOptions no_ring;
  no_ring.formation.ring = false;
  for (const auto& dead : sets) {
    History h = intact;
    std::vector<std::size_t> live;
    for (std::size_t k = 0; k < 16; ++k) {
      if (std::find(dead.begin(), dead.end(), k) == dead.end()) live.push_back(k + 1);
    }
    for (std::size_t t = 0; t < h.steps; ++t) {
      for (std::size_t k : dead) h.senses[t * n + k + 1] = 1.0;
    }
    const auto rho = [&](const Model& model) {
      const Formation& f = model.sensoria.at(0).formation;
      EXPECT_EQ(f.sensors, live) << fmt::format("{}", fmt::join(dead, " "));
      std::vector<Point> truth;
      for (std::size_t s : f.sensors) {
        const double a = -2.0 * 3.141592653589793 * static_cast<double>(s - 1) / 16.0;
        truth.push_back({std::cos(a), std::sin(a)});
      }
      return spearman(pairwise_distances(f.positions), pairwise_distances(truth));
    };
    const Model model = learn(h);
    ASSERT_EQ(model.sensoria.size(), 1u);
    EXPECT_EQ(model.sensoria[0].formation.graph, "tour");
    EXPECT_GE(rho(model), 0.9) << fmt::format("dead {}", fmt::join(dead, " "));
    EXPECT_LT(rho(learn(h, no_ring)), 0.9) << fmt::format("dead {}", fmt::join(dead, " "));
  }
}

// PC1 and PC2 of the sonar sensorium against the ideal rotation and translation fields.
struct ActionScores {
  double rotation = 0, translation = 0;
};
ActionScores scores(const Model& model) {
  const auto& s = model.sensoria.at(0);
  const MotionDetectors detectors(s.formation, model.options.motion, s.motion_levels);
  const auto& c = s.action_space->components;
  return {rotation_cosine(detectors, s.formation, c.at(0).field),
          translation_cosine(detectors, c.at(1).field)};
}

TEST(Learn, CritterActionSpaceIsThePapersOverFiveSeeds) {
  // 15 000 steps is the fewest (of 5 000, 10 000, 15 000, 20 000) at which all five seeds give
  // the paper's three primitives.
  const double turn = 10.0 / 11.0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Model model = learn(critter_history(15000, seed));
    ASSERT_EQ(model.sensoria.size(), 1u);
    const ActionSpace& space = *model.sensoria[0].action_space;
    // A turn moves the sonar ring by at most one sonar: the paper's detectors alone.
    EXPECT_EQ(model.sensoria[0].motion_levels, 1u) << "seed " << seed;
    const ActionScores score = scores(model);
    EXPECT_GE(score.rotation, 0.9) << "seed " << seed;
    EXPECT_GE(score.translation, 0.8) << "seed " << seed;
    EXPECT_EQ(space.dof, 2u) << "seed " << seed;
    // PC1: pure turns both ways, (+-0.91, -0.91); PC2: pure advance (0, 0.91).
    std::vector<std::vector<double>> pc1, pc2;
    for (const Primitive& p : space.primitives) (p.component == 0 ? pc1 : pc2).push_back(p.action);
    std::sort(pc1.begin(), pc1.end());
    EXPECT_EQ(pc1, (std::vector<std::vector<double>>{{-turn, -turn}, {turn, -turn}}))
        << "seed " << seed;
    EXPECT_EQ(pc2, (std::vector<std::vector<double>>{{0.0, turn}})) << "seed " << seed;
  }
}

// The primitives of each of PC1 and PC2, sorted.
std::pair<std::vector<std::vector<double>>, std::vector<std::vector<double>>> primitives_of(
    const ActionSpace& space) {
  std::vector<std::vector<double>> pc1, pc2;
  for (const Primitive& p : space.primitives) {
    if (p.component == 0) pc1.push_back(p.action);
    if (p.component == 1) pc2.push_back(p.action);
  }
  std::sort(pc1.begin(), pc1.end());
  std::sort(pc2.begin(), pc2.end());
  return {pc1, pc2};
}

TEST(Learn, CritterPrimitivesAtFewStepsOverFifteenSeeds) {
  // At 3 500 steps the paper's 121 boxes get 29 steps each, and their shares are noisy enough
  // that the purest of the strongest is a coin toss among boxes equally pure within noise;
  // taking each of them as a reference gave the paper's primitives on all 15 seeds (with the
  // purest alone as the reference, 13 of 15: seeds 6 and 14 miss). The learner now takes 9
  // boxes per component there (43 steps each), and the primitives are the same motions at the
  // ends of that grid: the full turns, (+-8/9, a) with a <= 0 (the critter does not move for an
  // advance of at most 0, so every such a is the same action to it; which one the learner
  // names is noise, and since the ring is laid out over 2 neighbours seeds 3 and 8 name
  // -4/9 and -2/3 where they named -8/9), and the full travel (0, 8/9).
  const double e = 8.0 / 9.0;
  for (std::uint64_t seed = 1; seed <= 15; ++seed) {
    const Model model = learn(critter_history(3500, seed));
    ASSERT_EQ(model.boxes_per_component, 9u) << "seed " << seed;
    ASSERT_EQ(model.sensoria.size(), 1u) << "seed " << seed;
    const auto [pc1, pc2] = primitives_of(*model.sensoria[0].action_space);
    ASSERT_EQ(pc1.size(), 2u) << "seed " << seed;
    EXPECT_EQ(pc1[0][0], -e) << "seed " << seed;
    EXPECT_EQ(pc1[1][0], e) << "seed " << seed;
    EXPECT_LE(pc1[0][1], 0.0) << "seed " << seed;
    EXPECT_LE(pc1[1][1], 0.0) << "seed " << seed;
    EXPECT_EQ(pc2, (std::vector<std::vector<double>>{{0.0, e}})) << "seed " << seed;
  }
}

TEST(Learn, CritterTravelAtTwoThousandStepsOnTheSeedsCountAloneMissed) {
  // Of seeds 1 to 60 at 2 000 steps, the SVD's rows weighted by count alone gave these four a
  // PC2 less than 0.8 from the ideal translation field (cosines 0.718, 0.793, 0.796, 0.770).
  // The fast turns' boxes scatter most (seed 9: spread 0.23 to 0.30 per value, against 0.06 to
  // 0.09 for the boxes that stand still and 0.22 for the full travel), and weighted by count
  // alone their noise pulls PC2 off the travel.
  // Weighted by count over spread (the default), measured 0.805, 0.890, 0.849, 0.878, and the
  // full travel (0, 6/7) is PC2's primitive.
  const double e = 6.0 / 7.0;
  for (const std::uint64_t seed : {9u, 32u, 44u, 51u}) {
    const History h = critter_history(2000, seed);
    const Model model = learn(h);
    ASSERT_EQ(model.boxes_per_component, 7u) << "seed " << seed;
    LearnOptions count;
    count.action.weighting = BoxWeighting::count;
    const double by_count = scores(learn(h, count)).translation;
    const double by_spread = scores(model).translation;
    EXPECT_GE(by_spread, 0.8) << "seed " << seed;
    EXPECT_GT(by_spread, by_count + 0.04) << "seed " << seed;
    const auto [pc1, pc2] = primitives_of(*model.sensoria.at(0).action_space);
    EXPECT_EQ(pc2, (std::vector<std::vector<double>>{{0.0, e}})) << "seed " << seed;
  }
}

TEST(Learn, TheTanksPrimitivesAreItsFullSpeedTurnsAndTravelsOverFiveSeeds) {
  // PC1: the turns in place (-+0.91, +-0.91); PC2: forward and backward travel (+-0.91, +-0.91),
  // although the travels at full speed turn a little (they meet walls more) and the travels
  // beside them, (0.91, 0.73) or (-0.73, -0.91), turn as little the other way.
  const double e = 10.0 / 11.0;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const Model model = learn(tank_history(20000, seed));
    ASSERT_EQ(model.sensoria.size(), 1u) << "seed " << seed;
    const auto [pc1, pc2] = primitives_of(*model.sensoria[0].action_space);
    EXPECT_EQ(pc1, (std::vector<std::vector<double>>{{-e, e}, {e, -e}})) << "seed " << seed;
    EXPECT_EQ(pc2, (std::vector<std::vector<double>>{{-e, -e}, {e, e}})) << "seed " << seed;
  }
}

TEST(Learn, AveragedSpatialGradientKeepsTranslationOutOfTheRadialField) {
  // With E_x from the current frame only, turning adds a radial field that mixes into PC2.
  // Measured (PC2's cosine with the ideal translation field, averaged against current), seeds
  // 1-3: 0.979 against 0.945, 0.959 against 0.901, 0.985 against 0.958. With the SVD's rows
  // weighted by count alone, before count_over_spread, the gaps were 0.08 to 0.13 (0.969
  // against 0.865, 0.944 against 0.810, 0.980 against 0.894): weighting the boxes whose steps
  // scatter least more also keeps much of the radial field out.
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const History h = critter_history(15000, seed);
    LearnOptions current;
    current.motion.spatial_gradient = SpatialGradient::current;
    const double averaged = scores(learn(h)).translation;
    const double paper = scores(learn(h, current)).translation;
    EXPECT_GT(averaged, paper + 0.02) << "seed " << seed << ": " << averaged << " vs " << paper;
  }
}

TEST(Learn, ShuffledColumnsGiveTheSameModelShuffled) {
  const History h = critter_history(5000, 3);
  // perm[k] is the original index of the k-th shuffled column.
  std::vector<std::size_t> perm(21);
  std::iota(perm.begin(), perm.end(), std::size_t{0});
  Rng rng(77);
  for (std::size_t k = 20; k > 0; --k) std::swap(perm[k], perm[rng.next() % (k + 1)]);
  History shuffled = h;
  for (std::size_t t = 0; t < h.steps; ++t) {
    for (std::size_t k = 0; k < 21; ++k) shuffled.senses[t * 21 + k] = h.senses[t * 21 + perm[k]];
  }
  for (std::size_t k = 0; k < 21; ++k) shuffled.header.senses[k] = h.header.senses[perm[k]];
  const Model a = learn(h);
  const Model b = learn(shuffled);
  // The same distances, permuted.
  for (std::size_t i = 0; i < 21; ++i) {
    for (std::size_t j = 0; j < 21; ++j) {
      EXPECT_EQ(b.distances.d[i * 21 + j], a.distances.d[perm[i] * 21 + perm[j]]);
    }
  }
  EXPECT_EQ(a.threshold, b.threshold);
  // The same groups, mapped back to the original indices.
  Groups mapped;
  for (const auto& g : b.groups) {
    std::vector<std::size_t> m;
    for (std::size_t k : g) m.push_back(perm[k]);
    std::sort(m.begin(), m.end());
    mapped.push_back(m);
  }
  std::sort(mapped.begin(), mapped.end());
  Groups original = a.groups;
  std::sort(original.begin(), original.end());
  EXPECT_EQ(mapped, original);
  // The same layout up to a rigid motion: equal distances between the same sensors.
  ASSERT_EQ(a.sensoria.size(), 1u);
  ASSERT_EQ(b.sensoria.size(), 1u);
  const Formation& fa = a.sensoria[0].formation;
  const Formation& fb = b.sensoria[0].formation;
  const auto where = [](const Formation& f, std::size_t sensor) {
    return static_cast<std::size_t>(std::find(f.sensors.begin(), f.sensors.end(), sensor) -
                                    f.sensors.begin());
  };
  for (std::size_t i = 0; i < fb.sensors.size(); ++i) {
    for (std::size_t j = 0; j < fb.sensors.size(); ++j) {
      const Point& p = fb.positions[i];
      const Point& q = fb.positions[j];
      const Point& r = fa.positions[where(fa, perm[fb.sensors[i]])];
      const Point& s = fa.positions[where(fa, perm[fb.sensors[j]])];
      // Floating-point sums in another order: 1e-6 of a layout of size 1.
      EXPECT_NEAR(std::hypot(p[0] - q[0], p[1] - q[1]), std::hypot(r[0] - s[0], r[1] - s[1]), 1e-6);
    }
  }
}

TEST(Learn, StreamingFromAFileEqualsLearningInMemory) {
  TempDir dir;
  const History h = critter_history(3000, 4);
  write_history(dir / "h.csv", h, HistoryFormat::csv);
  const Model streamed = critter::learn(dir / "h.csv", {});
  EXPECT_EQ(model_json(streamed), model_json(learn(h)));
}

// Each pass tells how long it waited for its history: a part of the pass, so no longer than it.
TEST(Learn, EachPassTellsHowLongItWaitedForTheHistory) {
  TempDir dir;
  write_history(dir / "h.csv", critter_history(3000, 4), HistoryFormat::csv);
  const Model model = critter::learn(dir / "h.csv", {});
  const auto& t = model.timings;
  ASSERT_EQ(t.parts.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    // Named, not bound: clang 14 cannot capture a structured binding in a lambda.
    const std::string& stage = std::get<0>(t.parts[k]);
    const std::string& part = std::get<1>(t.parts[k]);
    const double seconds = std::get<2>(t.parts[k]);
    EXPECT_EQ(stage, k == 0 ? "pass 1" : "pass 2");
    EXPECT_EQ(part, "waiting for the history");
    const auto of = std::find_if(t.stages.begin(), t.stages.end(),
                                 [&](const auto& s) { return s.first == stage; });
    ASSERT_NE(of, t.stages.end()) << stage;
    EXPECT_GT(seconds, 0.0) << stage;
    EXPECT_LE(seconds, of->second) << stage;
  }
}

// Progress is told on the calling thread alone (Python checks for Ctrl-C there), though the
// passes read their chunks on any of their threads; it is told for both passes, its steps never
// go back within a pass, and each pass ends with all its steps, told once.
TEST(Learn, ProgressIsToldOnTheCallingThread) {
  TempDir dir;
  write_history(dir / "h.csv", critter_history(60000, 6), HistoryFormat::csv);
  for (std::size_t threads : {2u, 3u}) {
    LearnOptions o;
    o.threads = threads;
    std::vector<std::thread::id> callers;
    std::map<std::string, std::vector<std::size_t>> steps;
    critter::learn(dir / "h.csv", o, [&](std::string_view stage, std::size_t done, std::size_t) {
      callers.push_back(std::this_thread::get_id());
      steps[std::string(stage)].push_back(done);
    });
    ASSERT_FALSE(callers.empty());
    for (const auto& id : callers) EXPECT_EQ(id, std::this_thread::get_id()) << threads;
    ASSERT_EQ(steps.count("pass 1"), 1u);
    ASSERT_EQ(steps.count("pass 2"), 1u);
    for (const auto& [stage, done] : steps) {
      EXPECT_GE(done.size(), 2u) << stage << " " << threads;
      EXPECT_TRUE(std::is_sorted(done.begin(), done.end())) << stage << " " << threads;
      // Told once more at the end of the pass, whichever thread read its last chunk.
      EXPECT_EQ(done.back(), 60000u) << stage << " " << threads;
      EXPECT_EQ(std::count(done.begin(), done.end(), 60000u), 1) << stage << " " << threads;
    }
  }
}

// The passes' progress: a call from another thread is dropped, and the end of a pass is told
// once, unless its steps were the last told.
TEST(Learn, CallerProgressTellsOnlyOnTheCallersThreadAndEndsOnce) {
  std::vector<std::size_t> told;
  detail::CallerProgress report(
      [&](std::string_view, std::size_t done, std::size_t) { told.push_back(done); });
  report("pass 1", 4096, 0);
  std::thread([&] { report("pass 1", 8192, 0); }).join();
  report.end("pass 1", 8192, 0);
  report.end("pass 1", 8192, 0);
  EXPECT_EQ(told, (std::vector<std::size_t>{4096, 8192}));
  report("pass 2", 100, 0);
  report.end("pass 2", 100, 0);
  EXPECT_EQ(told, (std::vector<std::size_t>{4096, 8192, 100}));
  // From another thread, end() tells nothing either.
  std::thread([&] { report.end("pass 2", 200, 0); }).join();
  EXPECT_EQ(told.size(), 3u);
  EXPECT_FALSE(detail::CallerProgress(Progress{}));
}

TEST(Learn, ThreadCountDoesNotChangeTheModel) {
  // 50 000 critter steps make 13 segments of 4 096 steps (detail::segment_steps), so two or three
  // threads add them at once in both passes.
  const History h = critter_history(50000, 5);
  std::string first;
  for (std::size_t threads : {1u, 2u, 3u}) {
    LearnOptions o;
    o.threads = threads;
    const Model model = learn(h, o);
    ASSERT_FALSE(model.sensoria.empty());
    ASSERT_TRUE(model.sensoria[0].action_space.has_value());
    const std::string json = model_json(model);
    if (first.empty()) first = json;
    EXPECT_EQ(json, first) << threads << " threads";
  }
}

// Pass 1 adds the segments of a narrow history side by side on threads. A value out of [-1, 1]
// far into the history makes every raw statistic so far useless (the senses are scaled): the
// segments on other threads drop theirs, and the model is the one of a single thread.
TEST(Learn, AValueOutOfRangeLateInTheHistoryGivesTheSameModelOnAnyThreads) {
  for (std::size_t late : {10u, 20000u, 39999u}) {
    History h = critter_history(40000, 8);
    h.senses[late * h.header.sense_count() + 18] = 3.5;
    std::string first;
    for (std::size_t threads : {1u, 2u, 3u}) {
      LearnOptions o;
      o.threads = threads;
      const Model model = learn(h, o);
      ASSERT_EQ(model.normalization.size(), h.header.sense_count());
      EXPECT_EQ(model.normalization[18].kind, ScalingKind::robust) << late;
      const std::string json = model_json(model);
      if (first.empty()) first = json;
      EXPECT_EQ(json, first) << "value out of range at step " << late << ", " << threads
                             << " threads";
    }
  }
}

TEST(Learn, ModelJsonHasTheContractFields) {
  const Model model = learn(critter_history(2000, 6));
  const nlohmann::json j = nlohmann::json::parse(model_json(model));
  EXPECT_EQ(j["format"], "critter-model");
  EXPECT_EQ(j["version"], 2);
  EXPECT_EQ(j["boxes_per_component"], 7);  // 2 000 steps spread over every box
  EXPECT_EQ(j["senses"].size(), 21u);
  EXPECT_EQ(j["actions"], (nlohmann::json{"a_turn", "a_advance"}));
  EXPECT_EQ(j["steps"], 2000);
  for (const char* key : {"d1", "d2", "d3", "d"}) {
    ASSERT_EQ(j["distance"][key].size(), 21u) << key;
    EXPECT_EQ(j["distance"][key][0].size(), 21u) << key;
  }
  EXPECT_EQ(j["mcrt"].size(), 21u);
  EXPECT_EQ(j["parameters"]["bins"], 100);
  EXPECT_EQ(j["parameters"]["threshold"], "auto");
  EXPECT_EQ(j["parameters"]["min_group"], 10);
  EXPECT_FALSE(j["parameters"].contains("threads"));
  const auto& s = j["sensoria"][0];
  EXPECT_EQ(s["sensors"].size(), s["positions"].size());
  EXPECT_TRUE(s["stress"].is_number());
  // Positions have largest distance 1.
  double largest = 0;
  for (const auto& p : s["positions"]) {
    for (const auto& q : s["positions"]) {
      largest = std::max(largest, std::hypot(p[0].get<double>() - q[0].get<double>(),
                                             p[1].get<double>() - q[1].get<double>()));
    }
  }
  EXPECT_NEAR(largest, 1.0, 1e-9);
  // The action space, as in DESIGN.md.
  const auto& a = s["action_space"];
  EXPECT_EQ(a["boxes_per_component"], 7);
  ASSERT_FALSE(a["amvf"].empty());
  for (const char* key : {"center", "count", "field"}) EXPECT_TRUE(a["amvf"][0].contains(key));
  EXPECT_EQ(a["amvf"][0]["field"].size(), 2 * s["sensors"].size());
  for (const char* key : {"singular_value", "variance_fraction", "field"}) {
    EXPECT_TRUE(a["components"][0].contains(key)) << key;
  }
  for (const char* key : {"component", "action", "sign", "cosine"}) {
    EXPECT_TRUE(a["primitives"][0].contains(key)) << key;
  }
  EXPECT_TRUE(a["dof"].is_number_unsigned());
}

// A history of the given columns (sense-major lists of values), no actions.
History columns(const std::vector<std::vector<double>>& values) {
  History h;
  for (std::size_t c = 0; c < values.size(); ++c)
    h.header.senses.push_back("s_" + std::to_string(c));
  h.steps = values[0].size();
  for (std::size_t t = 0; t < h.steps; ++t) {
    for (const auto& column : values) h.senses.push_back(column[t]);
  }
  return h;
}

void expect_finite(const Model& model) {
  for (const auto* m :
       {&model.distances.d1, &model.distances.d2, &model.distances.d3, &model.distances.d}) {
    for (double v : *m) EXPECT_TRUE(std::isfinite(v));
  }
  for (const auto& s : model.sensoria) {
    for (const Point& p : s.formation.positions) EXPECT_TRUE(std::isfinite(p[0] + p[1]));
    EXPECT_TRUE(std::isfinite(s.formation.stress));
  }
}

TEST(Learn, DegenerateHistoriesGiveAClearOutcome) {
  // A constant sensor, two identical sensors and a sensor with two values, over 50 steps.
  std::vector<double> wave, constant(50, 0.5), two_valued;
  for (int t = 0; t < 50; ++t) {
    wave.push_back(std::sin(0.3 * t));
    two_valued.push_back(t % 3 == 0 ? 1.0 : -1.0);
  }
  LearnOptions small;
  small.grouping.min_group = 2;
  const Model m = learn(columns({wave, wave, constant, two_valued}), small);
  expect_finite(m);
  EXPECT_EQ(m.distances.d[0 * 4 + 1], 0.0);
  // The identical pair is one group, which gets a formation of its two sensors.
  EXPECT_NE(std::find(m.groups.begin(), m.groups.end(), std::vector<std::size_t>{0, 1}),
            m.groups.end());

  // Two steps only.
  const Model two = learn(columns({{0.1, 0.2}, {0.3, -0.1}, {0.5, 0.5}}));
  expect_finite(two);
  EXPECT_EQ(two.steps, 2u);
  EXPECT_TRUE(two.sensoria.empty());

  // No group can reach min_group: no sensorium, and the reason says why.
  const Model none = learn(columns({wave, constant, two_valued}));
  EXPECT_TRUE(none.sensoria.empty());
  EXPECT_NE(none.threshold_reason.find("no threshold gives a group of min_group = 10"),
            std::string::npos)
      << none.threshold_reason;
}

TEST(Learn, GivenThresholdIsUsed) {
  LearnOptions o;
  o.grouping.threshold = 0.0;
  const Model m = learn(critter_history(1000, 1), o);
  EXPECT_EQ(m.threshold, 0.0);
  EXPECT_EQ(m.threshold_reason, "given");
  // Nothing is below 0: every sense that changed is a group of its own. In 1 000 steps the
  // critter never reaches the food, so at-food never changed: it is dead, in no group.
  EXPECT_EQ(m.dead, (std::vector<std::size_t>{0}));
  EXPECT_EQ(m.groups.size() + m.dead.size(), 21u);
  EXPECT_TRUE(m.sensoria.empty());
}

// A sense that never changes is dead: in no group, with an empty mcrt, and it does not change the
// distances among the others (the same bits), nor the threshold.
TEST(Learn, DeadSensesAreInNoGroupAndLeaveTheOthersAlone) {
  Rng rng(8);
  History live, with_dead;
  for (std::size_t c = 0; c < 12; ++c) live.header.senses.push_back("s_" + std::to_string(c));
  with_dead.header.senses = live.header.senses;
  with_dead.header.senses.insert(with_dead.header.senses.begin() + 3, "s_dead_a");
  with_dead.header.senses.push_back("s_dead_b");
  live.steps = with_dead.steps = 3000;
  for (std::size_t t = 0; t < 3000; ++t) {
    // Twelve sensors along a line looking at a smooth pattern that moves.
    std::vector<double> row;
    const double phase = 0.01 * static_cast<double>(t) + 0.3 * rng.uniform();
    for (std::size_t c = 0; c < 12; ++c) {
      row.push_back(std::sin(phase + 0.4 * static_cast<double>(c)));
    }
    live.senses.insert(live.senses.end(), row.begin(), row.end());
    row.insert(row.begin() + 3, 0.5);
    row.push_back(-1.0);
    with_dead.senses.insert(with_dead.senses.end(), row.begin(), row.end());
  }
  const Model a = learn(live);
  const Model b = learn(with_dead);
  EXPECT_TRUE(a.dead.empty());
  EXPECT_EQ(b.dead, (std::vector<std::size_t>{3, 13}));
  EXPECT_TRUE(b.mcrt[3].empty());
  EXPECT_TRUE(b.mcrt[13].empty());
  ASSERT_EQ(a.groups.size(), 1u);
  ASSERT_EQ(b.groups.size(), 1u);
  EXPECT_EQ(b.groups[0].size(), 12u);
  EXPECT_EQ(std::count(b.groups[0].begin(), b.groups[0].end(), 3u), 0);
  EXPECT_EQ(a.threshold, b.threshold);
  // The live distances are the same bits with or without the dead senses.
  const auto at = [](std::size_t k) { return k < 3 ? k : k + 1; };
  for (std::size_t i = 0; i < 12; ++i) {
    for (std::size_t j = 0; j < 12; ++j) {
      EXPECT_EQ(a.distances.d[i * 12 + j], b.distances.d[at(i) * 14 + at(j)]) << i << " " << j;
    }
  }
  const auto json = nlohmann::json::parse(model_json(b));
  EXPECT_EQ(json["dead"], nlohmann::json::array({3, 13}));
  EXPECT_EQ(json["normalization"].size(), 14u);
  EXPECT_EQ(json["normalization"][3]["kind"], "none");
}

TEST(Learn, WritesModelAndFiguresOrNothing) {
  TempDir dir;
  write_history(dir / "h.csv", critter_history(2000, 2), HistoryFormat::csv);
  save_model(learn(dir / "h.csv"), dir / "out");
  for (const char* name :
       {"model.json", "distance.svg", "sweep.svg", "formation_0.svg", "amvf_0.svg",
        "components_0.svg", "spectrum_0.svg", "coefficients_0.svg"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / name)) << name;
  }
  const auto json = nlohmann::json::parse(test::read_file(dir / "out" / "model.json"));
  EXPECT_EQ(json["format"], "critter-model");
  test::write_file(dir / "bad.csv", "s_a,s_b\n1,2\n");
  EXPECT_THROW(save_model(learn(dir / "bad.csv"), dir / "bad_out"), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "bad_out" / "model.json"));
}

}  // namespace
}  // namespace critter

namespace critter {
namespace {

TEST(Learn, TheSpillChangesNothingInTheModel) {
  // Parsed once and kept in a binary spill, or parsed every pass: the same model, also when the
  // senses need scaling (the scaled pass 1 then reads the spill too).
  test::TempDir dir;
  // The spill goes to TMPDIR; a folder of this test's own, so that another test's spill running
  // at the same time is not taken for one left behind.
  const std::filesystem::path spills = dir / "tmp";
  std::filesystem::create_directory(spills);
  const char* before = std::getenv("TMPDIR");
  const std::string saved = before != nullptr ? before : "";
  ::setenv("TMPDIR", spills.c_str(), 1);
  History h = critter_history(3000, 4);
  write_history(dir / "h.csv", h, HistoryFormat::csv);
  for (double& v : h.senses) v *= 7.0;  // physical units: scaled by their fences
  write_history(dir / "units.csv", h, HistoryFormat::csv);
  for (const char* name : {"h.csv", "units.csv"}) {
    LearnOptions spilled, parsed;
    parsed.spill = false;
    const auto a = model_json(learn(dir / name, spilled));
    const auto b = model_json(learn(dir / name, parsed));
    EXPECT_EQ(a, b) << name;
    EXPECT_FALSE(nlohmann::json::parse(a)["sensoria"].empty()) << name;
  }
  // The work that --timings sets against this machine's ceilings: the pair-steps of one pass of
  // statistics, also for values in physical units (the raw statistics stop at the first chunk
  // outside [-1, 1], before adding it; the scaled pass adds every step); pass 2's steps; and what
  // each pass read: the history files, or the spill (absent without a spill).
  const double pairs = 3000.0 * 21.0 * 20.0 / 2.0, bytes = 3000.0 * (21 + 2) * 8;
  const auto amount = [](const Model& m, const std::string& stage, const std::string& what) {
    for (const auto& [of, name, value] : m.timings.amounts) {
      if (of == stage && name == what) return value;
    }
    return -1.0;
  };
  const std::string files = "steps from the history files", spill = "bytes from the spill";
  LearnOptions parsed;
  parsed.spill = false;
  const Model plain = learn(dir / "h.csv", LearnOptions{});
  EXPECT_EQ(amount(plain, "pass 1", "pair-steps"), pairs);
  EXPECT_EQ(amount(plain, "pass 1", files), 3000.0);
  EXPECT_EQ(amount(plain, "pass 1", spill), -1.0);
  EXPECT_EQ(amount(plain, "pass 2", spill), bytes);
  EXPECT_EQ(amount(plain, "pass 2", files), -1.0);
  const Model unspilled = learn(dir / "h.csv", parsed);
  EXPECT_EQ(amount(unspilled, "pass 1", files), 3000.0);
  EXPECT_EQ(amount(unspilled, "pass 2", files), 3000.0);
  EXPECT_EQ(amount(unspilled, "pass 2", spill), -1.0);
  // Pass 2 adds the motion fields of every step, from the spill or not.
  EXPECT_EQ(amount(plain, "pass 2", "steps"), 3000.0);
  EXPECT_EQ(amount(unspilled, "pass 2", "steps"), 3000.0);
  // In physical units, the pass that finds the fences and the scaled pass 1 read the spill.
  const Model units = learn(dir / "units.csv", LearnOptions{});
  EXPECT_EQ(amount(units, "pass 1", "pair-steps"), pairs);
  EXPECT_EQ(amount(units, "pass 1", files), 3000.0);
  EXPECT_EQ(amount(units, "pass 1", spill), 2 * bytes);
  // Two passes of statistics: the raw one, then (the sonars' saturation at 1 taken as missing)
  // the scaled one, after the pass that finds the sentinels: two passes over the spill.
  LearnOptions missing;
  missing.sentinel_mode = SentinelMode::missing;
  const Model sentinels = learn(dir / "h.csv", missing);
  EXPECT_EQ(amount(sentinels, "pass 1", "pair-steps"), 2 * pairs);
  EXPECT_EQ(amount(sentinels, "pass 1", spill), 2 * bytes);
  // A history in memory reads no files.
  const Model memory = learn(h, LearnOptions{});
  EXPECT_EQ(amount(memory, "pass 1", files), -1.0);
  EXPECT_EQ(amount(memory, "pass 2", files), -1.0);
  // The spills were made there, and none is left.
  EXPECT_EQ(std::filesystem::temp_directory_path(), spills);
  EXPECT_TRUE(std::filesystem::is_empty(spills));
  if (before != nullptr) {
    ::setenv("TMPDIR", saved.c_str(), 1);
  } else {
    ::unsetenv("TMPDIR");
  }
}

// Pass 1's statistics have a ceiling at every width, a wide history's too (its --timings sets
// pass 1 against it, not against the pair kernel alone); more senses a step take longer.
TEST(Ceilings, StatisticsHaveASpeedAtEveryWidth) {
  std::vector<double> speeds;
  for (std::size_t ns : {1u, 21u, 97u, 513u, 1030u}) {
    speeds.push_back(detail::statistics_speed(ns, {}, 2));
    EXPECT_TRUE(std::isfinite(speeds.back()) && speeds.back() > 0) << ns << " senses";
  }
  EXPECT_GT(speeds[1], speeds[4]);
  EXPECT_EQ(detail::statistics_speed(0, {}, 2), 0.0);
}

}  // namespace
}  // namespace critter
