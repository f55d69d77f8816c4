#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <tuple>
#include <utility>

#include "critter/history.hpp"
#include "history/history_internal.hpp"
#include "test_util.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

using test::input_error_of;
using test::read_file;
using test::TempDir;
using test::write_file;

// Writes text to a CSV file in dir and reads it whole.
History read_text(const TempDir& dir, const std::string& text) {
  const auto path = dir / "h.csv";
  write_file(path, text);
  return read_history(path);
}

// The exact error for a CSV file holding text.
std::string error_for(const TempDir& dir, const std::string& text) {
  const auto path = dir / "h.csv";
  write_file(path, text);
  return input_error_of([&] { read_history(path); });
}

// The line ends the reader counts to size its blocks' rows, against std::count: every length
// up to 300 bytes (the vector loop and its tail), at every alignment, ends close together and not.
TEST(HistoryCsv, LineEndsAreCountedExactly) {
  Rng rng(3);
  std::string text(400, 'x');
  for (char& c : text) c = rng.uniform() < 0.2 ? '\n' : static_cast<char>('0' + rng.uniform() * 60);
  for (std::size_t start = 0; start < 64; start += 7) {
    for (std::size_t n = 0; n + start <= 300 + 64; ++n) {
      const char* p = text.data() + start;
      ASSERT_EQ(detail::line_ends(p, n), static_cast<std::size_t>(std::count(p, p + n, '\n')))
          << start << " + " << n;
    }
  }
  const std::string ends(130, '\n');
  EXPECT_EQ(detail::line_ends(ends.data(), ends.size()), 130u);
}

TEST(HistoryCsv, ReadsSensesAndActionsInColumnOrder) {
  TempDir dir;
  const History h = read_text(dir, "t,s_b,a_x,s_a,time\n0,0.5,-1,2.5,9\n1,-0.25,1,+3e-1,9\n");
  EXPECT_EQ(h.header.senses, (std::vector<std::string>{"s_b", "s_a"}));
  EXPECT_EQ(h.header.actions, (std::vector<std::string>{"a_x"}));
  ASSERT_EQ(h.steps, 2u);
  EXPECT_EQ(h.senses, (std::vector<double>{0.5, 2.5, -0.25, 0.3}));
  EXPECT_EQ(h.actions, (std::vector<double>{-1.0, 1.0}));
}

TEST(HistoryCsv, AcceptsCrlfSpacesAndNoFinalNewline) {
  TempDir dir;
  const History h = read_text(dir, "s_a , a_b\r\n 1.5 ,\t0.5\r\n2,-0.5");
  EXPECT_EQ(h.header.senses, (std::vector<std::string>{"s_a"}));
  EXPECT_EQ(h.senses, (std::vector<double>{1.5, 2.0}));
  EXPECT_EQ(h.actions, (std::vector<double>{0.5, -0.5}));
}

TEST(HistoryCsv, TrailingBlankLinesAreAllowed) {
  TempDir dir;
  EXPECT_EQ(read_text(dir, "s_a\n1\n2\n\n\n").steps, 2u);
}

TEST(HistoryCsv, AHistoryWithoutActionsReads) {
  TempDir dir;
  const History h = read_text(dir, "s_a,s_b\n1,2\n3,4\n");
  EXPECT_EQ(h.header.action_count(), 0u);
  EXPECT_EQ(h.senses, (std::vector<double>{1, 2, 3, 4}));
}

TEST(HistoryCsv, ChunkedReadingEqualsWholeReading) {
  TempDir dir;
  std::string text = "s_a,a_b\n";
  for (int t = 0; t < 10; ++t) text += std::to_string(t) + "," + std::to_string(t % 2) + "\n";
  write_file(dir / "h.csv", text);
  auto reader = open_history(dir / "h.csv");
  HistoryChunk chunk;
  std::vector<double> senses;
  std::vector<std::size_t> firsts;
  while (reader->read(chunk, 3)) {
    EXPECT_LE(chunk.steps, 3u);
    firsts.push_back(chunk.first);
    senses.insert(senses.end(), chunk.senses.begin(), chunk.senses.end());
  }
  EXPECT_EQ(firsts, (std::vector<std::size_t>{0, 3, 6, 9}));
  EXPECT_EQ(senses, read_history(dir / "h.csv").senses);
  EXPECT_EQ(reader->steps_read(), 10u);
}

// Every value of a file read with the given parsing threads, and the error if one is thrown.
std::pair<std::vector<double>, std::string> read_with_threads(const std::filesystem::path& path,
                                                              std::size_t threads) {
  std::vector<double> values;
  const std::string error = input_error_of([&] {
    auto reader = open_history(path);
    reader->set_threads(threads);
    HistoryChunk chunk;
    while (reader->read(chunk)) {
      values.insert(values.end(), chunk.senses.begin(), chunk.senses.end());
      values.insert(values.end(), chunk.actions.begin(), chunk.actions.end());
    }
  });
  return {values, error};
}

TEST(HistoryCsv, ParsingThreadsReadTheSameValuesAndTheFirstError) {
  // 20 000 rows: batches of thousands of lines, parsed in parts by 2 or 3 threads.
  TempDir dir;
  std::string text = "s_a,s_b,a_c\n";
  for (int t = 0; t < 20000; ++t) {
    text += fmt::format("{},{},{}\n", t * 0.001, std::sin(t), (t % 7) / 7.0);
  }
  write_file(dir / "h.csv", text);
  const auto one = read_with_threads(dir / "h.csv", 1);
  EXPECT_EQ(one.second, "<no exception>");
  ASSERT_EQ(one.first.size(), 60000u);
  for (std::size_t threads : {2u, 3u}) EXPECT_EQ(read_with_threads(dir / "h.csv", threads), one);
  // Errors at lines 9 001 (not a number) and 11 000 (ragged), in one batch of 4 096 lines but in
  // different threads' parts: the first one is thrown, and before a blank line further on.
  std::string bad = "s_a,s_b,a_c\n";
  for (std::size_t line = 2; line < 20000; ++line) {
    if (line == 9001) {
      bad += "1,x,0\n";
    } else if (line == 11000) {
      bad += "1,2,0,4\n";
    } else if (line == 12000) {
      bad += "\n";
    } else {
      bad += "0.5,0.25,0\n";
    }
  }
  write_file(dir / "bad.csv", bad);
  const std::string expected = (dir / "bad.csv").string() +
                               ":9001:2: column 's_b': 'x' is not a number; values must be finite "
                               "decimals such as 0.25 or -1e-3";
  for (std::size_t threads : {1u, 2u, 3u}) {
    EXPECT_EQ(read_with_threads(dir / "bad.csv", threads).second, expected) << threads;
  }
}

// Every value a reader hands out in reads of at most `most` steps, senses then actions of each
// step, checking that the chunks follow one another and keep to `most`.
std::vector<double> steps_of(HistoryReader& reader, std::size_t most) {
  std::vector<double> out;
  HistoryChunk chunk;
  std::size_t next = 0;
  while (reader.read(chunk, most)) {
    EXPECT_EQ(chunk.first, next);
    EXPECT_LE(chunk.steps, most);
    next += chunk.steps;
    for (std::size_t t = 0; t < chunk.steps; ++t) {
      out.insert(out.end(), chunk.sense(t).begin(), chunk.sense(t).end());
      out.insert(out.end(), chunk.action(t).begin(), chunk.action(t).end());
    }
  }
  return out;
}

// The value std::from_chars gives for a field as the reader takes it: spaces and tabs trimmed,
// one leading '+' dropped. The reader's own parser must give the same bits.
double reference_value(std::string_view field) {
  while (!field.empty() && (field.front() == ' ' || field.front() == '\t')) field.remove_prefix(1);
  while (!field.empty() && (field.back() == ' ' || field.back() == '\t')) field.remove_suffix(1);
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  double value = std::nan("");
  const auto result = std::from_chars(field.data(), field.data() + field.size(), value);
  EXPECT_TRUE(result.ec == std::errc() && result.ptr == field.data() + field.size()) << field;
  return value;
}

TEST(HistoryCsv, ValuesAreWhatStdFromCharsReadsOnEveryThreadCount) {
  // 60 000 rows (more than one 4 MB block, so that lines cross refills) of every way to write a
  // number: shortest, 17 digits, exponents, '+', padding, integers, subnormals, long mantissas;
  // with an episode and an ignored column between them.
  TempDir dir;
  Rng rng(18);
  std::string text = "s_a,t,s_b,episode,s_c,a_d\n";
  std::vector<double> expected;
  for (int row = 0; row < 60000; ++row) {
    const double a = rng.uniform(-1.0, 1.0) * std::pow(10.0, rng.uniform(-8.0, 8.0));
    const std::string fa = fmt::format("{}", a);
    const double b = rng.uniform(-1e3, 1e3);
    std::string fb;
    switch (row % 6) {
      case 0:
        fb = fmt::format("{:.17g}", b);
        break;
      case 1:
        fb = fmt::format("{:.3e}", b);
        break;
      case 2:
        fb = fmt::format("+{}", std::abs(b));
        break;
      case 3:
        fb = fmt::format(" {}\t", b);
        break;
      case 4:
        fb = fmt::format("{:.25f}", b);
        break;
      default:
        fb = fmt::format("{:E}", b);
        break;
    }
    const std::string fc = row % 5 == 0   ? "-0"
                           : row % 5 == 1 ? fmt::format("{}", row)
                           : row % 5 == 2 ? "1e-310"
                           : row % 5 == 3 ? "0.000000000000000000000012345678901234567890123"
                                          : fmt::format("{}", rng.uniform());
    const std::string fd = fmt::format("{}", rng.uniform(-1.0, 1.0));
    text += fmt::format("{},{},{},{},{},{}{}", fa, row * 3, fb, row / 1000, fc, fd,
                        row % 2 == 0 ? "\n" : "\r\n");
    for (const std::string_view field :
         {std::string_view(fa), std::string_view(fb), std::string_view(fc), std::string_view(fd)})
      expected.push_back(reference_value(field));
  }
  write_file(dir / "h.csv", text);
  std::vector<double> senses, actions;  // each row's fourth value is its action
  for (std::size_t k = 0; k < expected.size(); ++k) {
    (k % 4 == 3 ? actions : senses).push_back(expected[k]);
  }
  const auto bits_differ = [](const std::vector<double>& got, const std::vector<double>& want) {
    std::size_t count = 0;
    for (std::size_t k = 0; k < want.size(); ++k) {
      count += std::bit_cast<std::uint64_t>(got[k]) != std::bit_cast<std::uint64_t>(want[k]);
    }
    return count;
  };
  for (std::size_t threads : {1u, 2u, 3u}) {
    std::vector<double> got_senses, got_actions;
    HistoryChunk chunk;
    auto reader = open_history(dir / "h.csv");
    reader->set_threads(threads);
    while (reader->read(chunk)) {
      got_senses.insert(got_senses.end(), chunk.senses.begin(), chunk.senses.end());
      got_actions.insert(got_actions.end(), chunk.actions.begin(), chunk.actions.end());
    }
    ASSERT_EQ(got_senses.size(), senses.size());
    ASSERT_EQ(got_actions.size(), actions.size());
    EXPECT_EQ(bits_differ(got_senses, senses), 0u) << threads << " threads";
    EXPECT_EQ(bits_differ(got_actions, actions), 0u) << threads << " threads";
  }
}

TEST(HistoryCsv, ReadingAheadHandsOutTheSameStepsAndErrors) {
  TempDir dir;
  std::string text = "s_a,s_b,a_c\n";
  for (int t = 0; t < 5000; ++t) text += fmt::format("{},{},{}\n", t, -t, (t % 3) / 3.0);
  write_file(dir / "h.csv", text);
  // Reads of 1, 700, 1 000 and 4 096 steps from chunks read ahead in 1 000s: the same steps.
  auto plain = open_history(dir / "h.csv");
  const std::vector<double> expected = steps_of(*plain, 4096);
  ASSERT_EQ(expected.size(), 15000u);
  for (std::size_t most : {1u, 700u, 1000u, 4096u}) {
    auto ahead = prefetch_history(open_history(dir / "h.csv"), 1000);
    EXPECT_EQ(ahead->header().senses, plain->header().senses);
    EXPECT_EQ(steps_of(*ahead, most), expected) << most;
    EXPECT_EQ(ahead->steps_read(), 5000u);
  }
  // The same error, after the same steps: line 3 002 is not a number.
  std::string bad = text;
  bad.replace(bad.find("\n3000,"), 7, "\n3000x,");
  write_file(dir / "bad.csv", bad);
  std::size_t before = 0;
  auto ahead = prefetch_history(open_history(dir / "bad.csv"), 1000);
  const std::string error = input_error_of([&] {
    HistoryChunk chunk;
    while (ahead->read(chunk, 1000)) before += chunk.steps;
  });
  EXPECT_EQ(error, input_error_of([&] { read_history(dir / "bad.csv"); }));
  EXPECT_EQ(error.rfind((dir / "bad.csv").string() + ":3002:1:", 0), 0u) << error;
  EXPECT_EQ(before, 3000u);
  // Too short a history: the reader's own error.
  write_file(dir / "one.csv", "s_a\n1\n");
  EXPECT_EQ(input_error_of([&] {
              auto one = prefetch_history(open_history(dir / "one.csv"));
              steps_of(*one, 10);
            }),
            input_error_of([&] { read_history(dir / "one.csv"); }));
  // A reader dropped halfway stops its thread.
  auto dropped = prefetch_history(open_history(dir / "h.csv"), 10);
  HistoryChunk chunk;
  EXPECT_TRUE(dropped->read(chunk, 10));
  dropped.reset();
}

// Parsing ahead in blocks of whole lines, each ending at the last line end before a multiple of
// kCsvParseBlockBytes (1 MiB) of the file: blank lines and errors where blocks meet are what one
// thread says. A file of about 8 MB whose rows are 20 to 40 bytes; each case puts its lines
// at the last line that ends before 4, 5, 6 and 7 MiB, where blocks end, and reads it with 1,
// 2 and 3 threads, in chunks of 4 096 and of 1 000 steps.
TEST(HistoryCsv, ParsingAheadInBlocksKeepsWhatOneThreadReadsAndThrows) {
  TempDir dir;
  std::vector<std::string> lines = {"s_a,s_b,a_c"};
  std::vector<std::size_t> ends;  // byte offset after each line's end
  std::size_t bytes = 0;
  for (int t = 0; bytes < (std::size_t{8} << 20); ++t) {
    lines.push_back(fmt::format("{},{},{}", t * 0.001, std::sin(t), (t % 7) / 7.0));
    bytes += lines.back().size() + 1;
  }
  bytes = 0;
  for (const auto& l : lines) ends.push_back(bytes += l.size() + 1);
  // The 0-based index of the last line that ends before `offset`.
  const auto last_before = [&](std::size_t offset) {
    return static_cast<std::size_t>(std::upper_bound(ends.begin(), ends.end(), offset) -
                                    ends.begin()) -
           1;
  };
  const auto text_of = [](const std::vector<std::string>& rows, bool final_newline) {
    std::string text;
    for (const auto& r : rows) text += r + "\n";
    if (!final_newline) text.pop_back();
    return text;
  };
  const auto read_all = [&](const std::string& text, std::size_t threads, std::size_t most) {
    write_file(dir / "h.csv", text);
    std::vector<double> values;
    std::size_t steps = 0;
    const std::string error = input_error_of([&] {
      auto reader = open_history(dir / "h.csv");
      reader->set_threads(threads);
      values = steps_of(*reader, most);
      steps = reader->steps_read();
    });
    return std::make_tuple(values, steps, error);
  };
  struct Case {
    const char* what;
    std::vector<std::string> rows;
    bool final_newline = true;
    std::string error;  // what its message starts with after the path, "" for none
  };
  std::vector<Case> cases;
  cases.push_back({"clean", lines, true, ""});
  cases.push_back({"no final line end, blank lines at the end", lines, false, ""});
  // Messages name the line (1-based, the header line 1) and no column.
  const auto at_line = [](std::size_t index, const char* message) {
    return fmt::format(":{}: {}", index + 1, message);
  };
  for (std::size_t mib : {4u, 5u, 6u, 7u}) {
    const std::size_t at = last_before(mib << 20);
    {
      Case c{"two blank lines ending a block, a row after", lines, true,
             at_line(at - 1, "empty line")};
      c.rows[at - 1] = c.rows[at] = "";
      cases.push_back(c);
    }
    {
      Case c{"a blank line ending a block, a bad row first in the next", lines, true,
             at_line(at, "empty line")};
      c.rows[at] = "";
      c.rows[at + 1] = "1,x,0";
      cases.push_back(c);
    }
    {
      Case c{"a bad row at the start of a block, a ragged one before it", lines, true,
             at_line(at - 3, "the row has 4 fields")};
      c.rows[at + 2] = "1,x,0";
      c.rows[at - 3] = "1,2,0,4";
      cases.push_back(c);
    }
  }
  {
    // A block of nothing but blank lines (1.5 million of them), then a row.
    const std::size_t at = last_before(std::size_t{5} << 20);
    Case c{"a whole block of blank lines, then a row", lines, true, at_line(at, "empty line")};
    c.rows.insert(c.rows.begin() + static_cast<long>(at), 1500000, "");
    cases.push_back(c);
    // The same at the end of the file: allowed.
    Case end{"a whole block of blank lines at the end", lines, true, ""};
    end.rows.insert(end.rows.end(), 1500000, "");
    cases.push_back(end);
  }
  // A reader dropped after its first chunk stops its threads, with blocks still being parsed.
  write_file(dir / "h.csv", text_of(lines, true));
  for (std::size_t threads : {2u, 3u}) {
    auto reader = open_history(dir / "h.csv");
    reader->set_threads(threads);
    HistoryChunk chunk;
    EXPECT_TRUE(reader->read(chunk, 10));
    EXPECT_EQ(chunk.steps, 10u);
    reader.reset();
  }
  for (const Case& c : cases) {
    const std::string text = text_of(c.rows, c.final_newline);
    const auto one = read_all(text, 1, 4096);
    const std::string& error = std::get<2>(one);
    if (c.error.empty()) {
      EXPECT_EQ(error, "<no exception>") << c.what;
      EXPECT_EQ(std::get<1>(one), lines.size() - 1) << c.what;
    } else {
      const std::string prefix = (dir / "h.csv").string() + c.error;
      EXPECT_EQ(error.rfind(prefix, 0), 0u) << c.what << ": " << error;
    }
    for (std::size_t threads : {2u, 3u}) {
      for (std::size_t most : {4096u, 1000u}) {
        const auto ahead = read_all(text, threads, most);
        EXPECT_EQ(std::get<2>(ahead), error) << c.what << ", " << threads << " threads";
        if (c.error.empty()) {
          EXPECT_EQ(std::get<0>(ahead), std::get<0>(one)) << c.what << ", " << threads;
          EXPECT_EQ(std::get<1>(ahead), std::get<1>(one)) << c.what << ", " << threads;
        }
      }
    }
  }
}

// skip() passes over rows by their line ends: CRLF, rows longer than the read block and trailing
// blank lines as read() takes them, values left unchecked (the process that reads those rows
// checks them), and an empty line inside the history the same error as reading it.
TEST(HistoryCsv, SkippingFindsLineEndsAndLeavesValuesUnchecked) {
  TempDir dir;
  // Rows 0-2 are short; row 3 is longer than the 4 MB read block; row 4 holds no number.
  std::string text = "s_a,a_x\r\n0,0\r\n1,0.5\n2,-0.5\n3" + std::string(5u << 20, ' ') + ",1\n";
  text += "oops,0\n5,0.25\n6,-1\n\n\n";
  write_file(dir / "h.csv", text);
  for (std::size_t skipped : {0u, 1u, 3u, 4u, 5u, 6u}) {
    auto reader = open_history(dir / "h.csv");
    EXPECT_EQ(reader->skip(skipped), skipped);
    EXPECT_EQ(reader->steps_read(), skipped);
    HistoryChunk chunk;
    if (skipped <= 4) {
      // Reading on meets row 4.
      EXPECT_EQ(input_error_of([&] { reader->read(chunk, 10); }),
                (dir / "h.csv").string() +
                    ":6:1: column 's_a': 'oops' is not a number; values must be finite "
                    "decimals such as 0.25 or -1e-3")
          << skipped;
    } else {
      ASSERT_TRUE(reader->read(chunk, 10));
      EXPECT_EQ(chunk.first, skipped);
      EXPECT_EQ(chunk.senses.front(), static_cast<double>(skipped));
      EXPECT_EQ(chunk.steps, 7 - skipped);
    }
  }
  auto to_the_end = open_history(dir / "h.csv");
  EXPECT_EQ(to_the_end->skip(100), 7u);
  HistoryChunk chunk;
  EXPECT_FALSE(to_the_end->read(chunk));
  // An empty line with rows after it.
  write_file(dir / "gap.csv", "s_a\n1\n2\n\n3\n4\n");
  EXPECT_EQ(input_error_of([&] { open_history(dir / "gap.csv")->skip(3); }),
            error_for(dir, "s_a\n1\n2\n\n3\n4\n")
                .replace(0, (dir / "h.csv").string().size(), (dir / "gap.csv").string()));
  EXPECT_EQ(open_history(dir / "gap.csv")->skip(2), 2u);
}

TEST(HistoryCsv, LinesLongerThanTheReadBlockAreRead) {
  TempDir dir;
  // 300 000 columns of 5 characters: each line is 1.8 MB, longer than the 1 MiB block.
  constexpr int kColumns = 300000;
  std::string text;
  for (int c = 0; c < kColumns; ++c) text += (c ? ",s_" : "s_") + std::to_string(c);
  text += '\n';
  for (int t = 0; t < 3; ++t) {
    for (int c = 0; c < kColumns; ++c) text += (c ? ",0.25" : "0.5");
    text += '\n';
  }
  const History h = read_text(dir, text);
  ASSERT_EQ(h.steps, 3u);
  EXPECT_EQ(h.senses[0], 0.5);
  EXPECT_EQ(h.senses.back(), 0.25);
  EXPECT_EQ(h.header.senses.back(), "s_299999");
}

TEST(HistoryCsv, EmptyFile) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, ""),
            (dir / "h.csv").string() +
                ": the file is empty; a history CSV starts with a header line such as "
                "'s_0,s_1,a_0'");
}

TEST(HistoryCsv, MissingHeaderName) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a,,a_b\n1,2,0\n"),
            (dir / "h.csv").string() +
                ":1:2: header column 2 has no name; name every column ('s_<name>' for a sense, "
                "'a_<name>' for an action)");
}

TEST(HistoryCsv, NulInAHeaderName) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, std::string("s_a,s_b\0x,a_c\n1,2,0\n", 20)),
            (dir / "h.csv").string() +
                ":1:2: header column 2 holds a NUL byte; column names are "
                "text");
}

TEST(HistoryCsv, HeaderNamesMustBeUtf8) {
  TempDir dir;
  // model.json and the report write the names as JSON strings, which must be UTF-8.
  EXPECT_EQ(error_for(dir, "s_a,s_\xF3x,a_c\n1,2,0\n"),
            (dir / "h.csv").string() +
                ":1:2: header column 2 is not UTF-8 text (byte 0xF3 at its byte 3); write column "
                "names in UTF-8");
  EXPECT_EQ(error_for(dir, "s_\xC3\xA9,s_\xE2\x82\xAC,s_\xED\xA0\x80,a_c\n1,2,3,0\n"),
            (dir / "h.csv").string() +
                ":1:3: header column 3 is not UTF-8 text (byte 0xED at its byte 3); write column "
                "names in UTF-8");  // s_é and s_€ are fine; a UTF-16 surrogate is not
  EXPECT_EQ(read_text(dir, "s_\xC3\xA9,a_\xF0\x9F\xA4\x96\n1,0\n2,0\n").header.senses,
            std::vector<std::string>{"s_\xC3\xA9"});
}

TEST(HistoryCsv, FieldsInMessagesAreShownAsText) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a,s_b\n1,\xFF\x01\n"),
            (dir / "h.csv").string() +
                ":2:2: column 's_b': '\\xFF\\x01' is not a number; values must be finite "
                "decimals such as 0.25 or -1e-3");
}

TEST(HistoryCsv, RefusedFilesAreClosed) {
  TempDir dir;
  // A reader that refuses the header in its constructor must not keep the file open.
  const auto before = test::open_file_count();
  for (int i = 0; i < 50; ++i) error_for(dir, "s_a,b\n1,2\n");
  EXPECT_EQ(test::open_file_count(), before);
}

TEST(HistoryCsv, DuplicateHeaderName) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a,a_b,s_a\n1,0,2\n"),
            (dir / "h.csv").string() +
                ":1:3: header column 3 's_a' repeats column 1; every column needs its own name");
}

TEST(HistoryCsv, ColumnThatIsNeitherSenseNorAction) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a,speed\n1,2\n"),
            (dir / "h.csv").string() +
                ":1:2: header column 2 'speed' is neither a sense ('s_<name>'), an action "
                "('a_<name>'), 'episode' nor 't'/'time'; rename or remove it");
}

TEST(HistoryCsv, PrefixWithoutName) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a,a_\n1,0\n"),
            (dir / "h.csv").string() +
                ":1:2: header column 2 'a_' has nothing after its prefix; write a name such as "
                "'a_0'");
}

TEST(HistoryCsv, NoSenseColumn) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "t,a_x\n0,0\n1,0\n"),
            (dir / "h.csv").string() +
                ":1: the header has no sense column; name sense columns 's_<name>'");
}

TEST(HistoryCsv, RaggedRows) {
  TempDir dir;
  const std::string file = (dir / "h.csv").string();
  EXPECT_EQ(error_for(dir, "s_a,s_b,a_c\n1,2,0\n1,2\n"),
            file +
                ":3: the row has 2 fields but the header has 3; every row needs one value "
                "per column");
  EXPECT_EQ(error_for(dir, "s_a,s_b,a_c\n1,2,0,4\n"),
            file +
                ":2: the row has 4 fields but the header has 3; every row needs one value "
                "per column");
}

TEST(HistoryCsv, NotANumber) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a,s_b\n1,2\n3,4x\n"),
            (dir / "h.csv").string() +
                ":3:2: column 's_b': '4x' is not a number; values must be finite decimals such "
                "as 0.25 or -1e-3");
}

TEST(HistoryCsv, EmptyValue) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a,s_b\n1, \n"),
            (dir / "h.csv").string() +
                ":2:2: column 's_b' is empty; every value must be a finite decimal");
}

TEST(HistoryCsv, NanAndInf) {
  TempDir dir;
  const std::string file = (dir / "h.csv").string();
  EXPECT_EQ(error_for(dir, "s_a,s_b\n1,2\nnan,4\n"),
            file +
                ":3:1: column 's_a': 'nan' is not finite; NaN and Inf are not allowed (drop "
                "or fill such steps first)");
  EXPECT_EQ(error_for(dir, "s_a,s_b\n1,-inf\n"),
            file +
                ":2:2: column 's_b': '-inf' is not finite; NaN and Inf are not allowed (drop "
                "or fill such steps first)");
}

TEST(HistoryCsv, OutOfDoubleRange) {
  TempDir dir;
  EXPECT_EQ(
      error_for(dir, "s_a\n1e999\n2\n"),
      (dir / "h.csv").string() + ":2:1: column 's_a': '1e999' is out of the range of a double");
}

TEST(HistoryCsv, ActionOutsideUnitInterval) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a,a_turn\n1,0.5\n2,1.0001\n"),
            (dir / "h.csv").string() +
                ":3:2: action 'a_turn' is 1.0001, outside [-1, 1]; scale actions into [-1, 1]");
}

TEST(HistoryCsv, SensesOutsideUnitIntervalAreKept) {
  TempDir dir;
  EXPECT_EQ(read_text(dir, "s_range\n7.5\n-12\n").senses, (std::vector<double>{7.5, -12.0}));
}

TEST(HistoryCsv, EmptyHistory) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a,a_b\n"),
            (dir / "h.csv").string() + ": the history holds no steps; it needs at least 2");
}

TEST(HistoryCsv, SingleStep) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a,a_b\n1,0\n"),
            (dir / "h.csv").string() +
                ": the history holds a single step; it needs at least 2 (a change needs two "
                "observations)");
}

TEST(HistoryCsv, BlankLineInside) {
  TempDir dir;
  EXPECT_EQ(error_for(dir, "s_a\n1\n\n2\n"),
            (dir / "h.csv").string() +
                ":3: empty line inside the history; remove it (only the end may be blank)");
}

TEST(HistoryCsv, MissingFile) {
  TempDir dir;
  EXPECT_EQ(input_error_of([&] { open_history(dir / "nope.csv"); }),
            "cannot open history " + (dir / "nope.csv").string() + ": No such file or directory");
}

TEST(HistoryCsv, UnknownFormat) {
  TempDir dir;
  EXPECT_EQ(input_error_of([&] { open_history(dir / "h.txt"); }),
            (dir / "h.txt").string() +
                ": not a history: give a .csv file or a folder holding senses.npy and actions.npy");
}

TEST(HistoryCsv, WriterRefusesValuesThatWouldNotReadBack) {
  TempDir dir;
  const HistoryHeader header{{"s_a"}, {"a_b"}};
  auto writer = create_history_writer(dir / "w.csv", header, HistoryFormat::csv);
  const double nan = std::nan("");
  const double ok = 0.0, bad_action = 1.5;
  EXPECT_EQ(input_error_of([&] {
              writer->write({&nan, 1}, {&ok, 1});
            }),
            (dir / "w.csv").string() + ": step 0: sense 's_a' is nan; values must be finite");
  EXPECT_EQ(input_error_of([&] {
              writer->write({&ok, 1}, {&bad_action, 1});
            }),
            (dir / "w.csv").string() +
                ": step 0: action 'a_b' is 1.5, outside [-1, 1]; scale actions into [-1, 1]");
}

TEST(HistoryCsv, WriterLeavesNothingBehindWithoutClose) {
  TempDir dir;
  {
    auto writer =
        create_history_writer(dir / "w.csv", HistoryHeader{{"s_a"}, {}}, HistoryFormat::csv);
    const double value = 1.0;
    writer->write({&value, 1}, {});
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

// The writer formats batches of rows on threads while it is filled; its text must be that of
// writing each row in turn with std::to_chars, for any width, whether the rows fill whole
// batches or not, with and without episode labels.
TEST(HistoryCsv, WriterGivesTheTextOfRowsWrittenOneByOne) {
  TempDir dir;
  Rng rng(5, 1);
  // Widths of 2, 23 and 3 000 values a row: 2^18 values make a batch, so these run over 4, 2 and
  // 12 batches, the last one partly filled (each formatted on a thread of its own, with up to one
  // batch more than the machine has cores in flight at once).
  for (const auto& [senses, steps] :
       {std::pair<std::size_t, std::size_t>{1, 500000}, {22, 12000}, {2999, 1000}}) {
    for (const bool episodes : {false, true}) {
      HistoryHeader header;
      for (std::size_t k = 0; k < senses; ++k) header.senses.push_back(fmt::format("s_{}", k));
      header.actions = {"a_x"};
      header.episodes = episodes;
      std::string expected;
      for (std::size_t k = 0; k < senses; ++k) expected += header.senses[k] + ",";
      expected += episodes ? "a_x,episode\n" : "a_x\n";
      const auto path = dir / "w.csv";
      auto writer = create_history_writer(path, header, HistoryFormat::csv);
      std::vector<double> row(senses);
      char number[32];
      for (std::size_t t = 0; t < steps; ++t) {
        // Long mantissas, integers on both sides of 10^4 (written as integers below it), tiny
        // and huge magnitudes, negative zero; and a third of the values the ones above them
        // (copied from the row above).
        for (std::size_t k = 0; k < senses; ++k) {
          const double u = rng.uniform(-1.0, 1.0);
          switch (t > 0 && (7 * t + k) % 3 == 0 ? 6 : (t + k) % 6) {
            case 6:
              break;
            case 5:
              row[k] = std::round(u * 20000.0);
              break;
            case 0:
              row[k] = u;
              break;
            case 1:
              row[k] = std::round(u * 1000.0);
              break;
            case 2:
              row[k] = u * 1e-200;
              break;
            case 3:
              row[k] = u * 1e250;
              break;
            default:
              row[k] = -0.0;
          }
          expected.append(number, std::to_chars(number, number + sizeof number, row[k]).ptr);
          expected += ',';
        }
        const double action = rng.uniform(-1.0, 1.0);
        expected.append(number, std::to_chars(number, number + sizeof number, action).ptr);
        const auto episode = static_cast<std::int64_t>(t / 7000) - 3;
        if (episodes) expected += fmt::format(",{}", episode);
        expected += '\n';
        writer->write(row, {&action, 1}, episode);
      }
      writer->close();
      // Compared by hand: gtest's diff of two texts of megabytes would take all memory.
      const std::string text = read_file(path);
      const auto differ = std::mismatch(text.begin(), text.end(), expected.begin(), expected.end());
      const auto at = static_cast<std::size_t>(differ.first - text.begin());
      EXPECT_TRUE(text == expected)
          << senses << " senses, " << steps << " steps: the texts differ from byte " << at << ": '"
          << text.substr(at, 40) << "' where '" << expected.substr(at, 40) << "'";
      std::filesystem::remove(path);
    }
  }
}

// An unclosed writer leaves no file even when batches are being written.
TEST(HistoryCsv, WriterLeavesNothingBehindWithoutCloseAfterManyBatches) {
  TempDir dir;
  {
    auto writer =
        create_history_writer(dir / "w.csv", HistoryHeader{{"s_a"}, {}}, HistoryFormat::csv);
    for (int t = 0; t < 1000000; ++t) {
      const double value = t;
      writer->write({&value, 1}, {});
    }
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(HistoryCsv, WriterRefusesBadNames) {
  TempDir dir;
  EXPECT_EQ(
      input_error_of([&] {
        create_history_writer(dir / "w.csv", HistoryHeader{{"s_a", "s_a"}, {}}, HistoryFormat::csv);
      }),
      (dir / "w.csv").string() +
          ": column 2 's_a' repeats column 1; every column needs its own name");
}

TEST(HistoryCsv, RoundTripThroughNpyIsExact) {
  TempDir dir;
  // Values whose shortest decimal forms are long, negative zero, and large magnitudes.
  const std::string text =
      "s_a,s_b,a_c,a_d\n"
      "0.1,-0,1,-1\n"
      "0.30000000000000004,123456789.125,-0.3333333333333333,0.7071067811865476\n"
      "1e-300,-2.5e+100,0,5e-324\n";
  write_file(dir / "in.csv", text);
  write_history(dir / "npy", read_history(dir / "in.csv"), HistoryFormat::npy);
  write_history(dir / "out.csv", read_history(dir / "npy"), HistoryFormat::csv);
  EXPECT_EQ(read_file(dir / "out.csv"), text);
}

TEST(HistoryRows, HandedOutInAnyPiecesTheyAreTheRowsInOrder) {
  // A chunk of 10 rows (2 senses, 1 action, labels or none) handed out in pieces of every size
  // from 1 to 11: the pieces, one after the other, are its rows, each numbered from its first.
  for (const bool labels : {false, true}) {
    for (std::size_t most = 1; most <= 11; ++most) {
      HistoryChunk from{100, 10, 2, 1, {}, {}, {}};
      for (std::size_t r = 0; r < 10; ++r) {
        from.senses.insert(from.senses.end(),
                           {static_cast<double>(r), 0.5 + static_cast<double>(r)});
        from.actions.push_back(-0.01 * static_cast<double>(r));
        if (labels) from.episodes.push_back(static_cast<std::int64_t>(7 + r / 4));
      }
      const HistoryChunk whole = from;
      // What the piece held before: storage of another size, which must not show.
      HistoryChunk piece{0, 3, 2, 1, std::vector<double>(6, -1.0), std::vector<double>(3, -1.0),
                         {}};
      std::size_t offset = 0, seen = 0;
      while (offset < from.steps) {
        const std::size_t first = from.first + offset;
        const std::size_t rows = detail::hand_out_rows(from, offset, most, piece);
        ASSERT_EQ(rows, std::min(most, whole.steps - seen)) << most;
        EXPECT_EQ(piece.first, first) << most;
        EXPECT_EQ(piece.steps, rows);
        EXPECT_EQ(piece.sense_count, 2u);
        EXPECT_EQ(piece.action_count, 1u);
        ASSERT_EQ(piece.senses.size(), 2 * rows);
        ASSERT_EQ(piece.actions.size(), rows);
        ASSERT_EQ(piece.episodes.size(), labels ? rows : 0u);
        for (std::size_t r = 0; r < rows; ++r) {
          EXPECT_EQ(piece.senses[2 * r], whole.senses[2 * (seen + r)]) << most << " " << r;
          EXPECT_EQ(piece.senses[2 * r + 1], whole.senses[2 * (seen + r) + 1]);
          EXPECT_EQ(piece.actions[r], whole.actions[seen + r]);
          if (labels) {
            EXPECT_EQ(piece.episodes[r], whole.episodes[seen + r]);
          }
        }
        seen += rows;
        // What is left is the rest of the rows, numbered on.
        EXPECT_EQ(from.steps - offset, whole.steps - seen) << most;
        if (seen < whole.steps) {
          EXPECT_EQ(from.first + offset, whole.first + seen) << most;
        }
      }
      EXPECT_EQ(seen, whole.steps) << most;
    }
  }
}

}  // namespace
}  // namespace critter
