#include "critter/model_io.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "critter/critter.hpp"
#include "test_util.hpp"

namespace critter {
namespace {

using test::input_error_of;
using test::TempDir;

History critter_history(std::size_t steps, std::uint64_t seed) {
  CritterWorld world;
  SimulateOptions o;
  o.steps = steps;
  o.seed = seed;
  return simulate(world, o);
}

// What load_model cannot give back: the options that are not in model.json, and the timings
// (which never compare).
Model as_saved(Model model) {
  model.options.threads = LearnOptions{}.threads;
  model.options.spill = LearnOptions{}.spill;
  return model;
}

TEST(ModelIo, SaveThenLoadGivesBackEveryField) {
  TempDir dir;
  // The critter world with an action space, one in physical units (scaled) with other
  // options, and the eye (a rotated pair of components).
  History units = critter_history(3000, 2);
  for (double& v : units.senses) v *= 7.0;
  LearnOptions other;
  other.statistics.bins = 60;
  other.grouping.threshold = 0.6;
  other.action.weighting = BoxWeighting::none;
  other.threads = 1;
  EyeWorld eye;
  SimulateOptions eye_run;
  eye_run.steps = 8000;
  const std::vector<Model> models = {learn(critter_history(5000, 1)), learn(units, other),
                                     learn(simulate(eye, eye_run))};
  ASSERT_TRUE(models[0].sensoria.at(0).action_space.has_value());
  ASSERT_EQ(models[1].normalization.at(0).kind, ScalingKind::robust);
  ASSERT_FALSE(models[2].sensoria.at(0).action_space->rotated.empty());
  // The formation's graph and kept nearest are set, so that the round trip checks them.
  ASSERT_FALSE(models[0].sensoria.at(0).formation.graph.empty());
  ASSERT_GT(models[0].sensoria.at(0).formation.kept_nearest, 0u);
  for (std::size_t k = 0; k < models.size(); ++k) {
    const auto folder = dir / ("m" + std::to_string(k));
    save_model(models[k], folder);
    const Model loaded = load_model(folder / "model.json");
    EXPECT_TRUE(loaded == as_saved(models[k])) << "model " << k;
    // And the same file again.
    EXPECT_EQ(model_json(loaded), test::read_file(folder / "model.json")) << "model " << k;
  }
  // A field that differs is seen by the comparison.
  Model changed = as_saved(models[0]);
  changed.sensoria[0].action_space->primitives[0].cosine += 1e-12;
  EXPECT_FALSE(changed == load_model(dir / "m0" / "model.json"));
  for (const auto& change :
       {+[](Formation& f) { f.graph += "x"; }, +[](Formation& f) { f.kept_nearest += 1; }}) {
    changed = as_saved(models[0]);
    change(changed.sensoria[0].formation);
    EXPECT_FALSE(changed == load_model(dir / "m0" / "model.json"));
  }
  // A model written before the formation said how it chose reads with empty defaults.
  auto old = nlohmann::json::parse(test::read_file(dir / "m0" / "model.json"));
  old["sensoria"][0].erase("neighbours_chosen_by");
  old["sensoria"][0].erase("kept_nearest");
  test::write_file(dir / "old.json", old.dump());
  const Model before = load_model(dir / "old.json");
  EXPECT_EQ(before.sensoria.at(0).formation.graph, "");
  EXPECT_EQ(before.sensoria.at(0).formation.kept_nearest, 0u);
}

// The records of issue 13 round-trip too: a laser whose no-return is 0, with masked beams (dead
// senses, robust scaling, sentinels), learned with sentinels saturated and missing; and a
// history whose actions never reach the last boxes (box ranges).
TEST(ModelIo, DeadSensesSentinelsAndBoxRangesRoundTrip) {
  TempDir dir;
  LaserWorldOptions o;
  o.beams = 30;
  o.max_range = 20.0;
  o.sentinel = LaserSentinel::zero;
  o.masked = 2;
  o.masked_beams.beams = {15};
  LaserWorld laser(o);
  SimulateOptions run;
  run.steps = 3000;
  run.policy = Policy::forward;
  const History h = simulate(laser, run);
  LearnOptions missing;
  missing.sentinel_mode = SentinelMode::missing;
  History slow = critter_history(4000, 6);
  for (double& a : slow.actions) a *= 0.4;
  const std::vector<Model> models = {learn(h), learn(h, missing), learn(slow)};
  EXPECT_EQ(models[0].dead, (std::vector<std::size_t>{0, 15, 29}));
  EXPECT_TRUE(models[0].normalization.at(5).sentinel.has_value());
  EXPECT_EQ(models[1].options.sentinel_mode, SentinelMode::missing);
  ASSERT_EQ(models[2].box_ranges.size(), 2u);
  EXPECT_LT(models[2].box_ranges[0], 0.5);
  ASSERT_TRUE(models[2].sensoria.at(0).action_space);
  EXPECT_EQ(models[2].sensoria[0].action_space->box_ranges, models[2].box_ranges);
  for (std::size_t k = 0; k < models.size(); ++k) {
    const auto folder = dir / ("m" + std::to_string(k));
    save_model(models[k], folder);
    const Model loaded = load_model(folder / "model.json");
    EXPECT_TRUE(loaded == as_saved(models[k])) << "model " << k;
    EXPECT_EQ(loaded.normalization, models[k].normalization) << "model " << k;
    EXPECT_EQ(loaded.dead, models[k].dead) << "model " << k;
    EXPECT_EQ(loaded.box_ranges, models[k].box_ranges) << "model " << k;
    EXPECT_EQ(model_json(loaded), test::read_file(folder / "model.json")) << "model " << k;
  }
  Model changed = as_saved(models[0]);
  changed.normalization[5].sentinel_edge += 1e-9;
  EXPECT_FALSE(changed == load_model(dir / "m0" / "model.json"));
}

// Models written before the normalization records ({"method": ...}) are read as the same scaling.
TEST(ModelIo, TheFirstFormOfTheNormalizationIsRead) {
  const std::string head = R"({"format": "critter-model", "senses": ["s_a", "s_b"], )";
  const Model none = parse_model(head + R"("normalization": {"method": "none"}})", "old");
  EXPECT_EQ(none.normalization, std::vector<SenseScaling>(2));
  const Model minmax = parse_model(
      head + R"("normalization": {"method": "minmax", "low": [0, 1], "high": [4, 3]}})", "old");
  ASSERT_EQ(minmax.normalization.size(), 2u);
  EXPECT_EQ(minmax.normalization[1].kind, ScalingKind::minmax);
  EXPECT_EQ(minmax.normalization[1].low, 1.0);
  EXPECT_EQ(minmax.normalization[1].high, 3.0);
  EXPECT_TRUE(parse_model(head + "\"steps\": 3}", "old").normalization ==
              std::vector<SenseScaling>(2));
  EXPECT_EQ(input_error_of([&] { parse_model(head + R"("normalization": [{}]})", "old"); }),
            "old: the normalization must hold one record per sense (2), got [{}]");
  EXPECT_EQ(input_error_of([&] { parse_model(head + R"("dead": [2]})", "old"); }),
            "old: dead sense 2 is not a sense index");
  EXPECT_EQ(input_error_of([&] { parse_model(head + R"("box_range": [0.5]})", "old"); }),
            "old: 1 box ranges for 0 action components");
}

TEST(ModelIo, SaveWritesTheModelItsFiguresAndTheReport) {
  TempDir dir;
  const History h = critter_history(2000, 3);
  write_history(dir / "h.csv", h, HistoryFormat::csv);
  const Model model = learn(dir / "h.csv");
  CritterWorld world;
  ReportInputs report{(dir / "h.csv").string(), read_truth_for(dir / "h.csv"),
                      diagnose(world, model), ""};
  ASSERT_TRUE(report.truth.has_value());
  save_model(model, dir / "out", report);
  for (const char* name :
       {"model.json", "report.html", "distance.svg", "sweep.svg", "formation_0.svg", "amvf_0.svg",
        "components_0.svg", "spectrum_0.svg", "coefficients_0.svg"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "out" / name)) << name;
  }
  const std::string html = test::read_file(dir / "out" / "report.html");
  EXPECT_NE(html.find("adjusted Rand index"), std::string::npos);
  EXPECT_NE(html.find("Turn or travel"), std::string::npos);
}

TEST(ModelIo, LearningFromMemoryEqualsLearningFromEveryFileFormat) {
  TempDir dir;
  History h = critter_history(6000, 4);
  const Model memory = learn(h);
  write_history(dir / "h.csv", h, HistoryFormat::csv);
  write_history(dir / "npy", h, HistoryFormat::npy);
  EXPECT_TRUE(learn(dir / "h.csv") == memory);
  EXPECT_TRUE(learn(dir / "npy") == memory);
  LearnOptions no_spill;
  no_spill.spill = false;
  EXPECT_TRUE(as_saved(learn(dir / "h.csv", no_spill)) == as_saved(memory));
  // Also when the senses need scaling, which adds a pass.
  for (double& v : h.senses) v = 3.0 * v + 10.0;
  write_history(dir / "units.csv", h, HistoryFormat::csv);
  const Model scaled = learn(h);
  ASSERT_EQ(scaled.normalization.at(0).kind, ScalingKind::robust);
  EXPECT_TRUE(learn(dir / "units.csv") == scaled);
}

TEST(ModelIo, BadArraysInMemoryNameTheirRowAndColumn) {
  History h = critter_history(100, 5);
  h.senses[7 * 21 + 3] = std::nan("");
  EXPECT_EQ(input_error_of([&] { learn(h); }),
            "history: row 7, column 3 ('s_sonar_2'): the sense is nan; values must be finite");
  h = critter_history(100, 5);
  h.actions[12 * 2 + 1] = 1.5;
  EXPECT_EQ(input_error_of([&] { learn(h); }),
            "history: row 12, column 1 ('a_advance'): action 'a_advance' is 1.5, outside [-1, 1]; "
            "scale actions into [-1, 1]");
  h = critter_history(100, 5);
  h.senses.pop_back();
  EXPECT_EQ(input_error_of([&] { learn(h); }),
            "history: 100 steps need 2100 sense values (100 x 21) and 200 action values (100 x "
            "2); got 2099 and 200");
  h = critter_history(100, 5);
  h.header.senses[4] = "sonar";
  EXPECT_NE(input_error_of([&] { learn(h); }).find("'sonar'"), std::string::npos);
}

TEST(ModelIo, LoadRefusesWhatIsNotACritterModel) {
  TempDir dir;
  EXPECT_EQ(
      input_error_of([&] { load_model(dir / "none.json"); }),
      "cannot open the model " + (dir / "none.json").string() + " (write one with critter learn)");
  test::write_file(dir / "other.json", R"({"format": "something-else"})");
  EXPECT_EQ(input_error_of([&] { load_model(dir / "other.json"); }),
            (dir / "other.json").string() +
                R"( is not a critter model: it has no "format": "critter-model" (write one with )"
                "critter learn)");
  test::write_file(dir / "v9.json", R"({"format": "critter-model", "version": 9})");
  EXPECT_EQ(input_error_of([&] { load_model(dir / "v9.json"); }),
            (dir / "v9.json").string() +
                ": model version 9 is not one this critter reads (1); learn the history again "
                "with this critter, or read the model with the critter that wrote it");
  test::write_file(dir / "broken.json", "{\"format\": \"critter-model\", ");
  EXPECT_NE(input_error_of([&] {
              load_model(dir / "broken.json");
            }).find((dir / "broken.json").string() + ": not a well-formed critter model: "),
            std::string::npos);
  // A field of the wrong type or out of range is named.
  test::write_file(dir / "bins.json",
                   R"({"format": "critter-model", "version": 1, "parameters": {"bins": -3}})");
  EXPECT_EQ(
      input_error_of([&] { load_model(dir / "bins.json"); }),
      (dir / "bins.json").string() + ": parameter bins must be an integer of at least 0, got -3");
  test::write_file(dir / "group.json",
                   R"({"format": "critter-model", "senses": ["s_a"], "groups": [[0, 4]]})");
  EXPECT_EQ(input_error_of([&] { load_model(dir / "group.json"); }),
            (dir / "group.json").string() + ": group member 4 is not a sense index");
}

TEST(ModelIo, CountsAndIndicesMustBeWholeNumbersThatFit) {
  // A count written as a float beyond 2^64 (found by fuzz_model_json: converting it was undefined
  // behaviour), a negative index (it wrapped to a huge one) and a fraction are refused by name.
  const std::string head = R"({"format": "critter-model", "senses": ["s_a", "s_b"], )";
  EXPECT_EQ(
      input_error_of([&] { parse_model(head + R"("sensoria": [{"neighbours": 2.2e19}]})", "m"); }),
      "m: \"neighbours\" must be a whole number of at least 0, not 2.2e+19");
  EXPECT_EQ(input_error_of([&] { parse_model(head + R"("groups": [[0, -1]]})", "m"); }),
            "m: \"groups\" must be a whole number of at least 0, not -1");
  EXPECT_EQ(input_error_of([&] { parse_model(head + R"("steps": 2.5})", "m"); }),
            "m: \"steps\" must be a whole number of at least 0, not 2.5");
  EXPECT_EQ(input_error_of([&] { parse_model(head + R"("dead": 1})", "m"); }),
            "m: \"dead\" must be a list, not 1");
  EXPECT_EQ(input_error_of([&] {
              parse_model(head + R"("sensoria": [{"action_space": {"rotated_components": )"
                                 R"([[0, 1, 2]]}}]})",
                          "m");
            }),
            "m: \"rotated_components\" must be a pair [a, b], not [0,1,2]");
  EXPECT_EQ(input_error_of([&] {
              parse_model(head + R"("sensoria": [{"action_space": {"primitives": )"
                                 R"([{"component": 0, "action": [], "sign": 3000000000}]}}]})",
                          "m");
            }),
            "m: \"sign\" must be a whole number from -2147483648 to 2147483647, not 3000000000");
  EXPECT_EQ(
      input_error_of([&] {
        parse_truth(R"({"format": "critter-truth", "senses": [{"index": -1}]})", "t.json");
      }),
      "t.json: a malformed critter truth file: \"index\" must be a whole number of at least 0, "
      "not -1");
  // The same fields, written as they should be, load.
  const Model model = parse_model(head + R"("steps": 12, "groups": [[0, 1]], "dead": []})", "m");
  EXPECT_EQ(model.steps, 12u);
  EXPECT_EQ(model.groups, (Groups{{0, 1}}));
  EXPECT_EQ(
      input_error_of([&] { parse_model(head + R"("sensoria": [{"motion_levels": 9}]})", "m"); }),
      "m: \"motion_levels\" must be from 1 to 8, not 9");
}

TEST(ModelIo, TruthFilesOfOtherToolsAreLeftOutAndMalformedOnesRefused) {
  EXPECT_FALSE(parse_truth(R"({"world": 3, "senses": 5})", "t.json").has_value());
  EXPECT_FALSE(parse_truth("[1, 2]", "t.json").has_value());
  EXPECT_EQ(input_error_of([] { parse_truth("{", "t.json"); }).rfind("t.json: not valid JSON", 0),
            0u);
  EXPECT_NE(input_error_of([] {
              parse_truth(R"({"format": "critter-truth", "senses": [{"index": "a"}]})", "t.json");
            }).find("t.json: a malformed critter truth file"),
            std::string::npos);
  CritterWorld world;
  const auto truth = parse_truth(world.truth(), "critter");
  ASSERT_TRUE(truth.has_value());
  EXPECT_EQ(truth->senses.size(), 21u);
  EXPECT_EQ(truth->senses[3].modality, "sonar");
  EXPECT_EQ(truth->senses[3].direction_deg, -45.0);
  EXPECT_TRUE(truth->motion && truth->motion->advance_forward_only);
}

}  // namespace
}  // namespace critter
