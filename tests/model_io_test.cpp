#include "critter/model_io.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "critter/critter.hpp"
#include "history/history_internal.hpp"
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
// (which never compare). With float32_fields, the amvf fields as save_model writes them when
// they are too many for model.json: rounded to float32.
Model as_saved(Model model, bool float32_fields = false) {
  model.options.threads = LearnOptions{}.threads;
  model.options.spill = LearnOptions{}.spill;
  if (float32_fields) {
    for (Sensorium& s : model.sensoria) {
      for (BoxField& b : s.action_space->amvf) {
        for (double& v : b.field) v = static_cast<float>(v);
      }
    }
  }
  return model;
}

// The names of the .npy files in a folder, sorted.
std::vector<std::string> npy_files(const std::filesystem::path& folder) {
  std::vector<std::string> out;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (entry.path().extension() == ".npy") out.push_back(entry.path().filename().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Saving a loaded model writes the same files again, byte for byte.
void expect_saved_again_the_same(const Model& loaded, const std::filesystem::path& folder,
                                 const std::filesystem::path& again) {
  save_model(loaded, again);
  EXPECT_EQ(npy_files(again), npy_files(folder));
  EXPECT_EQ(test::read_file(again / "model.json"), test::read_file(folder / "model.json"));
  for (const std::string& name : npy_files(folder)) {
    EXPECT_EQ(test::read_file(again / name), test::read_file(folder / name)) << name;
  }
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
    // Every array is small enough for model.json (the eye's 8 000 steps take 7 boxes per
    // component: 343 fields of 128 values); LargeArraysGoIntoNpyFiles... has the others.
    EXPECT_EQ(npy_files(folder), std::vector<std::string>{});
    const Model loaded = load_model(folder / "model.json");
    EXPECT_TRUE(loaded == as_saved(models[k])) << "model " << k;
    EXPECT_EQ(model_json(loaded), test::read_file(folder / "model.json")) << k;
    expect_saved_again_the_same(loaded, folder, dir / ("again" + std::to_string(k)));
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
  EXPECT_EQ(
      input_error_of([&] { load_model(dir / "v9.json"); }),
      (dir / "v9.json").string() +
          ": model version 9 is not one this critter reads (1 and 2); learn the history again "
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

// Version 2: a 360-beam laser's n x n distances, its mcrt lists, its sweep of 360 partitions and
// its 121 fields of 720 values go into NPY files beside model.json, which stays small; what comes
// back is the model with those arrays in float32, and every measure of the report the same.
TEST(ModelIo, LargeArraysGoIntoNpyFilesAndEveryMeasureStaysTheSame) {
  TempDir dir;
  LaserWorldOptions o;
  o.beams = 360;
  LaserWorld laser(o);
  SimulateOptions run;
  run.steps = 1200;
  run.seed = 4;
  const History h = simulate(laser, run);
  LearnOptions paper_boxes;  // 1 200 steps would choose 7 boxes per component, 35 280 values
  paper_boxes.amvf.boxes_per_component = 11;
  const Model model = learn(h, paper_boxes);
  ASSERT_TRUE(model.sensoria.at(0).action_space);
  save_model(model, dir / "m");
  EXPECT_EQ(npy_files(dir / "m"),
            (std::vector<std::string>{"amvf_fields_0.npy", "d.npy", "d1.npy", "d2.npy", "d3.npy",
                                      "mcrt.npy", "sweep_groups.npy"}));
  // Inline, model.json would hold 4 x 129 600 distances and 87 120 field values.
  const auto size = std::filesystem::file_size(dir / "m" / "model.json");
  EXPECT_LT(size, 600u * 1024) << size;
  const auto j = nlohmann::json::parse(test::read_file(dir / "m" / "model.json"));
  EXPECT_EQ(j["version"], 2);
  EXPECT_EQ(j["distance"]["d1"],
            (nlohmann::json{{"npy", "d1.npy"}, {"shape", {360, 360}}, {"dtype", "<f4"}}));
  EXPECT_EQ(j["threshold_sweep_groups"]["dtype"], "<i4");
  EXPECT_FALSE(j["threshold_sweep"][0].contains("groups"));
  EXPECT_FALSE(j["sensoria"][0]["action_space"]["amvf"][0].contains("field"));

  const Model loaded = load_model(dir / "m" / "model.json");
  Model expected = as_saved(model, true);
  for (auto* m : {&expected.distances.d1, &expected.distances.d2, &expected.distances.d3,
                  &expected.distances.d}) {
    for (double& v : *m) v = static_cast<float>(v);
  }
  EXPECT_TRUE(loaded.sweep == expected.sweep);
  EXPECT_TRUE(loaded.mcrt == expected.mcrt);
  EXPECT_TRUE(loaded.distances.d1 == expected.distances.d1);
  EXPECT_TRUE(loaded == expected);
  expect_saved_again_the_same(loaded, dir / "m", dir / "again");

  const auto truth = parse_truth(laser.truth(), "truth");
  ASSERT_TRUE(truth.has_value());
  const auto before = quality_measures(model, truth, std::nullopt);
  const auto after = quality_measures(loaded, truth, std::nullopt);
  ASSERT_EQ(before.size(), after.size());
  ASSERT_GT(before.size(), 5u);
  for (std::size_t k = 0; k < before.size(); ++k) {
    EXPECT_EQ(after[k].name, before[k].name);
    EXPECT_EQ(after[k].value, before[k].value) << before[k].name;
    EXPECT_EQ(after[k].met, before[k].met) << before[k].name;
  }
}

// The arrays a version 2 model.json refers to are checked: their names, that they are there, and
// their shapes and values; without its folder a model that refers to files cannot be read.
TEST(ModelIo, ReferencedArraysAreCheckedWithExactMessages) {
  TempDir dir;
  const std::string head =
      R"({"format": "critter-model", "version": 2, "senses": ["s_a", "s_b", "s_c"], )";
  const auto write_ints = [&](const std::string& name, std::size_t rows, std::size_t columns,
                              std::vector<std::int32_t> values) {
    test::write_file(dir / name, detail::npy_int32(rows, columns, values));
  };
  const auto load = [&](const std::string& json) {
    test::write_file(dir / "model.json", head + json);
    return load_model(dir / "model.json");
  };
  const std::string where = (dir / "model.json").string() + ": ";
  // mcrt as rows padded with -1, and a sweep as one label per sense.
  write_ints("mcrt.npy", 3, 2, {0, 1, 0, 1, 2, -1});
  write_ints("sweep.npy", 2, 3, {0, 1, 2, 0, 0, -1});
  const Model m = load(R"("mcrt": {"npy": "mcrt.npy", "shape": [3, 2], "dtype": "<i4"},
      "threshold_sweep": [{"from": 0, "to": 0.5, "largest": 1}, {"from": 0.5, "to": 1, "largest": 2}],
      "threshold_sweep_groups": {"npy": "sweep.npy", "shape": [2, 3], "dtype": "<i4"}})");
  EXPECT_EQ(m.mcrt, (Groups{{0, 1}, {0, 1}, {2}}));
  ASSERT_EQ(m.sweep.size(), 2u);
  EXPECT_EQ(m.sweep[0].groups, (Groups{{0}, {1}, {2}}));
  EXPECT_EQ(m.sweep[1].groups, (Groups{{0, 1}}));

  EXPECT_EQ(input_error_of([&] { load(R"("mcrt": {"npy": "../mcrt.npy"}})"); }),
            where + R"(mcrt refers to "../mcrt.npy"; an array's file must be a plain file name )"
                    "beside model.json");
  EXPECT_EQ(input_error_of([&] { load(R"("mcrt": {"npy": "gone.npy"}})"); }),
            where + "cannot open " + (dir / "gone.npy").string() +
                ": No such file or directory; model.json holds mcrt there (keep a model's folder "
                "together)");
  EXPECT_EQ(input_error_of([&] { load(R"("mcrt": {"npy": "sweep.npy", "shape": [3, 2]}})"); }),
            where + (dir / "sweep.npy").string() +
                ": model.json says mcrt is <i4 of shape [3, 2], but the file holds <i4 of shape "
                "[2, 3]");
  EXPECT_EQ(input_error_of([&] { load(R"("mcrt": {"npy": "sweep.npy"}})"); }),
            where + (dir / "sweep.npy").string() + ": mcrt must be 3 x any, not 2 x 3");
  write_ints("bad.npy", 3, 1, {0, 7, 1});
  EXPECT_EQ(input_error_of([&] { load(R"("mcrt": {"npy": "bad.npy"}})"); }),
            where + "mcrt[1, 0] is 7, not -1 or an index below 3");
  write_ints("gap.npy", 1, 3, {0, 2, 2});
  EXPECT_EQ(input_error_of([&] {
              load(R"("threshold_sweep": [{"from": 0, "to": 1, "largest": 2}],
                      "threshold_sweep_groups": {"npy": "gap.npy"}})");
            }),
            where +
                "threshold_sweep_groups: interval 0 has no sense in group 1 but senses in "
                "group 2");
  // Floats where integers belong, and the other way round.
  test::write_file(dir / "floats.npy", detail::npy_float32(3, 3, std::vector<float>(9, 0.5f)));
  EXPECT_EQ(input_error_of([&] { load(R"("mcrt": {"npy": "floats.npy"}})"); }),
            where + (dir / "floats.npy").string() +
                ": dtype '<f4' is not supported here; save integers (<i4 or <i8)");
  EXPECT_EQ(
      input_error_of([&] {
        load(R"("distance": {"d1": {"npy": "mcrt.npy"}, "d2": [], "d3": [], "d": []}})");
      }),
      where + (dir / "mcrt.npy").string() +
          ": dtype '<i4' is not supported; save float32 or float64 (a.astype(numpy.float64))");
  // parse_model has no folder to read them from.
  EXPECT_EQ(input_error_of([&] { parse_model(head + R"("mcrt": {"npy": "mcrt.npy"}})", "text"); }),
            "text: mcrt is in mcrt.npy beside model.json, and a model parsed from text alone has "
            "no folder; read it with load_model(path to model.json)");
}

}  // namespace
}  // namespace critter
