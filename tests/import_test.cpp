#include "critter/import.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <set>

#include "critter/history.hpp"
#include "critter/learn.hpp"
#include "critter/model_io.hpp"
#include "report/scoring.hpp"
#include "test_util.hpp"
#include "testing/synthetic.hpp"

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

// The history of the hand-written logs below: three scans of 3 beams; from scan 0 to 1 the
// robot advances 0.2 m and turns +0.1 rad, from 1 to 2 it advances 0.1 m and turns -0.05 rad.
// Scales: the largest turn is 0.1 rad and the largest advance 0.2 m.
void expect_three_scans(const History& h) {
  EXPECT_EQ(h.senses, (std::vector<double>{0.5, 1.5, 8.183001, 0.6, 1.4, 8.183001, 0.7, 1.3, 2.0}));
  ASSERT_EQ(h.actions.size(), 6u);
  EXPECT_NEAR(h.actions[0], 1.0, 1e-12);
  EXPECT_NEAR(h.actions[1], 1.0, 1e-12);
  EXPECT_NEAR(h.actions[2], -0.5, 1e-9);
  EXPECT_NEAR(h.actions[3], 0.5, 1e-9);
  EXPECT_EQ(h.actions[4], 0.0);
  EXPECT_EQ(h.actions[5], 0.0);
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
  expect_three_scans(h);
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
  // A count beyond size_t (found by fuzz_import under UBSan: it was converted to size_t).
  EXPECT_EQ(error("Odometry 0 0 0\nLaser 3555555555555555555555555555555 1 2 3\n"),
            log +
                ":2: the Laser line announces 3555555555555555555555555555555 ranges but holds 3 "
                "(truncated?)");
  EXPECT_EQ(error("Laser 1 2\n"), log + ":1: a Laser line without an Odometry line before it");
  EXPECT_EQ(error("Odometry 0 x 0\n"), log + ":1:3: field 3 'x' is not a finite number");
  EXPECT_EQ(error("Odometry 0 0\n"),
            log + ":1: an Odometry line needs x, y and theta, got 2 fields");
  EXPECT_EQ(error("FLASER 3 1 2 3\n"),
            log + ":1:1: 'FLASER' is neither Odometry nor Laser; is this a DP-SLAM log?");
  // One scan of each beam count: a tie, the first count is taken, and one scan is too few.
  EXPECT_EQ(error("Odometry 0 0 0\nLaser 2 1 2\nOdometry 0 0 0\nLaser 1 1\n"),
            log + ": the log holds 1 scans; a history needs 2");
  EXPECT_EQ(error("Odometry 0 0 0\nLaser 1 x\n"),
            log + ":2:3: field 3 'x' is not a number (a range may also be inf or nan)");
  EXPECT_EQ(error("Odometry 0 0 0\nLaser 1 inf\nOdometry 1 0 0\nLaser 1 nan\n"),
            log + ": the log's ranges are all inf or nan; a history needs numbers");
  EXPECT_EQ(error("Odometry 0 0 0\nLaser 1 1\n"),
            log + ": the log holds 1 scans; a history needs 2");
  EXPECT_EQ(error(std::string("Odometry 0 0 0\nLaser 1 1\0\nOdometry 1 0 0\nLaser 1 2\n", 51)),
            log + ":2:10: the line holds a NUL byte; a log is text");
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
  const Model m = learn(dir / "h.csv", o);
  // Every sense robustly scaled; a history this short has no sentinel, and its fences are its
  // extremes.
  const std::vector<double> low = {0.5, 10, -0.1}, high = {4.5, 40, 0.3};
  ASSERT_EQ(m.normalization.size(), 3u);
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_EQ(m.normalization[c].kind, ScalingKind::robust) << c;
    EXPECT_EQ(m.normalization[c].low, low[c]) << c;
    EXPECT_EQ(m.normalization[c].high, high[c]) << c;
    EXPECT_FALSE(m.normalization[c].sentinel) << c;
  }
  // One record per sense in model.json (DESIGN.md).
  const auto record = nlohmann::json::parse(model_json(m))["normalization"];
  ASSERT_EQ(record.size(), 3u);
  EXPECT_EQ(record[0]["kind"], "robust");
  EXPECT_EQ(record[1]["low"], 10.0);
  EXPECT_EQ(record[1]["high"], 40.0);
  EXPECT_TRUE(record[2]["sentinel"].is_null());
  for (auto count : m.out_of_range) EXPECT_EQ(count, 0u);
  const auto unscaled = [](const Model& model) {
    return std::all_of(model.normalization.begin(), model.normalization.end(),
                       [](const SenseScaling& s) { return s == SenseScaling{}; });
  };
  // Senses already in [-1, 1] are left alone by auto, and none leaves physical units as they are.
  History unit = h;
  for (double& v : unit.senses) v = std::tanh(v);
  write_history(dir / "u.csv", unit, HistoryFormat::csv);
  EXPECT_TRUE(unscaled(learn(dir / "u.csv", o)));
  o.normalize = Normalize::none;
  const Model raw = learn(dir / "h.csv", o);
  EXPECT_TRUE(unscaled(raw));
  EXPECT_GT(raw.out_of_range[1], 0u);
  EXPECT_EQ(input_error_of([&] { parse_option(OptionField{"normalize"}, "loud", o.normalize); }),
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
  EXPECT_EQ(m.normalization.at(0).kind, ScalingKind::robust);
  // One group of all 181 beams, laid out in beam order (measured: nearest-neighbour order 0.933,
  // Spearman 0.957).
  ASSERT_EQ(m.groups.size(), 1u);
  ASSERT_EQ(m.sensoria.size(), 1u);
  const Sensorium& s = m.sensoria[0];
  ASSERT_EQ(s.formation.sensors.size(), 181u);
  std::vector<bool> inner(181, true);
  inner.front() = inner.back() = false;
  const auto fan = arc_positions(181, 180.0);
  EXPECT_GE(neighbour_score(s.formation.positions, fan, 2, inner), 0.9);
  std::vector<double> index_gap;
  for (std::size_t i = 0; i < 181; ++i) {
    for (std::size_t j = i + 1; j < 181; ++j) index_gap.push_back(static_cast<double>(j - i));
  }
  EXPECT_GE(spearman(pairwise_distances(s.formation.positions), index_gap), 0.9);
  // A turning primitive and an advancing one.
  ASSERT_TRUE(s.action_space);
  bool turns = false, advances = false;
  for (const auto& p : s.action_space->primitives) {
    turns = turns || (p.action[0] != 0.0 && p.action[1] == 0.0);
    advances = advances || (p.action[0] == 0.0 && p.action[1] > 0.0);
  }
  EXPECT_TRUE(turns);
  EXPECT_TRUE(advances);
}

// A CARMEN log by hand: the same three scans and motions as the DP-SLAM one, as FLASER lines
// with timestamps, among comments and other messages.
std::string carmen_flaser_log() {
  const double h1 = 0.1;
  char third[256];
  std::snprintf(third, sizeof third,
                "FLASER 3 0.7 1.3 2.0 9 9 9 %.17g %.17g 0.05 100.35 host 100.35\n",
                1.2 + 0.1 * std::cos(h1), 2.0 + 0.1 * std::sin(h1));
  return std::string(
             "# CARMEN Logfile\n"
             "PARAM robot_length 0.5 nohost 0.0\n"
             "ODOM 5 5 5 0 0 0 100.0 host 100.0\n"
             "FLASER 3 0.5 1.5 8.183001 9 9 9 1.0 2.0 0.0 100.10 host 100.10\n"
             "SYNC tag\n"
             "FLASER 3 0.6 1.4 8.183001 9 9 9 1.2 2.0 0.1 100.30 host 100.30\n") +
         third;
}

TEST(ImportCarmen, FlaserLinesGiveExactlyTheExpectedHistory) {
  TempDir dir;
  write_file(dir / "log", carmen_flaser_log());
  const ImportResult result = import_carmen(dir / "log", dir / "h.csv");
  EXPECT_EQ(result.steps, 3u);
  EXPECT_EQ(result.beams, 3u);
  const History h = read_history(dir / "h.csv");
  EXPECT_EQ(h.header.senses, (std::vector<std::string>{"s_beam_0", "s_beam_1", "s_beam_2"}));
  expect_three_scans(h);
  const auto meta = nlohmann::json::parse(test::read_file(dir / "h.import.json"));
  EXPECT_EQ(meta["log_format"], "carmen");
  EXPECT_EQ(meta["scan_lines"], "FLASER");
  EXPECT_EQ(meta["skipped_lines"]["PARAM"], 1);
  EXPECT_EQ(meta["skipped_lines"]["SYNC"], 1);
  // Steps of 0.2 s and 0.05 s: the median is 0.2, and the short one is irregular.
  EXPECT_NEAR(meta["time"]["median_step"].get<double>(), 0.2, 1e-9);
  EXPECT_EQ(meta["time"]["irregular_steps"], 1);
  EXPECT_EQ(meta["timestamps"].size(), 3u);
}

// Two ROBOTLASER scans (of the given kind) of 2 beams with 1 remission each, the robot at heading
// 0.5 rad moving from (0, 0) to (0.4, 0).
std::string two_robotlaser_scans(const std::string& kind) {
  return kind +
         " 0 -1.57 3.14 1.57 8.0 0.01 0 2 1.5 2.5 1 0.3 0 0 0 0 0 0.5 0 0 0 0 0 2.0 host 2.0\n" +
         kind +
         " 0 -1.57 3.14 1.57 8.0 0.01 0 2 1.6 2.4 1 0.3 0 0 0 0.4 0 0.5 0 0 0 0 0 2.1 host 2.1\n";
}

TEST(ImportCarmen, GzipAndOdomPosesAndRobotlaserLines) {
  TempDir dir;
  write_file(dir / "log", carmen_flaser_log());
  ASSERT_EQ(std::system(("gzip -k " + (dir / "log").string()).c_str()), 0);
  import_carmen(dir / "log", dir / "plain.csv");
  import_carmen(dir / "log.gz", dir / "packed.csv");
  EXPECT_EQ(test::read_file(dir / "plain.csv"), test::read_file(dir / "packed.csv"));
  // Poses from ODOM lines: the robot advances 1 m and turns -0.2 rad between the two scans.
  write_file(dir / "odom.log",
             "ODOM 0 0 0 0 0 0 1.0 host 1.0\n"
             "FLASER 2 1 2 7 7 7 7 7 7 1.1 host 1.1\n"
             "ODOM 1 0 -0.2 0 0 0 1.2 host 1.2\n"
             "FLASER 2 3 4 7 7 7 7 7 7 1.3 host 1.3\n");
  CarmenImportOptions odom;
  odom.pose = CarmenPose::odom;
  import_carmen(dir / "odom.log", dir / "odom.csv", odom);
  const History o = read_history(dir / "odom.csv");
  EXPECT_EQ(o.actions, (std::vector<double>{-1.0, 1.0, 0.0, 0.0}));
  // ROBOTLASER1: the robot pose follows the laser parameters, ranges, remissions and laser pose.
  write_file(dir / "robot.log",
             two_robotlaser_scans("ROBOTLASER1") + "FLASER 2 1 2 7 7 7 7 7 7 2.2 host 2.2\n");
  import_carmen(dir / "robot.log", dir / "robot.csv");
  const History r = read_history(dir / "robot.csv");
  EXPECT_EQ(r.senses, (std::vector<double>{1.5, 2.5, 1.6, 2.4}));
  // Heading 0.5 rad, a move of (0.4, 0): forward 0.4 cos 0.5, no turn.
  EXPECT_EQ(r.actions, (std::vector<double>{0.0, 1.0, 0.0, 0.0}));
  const auto meta = nlohmann::json::parse(test::read_file(dir / "robot.import.json"));
  EXPECT_EQ(meta["scan_lines"], "ROBOTLASER1");
  EXPECT_EQ(meta["skipped_lines"]["FLASER"], 1);
  EXPECT_NEAR(meta["actions"][1]["scale"].get<double>(), 0.4 * std::cos(0.5), 1e-12);
}

// The other laser messages: the rear laser (RLASER, ROBOTLASER2) and the raw lasers, whose
// pose is the last ODOM line's.
TEST(ImportCarmen, RearAndRawLaserLines) {
  TempDir dir;
  // A raw log: the robot advances 1 m and turns -0.2 rad between the two scans. The ODOM line
  // after the second scan does not move it.
  write_file(dir / "raw.log",
             "ODOM 0 0 0 0 0 0 1.0 host 1.0\n"
             "RAWLASER1 0 -1.57 3.14 1.57 8.0 0.01 0 2 1.5 2.5 0 1.1 host 1.1\n"
             "ODOM 1 0 -0.2 0 0 0 1.2 host 1.2\n"
             "RAWLASER2 0 -1.57 3.14 1.57 8.0 0.01 0 1 9.0 0 1.25 host 1.25\n"
             "RAWLASER1 0 -1.57 3.14 1.57 8.0 0.01 0 2 1.6 2.4 2 0.1 0.2 1.4 host 1.4\n"
             "ODOM 5 5 1 0 0 0 1.5 host 1.5\n");
  import_carmen(dir / "raw.log", dir / "raw.csv");
  const History raw = read_history(dir / "raw.csv");
  EXPECT_EQ(raw.senses, (std::vector<double>{1.5, 2.5, 1.6, 2.4}));
  EXPECT_EQ(raw.actions, (std::vector<double>{-1.0, 1.0, 0.0, 0.0}));
  auto meta = nlohmann::json::parse(test::read_file(dir / "raw.import.json"));
  EXPECT_EQ(meta["scan_lines"], "RAWLASER1");
  EXPECT_EQ(meta["skipped_lines"]["RAWLASER2"], 1);
  EXPECT_EQ(meta["pose"], "the last ODOM line before each scan (RAWLASER1 lines have no pose)");
  EXPECT_EQ(meta["timestamps"], (std::vector<double>{1.1, 1.4}));
  // Asked for, the second raw laser; it has only one scan here.
  CarmenImportOptions second;
  second.scans = CarmenScans::rawlaser2;
  EXPECT_EQ(input_error_of([&] { import_carmen(dir / "raw.log", dir / "r2.csv", second); }),
            (dir / "raw.log").string() + ": the log holds 1 scans; a history needs 2");

  // A raw laser first, then the front laser with the robot's pose: the front laser is the scans,
  // wherever it starts. RLASER lines have FLASER's layout.
  const std::string raw_line = "RAWLASER1 0 -1.57 3.14 1.57 8.0 0.01 0 2 1.5 2.5 0 0.9 h 0.9\n";
  write_file(dir / "both.log", raw_line +
                                   "RLASER 2 5 6 7 7 7 0 0 0 1.0 host 1.0\n"
                                   "FLASER 2 1 2 7 7 7 0 0 0 1.1 host 1.1\n"
                                   "RLASER 2 7 8 7 7 7 0 0.5 0 1.15 host 1.15\n"
                                   "FLASER 2 3 4 7 7 7 1 0 0 1.2 host 1.2\n");
  import_carmen(dir / "both.log", dir / "front.csv");
  const History front = read_history(dir / "front.csv");
  EXPECT_EQ(front.senses, (std::vector<double>{1, 2, 3, 4}));
  meta = nlohmann::json::parse(test::read_file(dir / "front.import.json"));
  EXPECT_EQ(meta["scan_lines"], "FLASER");
  EXPECT_EQ(meta["skipped_lines"]["RLASER"], 2);
  EXPECT_EQ(meta["skipped_lines"]["RAWLASER1"], 1);
  // The rear laser by name: its odometry moves 0.5 m to the left, no advance.
  CarmenImportOptions rear;
  rear.scans = CarmenScans::rlaser;
  import_carmen(dir / "both.log", dir / "rear.csv", rear);
  const History back = read_history(dir / "rear.csv");
  EXPECT_EQ(back.senses, (std::vector<double>{5, 6, 7, 8}));
  EXPECT_EQ(back.actions, (std::vector<double>{0.0, 0.0, 0.0, 0.0}));
  meta = nlohmann::json::parse(test::read_file(dir / "rear.import.json"));
  EXPECT_EQ(meta["pose"], "the RLASER line's odom_x odom_y odom_theta");
  // A log with only the rear laser takes it by itself.
  write_file(dir / "rear.log",
             "RLASER 2 5 6 7 7 7 0 0 0 1.0 host 1.0\n"
             "RLASER 2 7 8 7 7 7 2 0 0 1.15 host 1.15\n");
  import_carmen(dir / "rear.log", dir / "rear_only.csv");
  const History only = read_history(dir / "rear_only.csv");
  EXPECT_EQ(only.actions, (std::vector<double>{0.0, 1.0, 0.0, 0.0}));
  // ROBOTLASER2 has ROBOTLASER1's layout.
  write_file(dir / "robot2.log", two_robotlaser_scans("ROBOTLASER2"));
  import_carmen(dir / "robot2.log", dir / "robot2.csv");
  EXPECT_EQ(read_history(dir / "robot2.csv").actions, (std::vector<double>{0.0, 1.0, 0.0, 0.0}));
}

TEST(ImportCarmen, BadLinesNameTheirLine) {
  TempDir dir;
  const auto error = [&](const std::string& text, const std::string& pose = "scan") {
    write_file(dir / "log", text);
    CarmenImportOptions o;
    o.pose = parse_enum<CarmenPose>(pose, "pose");
    return input_error_of([&] { import_carmen(dir / "log", dir / "h.csv", o); });
  };
  const std::string log = (dir / "log").string();
  EXPECT_EQ(error("# c\nFLASER 3 1 2\n"),
            log +
                ":2: the FLASER line has 4 fields, fewer than the 11 it needs (3 ranges, then x y "
                "theta odom_x odom_y odom_theta) (truncated?)");
  EXPECT_EQ(error("FLASER 2 1 x 0 0 0 0 0 0\n"),
            log + ":1:4: field 4 'x' is not a number (a range may also be inf or nan)");
  EXPECT_EQ(error("FLASER 2 1 2 0 0 0 inf 0 0\n"),
            log + ":1:8: field 8 'inf' is not a finite number");
  EXPECT_EQ(error("FLASER 2.5 1 2 0 0 0 0 0 0\n"),
            log + ":1:2: the number of readings '2.5' is not a count");
  EXPECT_EQ(error("ODOM 1 2 3\n"),
            log +
                ":1: the ODOM line has 4 fields, fewer than the 7 it needs (x y theta tv rv accel) "
                "(truncated?)");
  EXPECT_EQ(error("FLASER 1 1 0 0 0 0 0 0\n", "odom"),
            log + ":1: a FLASER line before any ODOM line");
  EXPECT_EQ(error("FLASER 1 1 0 0 0 0 0 0\nFLASER 2 1 1 0 0 0 0 0 0\n"),
            log + ": the log holds 1 scans; a history needs 2");
  EXPECT_EQ(error("FLASER 0 0 0 0 0 0 0\nFLASER 0 0 0 0 0 0 0\nFLASER 1 1 0 0 0 0 0 0\n"),
            log + ": most of the log's scans hold no range");
  EXPECT_EQ(error("PARAM a b\n"),
            log +
                ": the log holds no laser scans (FLASER, RLASER, ROBOTLASER1, ROBOTLASER2 or "
                "RAWLASER1 to RAWLASER4 lines); its lines: PARAM 1; is this a CARMEN log?");
  EXPECT_EQ(error("Odometry 0 0 0\nLaser 1 2.0\n"),
            log +
                ": the log holds no laser scans (FLASER, RLASER, ROBOTLASER1, ROBOTLASER2 or "
                "RAWLASER1 to RAWLASER4 lines); its lines: Laser 1, Odometry 1; a DP-SLAM log "
                "(Odometry and Laser lines) is read by 'critter import dpslam'");
  EXPECT_EQ(error(""), log +
                           ": the log holds no laser scans (FLASER, RLASER, ROBOTLASER1, "
                           "ROBOTLASER2 or RAWLASER1 to RAWLASER4 lines); is this a CARMEN log?");
  EXPECT_EQ(error("RAWLASER1 0 -1.57 3.14 1.57 8.0 0.01 0 1 1.5 0 1 h 1\n"),
            log + ":1: a RAWLASER1 line before any ODOM line");
  EXPECT_EQ(error("ODOM 0 0 0 0 0 0 1 h 1\nRAWLASER1 0 -1.57 3.14 1.57 8.0 0.01 0 2 1.5 2.5 3\n"),
            log +
                ":2: the RAWLASER1 line has 12 fields, fewer than the 15 it needs (2 ranges, 3 "
                "remissions) (truncated?)");
  // A NUL at the end of a line does not join it to the next and lose an ODOM line.
  EXPECT_EQ(error(std::string("ODOM 0 0 0 0 0 0 1.0 host 1.0\0\nODOM 1 0 0 0 0 0 2 h 2\n", 54)),
            log + ":1:30: the line holds a NUL byte; a log is text");
  // A skipped message whose name is not text is counted under a printable name in import.json.
  write_file(dir / "log",
             "FL\xD3X 1\nFLASER 1 1 0 0 0 0 0 0 1 h 1\nFLASER 1 2 0 0 0 0 0 0 2 h 2\n");
  import_carmen(dir / "log", dir / "ok.csv");
  EXPECT_NE(test::read_file(dir / "ok.import.json").find("\"FL\\\\xD3X\": 1"), std::string::npos)
      << test::read_file(dir / "ok.import.json");
  EXPECT_EQ(input_error_of([&] { import_carmen(dir / "missing", dir / "h.csv"); }),
            "cannot open the log " + (dir / "missing").string());
  EXPECT_FALSE(std::filesystem::exists(dir / "h.csv"));
}

// Scans of another beam count than most (also none) are left out, and the motion to the next kept
// scan spans them; inf and nan readings (no return, as some converters write it) become the log's
// largest finite reading.
TEST(ImportCarmen, OddScansAreLeftOutAndInfiniteRangesBecomeTheLargest) {
  TempDir dir;
  write_file(dir / "log",
             "FLASER 2 1 inf 0 0 0 0 0 0 1.0 h 1.0\n"
             "FLASER 3 5 5 5 0 0 0 0.5 0 0 1.1 h 1.1\n"
             "FLASER 0 0 0 0 0.7 0 0 1.15 h 1.15\n"
             "FLASER 2 nan 2.5 0 0 0 1 0 0 1.2 h 1.2\n"
             "FLASER 2 1.5 -inf 0 0 0 2 0 0 1.3 h 1.3\n");
  const ImportResult result = import_carmen(dir / "log", dir / "h.csv");
  EXPECT_EQ(result.steps, 3u);
  EXPECT_EQ(result.beams, 2u);
  const History h = read_history(dir / "h.csv");
  EXPECT_EQ(h.senses, (std::vector<double>{1, 2.5, 2.5, 2.5, 1.5, 2.5}));
  // Advances of 1 m (over the left-out scan) and 1 m.
  EXPECT_EQ(h.actions, (std::vector<double>{0.0, 1.0, 0.0, 1.0, 0.0, 0.0}));
  const auto meta = nlohmann::json::parse(test::read_file(dir / "h.import.json"));
  EXPECT_EQ(meta["skipped_scans"]["scans"], 2);
  EXPECT_EQ(meta["skipped_scans"]["by_beam_count"]["3"], 1);
  EXPECT_EQ(meta["skipped_scans"]["by_beam_count"]["0"], 1);
  EXPECT_EQ(meta["non_finite_ranges"]["readings"], 3);
  EXPECT_EQ(meta["non_finite_ranges"]["written_as"], 2.5);
  EXPECT_EQ(meta["timestamps"], (std::vector<double>{1.0, 1.2, 1.3}));
  // A log without odd scans or infinite readings says nothing of them.
  write_file(dir / "plain.log", carmen_flaser_log());
  import_carmen(dir / "plain.log", dir / "p.csv");
  const auto plain = nlohmann::json::parse(test::read_file(dir / "p.import.json"));
  EXPECT_FALSE(plain.contains("skipped_scans"));
  EXPECT_FALSE(plain.contains("non_finite_ranges"));
}

// A table of any robot's readings with its pose: the senses are the other columns, by name.
TEST(ImportTable, ColumnsBecomeSensesAndPosesBecomeActions) {
  TempDir dir;
  // Heading in degrees: -0.2 rad = -11.459... degrees; a move of 1 m ahead, then 0.5 m to the
  // left, which at heading -0.2 rad is an advance of 0.5 sin(-0.2).
  write_file(dir / "log.csv",
             "# a robot's log\n"
             "time,x,y,yaw,sonar_0,s_sonar_1,status\n"
             "0.0,0,0,0,1.5,2.5,7\n"
             "0.1,1,0,-11.459155902616464,1.6,2.4,7\n"
             "\n"
             "0.2, 1 ,0.5,-11.459155902616464,1.7,2.3,ok\n");
  TableImportOptions o;
  parse_option(OptionField{"pose"}, "x,y,yaw", o.pose);
  o.heading_unit = HeadingUnit::degrees;
  parse_option(OptionField{"time"}, "time", o.time);
  parse_option(OptionField{"leave_out"}, "status", o.leave_out);
  const ImportResult result = import_table(dir / "log.csv", dir / "h.csv", o);
  EXPECT_EQ(result.steps, 3u);
  EXPECT_EQ(result.beams, 2u);
  const History h = read_history(dir / "h.csv");
  EXPECT_EQ(h.header.senses, (std::vector<std::string>{"s_sonar_0", "s_sonar_1"}));
  EXPECT_EQ(h.senses, (std::vector<double>{1.5, 2.5, 1.6, 2.4, 1.7, 2.3}));
  ASSERT_EQ(h.actions.size(), 6u);
  EXPECT_DOUBLE_EQ(h.actions[0], -1.0);  // the turn of -0.2 rad is the largest
  EXPECT_DOUBLE_EQ(h.actions[1], 1.0);
  EXPECT_DOUBLE_EQ(h.actions[2], 0.0);
  EXPECT_DOUBLE_EQ(h.actions[3], 0.5 * std::sin(-0.2));
  const auto meta = nlohmann::json::parse(test::read_file(dir / "h.import.json"));
  EXPECT_EQ(meta["log_format"], "table");
  EXPECT_EQ(meta["pose"]["columns"], (std::vector<std::string>{"x", "y", "yaw"}));
  EXPECT_EQ(meta["pose"]["heading_unit"], "deg");
  EXPECT_EQ(meta["left_out_columns"], (std::vector<std::string>{"status"}));
  EXPECT_EQ(meta["timestamps"], (std::vector<double>{0.0, 0.1, 0.2}));
  EXPECT_EQ(format_option(o.pose), "x,y,yaw");
}

// The same scans and odometry as a CARMEN log and as a table give the same history.
TEST(ImportTable, ATableOfACarmenLogsScansIsThatLogsHistory) {
  TempDir dir;
  write_file(dir / "log", carmen_flaser_log());
  import_carmen(dir / "log", dir / "carmen.csv");
  const History carmen = read_history(dir / "carmen.csv");
  // The FLASER lines' odometry (x, y, theta per scan), as carmen_flaser_log writes it.
  const double h1 = 0.1;
  const std::vector<double> poses = {
      1.0, 2.0, 0.0, 1.2, 2.0, 0.1, 1.2 + 0.1 * std::cos(h1), 2.0 + 0.1 * std::sin(h1), 0.05};
  std::string table = "r0,r1,r2,x,y,theta\n";
  for (std::size_t t = 0; t < 3; ++t) {
    const double row[6] = {carmen.senses[3 * t], carmen.senses[3 * t + 1], carmen.senses[3 * t + 2],
                           poses[3 * t],         poses[3 * t + 1],         poses[3 * t + 2]};
    for (std::size_t c = 0; c < 6; ++c) {
      char value[32];
      std::snprintf(value, sizeof value, "%.17g", row[c]);
      table += std::string(value) + (c + 1 < 6 ? "," : "\n");
    }
  }
  write_file(dir / "table.csv", table);
  const History from_table = read_table(dir / "table.csv");
  EXPECT_EQ(from_table.senses, carmen.senses);
  EXPECT_EQ(from_table.actions, carmen.actions);
  EXPECT_EQ(from_table.header.senses, (std::vector<std::string>{"s_r0", "s_r1", "s_r2"}));
}

TEST(ImportTable, BadTablesAndOptionsNameTheirFault) {
  TempDir dir;
  const std::string log = (dir / "t.csv").string();
  const auto error = [&](const std::string& text, TableImportOptions o = {}) {
    write_file(dir / "t.csv", text);
    return input_error_of([&] { import_table(dir / "t.csv", dir / "h.csv", o); });
  };
  EXPECT_EQ(error("x,y,heading,a\n0,0,0,1\n"),
            log +
                ":1: the header has no column 'theta' (the pose's heading); its columns are x, "
                "y, heading, a");
  EXPECT_EQ(error("x,y,theta,a,a\n"), log + ":1:5: header column 5 'a' repeats column 4");
  EXPECT_EQ(error("x,y,theta,,a\n"), log + ":1:4: header column 4 has no name");
  EXPECT_EQ(error("x,y,theta,s_a,a\n"),
            log + ":1:5: columns 's_a' and 'a' would both be the sense 's_a'");
  EXPECT_EQ(error("x,y,theta\n0,0,0\n"),
            log +
                ":1: the table has no sense column: every column is the pose, the time or left "
                "out");
  EXPECT_EQ(error("x,y,theta,a\n0,0,0,1\n0,0,0\n"),
            log + ":3: the row has 3 fields but the header has 4");
  EXPECT_EQ(error("x,y,theta,a\n0,0,0,1\n0,0,0,nan\n"),
            log + ":3:4: field 4 'nan' is not a finite number");
  EXPECT_EQ(error("x,y,theta,a\n0,0,0,1\n"), log + ": the log holds 1 scans; a history needs 2");
  EXPECT_EQ(error("# only a comment\n"), log + ": the table is empty: no header line");
  TableImportOptions two;
  parse_option(OptionField{"time"}, "x", two.time);
  EXPECT_EQ(error("x,y,theta,a\n0,0,0,1\n", two), log + ":1:1: column 'x' is named by two options");
  TableImportOptions short_pose;
  parse_option(OptionField{"pose"}, "x,y", short_pose.pose);
  EXPECT_EQ(error("x,y,theta,a\n", short_pose),
            "option pose takes three column names (x, y, heading), got 2");
  EXPECT_FALSE(std::filesystem::exists(dir / "h.csv"));
}

// A DP-SLAM log of 101 scans of 2 beams whose motions grow step by step: turn 0.002 k rad and
// advance 0.1 + 0.001 k m from scan k to k + 1.
std::string growing_motion_log() {
  std::string log;
  double x = 0, y = 0, theta = 0;
  for (std::size_t k = 0; k <= 100; ++k) {
    log += fmt_pose(x, y, theta) + "Laser 2 1.0 2.0\n";
    const double advance = 0.1 + 0.001 * static_cast<double>(k);
    x += advance * std::cos(theta);
    y += advance * std::sin(theta);
    theta += 0.002 * static_cast<double>(k);
  }
  return log;
}

// Each motion is scaled by the 98th percentile of its magnitude (nearest rank), not its largest,
// and clipped; the metadata says so.
TEST(ImportDpslam, MotionsAreScaledByTheir98thPercentileAndClipped) {
  TempDir dir;
  write_file(dir / "log", growing_motion_log());
  const ImportResult result = import_dpslam(dir / "log", dir / "h.csv");
  const History h = read_history(dir / "h.csv");
  const auto meta = nlohmann::json::parse(test::read_file(dir / "h.import.json"));
  EXPECT_EQ(meta, nlohmann::json::parse(result.metadata));
  // 100 motions: the 98th smallest turn is 0.002 * 97, the 98th advance 0.1 + 0.001 * 97.
  const auto& turn = meta["actions"][0];
  EXPECT_NEAR(turn["scale"].get<double>(), 0.194, 1e-9);
  EXPECT_EQ(result.turn_scale, turn["scale"].get<double>());
  EXPECT_EQ(turn["quantile"], 0.98);
  EXPECT_NEAR(turn["largest"].get<double>(), 0.198, 1e-9);
  EXPECT_EQ(turn["clipped_steps"], 2);
  EXPECT_NEAR(meta["actions"][1]["scale"].get<double>(), 0.197, 1e-9);
  EXPECT_EQ(meta["actions"][1]["clipped_steps"], 2);
  EXPECT_NEAR(h.actions[2 * 50], 0.1 / 0.194, 1e-9);
  EXPECT_EQ(h.actions[2 * 98], 1.0);
  EXPECT_EQ(h.actions[2 * 99], 1.0);
  EXPECT_EQ(h.actions[2 * 99 + 1], 1.0);
  // The largest magnitude, as before, with action_quantile 1; the same in memory.
  DpslamImportOptions largest;
  largest.action_quantile = 1.0;
  import_dpslam(dir / "log", dir / "max.csv", largest);
  const auto max_meta = nlohmann::json::parse(test::read_file(dir / "max.import.json"));
  EXPECT_NEAR(max_meta["actions"][0]["scale"].get<double>(), 0.198, 1e-9);
  EXPECT_EQ(max_meta["actions"][0]["clipped_steps"], 0);
  EXPECT_EQ(read_dpslam(dir / "log", largest).actions, read_history(dir / "max.csv").actions);
  largest.action_quantile = 0.0;
  EXPECT_EQ(input_error_of([&] { import_dpslam(dir / "log", dir / "bad.csv", largest); }),
            "option action_quantile takes a number greater than 0 and of at most 1, got '0'");
  CarmenImportOptions carmen;
  carmen.action_quantile = 1.5;
  EXPECT_EQ(input_error_of([&] { read_carmen(dir / "log", carmen); }),
            "option action_quantile takes a number greater than 0 and of at most 1, got '1.5'");
  EXPECT_FALSE(std::filesystem::exists(dir / "bad.csv"));
}

// The real logs of ../shared/data, imported and learned with default flags. Every beam that ever
// changes is in one group with nothing else and the others are dead; the layout keeps the beam
// order (Spearman against beam-index distance, measured 0.957 to 0.995); every beam with a
// sentinel has it at its largest reading, at least 8 m, and its upper fence below it: the
// no-return sets no scale.
struct RealLog {
  const char* file;
  std::size_t scans, beams;
  std::vector<std::size_t> dead;
  std::size_t least_sentinels;  // beams with a sentinel, at least (measured)
};

Model import_and_learn(const RealLog& log, const TempDir& dir, History& history) {
  const std::filesystem::path path = std::filesystem::path(CRITTER_SHARED_DIR) / "data" / log.file;
  const auto csv = dir / "h.csv";
  const ImportResult result =
      std::string(log.file).ends_with(".gz") ? import_carmen(path, csv) : import_dpslam(path, csv);
  EXPECT_EQ(result.steps, log.scans);
  EXPECT_EQ(result.beams, log.beams);
  history = read_history(csv);
  return learn(csv, {});
}

void expect_beams_found(const RealLog& log, const Model& m, const History& h) {
  const std::size_t n = log.beams;
  std::vector<std::size_t> changing, constant;
  for (std::size_t k = 0; k < n; ++k) {
    bool changes = false;
    for (std::size_t t = 1; t < h.steps && !changes; ++t) {
      changes = h.senses[t * n + k] != h.senses[k];
    }
    (changes ? changing : constant).push_back(k);
  }
  EXPECT_EQ(constant, log.dead) << log.file;
  EXPECT_EQ(m.dead, log.dead) << log.file;
  ASSERT_EQ(m.groups, Groups{changing}) << log.file;
  ASSERT_EQ(m.sensoria.size(), 1u) << log.file;
  const Formation& f = m.sensoria[0].formation;
  std::vector<Point> order;
  for (std::size_t k : f.sensors) order.push_back({static_cast<double>(k), 0.0});
  EXPECT_GE(spearman(pairwise_distances(f.positions), pairwise_distances(order)), 0.9) << log.file;
  std::size_t sentinels = 0;
  for (std::size_t k : changing) {
    const SenseScaling& s = m.normalization[k];
    EXPECT_EQ(s.kind, ScalingKind::robust);
    if (!s.sentinel) continue;
    ++sentinels;
    double largest = 0.0;
    for (std::size_t t = 0; t < h.steps; ++t) largest = std::max(largest, h.senses[t * n + k]);
    EXPECT_EQ(*s.sentinel, largest) << log.file << " beam " << k;
    EXPECT_GE(*s.sentinel, 8.0) << log.file << " beam " << k;
    EXPECT_LT(s.high, s.sentinel_edge) << log.file << " beam " << k;
    EXPECT_GT(s.sentinel_share, 0.0);
  }
  EXPECT_GE(sentinels, log.least_sentinels) << log.file;
}

// Whether a model has a turning primitive (|turn| >= 0.6, |advance| <= 0.3) and a travelling
// one (|turn| <= 0.2, advance >= 0.25) on different components: issue 13's check on real logs.
bool turns_and_travels_apart(const Model& m) {
  std::set<std::size_t> turning, travelling;
  for (const Sensorium& s : m.sensoria) {
    if (!s.action_space) continue;
    for (const auto& p : s.action_space->primitives) {
      if (std::abs(p.action[0]) >= 0.6 && std::abs(p.action[1]) <= 0.3) {
        turning.insert(p.component);
      }
      if (std::abs(p.action[0]) <= 0.2 && p.action[1] >= 0.25) travelling.insert(p.component);
    }
  }
  for (std::size_t a : turning) {
    for (std::size_t b : travelling) {
      if (a != b) return true;
    }
  }
  return false;
}

TEST(RealLogs, EveryChangingBeamIsOneGroupInBeamOrderAndNoReturnSetsNoScale) {
  const RealLog logs[] = {{"duke_loop5.log", 551, 181, {}, 181},
                          {"intel-corrected.log.gz", 910, 180, {}, 180},
                          {"csail-corrected.log.gz", 406, 361, {}, 355},
                          {"acapulco-corrected.log.gz", 861, 181, {180}, 175},
                          {"aces-corrected.log.gz", 440, 180, {}, 100}};
  if (!std::filesystem::exists(std::filesystem::path(CRITTER_SHARED_DIR) / "data")) {
    GTEST_SKIP() << "no " << CRITTER_SHARED_DIR << "/data (../shared is absent)";
  }
  for (const RealLog& log : logs) {
    TempDir dir;
    History h;
    const Model m = import_and_learn(log, dir, h);
    expect_beams_found(log, m, h);
    // A turn moves these scans by 4 to 32 beams a step (the median shift motion_levels reads):
    // coarser detectors measure it, and every log yields a turn and a travel. With the paper's
    // detectors alone, only the Duke log did (CSAIL had no significant component at all).
    ASSERT_EQ(m.sensoria.size(), 1u) << log.file;
    EXPECT_GE(m.sensoria[0].motion_levels, 3u) << log.file;
    EXPECT_TRUE(turns_and_travels_apart(m)) << log.file;
  }
}

// The Duke log's robot mostly drives forward and turns in place: imported with default flags,
// it yields a turning primitive (|turn| >= 0.6, |advance| <= 0.3) and a travelling one
// (|turn| <= 0.2, advance >= 0.25) on different components (measured: (-0.73, 0) and (0.91, 0)
// on PC1, (0, 0.91) on PC2). Imported with its motions scaled by their largest (|turn| >= 0.6
// on 1.1% of the steps), the learner's boxes span what the robot did instead (the 98th
// percentile of |turn|, 0.464): its turning primitives are then at the ends of that range.
TEST(RealLogs, TheDukeRobotTurnsAndTravelsAtTheExtremesOfWhatItDid) {
  const std::filesystem::path log =
      std::filesystem::path(CRITTER_SHARED_DIR) / "data" / "duke_loop5.log";
  if (!std::filesystem::exists(log)) GTEST_SKIP() << "no " << log << " (../shared is absent)";
  TempDir dir;
  const auto primitives_of = [](const Model& m) {
    EXPECT_EQ(m.sensoria.size(), 1u);
    EXPECT_TRUE(m.sensoria.at(0).action_space);
    return m.sensoria.at(0).action_space->primitives;
  };
  import_dpslam(log, dir / "duke.csv");
  const Model m = learn(dir / "duke.csv", {});
  EXPECT_TRUE(m.box_ranges.empty());
  primitives_of(m);
  EXPECT_TRUE(turns_and_travels_apart(m));
  DpslamImportOptions largest;
  largest.action_quantile = 1.0;
  import_dpslam(log, dir / "max.csv", largest);
  const Model max = learn(dir / "max.csv", {});
  ASSERT_EQ(max.box_ranges.size(), 2u);
  EXPECT_LT(max.box_ranges[0], 0.5);
  bool extreme = false;
  for (const auto& p : primitives_of(max)) {
    extreme = extreme || (std::abs(p.action[0]) >= 0.7 * max.box_ranges[0] && p.action[1] == 0.0);
  }
  EXPECT_TRUE(extreme);
  const auto json = nlohmann::json::parse(model_json(max));
  EXPECT_EQ(json["sensoria"][0]["action_space"]["box_range"][0], max.box_ranges[0]);
  EXPECT_EQ(json["box_range"], nlohmann::json(max.box_ranges));
  // The paper's boxes, when asked for.
  LearnOptions full;
  full.amvf.box_range = BoxRange::full;
  EXPECT_TRUE(learn(dir / "max.csv", full).box_ranges.empty());
}

}  // namespace
}  // namespace critter
