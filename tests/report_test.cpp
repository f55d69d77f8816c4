#include "critter/report.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <map>
#include <string>

#include "critter/critter_world.hpp"
#include "critter/diagnosis.hpp"
#include "critter/simulate.hpp"
#include "test_util.hpp"

namespace critter {
namespace {

using test::TempDir;

TEST(Report, AdjustedRandIndex) {
  EXPECT_DOUBLE_EQ(adjusted_rand_index({{0, 1}, {2, 3}}, {{2, 3}, {0, 1}}, 4), 1.0);
  // {0,1,2},{3,4,5} against {0,1},{2,3},{4,5}: a hand-computed 0.2424...
  EXPECT_NEAR(adjusted_rand_index({{0, 1, 2}, {3, 4, 5}}, {{0, 1}, {2, 3}, {4, 5}}, 6),
              (2.0 - 6.0 * 3.0 / 15.0) / (0.5 * (6.0 + 3.0) - 6.0 * 3.0 / 15.0), 1e-12);
  EXPECT_LT(adjusted_rand_index({{0, 1, 2, 3, 4, 5}}, {{0}, {1}, {2}, {3}, {4}, {5}}, 6), 0.01);
}

// simulate -> learn -> diagnose for one seed, as the demo does.
struct DemoRun {
  Model model;
  std::optional<Truth> truth;
  Diagnosis diagnosis;
};
DemoRun demo_run(const TempDir& dir, std::uint64_t seed) {
  CritterWorld world;
  SimulateOptions options;
  options.seed = seed;
  options.figure_steps = 0;
  const auto result =
      simulate_to_files(world, options, dir / "h.csv", HistoryFormat::csv, std::nullopt);
  DemoRun run{learn(dir / "h.csv", {}), parse_truth(result.truth, "h.truth.json"), {}};
  run.diagnosis = diagnose(world, run.model, {});
  return run;
}

TEST(Report, EveryMeasureIsMetOnTheDefaultSeedAndFourOthers) {
  TempDir dir;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const DemoRun run = demo_run(dir, seed);
    const auto measures = quality_measures(run.model, run.truth, run.diagnosis);
    std::size_t with_truth = 0;
    for (const auto& m : measures) {
      EXPECT_TRUE(m.met) << "seed " << seed << ": " << m.stage << " / " << m.name << " = "
                         << m.value << " (target " << m.target << ")";
      with_truth += m.needs_truth ? 1 : 0;
    }
    // Grouping 2, layout 3, action space 3, diagnosis 3.
    EXPECT_EQ(with_truth, 11u) << "seed " << seed;
  }
}

TEST(Report, ARingWithDeadSonarsIsMeasuredAsARing) {
  // Sonars 0, 3 and 12 read 1.0 throughout, in a history edited after the simulation, whose
  // truth file still names all 16. The 13 left no longer span the circle themselves (22.5 to
  // 337.5 degrees), but the sonars are a ring: their angles are taken the short way round, and
  // the two-nearest measure judges the 7 sonars away from the gaps. Measured as an arc, the
  // same layout had Spearman 0.765 and the old chain layout 13 of 13 measures.
  CritterWorld world;
  SimulateOptions options;
  options.figure_steps = 0;
  History h = simulate(world, options);
  const std::size_t n = h.header.sense_count();
  for (std::size_t t = 0; t < h.steps; ++t) {
    for (const std::size_t sonar : {0u, 3u, 12u}) h.senses[t * n + 1 + sonar] = 1.0;
  }
  const Model model = learn(h);
  const auto truth = parse_truth(h.truth, "truth");
  ASSERT_EQ(model.sensoria.size(), 1u);
  EXPECT_EQ(model.sensoria[0].formation.graph, "tour");
  const Diagnosis diagnosis = diagnose(world, model, {});
  const auto measures = quality_measures(model, truth, diagnosis);
  std::map<std::string, std::string> value;
  for (const auto& m : measures) {
    EXPECT_TRUE(m.met) << m.stage << " / " << m.name << " = " << m.value;
    value[m.name] = m.value;
  }
  EXPECT_EQ(value.count("Procrustes disparity against the true directions"), 1u);
  EXPECT_EQ(value.at("sensors whose two nearest are their true neighbours"), "1.000");
  EXPECT_GE(std::stod(value.at("Spearman: learned distance vs true angular separation")), 0.95);
}

// A primitive is the pure turn when it moves the body as the pure turn does: for the critter,
// whose advance of at most 0 does not move it, (0.91, 0) and (0.91, -0.73) are the turn
// (0.91, -0.91); a slower turn is not.
TEST(Report, APrimitiveThatMovesTheBodyAsThePureTurnIsThePureTurn) {
  TempDir dir;
  const DemoRun run = demo_run(dir, 1);
  const auto primitives_met = [&](const Model& model) {
    for (const auto& m : quality_measures(model, run.truth, run.diagnosis)) {
      if (m.name == "primitives: PC1 the pure turns, PC2 the pure travels") return m.met;
    }
    ADD_FAILURE() << "no primitives measure";
    return false;
  };
  ASSERT_TRUE(primitives_met(run.model));
  const double e = 10.0 / 11.0;
  const auto with_turns = [&](std::vector<double> advances, double speed) {
    Model m = run.model;
    std::size_t k = 0;
    for (auto& p : m.sensoria.at(0).action_space->primitives) {
      if (p.component != 0) continue;
      p.action = {p.action[0] > 0 ? speed : -speed, advances.at(k++)};
    }
    return m;
  };
  EXPECT_TRUE(primitives_met(with_turns({0.0, -8.0 / 11.0}, e)));
  EXPECT_TRUE(primitives_met(with_turns({-e, -e}, e)));
  EXPECT_FALSE(primitives_met(with_turns({-e, -e}, 8.0 / 11.0)));  // slower
  EXPECT_FALSE(primitives_met(with_turns({0.0, 2.0 / 11.0}, e)));  // one advances
}

TEST(Report, IsSelfContainedAndShowsOnlyTruthFreeMeasuresWithoutTruth) {
  TempDir dir;
  const DemoRun run = demo_run(dir, 2);
  ReportInputs with;
  with.history = "h.csv";
  with.truth = run.truth;
  with.diagnosis = run.diagnosis;
  const std::string html = report_html(run.model, with);
  EXPECT_TRUE(html.starts_with("<!DOCTYPE html>"));
  EXPECT_NE(html.find("Figure 4"), std::string::npos);
  EXPECT_NE(html.find("primitives: PC1 the pure turns"), std::string::npos);
  // Nothing to fetch: no scripts, stylesheets or images from elsewhere.
  for (const char* outside : {"<script", "<link", "<img", "src=", "https://"}) {
    EXPECT_EQ(html.find(outside), std::string::npos) << outside;
  }
  const std::string bare = report_html(run.model, ReportInputs{"h.csv", {}, {}, ""});
  EXPECT_NE(bare.find("No truth file"), std::string::npos);
  EXPECT_EQ(bare.find("adjusted Rand index"), std::string::npos);
  EXPECT_NE(bare.find("formation stress"), std::string::npos);
  EXPECT_NE(bare.find("variance fractions"), std::string::npos);
  // The critter's ring has the paper's detectors; a model with coarser ones says how many.
  EXPECT_NE(html.find("Motion detectors (§4.5): the paper's alone"), std::string::npos);
  Model coarse = run.model;
  coarse.sensoria.at(0).motion_levels = 4;
  EXPECT_NE(report_html(coarse, with)
                .find("Motion detectors (§4.5): 4 levels, the coarsest blurred over 8 spacings"),
            std::string::npos);
}

}  // namespace
}  // namespace critter
