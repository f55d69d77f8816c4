#include "critter/eye_world.hpp"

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
#include "report/figures.hpp"
#include "report/scoring.hpp"
#include "test_util.hpp"

namespace critter {
namespace {

std::vector<double> senses_of(const EyeWorld& eye) {
  std::vector<double> s(eye.sense_count());
  eye.sense(s);
  return s;
}

TEST(EyeWorld, ReceptorsFormASquareGridInTheEyesFrame) {
  EyeWorldOptions o;
  o.retina = 4;
  o.field_of_view = 3.0;
  const EyeWorld eye(o);
  ASSERT_EQ(eye.sense_count(), 16u);
  EXPECT_EQ(eye.header().senses.front(), "s_r0_c0");
  EXPECT_EQ(eye.header().senses.back(), "s_r3_c3");
  EXPECT_EQ(eye.header().actions, (std::vector<std::string>{"a_dx", "a_dy", "a_turn"}));
  // Row-major from the upper left, spacing 3 / (4 - 1) = 1.
  EXPECT_DOUBLE_EQ(eye.receptor_x(0), -1.5);
  EXPECT_DOUBLE_EQ(eye.receptor_y(0), 1.5);
  EXPECT_DOUBLE_EQ(eye.receptor_x(1), -0.5);
  EXPECT_DOUBLE_EQ(eye.receptor_y(4), 0.5);
  EXPECT_DOUBLE_EQ(eye.receptor_x(15), 1.5);
  EXPECT_DOUBLE_EQ(eye.receptor_y(15), -1.5);
  const auto truth = nlohmann::json::parse(eye.truth());
  EXPECT_EQ(truth["senses"][5]["position"], (std::vector<double>{-0.5, 0.5}));
  EXPECT_EQ(truth["senses"][5]["modality"], "retina");
  EXPECT_EQ(truth["motion"]["turn_deg"], (std::vector<double>{0.0, 0.0, 10.0}));
  EXPECT_EQ(truth["motion"]["advance"], (std::vector<double>{0.1, 0.0, 0.0}));
  EXPECT_EQ(truth["motion"]["lateral"], (std::vector<double>{0.0, 0.1, 0.0}));
}

TEST(EyeWorld, EveryReceptorReadsTheSurfaceUnderIt) {
  // The per-step patch of lattice values against the direct hash of every point.
  EyeWorldOptions o;
  o.retina = 16;
  EyeWorld eye(o);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    eye.reset(seed);
    const auto s = senses_of(eye);
    const auto state = eye.state();
    const double c = std::cos(state[2]), n = std::sin(state[2]);
    for (std::size_t k = 0; k < s.size(); ++k) {
      const double x = state[0] + c * eye.receptor_x(k) - n * eye.receptor_y(k);
      const double y = state[1] + n * eye.receptor_x(k) + c * eye.receptor_y(k);
      ASSERT_NEAR(s[k], eye.brightness(x, y), 1e-12) << "seed " << seed << " receptor " << k;
      ASSERT_GT(s[k], -1.0);
      ASSERT_LT(s[k], 1.0);
    }
  }
}

TEST(EyeWorld, AShiftOfOneSpacingMovesTheImageByOneReceptor) {
  EyeWorldOptions o;
  o.retina = 5;
  o.max_shift = o.field_of_view / 4.0;  // one spacing
  EyeWorld eye(o);
  eye.place(12.3, -4.5, 0.7);
  const auto before = senses_of(eye);
  const double right[3] = {1.0, 0.0, 0.0};
  eye.act(right);
  const auto after = senses_of(eye);
  // Moving right by one spacing, receptor (r, c) sees what (r, c + 1) saw.
  for (std::size_t r = 0; r < 5; ++r) {
    for (std::size_t c = 0; c + 1 < 5; ++c) {
      EXPECT_NEAR(after[r * 5 + c], before[r * 5 + c + 1], 1e-9);
    }
  }
  const double up[3] = {0.0, 1.0, 0.0};
  const auto middle = senses_of(eye);
  eye.act(up);
  const auto above = senses_of(eye);
  // Moving towards the top row, receptor (r, c) sees what (r - 1, c) saw.
  for (std::size_t r = 1; r < 5; ++r) {
    for (std::size_t c = 0; c < 5; ++c) {
      EXPECT_NEAR(above[r * 5 + c], middle[(r - 1) * 5 + c], 1e-9);
    }
  }
}

TEST(EyeWorld, AQuarterTurnPermutesTheReceptorsAndAFullTurnRestoresThem) {
  EyeWorldOptions o;
  o.retina = 6;
  o.max_turn_deg = 90.0;
  EyeWorld eye(o);
  eye.place(-3.0, 8.0, 0.2);
  const auto before = senses_of(eye);
  const double turn[3] = {0.0, 0.0, 1.0};
  eye.act(turn);
  const auto after = senses_of(eye);
  // Turned counterclockwise by 90 degrees, (r, c) sees what (n-1-c, r) saw: the offset (x, y)
  // now looks where (-y, x) looked.
  for (std::size_t r = 0; r < 6; ++r) {
    for (std::size_t c = 0; c < 6; ++c) {
      EXPECT_NEAR(after[r * 6 + c], before[(5 - c) * 6 + r], 1e-9);
    }
  }
  for (int k = 0; k < 3; ++k) eye.act(turn);
  const auto back = senses_of(eye);
  for (std::size_t k = 0; k < back.size(); ++k) EXPECT_NEAR(back[k], before[k], 1e-9);
  EXPECT_NEAR(eye.state()[2], 0.2, 1e-12);
}

TEST(EyeWorld, TheSurfaceNeverRepeatsAlongATravel) {
  // No tiling: over 2000 steps of a full shift the senses never come near the start again.
  EyeWorld eye;
  eye.reset(3);
  const auto start = senses_of(eye);
  const double shift[3] = {1.0, 0.0, 0.0};
  double nearest = 1e300;
  for (int t = 0; t < 2000; ++t) {
    eye.act(shift);
    const auto s = senses_of(eye);
    double d = 0.0;
    for (std::size_t k = 0; k < s.size(); ++k) d += std::abs(s[k] - start[k]);
    if (t >= 10) nearest = std::min(nearest, d / static_cast<double>(s.size()));
  }
  EXPECT_GT(nearest, 0.05);
}

TEST(EyeWorld, BadOptionsAndActionsAreInputErrors) {
  EyeWorldOptions o;
  o.retina = 1;
  EXPECT_EQ(test::input_error_of([&] { EyeWorld{o}; }),
            "eye world option retina must be 2 to 64, got 1");
  o = {};
  o.octaves = 0;
  EXPECT_EQ(test::input_error_of([&] { EyeWorld{o}; }),
            "eye world option octaves must be 1 to 8, got 0");
  o = {};
  o.max_shift = -0.1;
  EXPECT_EQ(test::input_error_of([&] { EyeWorld{o}; }),
            "eye world option max_shift must be a positive number, got -0.1");
  EyeWorld eye;
  const double two[2] = {0.0, 0.0};
  EXPECT_EQ(test::input_error_of([&] { eye.act(two); }),
            "the eye takes 3 action components (dx, dy, turn), got 2");
  const double far[3] = {0.0, 1.5, 0.0};
  EXPECT_EQ(test::input_error_of([&] { eye.act(far); }), "eye action 1 is 1.5, outside [-1, 1]");
}

TEST(EyeWorld, TheSameSeedTheSameHistory) {
  test::TempDir dir;
  EyeWorld a, b;
  SimulateOptions run;
  run.steps = 300;
  run.seed = 9;
  const auto first = simulate_stream(a, run, nullptr);
  const auto second = simulate_stream(b, run, nullptr);
  EXPECT_EQ(first.path, second.path);
  EXPECT_EQ(first.truth, second.truth);
  const std::string svg = a.figure_svg(first.path);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find("roving eye, 300 steps"), std::string::npos);
}

// The expectations for the roving eye, learned with default options: one group of all
// receptors, the grid recovered, three components (two translations and a rotation) with the
// six pure primitives, the rotation diagnosed as a turn of 360 / (10 e) steps and the
// translations as travels; and every measure of the report met. At 20 000 steps the learner
// takes 7 boxes per component, so the extremes are e = 6/7. Seeds 1 to 5, each with its own
// texture. (Before the SVD's axes were turned back to the motor's across components apart in
// singular value, 60 000 steps was the fewest at which every seed gave the six pure primitives.)
TEST(EyeWorld, TheLearnerFindsTheGridTheThreeMotionsAndTheirPrimitives) {
  test::TempDir dir;
  const double e = 6.0 / 7.0;
  const std::vector<std::vector<double>> pure = {{-e, 0, 0}, {0, -e, 0}, {0, 0, -e},
                                                 {0, 0, e},  {0, e, 0},  {e, 0, 0}};
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    EyeWorldOptions o;
    o.texture_seed = seed;
    EyeWorld eye(o);
    SimulateOptions run;
    run.steps = 20000;
    run.seed = seed;
    run.figure_steps = 0;
    simulate_to_files(eye, run, dir / "eye.csv", HistoryFormat::csv, std::nullopt);
    const Model model = learn(dir / "eye.csv", {});
    ASSERT_EQ(model.groups.size(), 1u) << "seed " << seed;
    ASSERT_EQ(model.sensoria.size(), 1u);
    const Sensorium& s = model.sensoria[0];
    // The grid: every inner receptor's four nearest are its grid neighbours.
    std::vector<Point> truth;
    std::vector<bool> inner;
    for (std::size_t k : s.formation.sensors) {
      truth.push_back({eye.receptor_x(k), eye.receptor_y(k)});
      const std::size_t r = k / 8, c = k % 8;
      inner.push_back(r > 0 && r < 7 && c > 0 && c < 7);
    }
    EXPECT_GE(neighbour_score(s.formation.positions, truth, 4, inner), 0.9) << "seed " << seed;
    ASSERT_TRUE(s.action_space);
    EXPECT_EQ(s.action_space->significant, 3u) << "seed " << seed;
    EXPECT_EQ(s.action_space->dof, 3u) << "seed " << seed;
    std::vector<std::vector<double>> primitives;
    for (const auto& p : s.action_space->primitives) primitives.push_back(p.action);
    std::sort(primitives.begin(), primitives.end());
    EXPECT_EQ(primitives, pure) << "seed " << seed;
    const Diagnosis d = diagnose(eye, model, {});
    for (const auto& p : d.primitives) {
      const auto& action = p.result.action;
      if (action[2] != 0.0) {
        EXPECT_EQ(p.result.verdict, Verdict::turn) << "seed " << seed;
        EXPECT_NEAR(p.result.period, 360.0 / (10.0 * e), 0.02 * 360.0 / (10.0 * e));
      } else {
        EXPECT_EQ(p.result.verdict, Verdict::travel) << "seed " << seed;
      }
    }
    const auto measures = quality_measures(model, parse_truth(eye.truth(), "eye"), d);
    for (const auto& m : measures) {
      EXPECT_TRUE(m.met) << "seed " << seed << ": " << m.name << " = " << m.value;
    }
  }
}

}  // namespace
}  // namespace critter

namespace critter {
namespace {

// The eye driven through a motor whose component k is the eye's channel map[k] (0 dx, 1 dy,
// 2 turn), or moves nothing when map[k] is -1.
class Remapped final : public World {
 public:
  explicit Remapped(std::vector<int> map) : map_(std::move(map)) {
    header_ = eye_.header();
    header_.actions.clear();
    for (std::size_t k = 0; k < map_.size(); ++k)
      header_.actions.push_back("a_" + std::to_string(k));
  }
  std::string name() const override { return "remapped eye"; }
  const HistoryHeader& header() const override { return header_; }
  void reset(std::uint64_t seed) override { eye_.reset(seed); }
  void sense(std::span<double> out) const override { eye_.sense(out); }
  void act(std::span<const double> action) override {
    double a[3] = {0.0, 0.0, 0.0};
    for (std::size_t k = 0; k < map_.size(); ++k) {
      if (map_[k] >= 0) a[map_[k]] = action[k];
    }
    eye_.act(a);
  }
  std::vector<double> state() const override { return eye_.state(); }
  std::string truth() const override { return eye_.truth(); }
  std::string figure_svg(std::span<const std::vector<double>> path) const override {
    return eye_.figure_svg(path);
  }

 private:
  EyeWorld eye_;
  std::vector<int> map_;
  HistoryHeader header_;
};

Model learn_remapped(Remapped& world, std::size_t steps, std::size_t boxes,
                     const test::TempDir& dir) {
  SimulateOptions run;
  run.steps = steps;
  run.figure_steps = 0;
  simulate_to_files(world, run, dir / "h.csv", HistoryFormat::csv, std::nullopt);
  LearnOptions options;
  options.amvf.boxes_per_component = boxes;
  return learn(dir / "h.csv", options);
}

TEST(EyeWorld, OneActionComponentGivesOneRotation) {
  // A motor that only turns: one component, the rotation, with its two primitives.
  test::TempDir dir;
  Remapped world({2});
  const Model model = learn_remapped(world, 5000, 11, dir);
  ASSERT_EQ(model.sensoria.size(), 1u);
  const Sensorium& s = *model.sensoria.begin();
  ASSERT_TRUE(s.action_space);
  EXPECT_EQ(s.action_space->significant, 1u);
  EXPECT_EQ(s.action_space->dof, 1u);
  const MotionDetectors detectors(s.formation, model.options.motion, s.motion_levels);
  EXPECT_GE(rotation_cosine(detectors, s.formation, s.action_space->components[0].field), 0.95);
  std::vector<std::vector<double>> primitives;
  for (const auto& p : s.action_space->primitives) primitives.push_back(p.action);
  std::sort(primitives.begin(), primitives.end());
  EXPECT_EQ(primitives, (std::vector<std::vector<double>>{{-10.0 / 11}, {10.0 / 11}}));
}

TEST(EyeWorld, SixActionComponentsOfWhichThreeMove) {
  // Six motor components, three of which move the eye (turn, dy, dx as components 1, 3 and 4),
  // 3 boxes per component (729 boxes): three components, and every primitive moves exactly one
  // of the eye's channels. (The inert components take their extreme values, as the critter's
  // negative advance does: the most extreme of the actions that do the same.)
  test::TempDir dir;
  Remapped world({-1, 2, -1, 1, 0, -1});
  const Model model = learn_remapped(world, 60000, 3, dir);
  ASSERT_EQ(model.sensoria.size(), 1u);
  const Sensorium& s = *model.sensoria.begin();
  ASSERT_TRUE(s.action_space);
  EXPECT_EQ(s.action_space->significant, 3u);
  EXPECT_EQ(s.action_space->dof, 3u);
  std::set<std::size_t> moved;
  for (const auto& p : s.action_space->primitives) {
    std::size_t acting = 0;
    for (std::size_t k : {1, 3, 4}) {
      if (p.action[k] != 0.0) {
        ++acting;
        moved.insert(k);
      }
    }
    EXPECT_EQ(acting, 1u) << format_action(p.action);
  }
  EXPECT_EQ(moved, (std::set<std::size_t>{1, 3, 4}));
  EXPECT_EQ(s.action_space->primitives.size(), 6u);
}

}  // namespace
}  // namespace critter
