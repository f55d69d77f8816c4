// Episodes: labels in CSV and NPY files and in memory, several files as one history, and the
// rule that no statistic pairs two steps of different episodes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <span>
#include <utility>
#include <vector>

#include "critter/critter.hpp"
#include "test_util.hpp"

namespace critter {
namespace {

using test::input_error_of;
using test::TempDir;
using test::write_file;

History wander(std::size_t steps, std::uint64_t seed, std::size_t episodes = 1) {
  CritterWorld world;
  SimulateOptions o;
  o.steps = steps;
  o.seed = seed;
  o.episodes = episodes;
  return simulate(world, o);
}

// Steps [first, last) of a history, without labels.
History rows(const History& h, std::size_t first, std::size_t last) {
  History out;
  out.header = h.header;
  out.header.episodes = false;
  const std::size_t ns = h.header.sense_count(), na = h.header.action_count();
  out.steps = last - first;
  out.senses.assign(h.senses.begin() + static_cast<long>(first * ns),
                    h.senses.begin() + static_cast<long>(last * ns));
  out.actions.assign(h.actions.begin() + static_cast<long>(first * na),
                     h.actions.begin() + static_cast<long>(last * na));
  return out;
}

// The history with labels: label a for steps before `split`, b from it on.
History labelled(History h, std::size_t split, std::int64_t a = 0, std::int64_t b = 1) {
  h.header.episodes = true;
  h.episodes.assign(h.steps, a);
  for (std::size_t t = split; t < h.steps; ++t) h.episodes[t] = b;
  return h;
}

TEST(Episodes, CsvAndNpyFilesKeepTheirLabels) {
  TempDir dir;
  write_file(dir / "h.csv", "s_a,episode,a_x\n1,7,0\n2,7,0.5\n3,-2,1\n4,+3,0\n");
  const History csv = read_history(dir / "h.csv");
  EXPECT_TRUE(csv.header.episodes);
  EXPECT_EQ(csv.episodes, (std::vector<std::int64_t>{7, 7, -2, 3}));
  EXPECT_EQ(csv.senses, (std::vector<double>{1, 2, 3, 4}));
  // Written back, to CSV and to NPY, the labels come back as they were.
  write_history(dir / "again.csv", csv, HistoryFormat::csv);
  EXPECT_EQ(test::read_file(dir / "again.csv"), "s_a,a_x,episode\n1,0,7\n2,0.5,7\n3,1,-2\n4,0,3\n");
  write_history(dir / "npy", csv, HistoryFormat::npy);
  EXPECT_TRUE(std::filesystem::exists(dir / "npy" / "episodes.npy"));
  const History npy = read_history(dir / "npy");
  EXPECT_EQ(npy.episodes, csv.episodes);
  EXPECT_TRUE(npy.header.episodes);
  // A history without labels written into that folder leaves no stale episodes.npy.
  write_history(dir / "npy", rows(csv, 0, 4), HistoryFormat::npy);
  EXPECT_FALSE(std::filesystem::exists(dir / "npy" / "episodes.npy"));
  EXPECT_FALSE(read_history(dir / "npy").header.episodes);
}

TEST(Episodes, BadLabelsNameTheirPlace) {
  TempDir dir;
  write_file(dir / "h.csv", "s_a,episode\n1,0\n2,1.5\n");
  EXPECT_EQ(input_error_of([&] { read_history(dir / "h.csv"); }),
            (dir / "h.csv").string() +
                ":3:2: column 'episode': '1.5' is not an integer label; episodes are labelled by "
                "integers such as 0, 1, 2");
  write_file(dir / "h.csv", "s_a,episode,episode\n1,0,0\n");
  EXPECT_EQ(input_error_of([&] { read_history(dir / "h.csv"); }),
            (dir / "h.csv").string() +
                ":1:3: header column 3 'episode' repeats column 2; every column needs its own "
                "name");
  // NPY: a float array, and labels of the wrong length.
  History h = labelled(wander(20, 1), 10);
  write_history(dir / "npy", h, HistoryFormat::npy);
  const std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (20,), }";
  std::string bytes = std::string("\x93NUMPY\x01\x00", 8);
  std::string dict = header;
  dict.resize(117, ' ');
  dict += '\n';
  bytes += static_cast<char>(dict.size());
  bytes += '\0';
  bytes += dict + std::string(20 * 8, '\0');
  write_file(dir / "npy" / "episodes.npy", bytes);
  EXPECT_EQ(input_error_of([&] { read_history(dir / "npy"); }),
            (dir / "npy" / "episodes.npy").string() +
                ": dtype '<f8' is not supported for episode labels; save integers "
                "(numpy.asarray(labels, dtype=numpy.int64))");
  History shorter = labelled(wander(19, 1), 10);
  write_history(dir / "short", shorter, HistoryFormat::npy);
  std::filesystem::copy_file(dir / "short" / "episodes.npy", dir / "npy" / "episodes.npy",
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_EQ(input_error_of([&] { read_history(dir / "npy"); }),
            (dir / "npy").string() +
                ": senses.npy has 20 steps but episodes.npy has 19 labels; both need one per step");
  // In memory: labels of the wrong count.
  h.episodes.pop_back();
  EXPECT_EQ(input_error_of([&] { learn(h); }), "history: 20 steps need 20 episode labels; got 19");
}

TEST(Episodes, SeveralFilesLearnAsOneFileWithLabels) {
  TempDir dir;
  const History h = wander(20000, 3);
  const History one = labelled(h, 8000);
  write_history(dir / "one.csv", one, HistoryFormat::csv);
  write_history(dir / "a.csv", rows(h, 0, 8000), HistoryFormat::csv);
  write_history(dir / "b_npy", rows(h, 8000, 20000), HistoryFormat::npy);
  const std::string expected = model_json(learn(dir / "one.csv"));
  const std::vector<std::filesystem::path> files = {dir / "a.csv", dir / "b_npy"};
  EXPECT_EQ(model_json(learn(std::span<const std::filesystem::path>(files))), expected);
  // The same from memory, and whatever the labels are: only where they change matters.
  EXPECT_EQ(model_json(learn(one)), expected);
  EXPECT_EQ(model_json(learn(labelled(h, 8000, 42, -5))), expected);
  LearnOptions no_spill;
  no_spill.spill = false;
  no_spill.threads = 3;
  EXPECT_EQ(model_json(learn(std::span<const std::filesystem::path>(files), no_spill)), expected);
  EXPECT_NE(model_json(learn(h)), expected);  // the boundary counts for something
  EXPECT_NE(expected.find("\"episodes\": 2"), std::string::npos);
}

TEST(Episodes, FilesOfDifferentColumnsAreRefusedNamingTheColumn) {
  TempDir dir;
  write_file(dir / "a.csv", "s_a,s_b,a_x\n1,2,0\n2,3,0\n");
  write_file(dir / "b.csv", "s_a,s_c,a_x\n1,2,0\n2,3,0\n");
  write_file(dir / "c.csv", "s_a,s_b\n1,2\n2,3\n");
  const auto error = [&](const char* second) {
    const std::vector<std::filesystem::path> files = {dir / "a.csv", dir / second};
    return input_error_of([&] { learn(std::span<const std::filesystem::path>(files)); });
  };
  EXPECT_EQ(error("b.csv"), (dir / "b.csv").string() + ": its columns differ from those of " +
                                (dir / "a.csv").string() +
                                ", the first file: its column 2 is 's_c' where the first file "
                                "has 's_b'; every file of one history needs the same sense and "
                                "action names in the same order");
  EXPECT_EQ(error("c.csv"), (dir / "c.csv").string() + ": its columns differ from those of " +
                                (dir / "a.csv").string() +
                                ", the first file: it lacks the columns from 'a_x' on; every "
                                "file of one history needs the same sense and action names in "
                                "the same order");
}

TEST(Episodes, NoTransitionAcrossABoundaryIsCredited) {
  // Two runs of the critter world; the second one's senses are turned upside down, so that the
  // step from one run to the other is a jump no step within a run makes.
  History h = wander(6000, 5);
  const std::size_t ns = h.header.sense_count(), na = h.header.action_count();
  const std::size_t split = 3000;
  for (std::size_t k = split * ns; k < h.senses.size(); ++k) h.senses[k] = 1.0 - h.senses[k];
  const History both = labelled(h, split);
  const History first = rows(h, 0, split), second = rows(h, split, h.steps);

  // Pass 1: the derivative histograms are those of the two runs added.
  SenseStatistics whole(ns), a(ns), b(ns), blind(ns);
  const std::vector<std::pair<const History*, SenseStatistics*>> runs = {
      {&both, &whole}, {&first, &a}, {&second, &b}, {&h, &blind}};
  for (const auto& [history, into] : runs) {
    for (std::size_t t = 0; t < history->steps; ++t) {
      into->add(std::span(history->senses).subspan(t * ns, ns),
                history->episodes.empty() ? 0 : history->episodes[t]);
    }
  }
  EXPECT_EQ(whole.episodes(), 2u);
  EXPECT_EQ(blind.episodes(), 1u);
  bool blind_differs = false;
  for (std::size_t c = 0; c < ns; ++c) {
    auto sum = a.delta_histogram(c);
    const auto other = b.delta_histogram(c);
    for (std::size_t x = 0; x < sum.size(); ++x) sum[x] += other[x];
    EXPECT_EQ(whole.delta_histogram(c), sum) << "sense " << c;
    blind_differs = blind_differs || blind.delta_histogram(c) != sum;
  }
  EXPECT_TRUE(blind_differs);
  // Merging a and b where they are one history with labels gives the same.
  SenseStatistics a1(ns), b1(ns);
  for (std::size_t t = 0; t < h.steps; ++t) {
    (t < split ? a1 : b1).add(std::span(both.senses).subspan(t * ns, ns), both.episodes[t]);
  }
  a1.merge(b1);
  for (std::size_t c = 0; c < ns; ++c) EXPECT_EQ(a1.delta_histogram(c), whole.delta_histogram(c));
  EXPECT_EQ(a1.episodes(), 2u);

  // Pass 2: the sonar ring's detectors; the box sums are those of the two runs added.
  const Model model = learn(both);
  ASSERT_FALSE(model.sensoria.empty());
  const MotionDetectors detectors(model.sensoria[0].formation, model.options.motion,
                                  model.sensoria[0].motion_levels);
  const auto accumulate = [&](const History& history) {
    AmvfAccumulator into(detectors, na, model.options.amvf);
    HistoryChunk chunk;
    auto reader = open_history(history);
    while (reader->read(chunk, 1000)) into.add(chunk);
    return into;
  };
  const AmvfAccumulator labelled_sums = accumulate(both), blind_sums = accumulate(h);
  const AmvfAccumulator first_sums = accumulate(first), second_sums = accumulate(second);
  EXPECT_EQ(labelled_sums.transitions(), h.steps - 2);
  EXPECT_EQ(blind_sums.transitions(), h.steps - 1);
  std::map<std::size_t, AmvfAccumulator::Box> added = first_sums.sums();
  for (const auto& [id, box] : second_sums.sums()) {
    auto& into = added[id];
    if (into.sum.empty()) into.sum.assign(box.sum.size(), 0.0);
    for (std::size_t k = 0; k < box.sum.size(); ++k) into.sum[k] += box.sum[k];
    into.count += box.count;
    into.squared_norms += box.squared_norms;
  }
  ASSERT_EQ(labelled_sums.sums().size(), added.size());
  for (const auto& [id, box] : labelled_sums.sums()) {
    EXPECT_EQ(box.count, added[id].count) << "box " << id;
    for (std::size_t k = 0; k < box.sum.size(); ++k) {
      EXPECT_NEAR(box.sum[k], added[id].sum[k], 1e-9 * (1.0 + std::abs(box.sum[k])));
    }
  }
  // The box of the action taken at the end of the first run is where crediting it would show.
  const std::size_t boundary_box =
      labelled_sums.boxes().box_of(std::span(h.actions).subspan((split - 1) * na, na));
  EXPECT_EQ(blind_sums.sums().at(boundary_box).count,
            labelled_sums.sums().at(boundary_box).count + 1);
}

TEST(Episodes, SimulateSplitsTheStepsIntoRunsOfTheirOwn) {
  const History h = wander(1001, 9, 4);
  ASSERT_TRUE(h.header.episodes);
  ASSERT_EQ(h.episodes.size(), 1001u);
  std::vector<std::size_t> lengths(4, 0);
  for (std::size_t t = 0; t < h.steps; ++t) ++lengths.at(static_cast<std::size_t>(h.episodes[t]));
  EXPECT_EQ(lengths, (std::vector<std::size_t>{250, 250, 250, 251}));
  // The first episode is the run of one episode; each other starts somewhere else.
  const History single = wander(1001, 9);
  EXPECT_FALSE(single.header.episodes);
  const std::size_t ns = h.header.sense_count();
  EXPECT_TRUE(
      std::equal(single.senses.begin(), single.senses.begin() + 250 * ns, h.senses.begin()));
  const std::size_t x = 18;  // the x position sense
  ASSERT_EQ(h.header.senses[x], "s_x");
  EXPECT_NE(h.senses[250 * ns + x], single.senses[250 * ns + x]);
  EXPECT_GT(std::abs(h.senses[250 * ns + x] - h.senses[249 * ns + x]), 0.02);
  EXPECT_EQ(learn(h).episodes, 4u);
  EXPECT_EQ(input_error_of([] { wander(9, 1, 5); }),
            "5 episodes of 9 steps in all leave some with fewer than 2 steps");
}

}  // namespace
}  // namespace critter
