#include "critter/import.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "critter/history.hpp"
#include "critter/learn.hpp"
#include "test_util.hpp"

namespace critter {
namespace {

using test::input_error_of;
using test::TempDir;
using test::write_file;

// An Odometry line with full precision.
std::string fmt_pose(double x, double y, double theta) {
  char line[128];
  std::snprintf(line, sizeof line, "Odometry %.17g %.17g %.17g\n", x, y, theta);
  return line;
}

TEST(ImportDpslam, AHandWrittenLogGivesExactlyTheExpectedHistory) {
  TempDir dir;
  // Three scans of 3 beams. From scan 0 to 1 the robot, heading east, advances 0.2 m and turns
  // +0.1 rad; from 1 to 2 it advances 0.1 m along its new heading and turns -0.05 rad.
  const double h1 = 0.1;
  write_file(dir / "log",
             "Odometry 1.0 2.0 0.0 \n"
             "Laser 3 0.5 1.5 8.183001 \n"
             "Odometry 1.2 2.0 0.1 \n"
             "Laser 3 0.6 1.4 8.183001 \n" +
                 fmt_pose(1.2 + 0.1 * std::cos(h1), 2.0 + 0.1 * std::sin(h1), 0.05) +
                 "Laser 3 0.7 1.3 2.0\n");
  const ImportResult result = import_dpslam(dir / "log", dir / "h.csv");
  EXPECT_EQ(result.steps, 3u);
  EXPECT_EQ(result.beams, 3u);
  const History h = read_history(dir / "h.csv");
  EXPECT_EQ(h.header.senses, (std::vector<std::string>{"s_beam_0", "s_beam_1", "s_beam_2"}));
  EXPECT_EQ(h.header.actions, (std::vector<std::string>{"a_turn", "a_advance"}));
  EXPECT_EQ(h.senses, (std::vector<double>{0.5, 1.5, 8.183001, 0.6, 1.4, 8.183001, 0.7, 1.3, 2.0}));
  // Scales: the largest turn is 0.1 rad and the largest advance 0.2 m.
  ASSERT_EQ(h.actions.size(), 6u);
  EXPECT_NEAR(h.actions[0], 1.0, 1e-12);
  EXPECT_NEAR(h.actions[1], 1.0, 1e-12);
  EXPECT_NEAR(h.actions[2], -0.5, 1e-9);
  EXPECT_NEAR(h.actions[3], 0.5, 1e-9);
  EXPECT_EQ(h.actions[4], 0.0);
  EXPECT_EQ(h.actions[5], 0.0);
  const auto meta = nlohmann::json::parse(test::read_file(dir / "h.import.json"));
  EXPECT_NEAR(meta["actions"][0]["scale"].get<double>(), 0.1, 1e-12);
  EXPECT_NEAR(meta["actions"][1]["scale"].get<double>(), 0.2, 1e-12);
}

TEST(ImportDpslam, BadLinesNameTheirLine) {
  TempDir dir;
  const auto error = [&](const std::string& text) {
    write_file(dir / "log", text);
    return input_error_of([&] { import_dpslam(dir / "log", dir / "h.csv"); });
  };
  const std::string log = (dir / "log").string();
  EXPECT_EQ(error("Odometry 0 0 0\nLaser 3 1 2\n"),
            log + ":2: the Laser line announces 3 ranges but holds 2 (truncated?)");
  EXPECT_EQ(error("Laser 1 2\n"), log + ":1: a Laser line without an Odometry line before it");
  EXPECT_EQ(error("Odometry 0 x 0\n"), log + ":1:3: field 3 'x' is not a finite number");
  EXPECT_EQ(error("Odometry 0 0\n"),
            log + ":1: an Odometry line needs x, y and theta, got 2 fields");
  EXPECT_EQ(error("FLASER 3 1 2 3\n"),
            log + ":1:1: 'FLASER' is neither Odometry nor Laser; is this a DP-SLAM log?");
  EXPECT_EQ(error("Odometry 0 0 0\nLaser 2 1 2\nOdometry 0 0 0\nLaser 1 1\n"),
            log + ":4: this scan has 1 beams but the first had 2");
  EXPECT_EQ(error("Odometry 0 0 0\nLaser 1 1\n"),
            log + ": the log holds 1 scans; a history needs 2");
  EXPECT_FALSE(std::filesystem::exists(dir / "h.csv"));
}

TEST(Normalize, PhysicalUnitsAreScaledPerSensorAndRecorded) {
  TempDir dir;
  // Two sensors in metres and one already in [-1, 1].
  History h;
  h.header.senses = {"s_a", "s_b", "s_c"};
  h.steps = 4;
  h.senses = {0.5, 10, 0.1, 1.5, 20, -0.1, 2.5, 30, 0.3, 4.5, 40, 0.0};
  write_history(dir / "h.csv", h, HistoryFormat::csv);
  LearnOptions o;
  o.grouping.min_group = 2;
  const Model m = learn_structure(dir / "h.csv", o);
  EXPECT_EQ(m.normalize_low, (std::vector<double>{0.5, 10, -0.1}));
  EXPECT_EQ(m.normalize_high, (std::vector<double>{4.5, 40, 0.3}));
  EXPECT_EQ(model_json(m)["normalization"]["method"], "minmax");
  for (auto count : m.out_of_range) EXPECT_EQ(count, 0u);
  // Senses already in [-1, 1] are left alone by auto, and none leaves physical units as they are.
  History unit = h;
  for (double& v : unit.senses) v = std::tanh(v);
  write_history(dir / "u.csv", unit, HistoryFormat::csv);
  EXPECT_TRUE(learn_structure(dir / "u.csv", o).normalize_low.empty());
  o.normalize = "none";
  const Model raw = learn_structure(dir / "h.csv", o);
  EXPECT_TRUE(raw.normalize_low.empty());
  EXPECT_GT(raw.out_of_range[1], 0u);
  o.normalize = "loud";
  EXPECT_EQ(input_error_of([&] { learn_structure(dir / "h.csv", o); }),
            "normalize 'loud' is not one of: auto, none, minmax");
}

TEST(ImportDpslam, TheDukeLogImportsAndLearnsWithDefaultFlags) {
  const std::filesystem::path log =
      std::filesystem::path(CRITTER_SHARED_DIR) / "data" / "duke_loop5.log";
  if (!std::filesystem::exists(log)) GTEST_SKIP() << "no " << log << " (../shared is absent)";
  TempDir dir;
  const ImportResult result = import_dpslam(log, dir / "duke.csv");
  EXPECT_EQ(result.steps, 551u);
  EXPECT_EQ(result.beams, 181u);
  const Model m = learn(dir / "duke.csv", {});
  EXPECT_FALSE(m.normalize_low.empty());
  // The beams make up the sensoria; nothing else is there to group.
  ASSERT_FALSE(m.sensoria.empty());
  std::size_t grouped = 0;
  for (const auto& s : m.sensoria) grouped += s.formation.sensors.size();
  EXPECT_GE(grouped, 170u);
}

}  // namespace
}  // namespace critter
