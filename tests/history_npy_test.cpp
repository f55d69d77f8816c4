#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "critter/history.hpp"
#include "history/history_internal.hpp"
#include "test_util.hpp"

namespace critter {
namespace {

using test::input_error_of;
using test::read_file;
using test::TempDir;
using test::write_file;

// The bytes of an .npy file as numpy.save writes it (version 1 or 2), with the given header
// entries and raw data.
std::string npy_bytes(const std::string& descr, const std::string& shape, const std::string& data,
                      bool fortran = false, int version = 1) {
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': " + (fortran ? "True" : "False") +
                     ", 'shape': " + shape + ", }";
  const std::size_t preamble = version == 1 ? 10 : 12;
  while ((preamble + dict.size() + 1) % 64 != 0) dict += ' ';
  dict += '\n';
  std::string bytes = "\x93NUMPY";
  bytes += static_cast<char>(version);
  bytes += '\0';
  const std::size_t n = dict.size();
  bytes += static_cast<char>(n & 0xff);
  bytes += static_cast<char>((n >> 8) & 0xff);
  if (version != 1) bytes += std::string(2, '\0');
  return bytes + dict + data;
}

template <typename T>
std::string raw(std::initializer_list<T> values) {
  std::string bytes(values.size() * sizeof(T), '\0');
  std::memcpy(bytes.data(), std::data(values), bytes.size());
  return bytes;
}

// A folder with senses.npy (3 x 2 float64) and actions.npy (3 x 1 float32).
void write_good_pair(const TempDir& dir) {
  write_file(dir / "senses.npy", npy_bytes("<f8", "(3, 2)", raw<double>({1, 2, 3, 4, 5, 6})));
  write_file(dir / "actions.npy", npy_bytes("<f4", "(3, 1)", raw<float>({0.5f, -1.0f, 0.25f})));
}

TEST(HistoryNpy, ReadsFloat64SensesAndFloat32ActionsWithDefaultNames) {
  TempDir dir;
  write_good_pair(dir);
  const History h = read_history(dir.path());
  EXPECT_EQ(h.header.senses, (std::vector<std::string>{"s_0", "s_1"}));
  EXPECT_EQ(h.header.actions, (std::vector<std::string>{"a_0"}));
  EXPECT_EQ(h.steps, 3u);
  EXPECT_EQ(h.senses, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  EXPECT_EQ(h.actions, (std::vector<double>{0.5, -1.0, 0.25}));
}

// skip() seeks past steps in an NPY pair (and its labels) and finds their line ends in a CSV;
// either way the steps after are those that reading through would give.
TEST(HistoryNpy, SkippingGivesTheStepsThatReadingPastThemGives) {
  TempDir dir;
  History h;
  h.header.senses = {"s_a", "s_b"};
  h.header.actions = {"a_x"};
  h.header.episodes = true;
  h.steps = 1000;
  for (std::size_t t = 0; t < 1000; ++t) {
    h.senses.insert(h.senses.end(), {0.001 * static_cast<double>(t), -0.5});
    h.actions.push_back(t % 2 == 0 ? 0.25 : -0.75);
    h.episodes.push_back(static_cast<std::int64_t>(t / 300));
  }
  write_history(dir / "npy", h, HistoryFormat::npy);
  write_history(dir / "h.csv", h, HistoryFormat::csv);
  for (const auto& path : {dir / "npy", dir / "h.csv"}) {
    auto skipping = open_history(path), reading = open_history(path);
    EXPECT_EQ(skipping->skip(350), 350u) << path;
    EXPECT_EQ(skipping->steps_read(), 350u) << path;
    HistoryChunk passed, a, b;
    ASSERT_TRUE(reading->read(passed, 350)) << path;
    ASSERT_TRUE(skipping->read(a, 1000)) << path;
    ASSERT_TRUE(reading->read(b, 1000)) << path;
    EXPECT_EQ(a.first, 350u) << path;
    EXPECT_EQ(a.first, b.first) << path;
    EXPECT_EQ(a.senses, b.senses) << path;
    EXPECT_EQ(a.actions, b.actions) << path;
    EXPECT_EQ(a.episodes, b.episodes) << path;
    EXPECT_EQ(a.steps, 650u) << path;
    // Past the end: what there was.
    auto short_of = open_history(path);
    EXPECT_EQ(short_of->skip(5000), 1000u) << path;
    EXPECT_FALSE(short_of->read(a)) << path;
  }
}

TEST(HistoryNpy, OpensThroughThePathOfSensesNpy) {
  TempDir dir;
  write_good_pair(dir);
  EXPECT_EQ(read_history(dir / "senses.npy").steps, 3u);
}

TEST(HistoryNpy, ReadsVersion2HeadersAndChunks) {
  TempDir dir;
  write_file(dir / "senses.npy",
             npy_bytes("<f8", "(5, 1)", raw<double>({1, 2, 3, 4, 5}), false, 2));
  write_file(dir / "actions.npy", npy_bytes("<f8", "(5, 0)", ""));
  auto reader = open_history(dir.path());
  HistoryChunk chunk;
  std::vector<double> seen;
  while (reader->read(chunk, 2)) seen.insert(seen.end(), chunk.senses.begin(), chunk.senses.end());
  EXPECT_EQ(seen, (std::vector<double>{1, 2, 3, 4, 5}));
}

TEST(HistoryNpy, NamesJsonGivesNames) {
  TempDir dir;
  write_good_pair(dir);
  write_file(dir / "names.json", R"({"senses": ["s_left", "s_right"], "actions": ["a_go"]})");
  const History h = read_history(dir.path());
  EXPECT_EQ(h.header.senses, (std::vector<std::string>{"s_left", "s_right"}));
  EXPECT_EQ(h.header.actions, (std::vector<std::string>{"a_go"}));
}

TEST(HistoryNpy, NamesJsonWithWrongCount) {
  TempDir dir;
  write_good_pair(dir);
  write_file(dir / "names.json", R"({"senses": ["s_left"]})");
  EXPECT_EQ(
      input_error_of([&] { read_history(dir.path()); }),
      (dir / "names.json").string() + ": 'senses' must list 2 names, one per column of senses.npy");
}

// The error for senses.npy holding bytes, beside a good actions.npy.
std::string senses_error(const TempDir& dir, const std::string& bytes) {
  write_good_pair(dir);
  write_file(dir / "senses.npy", bytes);
  return input_error_of([&] { read_history(dir.path()); });
}

TEST(HistoryNpy, NotAnNpyFile) {
  TempDir dir;
  EXPECT_EQ(senses_error(dir, "s_0,s_1\n1,2\n"),
            (dir / "senses.npy").string() +
                ": not an NPY file (it does not start with \\x93NUMPY); write it with numpy.save");
}

TEST(HistoryNpy, RefusedFilesAreClosed) {
  TempDir dir;
  const auto before = test::open_file_count();
  for (int i = 0; i < 50; ++i) senses_error(dir, "s_0,s_1\n1,2\n");
  EXPECT_EQ(test::open_file_count(), before);
}

TEST(HistoryNpy, BigEndian) {
  TempDir dir;
  EXPECT_EQ(senses_error(dir, npy_bytes(">f8", "(3, 2)", std::string(48, '\0'))),
            (dir / "senses.npy").string() +
                ": the data is big-endian ('>f8'); convert it with a.astype('<f8')");
}

TEST(HistoryNpy, WrongDtype) {
  TempDir dir;
  EXPECT_EQ(senses_error(dir, npy_bytes("<i8", "(3, 2)", std::string(48, '\0'))),
            (dir / "senses.npy").string() +
                ": dtype '<i8' is not supported; save float32 or float64 "
                "(a.astype(numpy.float64))");
}

TEST(HistoryNpy, FortranOrder) {
  TempDir dir;
  EXPECT_EQ(senses_error(dir, npy_bytes("<f8", "(3, 2)", std::string(48, '\0'), true)),
            (dir / "senses.npy").string() +
                ": the array is in Fortran order; save numpy.ascontiguousarray(a)");
}

TEST(HistoryNpy, WrongShape) {
  TempDir dir;
  const std::string file = (dir / "senses.npy").string();
  EXPECT_EQ(senses_error(dir, npy_bytes("<f8", "(3,)", std::string(24, '\0'))),
            file +
                ": the array has shape (3) but must be 2-D (steps x components); for one "
                "component save a.reshape(-1, 1)");
  EXPECT_EQ(senses_error(dir, npy_bytes("<f8", "(3, 1, 2)", std::string(48, '\0'))),
            file +
                ": the array has shape (3, 1, 2) but must be 2-D (steps x components); for "
                "one component save a.reshape(-1, 1)");
}

TEST(HistoryNpy, TruncatedData) {
  TempDir dir;
  const std::string bytes = npy_bytes("<f8", "(3, 2)", std::string(40, '\0'));
  EXPECT_EQ(senses_error(dir, bytes),
            (dir / "senses.npy").string() +
                ": the file is truncated: its header promises 3 x 2 values (" +
                std::to_string(bytes.size() + 8) + " bytes) but it holds " +
                std::to_string(bytes.size()) + " bytes");
}

TEST(HistoryNpy, TruncatedHeader) {
  TempDir dir;
  EXPECT_EQ(senses_error(dir, npy_bytes("<f8", "(3, 2)", "").substr(0, 30)),
            (dir / "senses.npy").string() + ": the NPY header is truncated");
}

TEST(HistoryNpy, CraftedHeadersFailAtOnce) {
  TempDir dir;
  // A version 2 header whose length field claims 4 GB, in a file of 8.5 KB: refused before
  // anything is read into memory.
  std::string huge = npy_bytes("<f8", "(3, 2)", std::string(8400, '\0'), false, 2);
  huge[8] = huge[9] = huge[10] = huge[11] = '\xff';
  huge[8] = '\xf0';
  EXPECT_EQ(senses_error(dir, huge),
            (dir / "senses.npy").string() + ": the NPY header is truncated");
  // Shapes whose size overflows, and a dimension beyond any integer.
  for (const std::string shape : {"(50, 2305843009213693973)",
                                  "(4611686018427387904, "
                                  "4611686018427387904)"}) {
    EXPECT_EQ(senses_error(dir, npy_bytes("<f8", shape, std::string(8400, '\0'))),
              (dir / "senses.npy").string() + ": the header promises " +
                  shape.substr(1, shape.find(',') - 1) + " x " +
                  shape.substr(shape.find(' ') + 1, shape.size() - shape.find(' ') - 2) +
                  " values, more than any file holds; it holds " +
                  std::to_string(npy_bytes("<f8", shape, std::string(8400, '\0')).size()) +
                  " bytes")
        << shape;
  }
  EXPECT_EQ(senses_error(dir, npy_bytes("<f8", "(3, 99999999999999999999999)", "")),
            (dir / "senses.npy").string() +
                ": the NPY header's shape has a dimension too large for any file");
}

TEST(HistoryNpy, NamesJsonThatIsNotAnObject) {
  TempDir dir;
  write_good_pair(dir);
  write_file(dir / "names.json", "[1, 2, 3]");
  EXPECT_EQ(input_error_of([&] { open_history(dir.path()); }),
            (dir / "names.json").string() +
                R"(: names.json must be an object {"senses": [...], "actions": [...]})");
}

TEST(HistoryNpy, TrailingBytes) {
  TempDir dir;
  EXPECT_EQ(senses_error(dir, npy_bytes("<f8", "(3, 2)", std::string(52, '\0'))),
            (dir / "senses.npy").string() +
                ": the file holds 4 bytes after its 3 x 2 array; it is not a single array "
                "written by numpy.save");
}

TEST(HistoryNpy, SensesAndActionsOfDifferentLengths) {
  TempDir dir;
  write_good_pair(dir);
  write_file(dir / "actions.npy", npy_bytes("<f8", "(4, 1)", raw<double>({0, 0, 0, 0})));
  EXPECT_EQ(input_error_of([&] { read_history(dir.path()); }),
            dir.path().string() +
                ": senses.npy has 3 steps but actions.npy has 4; both need one row per step");
}

TEST(HistoryNpy, MissingActions) {
  TempDir dir;
  write_good_pair(dir);
  std::filesystem::remove(dir / "actions.npy");
  EXPECT_EQ(input_error_of([&] { read_history(dir.path()); }),
            "cannot open " + (dir / "actions.npy").string() +
                ": No such file or directory; an NPY history is a folder holding senses.npy and "
                "actions.npy");
}

TEST(HistoryNpy, NotFinite) {
  TempDir dir;
  const double nan = std::nan("");
  EXPECT_EQ(senses_error(dir, npy_bytes("<f8", "(3, 2)", raw<double>({1, 2, 3, nan, 5, 6}))),
            (dir / "senses.npy").string() + ": senses[1, 1] ('s_1') is nan; values must be finite");
}

// The values are checked on vector lanes first, then one by one where one is wrong: a wrong value
// anywhere in a long array, in the lanes or in the tail, is the one the message names, and the
// values at the edges pass.
TEST(HistoryNpy, EveryWrongValueIsFoundWhereverItIs) {
  TempDir dir;
  constexpr std::size_t kRows = 101, kSenses = 3;
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> senses(kRows * kSenses), actions(kRows * 2);
  for (std::size_t k = 0; k < senses.size(); ++k) {
    // Large, tiny, subnormal and negative zero are all finite.
    senses[k] = k % 4 == 0   ? 1e308
                : k % 4 == 1 ? -4.9e-324
                : k % 4 == 2 ? -0.0
                             : 0.1 * static_cast<double>(k);
  }
  for (std::size_t k = 0; k < actions.size(); ++k) actions[k] = k % 2 == 0 ? 1.0 : -1.0;
  const auto write = [&] {
    write_file(dir / "senses.npy",
               npy_bytes("<f8", "(101, 3)",
                         std::string(reinterpret_cast<const char*>(senses.data()),
                                     senses.size() * sizeof(double))));
    write_file(dir / "actions.npy",
               npy_bytes("<f8", "(101, 2)",
                         std::string(reinterpret_cast<const char*>(actions.data()),
                                     actions.size() * sizeof(double))));
  };
  write();
  EXPECT_EQ(read_history(dir.path()).steps, kRows);
  for (const std::size_t at : {std::size_t{0}, std::size_t{7}, std::size_t{8}, std::size_t{150},
                               std::size_t{295}, kRows * kSenses - 1}) {
    for (const double wrong : {inf, -inf, std::nan("")}) {
      const double kept = senses[at];
      senses[at] = wrong;
      write();
      EXPECT_EQ(input_error_of([&] { read_history(dir.path()); }),
                fmt::format("{}: senses[{}, {}] ('s_{}') is {}; values must be finite",
                            (dir / "senses.npy").string(), at / kSenses, at % kSenses, at % kSenses,
                            wrong))
          << at;
      senses[at] = kept;
    }
  }
  for (const std::size_t at : {std::size_t{0}, std::size_t{9}, std::size_t{100}, kRows * 2 - 1}) {
    for (const double wrong : {1.0000000000000002, -1.5, std::nan("")}) {
      const double kept = actions[at];
      actions[at] = wrong;
      write();
      EXPECT_EQ(
          input_error_of([&] { read_history(dir.path()); }),
          fmt::format("{}: actions[{}, {}]: {}", (dir / "actions.npy").string(), at / 2, at % 2,
                      detail::action_range_message(fmt::format("a_{}", at % 2), wrong)))
          << at;
      actions[at] = kept;
    }
  }
}

TEST(HistoryNpy, ActionOutOfRange) {
  TempDir dir;
  write_good_pair(dir);
  write_file(dir / "actions.npy", npy_bytes("<f8", "(3, 1)", raw<double>({0, -3, 0})));
  EXPECT_EQ(input_error_of([&] { read_history(dir.path()); }),
            (dir / "actions.npy").string() +
                ": actions[1, 0]: action 'a_0' is -3, outside [-1, 1]; scale actions into [-1, 1]");
}

TEST(HistoryNpy, NoSenseColumns) {
  TempDir dir;
  EXPECT_EQ(senses_error(dir, npy_bytes("<f8", "(3, 0)", "")),
            dir.path().string() + ": the history has no sense component ('s_<name>' column)");
}

TEST(HistoryNpy, EmptyAndSingleStep) {
  TempDir dir;
  write_file(dir / "senses.npy", npy_bytes("<f8", "(1, 1)", raw<double>({1})));
  write_file(dir / "actions.npy", npy_bytes("<f8", "(1, 1)", raw<double>({0})));
  EXPECT_EQ(input_error_of([&] { read_history(dir.path()); }),
            dir.path().string() +
                ": the history holds a single step; it needs at least 2 (a change needs two "
                "observations)");
  write_file(dir / "senses.npy", npy_bytes("<f8", "(0, 1)", ""));
  write_file(dir / "actions.npy", npy_bytes("<f8", "(0, 1)", ""));
  EXPECT_EQ(input_error_of([&] { read_history(dir.path()); }),
            dir.path().string() + ": the history holds no steps; it needs at least 2");
}

TEST(HistoryNpy, WriterOutputIsWhatNumpyWrites) {
  TempDir dir;
  History h;
  h.header = {{"s_0", "s_1"}, {"a_0"}};
  h.steps = 2;
  h.senses = {1, 2, 3, 4};
  h.actions = {0.5, -0.5};
  write_history(dir / "out", h, HistoryFormat::npy);
  const std::string senses = read_file(dir / "out" / "senses.npy");
  // Version 1.0, a 118-byte dict ending in a newline, so the data starts at byte 128.
  ASSERT_EQ(senses.size(), 128u + 4 * 8);
  EXPECT_EQ(senses.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  EXPECT_NE(senses.find("'descr': '<f8', 'fortran_order': False, 'shape': (2, 2), }"),
            std::string::npos);
  EXPECT_EQ(senses[127], '\n');
  const History back = read_history(dir / "out");
  EXPECT_EQ(back.senses, h.senses);
  EXPECT_EQ(back.actions, h.actions);
  EXPECT_EQ(back.header, h.header);
}

}  // namespace
}  // namespace critter
