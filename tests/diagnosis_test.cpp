#include "critter/diagnosis.hpp"
#include "critter/laser_world.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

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
    EXPECT_EQ(model.sensoria[0].formation.sensors.size(), 16u) << "seed " << seed;
    EXPECT_EQ(model.sensoria[0].formation.sensors.front(), 1u);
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
