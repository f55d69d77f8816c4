// The critter command line, run as a user runs it: exit codes, one-line errors, files written.
#include <fcntl.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "util/huge_pages.hpp"

extern char** environ;

namespace critter {
namespace {

using test::read_file;
using test::TempDir;
using test::write_file;

struct Outcome {
  int code = -1;
  std::string out;
  std::string err;
};

// Runs the critter executable with arguments (a shell fragment) and captures everything.
Outcome run(const TempDir& dir, const std::string& arguments) {
  const auto out = dir / "stdout.txt";
  const auto err = dir / "stderr.txt";
  const std::string command = std::string(CRITTER_EXE) + " " + arguments + " >" + out.string() +
                              " 2>" + err.string() + " </dev/null";
  const int status = std::system(command.c_str());
  Outcome result;
  result.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.out = read_file(out);
  result.err = read_file(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return result;
}

int lines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

TEST(Cli, HelpExitsZero) {
  TempDir dir;
  const Outcome r = run(dir, "--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("simulate"), std::string::npos);
  EXPECT_NE(r.out.find("demo"), std::string::npos);
  for (const char* command : {"simulate", "demo", "convert", "info"}) {
    EXPECT_EQ(run(dir, std::string(command) + " --help").code, 0) << command;
  }
}

TEST(Cli, BadUsageExitsTwoWithOneLine) {
  TempDir dir;
  for (const char* arguments : {"", "simulate", "simulate -o x.csv --steps many", "frobnicate",
                                "simulate -o x.csv --world moon"}) {
    const Outcome r = run(dir, arguments);
    EXPECT_EQ(r.code, 2) << arguments;
    EXPECT_EQ(lines(r.err), 1) << arguments << ": " << r.err;
    EXPECT_TRUE(r.err.starts_with("critter: ")) << r.err;
  }
}

TEST(Cli, SimulateWritesHistoryTruthAndFigure) {
  TempDir dir;
  const Outcome r =
      run(dir, "simulate --world critter --steps 500 --seed 3 -o " + (dir / "h.csv").string() +
                   " --figure " + (dir / "w.svg").string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "h.csv"));
  EXPECT_TRUE(std::filesystem::exists(dir / "h.truth.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "w.svg"));
  const Outcome again =
      run(dir, "simulate --steps 500 --seed 3 --sonar-range 50 --wall_contact align -o " +
                   (dir / "h2.csv").string());
  EXPECT_EQ(again.code, 0) << again.err;
  EXPECT_TRUE(read_file(dir / "h.csv") == read_file(dir / "h2.csv"));
}

TEST(Cli, BadHistoryExitsTwoWithTheReadersMessage) {
  TempDir dir;
  write_file(dir / "bad.csv", "s_a,s_b\n1,2\n3,x\n");
  const Outcome r = run(dir, "info " + (dir / "bad.csv").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "critter: " + (dir / "bad.csv").string() +
                       ":3:2: column 's_b': 'x' is not a number; values must be finite decimals "
                       "such as 0.25 or -1e-3\n");
}

TEST(Cli, ConvertOfABadHistoryLeavesNoOutput) {
  TempDir dir;
  write_file(dir / "bad.csv", "s_a,a_b\n1,0\n2,0\n3,7\n");
  const Outcome r =
      run(dir, "convert " + (dir / "bad.csv").string() + " -o " + (dir / "out.csv").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "out.csv.partial"));
}

TEST(Cli, ConvertRoundTripsThroughNpy) {
  TempDir dir;
  ASSERT_EQ(run(dir, "simulate --steps 200 -o " + (dir / "h.csv").string()).code, 0);
  ASSERT_EQ(run(dir, "convert " + (dir / "h.csv").string() + " -o " + (dir / "npy").string() +
                         " --format npy")
                .code,
            0);
  ASSERT_EQ(
      run(dir, "convert " + (dir / "npy").string() + " -o " + (dir / "back.csv").string()).code, 0);
  EXPECT_TRUE(read_file(dir / "h.csv") == read_file(dir / "back.csv"));
}

TEST(Cli, InfoPrintsSizeAndRanges) {
  TempDir dir;
  write_file(dir / "h.csv", "s_a,a_b\n1,0\n-2.5,0.5\n");
  const Outcome r = run(dir, "info " + (dir / "h.csv").string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("2 steps, 1 senses, 1 actions"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("-2.5"), std::string::npos) << r.out;
}

TEST(Cli, DemoWritesItsFilesAndSaysWhere) {
  TempDir dir;
  const Outcome r = run(dir, "demo --steps 1000 -o " + (dir / "demo").string());
  EXPECT_EQ(r.code, 0) << r.err;
  for (const char* name : {"history.csv", "history.truth.json", "world.svg"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "demo" / name)) << name;
    EXPECT_NE(r.out.find((dir / "demo" / name).string()), std::string::npos) << r.out;
  }
}

TEST(Cli, UnwritableOutputExitsTwo) {
  TempDir dir;
  const Outcome r = run(dir, "simulate --steps 10 -o " + (dir / "missing" / "h.csv").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("check that its folder exists"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace critter

namespace critter {
namespace {

TEST(Cli, LearnWritesTheModelAndSaysWhatItFound) {
  TempDir dir;
  ASSERT_EQ(run(dir, "simulate --steps 3000 -o " + (dir / "h.csv").string()).code, 0);
  const Outcome r = run(dir, "learn " + (dir / "h.csv").string() + " -o " + (dir / "out").string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16)"), std::string::npos) << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "model.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "out" / "formation_0.svg"));
  const Outcome fixed = run(dir, "learn " + (dir / "h.csv").string() + " -o " +
                                     (dir / "out2").string() + " --threshold 0.6 --min-group 16");
  EXPECT_EQ(fixed.code, 0) << fixed.err;
  EXPECT_NE(fixed.out.find("threshold 0.6000 (given)"), std::string::npos) << fixed.out;
  EXPECT_EQ(fixed.out.find("time pass 1:"), std::string::npos);
  // --timings lists every stage; --threads 1 and --spill false change nothing in the model.
  const Outcome timed =
      run(dir, "learn " + (dir / "h.csv").string() + " -o " + (dir / "out3").string() +
                   " --timings --threads 1 --spill false");
  EXPECT_EQ(timed.code, 0) << timed.err;
  for (const char* stage :
       {"pass 1", "metrics and groups", "formation", "pass 2", "action space"}) {
    EXPECT_NE(timed.out.find(std::string("  time ") + stage + ": "), std::string::npos)
        << timed.out;
  }
  // And pass 1's d1 sums against the pair kernel's speed here, pass 2's motion fields of every
  // step (3 000 steps) against the detectors' speed (the spill is off: no spill ceiling).
  EXPECT_NE(timed.out.find("  ceiling of pass 1: its "), std::string::npos) << timed.out;
  EXPECT_NE(timed.out.find(" pair-steps take "), std::string::npos) << timed.out;
  // And its statistics, of the 3 000 steps, against a state adding a block over and over.
  EXPECT_NE(timed.out.find("  ceiling of pass 1: its 3000 steps of statistics take "),
            std::string::npos)
      << timed.out;
  EXPECT_NE(timed.out.find("  ceiling of pass 2: its 3000 steps of motion fields take "),
            std::string::npos)
      << timed.out;
  EXPECT_NE(timed.out.find(" M steps/s on 1 thread, 512 steps over and over)"), std::string::npos)
      << timed.out;
  EXPECT_EQ(timed.out.find("MB from the spill"), std::string::npos) << timed.out;
  // Both passes parsed the file (no spill), against the reader's speed on its first steps; and
  // each pass against the sum of its ceilings.
  for (const char* pass : {"pass 1", "pass 2"}) {
    EXPECT_NE(timed.out.find(std::string("  ceiling of ") + pass +
                             ": its 3000 steps from the history files take "),
              std::string::npos)
        << timed.out;
    EXPECT_NE(timed.out.find(std::string("  ") + pass + " against its ceilings: "),
              std::string::npos)
        << timed.out;
  }
  EXPECT_NE(timed.out.find("one reader on the first 3000 steps over and over, times 1 thread)"),
            std::string::npos)
      << timed.out;
  EXPECT_EQ(read_file(dir / "out3" / "model.json"), read_file(dir / "out" / "model.json"));
}

// The laser world's sentinel and masks from the command line; learn says which senses are dead,
// and its model (scaled, with sentinels, either sentinel mode) is the same bits for any thread
// count and with or without the spill.
TEST(Cli, ALaserWithZeroForNoReturnAndMaskedBeamsThroughSimulateAndLearn) {
  TempDir dir;
  const std::string h = (dir / "h.csv").string();
  const Outcome simulated = run(dir,
                                "simulate --world laser --beams 40 --max-range 25 --sentinel zero "
                                "--masked 4 --masked-beams 20-21 --steps 3000 -o " +
                                    h);
  ASSERT_EQ(simulated.code, 0) << simulated.err;
  const auto truth = nlohmann::json::parse(read_file(dir / "h.truth.json"));
  EXPECT_EQ(truth["parameters"]["masked"], nlohmann::json::array({0, 1, 20, 21, 38, 39}));
  const Outcome r = run(dir, "learn " + h + " -o " + (dir / "a").string() + " --threads 2");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("6 dead senses (never changed, in no group): 0 1 20 21 38 39"),
            std::string::npos)
      << r.out;
  const Outcome one =
      run(dir, "learn " + h + " -o " + (dir / "b").string() + " --threads 1 --spill false");
  EXPECT_EQ(one.code, 0) << one.err;
  EXPECT_EQ(read_file(dir / "a" / "model.json"), read_file(dir / "b" / "model.json"));
  for (const char* threads : {"1", "2"}) {
    const Outcome m = run(dir, "learn " + h + " -o " + (dir / "m").string() + threads +
                                   " --sentinel-mode missing --threads " + threads);
    EXPECT_EQ(m.code, 0) << m.err;
  }
  EXPECT_EQ(read_file(dir / "m1" / "model.json"), read_file(dir / "m2" / "model.json"));
  const auto model = nlohmann::json::parse(read_file(dir / "m1" / "model.json"));
  EXPECT_EQ(model["parameters"]["sentinel_mode"], "missing");
  EXPECT_EQ(model["parameters"]["fence"], 1.5);
  EXPECT_EQ(model["parameters"]["box_range"], "auto");
  EXPECT_EQ(model["dead"], nlohmann::json::array({0, 1, 20, 21, 38, 39}));
  EXPECT_EQ(model["normalization"][5]["sentinel"], 0.0);
  EXPECT_EQ(model["normalization"][5]["kind"], "robust");
  const Outcome fence = run(dir, "learn " + h + " -o " + (dir / "c").string() + " --fence -1");
  EXPECT_EQ(fence.code, 2);
  EXPECT_EQ(fence.err, "critter: option fence takes a number from 0 to 1000000, got '-1'\n");
  EXPECT_FALSE(std::filesystem::exists(dir / "c"));
  const Outcome masked = run(dir, "simulate --world laser --masked-beams 3,x -o " + h);
  EXPECT_EQ(masked.code, 2);
  EXPECT_NE(masked.err.find("'x' is neither a beam index nor a range"), std::string::npos)
      << masked.err;
}

TEST(Cli, SeveralFilesLearnAsOneFileWithAnEpisodeColumn) {
  TempDir dir;
  const std::string one = (dir / "one.csv").string();
  ASSERT_EQ(run(dir, "simulate --steps 6000 --episodes 2 --seed 4 -o " + one).code, 0);
  // The two episodes as files of their own, without the label column (written last).
  const std::string text = read_file(dir / "one.csv");
  std::string header = text.substr(0, text.find('\n'));
  ASSERT_TRUE(header.ends_with(",episode")) << header;
  header.resize(header.size() - 8);
  std::string parts[2] = {header + "\n", header + "\n"};
  for (std::size_t at = text.find('\n') + 1; at < text.size();) {
    const std::size_t end = text.find('\n', at);
    const std::string row = text.substr(at, end - at);
    const std::size_t comma = row.rfind(',');
    parts[row.substr(comma + 1) == "1" ? 1 : 0] += row.substr(0, comma) + "\n";
    at = end + 1;
  }
  write_file(dir / "a.csv", parts[0]);
  write_file(dir / "b.csv", parts[1]);
  EXPECT_EQ(lines(parts[0]) + lines(parts[1]), 6002);
  const Outcome whole = run(dir, "learn " + one + " -o " + (dir / "m1").string());
  ASSERT_EQ(whole.code, 0) << whole.err;
  const Outcome split = run(dir, "learn " + (dir / "a.csv").string() + " " +
                                     (dir / "b.csv").string() + " -o " + (dir / "m2").string());
  ASSERT_EQ(split.code, 0) << split.err;
  EXPECT_EQ(read_file(dir / "m2" / "model.json"), read_file(dir / "m1" / "model.json"));
  EXPECT_NE(read_file(dir / "m1" / "model.json").find("\"episodes\": 2"), std::string::npos);
  // A file with other columns: exit 2, one line naming it, nothing written.
  write_file(dir / "c.csv", "s_other,a_turn\n0,0\n1,0\n");
  const Outcome bad = run(dir, "learn " + (dir / "a.csv").string() + " " +
                                   (dir / "c.csv").string() + " -o " + (dir / "m3").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(lines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find((dir / "c.csv").string() + ": its columns differ from those of"),
            std::string::npos)
      << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "m3"));
}

TEST(Cli, LearnOnBadInputExitsTwoAndWritesNothing) {
  TempDir dir;
  write_file(dir / "bad.csv", "s_a,s_b\n1,2\n3,4,5\n");
  const Outcome r =
      run(dir, "learn " + (dir / "bad.csv").string() + " -o " + (dir / "out").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(lines(r.err), 1) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "model.json"));
  const Outcome t = run(dir, "learn " + (dir / "bad.csv").string() + " -o " +
                                 (dir / "out").string() + " --threshold lots");
  EXPECT_EQ(t.code, 2);
  EXPECT_EQ(t.err,
            "critter: option threshold takes auto or a number from 0 to 1000000, got 'lots'\n");
}

}  // namespace
}  // namespace critter

namespace critter {
namespace {

TEST(Cli, DemoRunsEveryStageAndDiagnoses) {
  TempDir dir;
  const Outcome r = run(dir, "demo --steps 15000 -o " + (dir / "demo").string());
  EXPECT_EQ(r.code, 0) << r.err;
  for (const char* name : {"model.json", "diagnosis.json", "amvf_0.svg", "formation_0.svg"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "demo" / name)) << name;
  }
  EXPECT_NE(r.out.find("primitive (0.91, -0.91) of PC1: turn, period 17.59"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("primitive (0.00, 0.91) of PC2: travel"), std::string::npos) << r.out;
}

TEST(Cli, TheEyeWithItsRetinaOptionThroughSimulateLearnAndDiagnose) {
  TempDir dir;
  const auto history = (dir / "eye.csv").string();
  Outcome r = run(dir, "simulate --world eye --retina 4 --steps 500 --seed 2 -o " + history);
  ASSERT_EQ(r.code, 0) << r.err;
  const std::string csv = read_file(dir / "eye.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "s_r0_c0,s_r0_c1,s_r0_c2,s_r0_c3,s_r1_c0,s_r1_c1,s_r1_c2,s_r1_c3,s_r2_c0,s_r2_c1,"
            "s_r2_c2,s_r2_c3,s_r3_c0,s_r3_c1,s_r3_c2,s_r3_c3,a_dx,a_dy,a_turn");
  EXPECT_NE(read_file(dir / "eye.truth.json").find("\"retina\": 4"), std::string::npos);
  // The world's own options reach it: a retina of 1 is refused by the eye.
  r = run(dir, "simulate --world eye --retina 1 --steps 10 -o " + (dir / "x.csv").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "critter: option retina takes an integer from 2 to 64, got '1'\n");
  // And diagnose takes the same options: a turn of 90 degrees a step has a period of 4.
  write_file(dir / "model.json",
             "{\"format\": \"critter-model\", \"actions\": [\"a_dx\", \"a_dy\", \"a_turn\"], "
             "\"sensoria\": [{\"action_space\": {\"primitives\": [{\"component\": 0, "
             "\"sign\": 1, \"action\": [0, 0, 1]}]}}]}");
  r = run(dir, "diagnose --world eye --retina 4 --max_turn_deg 90 --starts 3 --model " +
                   (dir / "model.json").string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("primitive (0.00, 0.00, 1.00) of PC1: turn, period 4.000"),
            std::string::npos)
      << r.out;
}

TEST(Cli, LearnWarnsWhenItDiagnosesInAnotherBodyThanTheHistorys) {
  TempDir dir;
  const auto history = (dir / "h.csv").string();
  ASSERT_EQ(run(dir, "simulate -q --steps 600 --max_turn_deg 10 -o " + history).code, 0);
  Outcome r = run(dir, "learn -q " + history + " -o " + (dir / "m").string() +
                           " --diagnose critter --starts 2");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "critter: warning: the diagnosis acts in another body than " + history +
                       "'s truth file describes (max_turn_deg: 10.0 in the history, 22.5 "
                       "here); give the world flags of its simulate again\n");
  r = run(dir, "learn -q " + history + " -o " + (dir / "m").string() +
                   " --diagnose critter --starts 2 --max_turn_deg 10");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
}

TEST(Cli, DiagnoseWritesBesideTheModelAndRefusesAMismatch) {
  TempDir dir;
  ASSERT_EQ(run(dir, "demo --steps 15000 -o " + (dir / "demo").string()).code, 0);
  std::filesystem::remove(dir / "demo" / "diagnosis.json");
  const Outcome r = run(
      dir, "diagnose --world critter --starts 3 --model " + (dir / "demo" / "model.json").string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "demo" / "diagnosis.json"));
  write_file(dir / "bad.json", "{\"format\": \"critter-model\", \"actions\": [\"a_0\"]}");
  const Outcome bad = run(dir, "diagnose --model " + (dir / "bad.json").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(bad.err,
            "critter: the model has 1 action components but world 'critter' takes 2; diagnose "
            "with the world the history came from\n");
  write_file(dir / "broken.json", "{");
  EXPECT_EQ(run(dir, "diagnose --model " + (dir / "broken.json").string()).code, 2);
}

}  // namespace
}  // namespace critter

namespace critter {
namespace {

TEST(Cli, ImportDpslamThenLearnWithoutFlags) {
  TempDir dir;
  // A robot driving straight at a constant speed: the senses are learned, the actions are
  // all one box, so there is no action space, and that is said, not an error.
  std::string log;
  char field[64];
  for (int scan = 0; scan < 40; ++scan) {
    std::snprintf(field, sizeof field, "Odometry %g 0 %g\nLaser 12", 0.1 * scan, 0.01 * scan);
    log += field;
    for (int beam = 0; beam < 12; ++beam) {
      std::snprintf(field, sizeof field, " %g",
                    1.0 + 0.1 * beam + 0.05 * ((scan * 7 + beam * 3) % 11));
      log += field;
    }
    log += '\n';
  }
  write_file(dir / "log", log);
  const Outcome r =
      run(dir, "import dpslam " + (dir / "log").string() + " -o " + (dir / "h.csv").string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "h.import.json"));
  EXPECT_NE(r.out.find("the 0.98 quantiles of their magnitudes; 0 and 0 steps clipped"),
            std::string::npos)
      << r.out;
  const Outcome q = run(dir, "import dpslam " + (dir / "log").string() + " -o " +
                                 (dir / "q.csv").string() + " --action-quantile 0.5");
  EXPECT_EQ(q.code, 0) << q.err;
  EXPECT_EQ(nlohmann::json::parse(read_file(dir / "q.import.json"))["actions"][0]["quantile"], 0.5);
  const Outcome learned =
      run(dir, "learn " + (dir / "h.csv").string() + " -o " + (dir / "out").string());
  EXPECT_EQ(learned.code, 0) << learned.err;
  EXPECT_NE(learned.out.find("no action space: only 1 action boxes"), std::string::npos)
      << learned.out;
  write_file(dir / "bad", "Odometry 0 0 0\nLaser 3 1 2\n");
  const Outcome bad =
      run(dir, "import dpslam " + (dir / "bad").string() + " -o " + (dir / "b.csv").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(bad.err, "critter: " + (dir / "bad").string() +
                         ":2: the Laser line announces 3 ranges but holds 2 (truncated?)\n");
}

}  // namespace
}  // namespace critter

namespace critter {
namespace {

TEST(Cli, ImportCarmenFromGzipSaysHowRegularTheStepsAre) {
  TempDir dir;
  std::string log = "# CARMEN Logfile\n";
  char line[256];
  for (int scan = 0; scan < 30; ++scan) {
    // Scans every 0.1 s, but for one late scan.
    const double time = 0.1 * scan + (scan == 20 ? 0.3 : 0.0);
    std::snprintf(line, sizeof line, "FLASER 3 %g %g %g 0 0 0 %g 0 %g %.3f host %.3f\n",
                  1.0 + 0.01 * scan, 2.0, 3.0 - 0.01 * scan, 0.05 * scan, 0.02 * (scan % 3), time,
                  time);
    log += line;
  }
  write_file(dir / "run.log", log);
  ASSERT_EQ(std::system(("gzip " + (dir / "run.log").string()).c_str()), 0);
  const Outcome r = run(
      dir, "import carmen " + (dir / "run.log.gz").string() + " -o " + (dir / "run.csv").string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("critter import: 30 scans of 3 beams"), std::string::npos) << r.out;
  // The late scan makes two irregular steps of 29: 0.4 s before it and -0.2 s after it.
  EXPECT_NE(r.out.find("time: median step 0.1 s, 2 of 29 steps irregular"), std::string::npos)
      << r.out;
  const Outcome bad =
      run(dir, "import carmen " + (dir / "none.log").string() + " -o " + (dir / "x.csv").string());
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(bad.err, "critter: cannot open the log " + (dir / "none.log").string() + "\n");
}

}  // namespace
}  // namespace critter

namespace critter {
namespace {

// Every file below a folder, recursively (names relative to it).
std::vector<std::string> files_below(const std::filesystem::path& folder) {
  std::vector<std::string> out;
  if (!std::filesystem::exists(folder)) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(folder)) {
    out.push_back(std::filesystem::relative(e.path(), folder).string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(Cli, AbsurdFlagsAreRefusedAtOnceWithWhatTheyTake) {
  TempDir dir;
  const std::string h = (dir / "h.csv").string();
  const std::pair<std::string, std::string> cases[] = {
      {"simulate --steps -5 -o " + h,
       "critter: option steps takes an integer from 2 to 1000000000000, got '-5'\n"},
      {"simulate --seed -1 -o " + h,
       "critter: option seed takes an integer of at least 0, got '-1'\n"},
      {"learn x.csv -o out --threads -1",
       "critter: option threads takes an integer from 0 to 4096, got '-1'\n"},
      {"learn x.csv -o out --bins 18446744073709551615",
       "critter: option bins takes an integer from 1 to 10000, got '18446744073709551615'\n"},
      {"learn x.csv -o out --bins 100000000",
       "critter: option bins takes an integer from 1 to 10000, got '100000000'\n"},
      {"learn x.csv -o out --weight_power nan",
       "critter: option weight_power takes a number from 0 to 16, got 'nan'\n"},
      {"learn x.csv -o out --iterations 0",
       "critter: option iterations takes an integer from 1 to 10000000, got '0'\n"},
      {"learn x.csv -o out --tolerance -1",
       "critter: option tolerance takes a number from 0 to 1, got '-1'\n"},
      {"learn x.csv -o out --noise_factor -5",
       "critter: option noise_factor takes a number from 0 to 1000000, got '-5'\n"},
      {"learn x.csv -o out --max_components 0",
       "critter: option max_components takes an integer from 1 to 1000, got '0'\n"},
      {"learn x.csv -o out --degenerate_ratio 2",
       "critter: option degenerate_ratio takes a number from 0 to 1, got '2'\n"},
      {"learn x.csv -o out --diagnose critter --starts 0",
       "critter: option starts takes an integer from 1 to 1000000, got '0'\n"},
      {"simulate --max_turn_deg 1e308 -o " + h,
       "critter: option max_turn_deg takes a number from 0 to 180, got '1e308'\n"},
  };
  for (const auto& [arguments, message] : cases) {
    const Outcome r = run(dir, arguments);
    EXPECT_EQ(r.code, 2) << arguments;
    EXPECT_EQ(r.err, message) << arguments;
  }
  EXPECT_EQ(files_below(dir.path()), std::vector<std::string>{}) << "nothing written";
}

TEST(Cli, ErrorsOfTheMachineAreBadInputAndLeaveNothing) {
  TempDir dir;
  ASSERT_EQ(run(dir, "simulate --steps 500 -q -o " + (dir / "h.csv").string()).code, 0);
  std::filesystem::create_directory(dir / "folder.csv");
  // An existing folder where a file is to go.
  Outcome r =
      run(dir, "convert " + (dir / "h.csv").string() + " -o " + (dir / "folder.csv").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.err, "critter: cannot write " + (dir / "folder.csv").string() +
                       ": Is a directory; it is a folder; name a file\n");
  // A figure that cannot be written stops simulate before it writes the history.
  r = run(dir, "simulate --steps 500 -q -o " + (dir / "s.csv").string() + " --figure " +
                   (dir / "folder.csv").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("it is a folder; name a file"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "s.csv"));
  EXPECT_FALSE(std::filesystem::exists(dir / "s.truth.json"));
  // A full disk, as a file size limit makes it: exit 2, a message, no file and no folder left.
  r = run(dir, "learn " + (dir / "h.csv").string() + " -o " + (dir / "out" / "deep").string() +
                   " -q; true");
  ASSERT_TRUE(std::filesystem::exists(dir / "out" / "deep" / "model.json"));
  std::filesystem::remove_all(dir / "out");
  const std::string limited = "sh -c 'ulimit -f 8; exec " + std::string(CRITTER_EXE) +
                              " simulate --steps 20000 -q -o " + (dir / "big.csv").string() + "'";
  const int status = std::system((limited + " 2>" + (dir / "err.txt").string()).c_str());
  EXPECT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 2);
  const std::string err = read_file(dir / "err.txt");
  EXPECT_NE(err.find("critter: cannot write " + (dir / "big.csv").string() +
                     ": File too large; free some space or write elsewhere"),
            std::string::npos)
      << err;
  std::filesystem::remove(dir / "err.txt");
  std::filesystem::remove_all(dir / "folder.csv");
  EXPECT_EQ(files_below(dir.path()), (std::vector<std::string>{"h.csv", "h.truth.json"}));
  // A learn that fails removes the output folders it created.
  write_file(dir / "bad.csv", "s_a,s_b\n1,2\n");
  r = run(dir, "learn " + (dir / "bad.csv").string() + " -o " + (dir / "new" / "model").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "new"));
}

// A spill that meets a full disk (a file size limit below its 3.7 MB, above every file of the
// model's) is dropped, and pass 2 parses the history again: the same model, and no bytes from
// the spill in --timings.
TEST(Cli, ASpillThatMeetsAFullDiskIsDroppedAndTheHistoryParsedAgain) {
  TempDir dir;
  const std::string h = (dir / "h.csv").string();
  ASSERT_EQ(run(dir, "simulate --steps 20000 -q -o " + h).code, 0);
  const Outcome free = run(dir, "learn " + h + " -q --timings -o " + (dir / "a").string());
  ASSERT_EQ(free.code, 0) << free.err;
  EXPECT_NE(free.out.find("MB from the spill"), std::string::npos) << free.out;
  // (ulimit -f counts blocks of 512 bytes in some shells, of 1024 in others: 1 or 2 MB.)
  const std::string limited = "sh -c 'ulimit -f 2048; exec " + std::string(CRITTER_EXE) +
                              " learn " + h + " -q --timings -o " + (dir / "b").string() + "' >" +
                              (dir / "out.txt").string() + " 2>&1";
  const int status = std::system(limited.c_str());
  const std::string out = read_file(dir / "out.txt");
  ASSERT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : -1, 0) << out;
  EXPECT_NE(out.find("time pass 2"), std::string::npos) << out;
  EXPECT_EQ(out.find("MB from the spill"), std::string::npos) << out;
  EXPECT_EQ(read_file(dir / "b" / "model.json"), read_file(dir / "a" / "model.json"));
}

TEST(Cli, AnotherToolsTruthFileIsNotedAndLeftOut) {
  TempDir dir;
  ASSERT_EQ(run(dir, "simulate --steps 3000 -q -o " + (dir / "h.csv").string()).code, 0);
  write_file(dir / "h.truth.json", R"({"robot": "other", "senses": 21, "truth": 3})");
  Outcome r = run(dir, "learn " + (dir / "h.csv").string() + " -o " + (dir / "m").string());
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "critter: note: " + (dir / "h.truth.json").string() +
                       " is not a critter truth file; the report leaves it out\n");
  EXPECT_NE(read_file(dir / "m" / "report.html").find("No truth file"), std::string::npos);
  // One that claims to be critter's but is malformed is bad input.
  write_file(dir / "h.truth.json", R"({"format": "critter-truth", "senses": [{"index": "x"}]})");
  r = run(dir, "learn " + (dir / "h.csv").string() + " -o " + (dir / "m2").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("a malformed critter truth file"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "m2"));
}

TEST(Cli, KilledCommandsLeaveNoFileNoSpillAndNoFolder) {
  TempDir dir;
  const auto spills = dir / "tmp";
  std::filesystem::create_directory(spills);
  ASSERT_EQ(run(dir, "simulate --steps 400000 -q -o " + (dir / "h.csv").string()).code, 0);
  for (const char* signal : {"TERM", "INT", "KILL"}) {
    for (int delay_ms : {30, 120, 250}) {
      const std::string command = "TMPDIR=" + spills.string() + " " + CRITTER_EXE + " learn " +
                                  (dir / "h.csv").string() + " -q -o " + (dir / "out").string() +
                                  " & pid=$!; sleep " + std::to_string(delay_ms / 1000.0) +
                                  "; kill -" + signal + " $pid 2>/dev/null; wait $pid";
      std::system(("sh -c '" + command + "' >/dev/null 2>&1").c_str());
      // Either it finished (the whole model is there) or nothing of it is.
      const auto left = files_below(dir / "out");
      const bool whole = std::find(left.begin(), left.end(), "report.html") != left.end();
      EXPECT_TRUE(left.empty() || whole) << signal << " after " << delay_ms << " ms";
      for (const auto& name : left) {
        EXPECT_EQ(name.find(".partial"), std::string::npos) << name;
      }
      EXPECT_EQ(files_below(spills), std::vector<std::string>{}) << signal;
      std::filesystem::remove_all(dir / "out");
    }
  }
}

TEST(Cli, AsksForHugePagesOnlyWhereTheKernelWaitsToBeAsked) {
  using detail::tunables_for_huge_pages;
  const std::string_view madvise = "always [madvise] never\n";
  EXPECT_EQ(tunables_for_huge_pages(nullptr, madvise), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(tunables_for_huge_pages("", madvise), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(tunables_for_huge_pages("glibc.cpu.hwcaps=-AVX2", madvise),
            "glibc.cpu.hwcaps=-AVX2:glibc.malloc.hugetlb=1");
  // A user who set the tunable, to 0 or to 1, keeps it; so does a process started again.
  EXPECT_EQ(tunables_for_huge_pages("glibc.malloc.hugetlb=0", madvise), std::nullopt);
  EXPECT_EQ(tunables_for_huge_pages("glibc.cpu.hwcaps=-AVX2:glibc.malloc.hugetlb=1", madvise),
            std::nullopt);
  EXPECT_EQ(tunables_for_huge_pages(nullptr, "[always] madvise never\n"), std::nullopt);
  EXPECT_EQ(tunables_for_huge_pages(nullptr, "always madvise [never]\n"), std::nullopt);
  EXPECT_EQ(tunables_for_huge_pages(nullptr, ""), std::nullopt);
}

#if defined(__GLIBC__)
// Whether malloc is the sanitizer's, not glibc's.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kSanitizerMalloc = true;
#elif defined(__has_feature)
constexpr bool kSanitizerMalloc = __has_feature(address_sanitizer);
#else
constexpr bool kSanitizerMalloc = false;
#endif

TEST(Cli, PaddedHeapsGrowByThePadAtLeast) {
  if (kSanitizerMalloc) GTEST_SKIP() << "malloc here is AddressSanitizer's, which has no pad";
  // Blocks of 100 KB (below malloc's mmap threshold) taken until the heap grows: it grows by the
  // pad and more, where an unpadded heap grows by little more than the block.
  ASSERT_TRUE(detail::pad_the_heaps());
  const std::size_t before = ::mallinfo2().arena;
  std::vector<void*> blocks;
  std::size_t grown = 0;
  while (grown == 0 && blocks.size() < 4096) {
    blocks.push_back(std::malloc(100 << 10));
    ASSERT_NE(blocks.back(), nullptr);
    grown = ::mallinfo2().arena - before;
  }
  EXPECT_GE(grown, detail::kHeapPadBytes) << blocks.size() << " blocks";
  for (void* block : blocks) std::free(block);
}

// A block of 30 MB that the heap has no room for is mapped on its own, except while
// HeapKeepsBigBlocks lives: then the heap grows for it; and after, it is mapped again. (The heap
// is trimmed first, so that its free top cannot hold the block.)
TEST(Cli, BigBlocksComeFromTheHeapWhileItKeepsThem) {
  if (kSanitizerMalloc) GTEST_SKIP() << "malloc here is AddressSanitizer's";
  ASSERT_TRUE(detail::pad_the_heaps());
  constexpr std::size_t kBig = std::size_t{30} << 20;
  // Whether a fresh block of kBig is a mapping of its own.
  const auto mapped_alone = [&] {
    ::malloc_trim(0);
    const std::size_t before = ::mallinfo2().hblks;
    void* block = std::malloc(kBig);
    [[maybe_unused]] static void* volatile seen;  // so that the compiler keeps the block
    seen = block;
    const bool alone = ::mallinfo2().hblks == before + 1;
    std::free(block);
    return alone;
  };
  EXPECT_TRUE(mapped_alone());
  {
    const detail::HeapKeepsBigBlocks kept;
    EXPECT_FALSE(mapped_alone());
  }
  EXPECT_TRUE(mapped_alone());
}
#endif

// The GLIBC_TUNABLES that a critter process started with `tunables` (unset when nullptr) runs
// under (as /proc shows them), once it reads its history: it is given a FIFO, whose opening for
// writing returns once critter has opened it, after any restart. Then it is fed a small history and
// must succeed.
std::string tunables_of_a_running_critter(const TempDir& dir, const char* tunables) {
  const auto fifo = dir / "fifo.csv";
  std::filesystem::remove(fifo);
  EXPECT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::vector<std::string> variables;
  for (char** e = environ; *e != nullptr; ++e) {
    if (!std::string_view(*e).starts_with("GLIBC_TUNABLES=")) variables.emplace_back(*e);
  }
  if (tunables != nullptr) variables.push_back(std::string("GLIBC_TUNABLES=") + tunables);
  std::vector<char*> envp;
  for (auto& v : variables) envp.push_back(v.data());
  envp.push_back(nullptr);
  std::string exe = CRITTER_EXE, command = "info", path = fifo.string();
  std::vector<char*> argv = {exe.data(), command.data(), path.data(), nullptr};
  pid_t pid = 0;
  EXPECT_EQ(::posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), envp.data()), 0);
  const int fd = ::open(fifo.c_str(), O_WRONLY);
  EXPECT_GE(fd, 0);
  const std::string environment = read_file("/proc/" + std::to_string(pid) + "/environ");
  // Started again or not, the process keeps its name (ps, top and pkill find it by it).
  EXPECT_EQ(read_file("/proc/" + std::to_string(pid) + "/comm"),
            std::filesystem::path(exe).filename().string() + "\n");
  const std::string history = "s_a,s_b,a_c\n0,1,0.5\n1,0,-0.5\n0.5,0.5,0\n";
  EXPECT_EQ(::write(fd, history.data(), history.size()), static_cast<ssize_t>(history.size()));
  ::close(fd);
  int status = 0;
  EXPECT_EQ(::waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  std::string found = "<unset>";
  for (std::size_t at = 0; at < environment.size();) {
    const std::size_t end = std::min(environment.find('\0', at), environment.size());
    const std::string_view variable(environment.data() + at, end - at);
    if (variable.starts_with("GLIBC_TUNABLES=")) found = variable.substr(15);
    at = end + 1;
  }
  return found;
}

TEST(Cli, RunsWithHugePagesWhereTheKernelWaitsToBeAsked) {
  TempDir dir;
  const std::string policy = read_file("/sys/kernel/mm/transparent_hugepage/enabled");
  const bool asks = policy.find("[madvise]") != std::string::npos;
  EXPECT_EQ(tunables_of_a_running_critter(dir, nullptr),
            asks ? "glibc.malloc.hugetlb=1" : "<unset>")
      << policy;
  EXPECT_EQ(tunables_of_a_running_critter(dir, "glibc.malloc.hugetlb=0"), "glibc.malloc.hugetlb=0");
  // With other tunables the process starts again once, and runs (glibc keeps only the first
  // tunable in the text that /proc shows, so the value is not compared here).
  tunables_of_a_running_critter(dir, "glibc.cpu.hwcaps=-AVX2");
}

TEST(Cli, HugePagesChangeNoModel) {
  // A 24 x 24 eye: pass 1's pairwise sums and the formation's matrices (2.7 MB each) are big enough
  // to be given huge pages.
  TempDir dir;
  const std::string history = (dir / "eye").string();
  ASSERT_EQ(
      run(dir, "simulate --world eye --retina 24 --steps 1000 --seed 2 --format npy -o " + history)
          .code,
      0);
  const Outcome plain =
      run(dir, "learn " + history + " -o " + (dir / "plain").string() + " --quiet");
  ASSERT_EQ(plain.code, 0) << plain.err;
  const std::string refusing = "GLIBC_TUNABLES=glibc.malloc.hugetlb=0 " + std::string(CRITTER_EXE);
  const int status = std::system((refusing + " learn " + history + " -o " +
                                  (dir / "refused").string() + " --quiet >/dev/null 2>&1")
                                     .c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir / "plain")) {
    const auto name = entry.path().filename();
    if (name.extension() != ".json" && name.extension() != ".npy") continue;
    EXPECT_TRUE(read_file(entry.path()) == read_file(dir / "refused" / name)) << name;
    ++files;
  }
  EXPECT_GE(files, 2u);
}

}  // namespace
}  // namespace critter
