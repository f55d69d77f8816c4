#include "critter/laser_world.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>

#include "critter/diagnosis.hpp"
#include "critter/learn.hpp"
#include "critter/report.hpp"
#include "critter/simulate.hpp"
#include "report/scoring.hpp"
#include "test_util.hpp"
#include "testing/synthetic.hpp"

namespace critter {
namespace {

constexpr double kPi = std::numbers::pi;

// The model of a drive of the forward policy, learned from a CSV in dir with default options.
Model learn_forward_drive(LaserWorld& laser, std::size_t steps, std::uint64_t seed,
                          const test::TempDir& dir) {
  SimulateOptions run;
  run.steps = steps;
  run.seed = seed;
  run.policy = Policy::forward;
  run.figure_steps = 0;
  simulate_to_files(laser, run, dir / "laser.csv", HistoryFormat::csv, std::nullopt);
  return learn(dir / "laser.csv", {});
}

TEST(LaserWorld, BeamsFanFromTheRightAndReadCellsUpToTheSentinel) {
  LaserWorldOptions o;
  o.beams = 5;
  o.fov_deg = 180.0;
  o.max_range = 40.0;
  o.body.obstacles.clear();
  o.body.food_x = 2.0;
  o.body.food_y = 98.0;
  LaserWorld laser(o);
  EXPECT_EQ(laser.header().senses.front(), "s_beam_0");
  EXPECT_EQ(laser.header().actions, (std::vector<std::string>{"a_turn", "a_advance"}));
  EXPECT_DOUBLE_EQ(laser.beam_deg(0), -90.0);
  EXPECT_DOUBLE_EQ(laser.beam_deg(2), 0.0);
  EXPECT_DOUBLE_EQ(laser.beam_deg(4), 90.0);
  // Facing east at (70, 50) of the empty room: right (south) 50 -> the sentinel 40, ahead 30,
  // left (north) 50 -> 40; the diagonals 30 sqrt 2 = 42.4 -> 40.
  laser.body().place(70.0, 50.0, 0.0);
  std::vector<double> s(5);
  laser.sense(s);
  EXPECT_EQ(s[0], 40.0);
  EXPECT_EQ(s[1], 40.0);
  EXPECT_NEAR(s[2], 30.0, 1e-9);
  EXPECT_EQ(s[4], 40.0);
  laser.body().place(90.0, 50.0, 0.0);
  laser.sense(s);
  EXPECT_NEAR(s[2], 10.0, 1e-9);
  EXPECT_NEAR(s[1], 10.0 * std::sqrt(2.0), 1e-9);
  const auto truth = nlohmann::json::parse(laser.truth());
  EXPECT_EQ(truth["world"], "laser");
  EXPECT_EQ(truth["senses"][4]["direction_deg"], 90.0);
  EXPECT_EQ(truth["senses"][4]["modality"], "laser");
  EXPECT_EQ(truth["parameters"]["max_range"], 40.0);
  // A full circle of 4 beams does not repeat its first beam.
  o.fov_deg = 360.0;
  o.beams = 4;
  const LaserWorld ring(o);
  EXPECT_DOUBLE_EQ(ring.beam_deg(3), 90.0);
  (void)kPi;
}

TEST(LaserWorld, BadOptionsAndThePolicyAreInputErrors) {
  LaserWorldOptions o;
  o.beams = 1;
  EXPECT_EQ(test::input_error_of([&] { LaserWorld{o}; }),
            "laser world option beams must be 2 to 4096, got 1");
  o = {};
  o.fov_deg = 400;
  EXPECT_EQ(test::input_error_of([&] { LaserWorld{o}; }),
            "laser world option fov_deg must be in (0, 360], got 400");
  SimulateOptions run;
  EXPECT_EQ(
      test::input_error_of([&] { parse_option(OptionField{"policy"}, "greedy", run.policy); }),
      "policy 'greedy' is not one of: uniform, forward, drive");
}

TEST(LaserWorld, TheForwardPolicyMostlyDrivesForwardWithSmallTurns) {
  LaserWorld laser;
  SimulateOptions run;
  run.steps = 20000;
  run.policy = Policy::forward;
  const History h = simulate(laser, run);
  std::size_t forward = 0, small_turn = 0;
  for (std::size_t t = 0; t < run.steps; ++t) {
    forward += h.actions[2 * t + 1] > 0.0 ? 1 : 0;
    small_turn += std::abs(h.actions[2 * t]) < 0.5 ? 1 : 0;
  }
  EXPECT_GT(forward, run.steps * 8 / 10);
  EXPECT_GT(small_turn, run.steps * 8 / 10);
  EXPECT_NE(nlohmann::json::parse(h.truth)["policy"].get<std::string>().find("forward"),
            std::string::npos);
  // Beams are in cells: values far outside [-1, 1].
  EXPECT_GT(*std::max_element(h.senses.begin(), h.senses.end()), 10.0);
}

// Issue 7's simulated laser: 180-degree fans of 90 and 360 beams in cells with the sentinel,
// driven by the forward policy, learned with default options, over seeds 1 to 3 for 90 beams
// and seed 1 for 360 (measured over seeds 1 to 3 for both at 20 000 steps: neighbour order
// 0.994 to 1.0, Spearman 0.992 to 0.994): one group, the fan's order,
// PC1 turning both ways with pure turns diagnosed as turns, and the pure advance (0, 0.91)
// diagnosed as a travel.
TEST(LaserWorld, TheLearnerFindsTheFanItsOrderAndTheTurnsAndAdvance) {
  test::TempDir dir;
  const double e = 10.0 / 11.0;
  for (std::size_t beams : {90u, 360u}) {
    for (std::uint64_t seed = 1; seed <= (beams == 90 ? 3u : 1u); ++seed) {
      LaserWorldOptions o;
      o.beams = beams;
      LaserWorld laser(o);
      const Model model = learn_forward_drive(laser, 20000, seed, dir);
      const std::string where = std::to_string(beams) + " beams, seed " + std::to_string(seed);
      ASSERT_EQ(model.groups.size(), 1u) << where;
      ASSERT_EQ(model.sensoria.size(), 1u) << where;
      const Sensorium& s = model.sensoria[0];
      std::vector<bool> inner(beams, true);
      inner.front() = inner.back() = false;
      const auto fan = arc_positions(beams, 180.0);
      EXPECT_GE(neighbour_score(s.formation.positions, fan, 2, inner), 0.9) << where;
      EXPECT_GE(spearman(pairwise_distances(s.formation.positions), pairwise_distances(fan)), 0.9)
          << where;
      // A turn moves the scan by up to 10 beams (90 beams) or 41 (360): more than the paper's
      // detectors measure, so coarser levels are added.
      EXPECT_GE(s.motion_levels, beams == 90 ? 3u : 4u) << where;
      ASSERT_TRUE(s.action_space) << where;
      bool left = false, right = false, advance = false;
      for (const auto& p : s.action_space->primitives) {
        if (p.component == 0) {
          // A pure turn: the turn-and-advance motor does not move for advances <= 0.
          EXPECT_LE(p.action[1], 0.0) << where;
          (p.action[0] > 0 ? left : right) = true;
        }
        advance = advance || (p.action == std::vector<double>{0.0, e});
      }
      EXPECT_TRUE(left && right) << where;
      EXPECT_TRUE(advance) << where;
      const Diagnosis d = diagnose(laser, model, {});
      for (const auto& p : d.primitives) {
        const auto& action = p.result.action;
        if (p.component == 0 && std::abs(action[0]) == e) {
          EXPECT_EQ(p.result.verdict, Verdict::turn) << where;
        }
        if (action == std::vector<double>{0.0, e}) {
          EXPECT_EQ(p.result.verdict, Verdict::travel) << where;
        }
      }
    }
  }
}

// A few thousand steps of driving forward: the travelling field is weak beside the turning one
// (its strength 230 against 700 here), and the purest travel box's share among the significant
// components is 0.752 (seed 2) and 0.760 (seed 4), below the 0.8 that a primitive needed until
// 2026-12-21, so these histories had turns and no travel.
TEST(LaserWorld, AShortForwardDriveStillGivesATravelOnItsOwnComponent) {
  test::TempDir dir;
  for (const std::uint64_t seed : {2u, 4u}) {
    LaserWorld laser(LaserWorldOptions{});
    const Model model = learn_forward_drive(laser, 3000, seed, dir);
    ASSERT_EQ(model.sensoria.size(), 1u) << "seed " << seed;
    ASSERT_TRUE(model.sensoria[0].action_space) << "seed " << seed;
    std::set<std::size_t> turns, travels;
    for (const auto& p : model.sensoria[0].action_space->primitives) {
      // Turns in place (an advance <= 0 does not move), and travels straight ahead.
      if (std::abs(p.action[0]) >= 0.6 && p.action[1] <= 0.0) turns.insert(p.component);
      if (p.action[0] == 0.0 && p.action[1] >= 0.25) travels.insert(p.component);
    }
    EXPECT_EQ(turns, std::set<std::size_t>{0}) << "seed " << seed;
    EXPECT_EQ(travels, std::set<std::size_t>{1}) << "seed " << seed;
  }
}

// A laser robot driven as real robots are (Policy::drive: driving forward, turning in place and
// standing, in segments), 3 000 steps, at full speed and with a controller 5 times slower than
// its laser and its motion per step a fifth (hold 5): what the outside check asks of a real log
// of a few thousand scans. One group of every beam, in beam order, and a turn and a travel on
// different components (measured: seeds 1 to 5 at full speed and 1 to 3 slow all pass, with
// turns of +-0.73 or +-0.91 and no advance, and travels (0, 0.73) or (0, 0.91)).
TEST(LaserWorld, ARobotDrivenInSegmentsHasTurnsAndTravelsOfItsOwn) {
  test::TempDir dir;
  for (const bool slow : {false, true}) {
    for (const std::uint64_t seed : {1u, 2u}) {
      LaserWorldOptions o;
      if (slow) {
        o.body.max_turn_deg = 4.5;
        o.body.max_advance = 1.0;
      }
      LaserWorld laser(o);
      SimulateOptions run;
      run.steps = slow ? 5000 : 3000;
      run.seed = seed;
      run.policy = Policy::drive;
      run.hold = slow ? 5 : 1;
      run.figure_steps = 0;
      simulate_to_files(laser, run, dir / "laser.csv", HistoryFormat::csv, std::nullopt);
      const Model model = learn(dir / "laser.csv", {});
      const std::string where = (slow ? "slow, seed " : "seed ") + std::to_string(seed);
      std::vector<std::size_t> beams(180);
      for (std::size_t k = 0; k < 180; ++k) beams[k] = k;
      ASSERT_EQ(model.groups, Groups{beams}) << where;
      const Sensorium& s = model.sensoria[0];
      EXPECT_GE(spearman(pairwise_distances(s.formation.positions),
                         pairwise_distances(arc_positions(180, 180.0))),
                0.95)
          << where;
      ASSERT_TRUE(s.action_space) << where;
      std::set<std::size_t> turns, travels;
      for (const auto& p : s.action_space->primitives) {
        if (std::abs(p.action[0]) >= 0.6 && std::abs(p.action[1]) <= 0.3) {
          turns.insert(p.component);
        }
        if (std::abs(p.action[0]) <= 0.2 && p.action[1] >= 0.25) travels.insert(p.component);
      }
      EXPECT_EQ(turns, std::set<std::size_t>{0}) << where;
      EXPECT_EQ(travels, std::set<std::size_t>{1}) << where;
    }
  }
}

// A dense fan: 341 beams over 120 degrees (0.35 apart), so the fastest turn moves the scan by
// 58 beams, farther than the detectors reach, and projects less than a turn of 0.55 (on seed 1,
// the boxes' means along PC1 are 600 to 1 400 at 0.91 against 800 to 1 900 at 0.55). The fastest
// pure turns are still the primitives, or near them: until 2026-12-21 a faster box had to be as
// strong, and three of the four turns were +-0.55.
TEST(LaserWorld, ADenseFansFastTurnsAreItsPrimitivesThoughWeaker) {
  test::TempDir dir;
  for (const std::uint64_t seed : {1u, 3u}) {
    LaserWorldOptions o;
    o.beams = 341;
    o.fov_deg = 120.0;
    o.sentinel = LaserSentinel::zero;
    LaserWorld laser(o);
    const Model model = learn_forward_drive(laser, 5000, seed, dir);
    ASSERT_EQ(model.sensoria.size(), 1u) << "seed " << seed;
    ASSERT_TRUE(model.sensoria[0].action_space) << "seed " << seed;
    bool left = false, right = false;
    for (const auto& p : model.sensoria[0].action_space->primitives) {
      if (p.component != 0) continue;
      EXPECT_GE(std::abs(p.action[0]), 0.7) << "seed " << seed;
      EXPECT_LE(p.action[1], 0.0) << "seed " << seed;  // no advance
      (p.action[0] > 0 ? left : right) = true;
    }
    EXPECT_TRUE(left && right) << "seed " << seed;
  }
}

TEST(LaserWorld, NoReturnReadsZeroWithTheZeroSentinelAndMaskedBeamsAlwaysZero) {
  LaserWorldOptions o;
  o.beams = 5;
  o.max_range = 40.0;
  o.sentinel = LaserSentinel::zero;
  o.masked_beams.beams = {2};
  o.body.obstacles.clear();
  o.body.food_x = 2.0;
  o.body.food_y = 98.0;
  LaserWorld laser(o);
  // As in the test above, facing east at (70, 50): right and left see nothing within 40, ahead
  // is masked; the diagonals read 30 sqrt 2 > 40: nothing either.
  laser.body().place(70.0, 50.0, 0.0);
  std::vector<double> s(5);
  laser.sense(s);
  EXPECT_EQ(s, (std::vector<double>{0.0, 0.0, 0.0, 0.0, 0.0}));
  laser.body().place(90.0, 50.0, 0.0);
  laser.sense(s);
  EXPECT_NEAR(s[1], 10.0 * std::sqrt(2.0), 1e-9);
  EXPECT_EQ(s[2], 0.0);  // masked, though the wall is 10 ahead
  EXPECT_TRUE(laser.masked(2));
  EXPECT_FALSE(laser.masked(1));
  const auto truth = nlohmann::json::parse(laser.truth());
  EXPECT_EQ(truth["parameters"]["sentinel"], "zero");
  EXPECT_EQ(truth["parameters"]["masked"], nlohmann::json::array({2}));
  EXPECT_TRUE(truth["senses"][2]["dead"].get<bool>());
  EXPECT_FALSE(truth["senses"][1].contains("dead"));
  const auto parsed = parse_truth(laser.truth(), "laser");
  ASSERT_TRUE(parsed);
  EXPECT_TRUE(parsed->senses[2].dead);
  EXPECT_FALSE(parsed->senses[1].dead);
  // Masked at the ends and by index together.
  o.masked = 3;
  EXPECT_EQ(nlohmann::json::parse(LaserWorld(o).truth())["parameters"]["masked"],
            nlohmann::json::array({0, 1, 2, 4}));
  o.masked = 6;
  EXPECT_EQ(test::input_error_of([&] { LaserWorld{o}; }),
            "laser world option masked: cannot mask 6 beams of 5");
  o.masked = 0;
  o.masked_beams.beams = {5};
  EXPECT_EQ(test::input_error_of([&] { LaserWorld{o}; }),
            "laser world: masked beam 5 does not exist (5 beams: 0 to 4)");
  EXPECT_EQ(masked_at_ends(5, 20), (std::vector<std::size_t>{0, 1, 2, 18, 19}));
  EXPECT_TRUE(masked_at_ends(0, 20).empty());
  // Beam lists as options.
  const OptionField field{"masked_beams"};
  BeamList list;
  parse_option(field, "3,7-9", list);
  EXPECT_EQ(list.beams, (std::vector<std::size_t>{3, 7, 8, 9}));
  EXPECT_EQ(format_option(list), "3,7-9");
  parse_option(field, "", list);
  EXPECT_TRUE(list.beams.empty());
  EXPECT_EQ(test::input_error_of([&] { parse_option(field, "3,x", list); }),
            "option masked_beams: 'x' is neither a beam index nor a range such as 0-24");
  EXPECT_EQ(test::input_error_of([&] { parse_option(field, "9-7", list); }),
            "option masked_beams: the range '9-7' runs backwards");
  LaserSentinel sentinel = LaserSentinel::max;
  EXPECT_EQ(test::input_error_of([&] { parse_option(OptionField{"sentinel"}, "far", sentinel); }),
            "sentinel 'far' is not one of: max, zero");
}

// A 120-beam laser whose "no return" is its maximum range or 0, with 9 beams masked off (3 at
// each end and 3 in the middle), driven forward, 8 000 steps, learned with default options.
// Measured for seeds 1 to 3: the masked beams are exactly the dead senses, the other 111 are one
// group (Spearman against the true directions 0.984 to 0.998), every live beam's sentinel is the
// no-return value, and PC1 turns both ways while another component travels.
TEST(LaserWorld, MaskedBeamsAreDeadAndTheFanIsFoundWithEitherSentinel) {
  test::TempDir dir;
  for (const LaserSentinel sentinel : {LaserSentinel::max, LaserSentinel::zero}) {
    LaserWorldOptions o;
    o.beams = 120;
    o.max_range = 25.0;
    o.sentinel = sentinel;
    o.masked = 6;
    o.masked_beams.beams = {60, 61, 62};
    LaserWorld laser(o);
    SimulateOptions run;
    run.steps = 8000;
    run.seed = 1;
    run.policy = Policy::forward;
    run.figure_steps = 0;
    simulate_to_files(laser, run, dir / "laser.csv", HistoryFormat::csv, std::nullopt);
    const Model model = learn(dir / "laser.csv", {});
    const std::string where = "sentinel " + std::string(to_string(sentinel));
    const std::vector<std::size_t> masked = {0, 1, 2, 60, 61, 62, 117, 118, 119};
    std::vector<std::size_t> live;
    for (std::size_t k = 0; k < 120; ++k) {
      if (!std::binary_search(masked.begin(), masked.end(), k)) live.push_back(k);
    }
    EXPECT_EQ(model.dead, masked) << where;
    ASSERT_EQ(model.groups, Groups{live}) << where;
    ASSERT_EQ(model.sensoria.size(), 1u) << where;
    const Sensorium& s = model.sensoria[0];
    std::vector<Point> fan;
    for (std::size_t k : s.formation.sensors) {
      const double a = laser.beam_deg(k) * kPi / 180.0;
      fan.push_back({std::cos(a), std::sin(a)});
    }
    EXPECT_GE(spearman(pairwise_distances(s.formation.positions), pairwise_distances(fan)), 0.95)
        << where;
    // The normalization records: masked beams constant at 0; every live beam robustly scaled,
    // its sentinel the no-return value on the share of its readings at or beyond the edge.
    const History h = read_history(dir / "laser.csv");
    const double no_return = sentinel == LaserSentinel::zero ? 0.0 : 25.0;
    ASSERT_EQ(model.normalization.size(), 120u);
    for (std::size_t k = 0; k < 120; ++k) {
      const SenseScaling& r = model.normalization[k];
      EXPECT_EQ(r.kind, ScalingKind::robust);
      if (std::binary_search(masked.begin(), masked.end(), k)) {
        EXPECT_EQ(r.low, 0.0);
        EXPECT_EQ(r.high, 0.0);
        EXPECT_FALSE(r.sentinel);
        continue;
      }
      ASSERT_TRUE(r.sentinel) << where << " beam " << k;
      EXPECT_EQ(*r.sentinel, no_return) << where << " beam " << k;
      std::size_t beyond = 0, exact = 0;
      double nearest = 25.0;  // the nearest return
      for (std::size_t t = 0; t < h.steps; ++t) {
        const double v = h.senses[t * 120 + k];
        beyond += r.is_sentinel(v) ? 1 : 0;
        exact += v == no_return ? 1 : 0;
        if (v != no_return) nearest = std::min(nearest, v);
      }
      EXPECT_DOUBLE_EQ(r.sentinel_share,
                       static_cast<double>(beyond) / static_cast<double>(h.steps));
      EXPECT_NEAR(r.sentinel_share, static_cast<double>(exact) / static_cast<double>(h.steps),
                  0.01);
      // The fences lie within what the beam ordinarily reads, and the no-return sets neither.
      EXPECT_GE(r.low, nearest);
      EXPECT_LT(r.high, 25.0);
      EXPECT_LT(r.low, r.high);
    }
    ASSERT_TRUE(s.action_space) << where;
    bool left = false, right = false, travel = false;
    for (const auto& p : s.action_space->primitives) {
      if (p.component == 0) (p.action[0] > 0 ? left : right) = true;
      travel = travel || (p.component > 0 && p.action[0] == 0.0 && p.action[1] >= 0.7);
    }
    EXPECT_TRUE(left && right) << where;
    EXPECT_TRUE(travel) << where;
    // The report says which senses are dead, and that they are the truth's masked beams.
    const auto truth = read_truth_for(dir / "laser.csv");
    ASSERT_TRUE(truth);
    bool dead_measure = false;
    for (const auto& m : quality_measures(model, truth, std::nullopt)) {
      if (m.name.find("dead senses") == std::string::npos) continue;
      dead_measure = true;
      EXPECT_TRUE(m.met) << m.value;
      EXPECT_EQ(m.value, "9 found: 0-2 60-62 117-119");
    }
    EXPECT_TRUE(dead_measure) << where;
    const std::string html = report_html(model, {"laser.csv", truth, std::nullopt, ""});
    EXPECT_NE(html.find("Dead senses (never changed: in no group and no formation): 0-2 60-62 "
                        "117-119."),
              std::string::npos);
    EXPECT_NE(html.find("Steps per action box"), std::string::npos);
  }
}

}  // namespace
}  // namespace critter
