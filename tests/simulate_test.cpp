#include "critter/simulate.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "critter/critter_world.hpp"
#include "critter/eye_world.hpp"
#include "test_util.hpp"

namespace critter {
namespace {

using test::read_file;
using test::TempDir;

SimulateOptions small_run(std::uint64_t seed) {
  SimulateOptions o;
  o.steps = 3000;
  o.seed = seed;
  o.figure_steps = 500;
  return o;
}

TEST(Simulate, SameSeedGivesByteIdenticalFiles) {
  TempDir dir;
  CritterWorld world;
  simulate_to_files(world, small_run(5), dir / "a.csv", HistoryFormat::csv, dir / "a.svg");
  simulate_to_files(world, small_run(5), dir / "b.csv", HistoryFormat::csv, dir / "b.svg");
  simulate_to_files(world, small_run(6), dir / "c.csv", HistoryFormat::csv, std::nullopt);
  EXPECT_TRUE(read_file(dir / "a.csv") == read_file(dir / "b.csv"));
  EXPECT_EQ(read_file(dir / "a.truth.json"), read_file(dir / "b.truth.json"));
  EXPECT_EQ(read_file(dir / "a.svg"), read_file(dir / "b.svg"));
  EXPECT_TRUE(read_file(dir / "a.csv") != read_file(dir / "c.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "c.svg"));
}

TEST(Simulate, RowTHoldsTheSensesThenTheActionThatProducedTheNextRow) {
  TempDir dir;
  CritterWorld world;
  simulate_to_files(world, small_run(3), dir / "h.csv", HistoryFormat::csv, std::nullopt);
  const History h = read_history(dir / "h.csv");
  ASSERT_EQ(h.steps, 3000u);
  EXPECT_EQ(h.header, world.header());
  // Replaying the recorded actions from the same start reproduces every recorded sense vector.
  CritterWorld replay;
  replay.reset(3);
  std::vector<double> s(21);
  for (std::size_t t = 0; t < h.steps; ++t) {
    replay.sense(s);
    for (std::size_t c = 0; c < 21; ++c) ASSERT_EQ(s[c], h.senses[t * 21 + c]) << t << "," << c;
    replay.act(std::span(h.actions).subspan(t * 2, 2));
  }
}

TEST(Simulate, NpyAndCsvHoldTheSameHistory) {
  TempDir dir;
  CritterWorld world;
  simulate_to_files(world, small_run(4), dir / "h.csv", HistoryFormat::csv, std::nullopt);
  simulate_to_files(world, small_run(4), dir / "npy", HistoryFormat::npy, std::nullopt);
  const History csv = read_history(dir / "h.csv");
  const History npy = read_history(dir / "npy");
  EXPECT_EQ(csv.senses, npy.senses);
  EXPECT_EQ(csv.actions, npy.actions);
  EXPECT_EQ(csv.header, npy.header);
  EXPECT_TRUE(std::filesystem::exists(dir / "npy" / "truth.json"));
}

TEST(Simulate, TruthRecordsSeedStepsAndStatistics) {
  TempDir dir;
  CritterWorld world;
  const auto result =
      simulate_to_files(world, small_run(8), dir / "h.csv", HistoryFormat::csv, std::nullopt);
  const auto truth = nlohmann::json::parse(read_file(dir / "h.truth.json"));
  EXPECT_EQ(read_file(dir / "h.truth.json"), result.truth);
  EXPECT_EQ(truth["seed"], 8);
  EXPECT_EQ(truth["steps"], 3000);
  EXPECT_EQ(truth["statistics"]["steps"], 3000);
  // About half of uniform advance commands are positive.
  EXPECT_NEAR(truth["statistics"]["advancing_steps"].get<double>(), 1500.0, 150.0);
}

TEST(Simulate, HoldKeepsEachDrawnActionForItsSteps) {
  CritterWorld world;
  SimulateOptions run = small_run(9);
  run.hold = 7;
  const History held = simulate(world, run);
  const History every = simulate(world, small_run(9));
  // Step t holds draw t / 7, which is the one the run without hold takes at step t / 7.
  for (std::size_t t = 0; t < held.steps; ++t) {
    for (std::size_t c = 0; c < 2; ++c) {
      ASSERT_EQ(held.actions[t * 2 + c], every.actions[(t / 7) * 2 + c]) << t;
    }
  }
  EXPECT_NE(held.actions[6 * 2], held.actions[7 * 2]);
  EXPECT_EQ(nlohmann::json::parse(held.truth)["hold"], 7);
  EXPECT_FALSE(nlohmann::json::parse(every.truth).contains("hold"));
  // The forward policy is held the same way.
  run.policy = Policy::forward;
  const History forward = simulate(world, run);
  EXPECT_EQ(forward.actions[0], forward.actions[6 * 2]);
  EXPECT_NE(forward.actions[0], forward.actions[7 * 2]);
}

// The drive policy: segments of one kind of command with jitter, and a turn in place after every
// advance that met a wall. The run is replayed step by step in a second world, which meets the
// walls where the first did, to see which steps touched one.
TEST(Simulate, TheDrivePolicyHoldsSegmentsAndTurnsAwayFromWalls) {
  CritterWorld world;
  SimulateOptions run = small_run(4);
  run.steps = 20000;
  run.policy = Policy::drive;
  const History h = simulate(world, run);
  EXPECT_NE(nlohmann::json::parse(h.truth)["policy"].get<std::string>().find("drive"),
            std::string::npos);
  enum Kind { stand, turn, forward, other };
  const auto kind_of = [&](std::size_t t) {
    const double a = h.actions[2 * t], b = h.actions[2 * t + 1];
    if (a == 0.0 && b == 0.0) return stand;
    if (std::abs(a) >= 0.15 && std::abs(b) <= 0.25) return turn;
    if (b >= 0.1 && std::abs(a) <= 0.6) return forward;
    return other;
  };
  std::size_t counts[4] = {}, same = 0;
  for (std::size_t t = 0; t < h.steps; ++t) {
    ++counts[kind_of(t)];
    same += t > 0 && kind_of(t) == kind_of(t - 1) ? 1 : 0;
  }
  EXPECT_EQ(counts[other], 0u);
  EXPECT_GT(counts[stand], h.steps / 20);
  EXPECT_LT(counts[stand], h.steps / 6);
  // Turns are 2 in 10 segments drawn and follow every bump: 34 % of the steps here.
  EXPECT_GT(counts[forward], h.steps * 45 / 100);
  EXPECT_GT(counts[turn], h.steps / 5);
  // A new segment comes on 1 draw in 8 (4 while turning), of the same kind on some of them.
  EXPECT_GT(same, h.steps * 8 / 10);
  // The jitter: two forward steps of one segment differ.
  EXPECT_NE(h.actions[2 * 0 + 1], h.actions[2 * 1 + 1]);
  CritterWorld replay;
  replay.reset(run.seed);
  std::size_t touched = 0;
  for (std::size_t t = 0; t + 1 < h.steps; ++t) {
    replay.act({h.actions.data() + 2 * t, 2});
    if (replay.touched() && kind_of(t) == forward) {
      ++touched;
      EXPECT_EQ(kind_of(t + 1), turn) << "step " << t + 1;
    }
  }
  EXPECT_GT(touched, 100u);
}

// The forward policy draws the same commands for every body; the tank's tracks carry them as
// (advance - turn, advance + turn), clipped: the action of least norm that turns and advances by
// the commanded fractions of the tank's largest turn and advance.
TEST(Simulate, APolicysCommandsDriveTheTanksTracks) {
  CritterWorld critter;
  CritterWorldOptions o;
  o.motor = Motor::tank;
  CritterWorld tank(o);
  SimulateOptions run = small_run(6);
  run.policy = Policy::forward;
  const History commands = simulate(critter, run), tracks = simulate(tank, run);
  std::size_t turning = 0;
  for (std::size_t t = 0; t < commands.steps; ++t) {
    const double turn = commands.actions[2 * t], advance = commands.actions[2 * t + 1];
    ASSERT_NEAR(tracks.actions[2 * t], std::clamp(advance - turn, -1.0, 1.0), 1e-12) << t;
    ASSERT_NEAR(tracks.actions[2 * t + 1], std::clamp(advance + turn, -1.0, 1.0), 1e-12) << t;
    turning += std::abs(turn) >= 0.5 ? 1 : 0;
  }
  EXPECT_GT(turning, commands.steps / 20);
  // The eye advances along its x axis and turns; its sideways shift keeps its uniform draw, so
  // where the drive stands still only that one moves.
  EyeWorld eye;
  SimulateOptions eye_run = small_run(6);
  eye_run.policy = Policy::drive;
  const History driven = simulate(eye, eye_run);
  std::size_t standing = 0, sideways = 0;
  for (std::size_t t = 0; t < driven.steps; ++t) {
    if (driven.actions[3 * t] != 0.0 || driven.actions[3 * t + 2] != 0.0) continue;
    ++standing;
    sideways += driven.actions[3 * t + 1] != 0.0 ? 1 : 0;
  }
  EXPECT_GT(standing, driven.steps / 20);
  EXPECT_EQ(sideways, standing);
}

// A body whose two action components both turn and advance alike, or (with an empty truth) one
// that does not say what its actions do.
class Coupled final : public World {
 public:
  explicit Coupled(std::string truth = R"({"motion": {"turn_deg": [1, 1], "advance": [2, 2]}})")
      : truth_(std::move(truth)) {}
  std::string name() const override { return "coupled"; }
  const HistoryHeader& header() const override { return header_; }
  void reset(std::uint64_t) override {}
  void sense(std::span<double> out) const override { out[0] = 0.0; }
  void act(std::span<const double>) override {}
  std::vector<double> state() const override { return {}; }
  std::string truth() const override { return truth_; }
  std::string figure_svg(std::span<const std::vector<double>>) const override { return ""; }

 private:
  std::string truth_;
  HistoryHeader header_{{"s_a"}, {"a_0", "a_1"}};
};

TEST(Simulate, APolicyNeedsActionsThatTurnAndAdvanceApart) {
  Coupled world;
  SimulateOptions run = small_run(1);
  run.policy = Policy::drive;
  EXPECT_EQ(test::input_error_of([&] { simulate(world, run); }),
            "policy drive needs actions that turn and advance independently; world 'coupled' "
            "has none");
  // A world that does not say takes the commands as they are: component 0 the turn, 1 the
  // advance, as the critter does.
  Coupled silent("{}");
  CritterWorld critter;
  run.policy = Policy::forward;
  EXPECT_EQ(simulate(silent, run).actions, simulate(critter, run).actions);
}

// The statistics of a 50 000-step wander with the given wall contact.
nlohmann::json wander_statistics(WallContact contact) {
  CritterWorldOptions o;
  o.wall_contact = contact;
  CritterWorld world(o);
  SimulateOptions run = small_run(11);
  run.steps = 50000;
  return nlohmann::json::parse(simulate_stream(world, run, nullptr).truth)["statistics"];
}

TEST(Simulate, AligningAtWallsFreesTheWanderThatStoppingPins) {
  // With stop-at-contact a random critter stays pinned against walls (about two thirds of its
  // advancing steps blocked); sliding frees some of it, aligning along the wall nearly all.
  const auto stop = wander_statistics(WallContact::stop);
  const auto slide = wander_statistics(WallContact::slide);
  const auto align = wander_statistics(WallContact::align);
  const auto blocked = [](const nlohmann::json& s) {
    return s["blocked_fraction_of_advancing"].get<double>();
  };
  EXPECT_GT(blocked(stop), 0.55);
  EXPECT_LT(blocked(slide), 0.7 * blocked(stop));
  EXPECT_LT(blocked(align), 0.05);
  // Every reachable cell of the 10 x 10 partition is visited (3 lie inside obstacles), and the
  // aligned wander spreads its time far more evenly.
  EXPECT_EQ(align["cells_visited_of_100"], 97);
  EXPECT_GT(align["effective_cells_of_100"].get<double>(), 80.0);
  EXPECT_LT(slide["effective_cells_of_100"].get<double>(), 70.0);
}

TEST(Simulate, TheFigureShowsTheWorldAndThePath) {
  TempDir dir;
  CritterWorld world;
  simulate_to_files(world, small_run(2), dir / "h.csv", HistoryFormat::csv, dir / "w.svg");
  const std::string svg = read_file(dir / "w.svg");
  EXPECT_TRUE(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  // The frame, four obstacles, and the at-food square.
  std::size_t rects = 0;
  for (std::size_t at = svg.find("<rect"); at != std::string::npos; at = svg.find("<rect", at + 1))
    ++rects;
  EXPECT_EQ(rects, 6u);
}

TEST(Simulate, TooFewStepsIsAnInputError) {
  CritterWorld world;
  SimulateOptions o;
  o.steps = 1;
  EXPECT_EQ(test::input_error_of([&] { simulate_stream(world, o, nullptr); }),
            "steps must be at least 2, got 1");
}

TEST(Simulate, AFailedRunLeavesNoFile) {
  TempDir dir;
  CritterWorld world;
  SimulateOptions o;
  o.steps = 1;
  EXPECT_THROW(simulate_to_files(world, o, dir / "h.csv", HistoryFormat::csv, dir / "w.svg"),
               InputError);
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

}  // namespace
}  // namespace critter
