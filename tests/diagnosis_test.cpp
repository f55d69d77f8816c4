#include "critter/diagnosis.hpp"
#include "critter/laser_world.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "critter/critter_world.hpp"
#include "critter/learn.hpp"
#include "critter/model_io.hpp"
#include "critter/simulate.hpp"
#include "test_util.hpp"

namespace critter {
namespace {

// The diagnosis of a model as diagnosis.json has it.
nlohmann::json diagnosis_json_of(World& world, const Model& model) {
  return nlohmann::json::parse(diagnosis_json(diagnose(world, model)));
}

// A turn-and-advance model with one sensorium whose action space holds just these primitives
// (component, sign, action).
struct Given {
  std::size_t component;
  int sign;
  std::vector<double> action;
};
Model model_with_primitives(const std::vector<Given>& given) {
  Model model;
  model.header = {{"s_0"}, {"a_turn", "a_advance"}};
  ActionSpace space;
  for (const Given& g : given) {
    Primitive p;
    p.component = g.component;
    p.sign = g.sign;
    p.action = g.action;
    space.primitives.push_back(p);
  }
  model.sensoria.push_back({Formation{}, space, 0, ""});
  return model;
}

constexpr double kTurn = 10.0 / 11.0;

// The period of a pure turn of a0 * 22.5 degrees a step.
double true_period(double a0) {
  return 360.0 / (std::abs(a0) * 22.5);
}

TEST(Diagnosis, PureTurnsHaveTheirPeriodWithinTwoPercent) {
  CritterWorld world;
  for (double a0 : {kTurn, -kTurn, 6.0 / 11.0, -2.0 / 11.0}) {
    const double action[2] = {a0, -kTurn};
    const ActionDiagnosis d = diagnose_action(world, action);
    EXPECT_EQ(d.verdict, Verdict::turn) << a0;
    EXPECT_GE(d.periodic_starts, 10u) << a0;
    EXPECT_NEAR(d.period, true_period(a0), 0.02 * true_period(a0)) << a0;
    EXPECT_LT(d.period_spread, 0.02) << a0;
  }
}

TEST(Diagnosis, AViewThatRepeatsWithinTheTurnCountsAtTheTurnsPeriod) {
  // A turn of 8/11 of 22.5 degrees on the laser body: one of the 12 starts is a place whose
  // 180-degree view looks alike after half a turn, and it returns every 11 steps where the
  // others return every 22. Averaged as they came (period 21.08, spread 14%), the turn was
  // "neither"; counted at twice its period, it agrees with the others.
  LaserWorld laser;
  const double action[2] = {8.0 / 11.0, -kTurn};
  const ActionDiagnosis d = diagnose_action(laser, action);
  std::size_t halves = 0;
  for (const auto& s : d.starts) halves += s.periodic && std::abs(s.period - 11.0) < 0.2 ? 1 : 0;
  EXPECT_EQ(halves, 1u);
  EXPECT_EQ(d.verdict, Verdict::turn);
  EXPECT_NEAR(d.period, true_period(8.0 / 11.0), 0.02 * true_period(8.0 / 11.0));
  EXPECT_LT(d.period_spread, 0.02);
}

TEST(Diagnosis, AdvancingIsATravel) {
  CritterWorld world;
  const double action[2] = {0.0, kTurn};
  const ActionDiagnosis d = diagnose_action(world, action);
  EXPECT_EQ(d.verdict, Verdict::travel);
  EXPECT_EQ(d.period, 0.0);
}

TEST(Diagnosis, APinnedTravelIsNotAReturnAtEveryStep) {
  // Stopping at walls: the travel ends pinned and its senses stop changing. The flat distance
  // must not count as a return at every step.
  CritterWorldOptions o;
  o.wall_contact = WallContact::stop;
  CritterWorld world(o);
  const double action[2] = {0.0, 1.0};
  DiagnosisOptions options;
  options.repeats = 300;  // long enough for every start to reach a wall
  const ActionDiagnosis d = diagnose_action(world, action, options);
  EXPECT_EQ(d.verdict, Verdict::travel);
  for (const auto& start : d.starts) {
    EXPECT_GT(start.median_distance, 0.0);
    EXPECT_LE(start.returns.size(), 1u);
  }
}

TEST(Diagnosis, TheCrittersLearnedPrimitivesOverFiveSeeds) {
  test::TempDir dir;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    CritterWorld world;
    SimulateOptions run;
    run.steps = 15000;
    run.seed = seed;
    run.figure_steps = 0;
    simulate_to_files(world, run, dir / "h.csv", HistoryFormat::csv, std::nullopt);
    const nlohmann::json diagnosis = diagnosis_json_of(world, learn(dir / "h.csv", {}));
    ASSERT_EQ(diagnosis["primitives"].size(), 3u) << "seed " << seed;
    for (const auto& p : diagnosis["primitives"]) {
      const double a0 = p["action"][0].get<double>();
      if (p["component"] == 0) {
        EXPECT_EQ(p["verdict"], "turn") << "seed " << seed;
        EXPECT_NEAR(p["period"].get<double>(), true_period(a0), 0.02 * true_period(a0));
      } else {
        EXPECT_EQ(p["verdict"], "travel") << "seed " << seed;
      }
    }
  }
}

// A world of nothing but a dial: 12 senses read cos(angle - 30 k degrees), and the one action
// turns the dial by 15 degrees times its value. Diagnosis knows nothing about it but the World
// interface, and finds its period of 24 steps.
class DialWorld final : public World {
 public:
  DialWorld() {
    for (int k = 0; k < 12; ++k) header_.senses.push_back("s_" + std::to_string(k));
    header_.actions = {"a_0"};
  }
  std::string name() const override { return "dial"; }
  const HistoryHeader& header() const override { return header_; }
  void reset(std::uint64_t seed) override { angle_ = static_cast<double>(seed % 360); }
  void sense(std::span<double> out) const override {
    for (int k = 0; k < 12; ++k) {
      out[static_cast<std::size_t>(k)] = std::cos((angle_ - 30.0 * k) * std::numbers::pi / 180);
    }
  }
  void act(std::span<const double> action) override { angle_ += 15.0 * action[0]; }
  std::vector<double> state() const override { return {angle_}; }
  std::string truth() const override { return "{}"; }
  std::string figure_svg(std::span<const std::vector<double>>) const override { return ""; }

 private:
  HistoryHeader header_;
  double angle_ = 0.0;
};

TEST(Diagnosis, WorksOnAnyWorld) {
  DialWorld dial;
  const double turn[1] = {1.0};
  const ActionDiagnosis d = diagnose_action(dial, turn);
  EXPECT_EQ(d.verdict, Verdict::turn);
  EXPECT_NEAR(d.period, 24.0, 0.01);
  const double still[1] = {0.0};
  EXPECT_EQ(diagnose_action(dial, still).verdict, Verdict::travel);  // nothing ever changes
}

TEST(Diagnosis, ASlowTurnIsFollowedUntilItReturnsOftenEnough) {
  // The dial turned by 0.75 degrees a step returns every 480 steps, the critter turning 2
  // degrees a step (10/11 of --max_turn_deg 2) every 198: neither returns twice in the first 200
  // repeats, after which the diagnosis of 2026-12-22 stopped and called both travels.
  DialWorld dial;
  const double slow[1] = {0.05};
  const ActionDiagnosis d = diagnose_action(dial, slow);
  EXPECT_EQ(d.verdict, Verdict::turn);
  EXPECT_NEAR(d.period, 480.0, 0.01);
  DiagnosisOptions first_only;
  first_only.max_repeats = first_only.repeats;
  EXPECT_EQ(diagnose_action(dial, slow, first_only).verdict, Verdict::travel);

  CritterWorldOptions o;
  o.max_turn_deg = 2.0;
  CritterWorld critter(o);
  const double turn[2] = {kTurn, -kTurn};
  const ActionDiagnosis c = diagnose_action(critter, turn);
  EXPECT_EQ(c.verdict, Verdict::turn);
  EXPECT_NEAR(c.period, 360.0 / (2.0 * kTurn), 0.02 * 360.0 / (2.0 * kTurn));
  EXPECT_EQ(diagnose_action(critter, turn, first_only).verdict, Verdict::travel);
  const double advance[2] = {0.0, kTurn};
  EXPECT_EQ(diagnose_action(critter, advance).verdict, Verdict::travel);
}

// One sense that reads 0 at the reset and at the given steps after it, 1 at every other step:
// a run whose near-returns fall exactly where the test puts them.
class ReturnsWorld final : public World {
 public:
  explicit ReturnsWorld(std::vector<std::size_t> returns) : returns_(std::move(returns)) {
    header_ = {{"s_0"}, {"a_0"}};
  }
  std::string name() const override { return "returns"; }
  const HistoryHeader& header() const override { return header_; }
  void reset(std::uint64_t) override { t_ = 0; }
  void sense(std::span<double> out) const override {
    out[0] = t_ == 0 || std::find(returns_.begin(), returns_.end(), t_) != returns_.end() ? 0 : 1;
  }
  void act(std::span<const double>) override { ++t_; }
  std::vector<double> state() const override { return {static_cast<double>(t_)}; }
  std::string truth() const override { return "{}"; }
  std::string figure_svg(std::span<const std::vector<double>>) const override { return ""; }

 private:
  HistoryHeader header_;
  std::vector<std::size_t> returns_;
  std::size_t t_ = 0;
};

TEST(Diagnosis, AContinuedRunNeedsOneReturnMoreThanTheFirstRepeats) {
  const double any[1] = {0.5};
  const auto diagnosed = [&](std::vector<std::size_t> returns) {
    ReturnsWorld world(std::move(returns));
    return diagnose_action(world, any);
  };
  // Two even returns within the first 200 repeats are enough, as they always were.
  const ActionDiagnosis early = diagnosed({90, 180});
  EXPECT_EQ(early.verdict, Verdict::turn);
  EXPECT_DOUBLE_EQ(early.period, 90.0);
  EXPECT_EQ(early.starts[0].returns, (std::vector<double>{90, 180}));
  // Two even returns later are not: the run goes on to max_repeats and stays at two.
  const ActionDiagnosis two = diagnosed({300, 600});
  EXPECT_EQ(two.verdict, Verdict::travel);
  EXPECT_EQ(two.starts[0].returns, (std::vector<double>{300, 600}));
  // A third makes it a turn, judged on the run up to the end of the block that held it.
  const ActionDiagnosis three = diagnosed({300, 600, 900, 1200, 1500});
  EXPECT_EQ(three.verdict, Verdict::turn);
  EXPECT_DOUBLE_EQ(three.period, 300.0);
  EXPECT_EQ(three.starts[0].returns, (std::vector<double>{300, 600, 900}));
  // A run with one early return goes on too.
  EXPECT_EQ(diagnosed({150, 300, 450}).verdict, Verdict::turn);
  EXPECT_EQ(diagnosed({150}).verdict, Verdict::travel);
}

TEST(Diagnosis, ASlowLaserDriveHasItsTurnsAtTheirLongPeriods) {
  // A laser body that drives as a robot logged at 10 Hz does: a tenth of the default motion a
  // step (2.25 degrees, 0.5 cells), each command held for 10 steps. Its learned turns return
  // every 176 to 300 steps; from the first 200 repeats alone they were travels.
  test::TempDir dir;
  LaserWorldOptions o;
  o.body.max_turn_deg = 2.25;
  o.body.max_advance = 0.5;
  LaserWorld laser(o);
  SimulateOptions run;
  run.steps = 20000;
  run.policy = Policy::forward;
  run.hold = 10;
  run.figure_steps = 0;
  simulate_to_files(laser, run, dir / "h.csv", HistoryFormat::csv, std::nullopt);
  const Model model = learn(dir / "h.csv", {});
  DiagnosisOptions first_only;
  first_only.max_repeats = first_only.repeats;
  const Diagnosis d = diagnose(laser, model), before = diagnose(laser, model, first_only);
  ASSERT_EQ(d.primitives.size(), before.primitives.size());
  std::size_t turns = 0, travels = 0;
  for (std::size_t k = 0; k < d.primitives.size(); ++k) {
    const auto& r = d.primitives[k].result;
    const double a0 = std::abs(r.action[0]);
    if (a0 >= 0.5) {
      ++turns;
      const double period = 360.0 / (a0 * 2.25);
      EXPECT_EQ(r.verdict, Verdict::turn) << k;
      EXPECT_NEAR(r.period, period, 0.02 * period) << k;
      EXPECT_GT(period, 100.0);
      EXPECT_NE(before.primitives[k].result.verdict, Verdict::turn) << k;
    } else if (a0 == 0.0 && r.action[1] > 0.5) {
      ++travels;
      EXPECT_EQ(r.verdict, Verdict::travel) << k;
    }
  }
  EXPECT_EQ(turns, 2u);
  EXPECT_EQ(travels, 1u);
}

TEST(Diagnosis, WorldDifferencesNameEveryFlagThatDiffers) {
  LaserWorldOptions slow;
  slow.body.max_turn_deg = 4.5;
  slow.body.max_advance = 1.0;
  const LaserWorld history(slow), here;
  EXPECT_EQ(world_differences(history.truth(), here),
            (std::vector<std::string>{"max_advance: 1.0 in the history, 5.0 here",
                                      "max_turn_deg: 4.5 in the history, 22.5 here"}));
  EXPECT_TRUE(world_differences(history.truth(), LaserWorld(slow)).empty());
  EXPECT_EQ(world_differences(history.truth(), CritterWorld()),
            (std::vector<std::string>{"world: \"laser\" in the history, \"critter\" here"}));
  // Not a simulator's truth file: nothing to compare.
  EXPECT_TRUE(world_differences("{}", here).empty());
  EXPECT_TRUE(world_differences("not json", here).empty());
}

TEST(Diagnosis, IsDeterministic) {
  CritterWorld a, b;
  const double action[2] = {0.5, -0.5};
  const auto da = diagnose_action(a, action), db = diagnose_action(b, action);
  ASSERT_EQ(da.starts.size(), db.starts.size());
  for (std::size_t k = 0; k < da.starts.size(); ++k) {
    EXPECT_EQ(da.starts[k].returns, db.starts[k].returns);
  }
}

TEST(Diagnosis, BadInputIsAnInputError) {
  CritterWorld world;
  const double one[1] = {0.5};
  EXPECT_EQ(test::input_error_of([&] { diagnose_action(world, one); }),
            "the action has 1 components but world 'critter' takes 2");
  EXPECT_EQ(test::input_error_of([&] { parse_model(R"({"format": "other"})", "model.json"); }),
            R"(model.json is not a critter model: it has no "format": "critter-model" (write one )"
            "with critter learn)");
  Model model;
  model.header = {{"s_0"}, {"a_0"}};
  EXPECT_EQ(test::input_error_of([&] { diagnose(world, model); }),
            "the model has 1 action components but world 'critter' takes 2; diagnose with the "
            "world the history came from");
}

}  // namespace
}  // namespace critter

namespace critter {
namespace {

TEST(Diagnosis, ASmallCircleIsNotATurn) {
  // A turn with a small advance returns with the turn's period in open space, so the paper's
  // test alone calls it a turn. From starts reached by the travel primitive (against a wall)
  // the circle is blocked and loses its period; the genuine turn keeps it.
  const double e = 10.0 / 11.0;
  const Model model = model_with_primitives(
      {{0, 1, {e, -e}}, {1, 1, {0.0, e}}, {2, 1, {e, 0.1}}, {3, 1, {6.0 / 11.0, 0.02}}});
  CritterWorld world;
  // The paper's test alone: every one but the travel is periodic like a turn.
  for (const double a0 : {e, 6.0 / 11.0}) {
    const double circle[2] = {a0, a0 == e ? 0.1 : 0.02};
    EXPECT_EQ(diagnose_action(world, circle).verdict, Verdict::turn) << a0;
  }
  const nlohmann::json d = diagnosis_json_of(world, model);
  ASSERT_EQ(d["primitives"].size(), 4u);
  EXPECT_EQ(d["primitives"][0]["verdict"], "turn");
  EXPECT_EQ(d["primitives"][0]["elsewhere"]["verdict"], "turn");
  EXPECT_NEAR(d["primitives"][0]["elsewhere"]["period"].get<double>(), true_period(e),
              0.02 * true_period(e));
  EXPECT_EQ(d["primitives"][1]["verdict"], "travel");
  EXPECT_EQ(d["primitives"][2]["verdict"], "neither");
  EXPECT_EQ(d["primitives"][3]["verdict"], "neither");
}

}  // namespace
}  // namespace critter

namespace critter {
namespace {

TEST(Diagnosis, TheTankLearnedWithTheSameLearnerOverThreeSeeds) {
  // Tank-style drive, the learner unchanged: one sonar group; PC1 rotation with the turns in
  // place (-+0.91, +-0.91), PC2 translation with forward and backward travel (+-0.91, +-0.91);
  // the turns are diagnosed as turns of 360 / 20.45 steps, the travels as travels.
  test::TempDir dir;
  const double e = 10.0 / 11.0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    CritterWorldOptions o;
    o.motor = Motor::tank;
    CritterWorld tank(o);
    SimulateOptions run;
    run.steps = 20000;
    run.seed = seed;
    run.figure_steps = 0;
    simulate_to_files(tank, run, dir / "h.csv", HistoryFormat::csv, std::nullopt);
    const Model model = learn(dir / "h.csv", {});
    ASSERT_EQ(model.sensoria.size(), 1u) << "seed " << seed;
    // The 16 sonars; on seed 1 the smell too (see Learn.TheTanksSonarRingIsExactOverFiveSeeds).
    const auto& sensors = model.sensoria[0].formation.sensors;
    EXPECT_EQ(sensors.size(), seed == 1 ? 17u : 16u) << "seed " << seed;
    EXPECT_EQ(sensors.front(), 1u);
    EXPECT_EQ(sensors.at(15), 16u) << "seed " << seed;
    EXPECT_EQ(model.sensoria[0].action_space->dof, 2u) << "seed " << seed;
    const nlohmann::json d = diagnosis_json_of(tank, model);
    std::vector<std::vector<double>> turns, travels;
    for (const auto& p : d["primitives"]) {
      const auto action = p["action"].get<std::vector<double>>();
      if (p["component"] == 0) {
        turns.push_back(action);
        EXPECT_EQ(p["verdict"], "turn") << "seed " << seed;
        EXPECT_NEAR(p["period"].get<double>(), true_period(e), 0.02 * true_period(e));
      } else {
        travels.push_back(action);
        EXPECT_EQ(p["verdict"], "travel") << "seed " << seed;
      }
    }
    std::sort(turns.begin(), turns.end());
    std::sort(travels.begin(), travels.end());
    EXPECT_EQ(turns, (std::vector<std::vector<double>>{{-e, e}, {e, -e}})) << "seed " << seed;
    EXPECT_EQ(travels, (std::vector<std::vector<double>>{{-e, -e}, {e, e}})) << "seed " << seed;
  }
}

}  // namespace
}  // namespace critter
