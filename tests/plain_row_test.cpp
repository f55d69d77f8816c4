// The plain way through CSV rows (history/plain_row.hpp) against std::from_chars field by field,
// and the CSV reader with it against the reader without it.
#include "history/plain_row.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "critter/critter_world.hpp"
#include "critter/history.hpp"
#include "critter/simulate.hpp"
#include "test_util.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

using detail::ColumnRole;
using test::input_error_of;
using test::TempDir;
using test::write_file;

// Skips a test on a machine without the instructions, saying so.
#define SKIP_WITHOUT_PLAIN_ROWS()                                                               \
  if (!detail::plain_rows_available()) {                                                        \
    GTEST_SKIP() << "this machine lacks AVX-512 (F, BW, VL, VBMI, VBMI2): rows go the general " \
                    "way only";                                                                 \
  }

// std::from_chars's double for a whole field, which must take it all.
double from_chars_of(const std::string& field) {
  double value = 0.0;
  const auto [stop, error] = std::from_chars(field.data(), field.data() + field.size(), value);
  EXPECT_TRUE(error == std::errc() && stop == field.data() + field.size()) << field;
  return value;
}

// The fields of a row, parsed the plain way as senses (empty when it declines).
std::vector<double> plain(const std::string& row, std::size_t columns) {
  std::vector<ColumnRole> roles(columns, ColumnRole::sense);
  std::vector<double> values(columns, -7.0);
  if (!detail::parse_plain_row(row, columns, roles.data(), values.data(), nullptr)) return {};
  return values;
}

// Checks that the plain way reads every field of fields, as one row, to from_chars's bits.
void expect_from_chars_bits(const std::vector<std::string>& fields) {
  std::string row;
  for (const auto& f : fields) row += (row.empty() ? "" : ",") + f;
  const auto values = plain(row, fields.size());
  ASSERT_EQ(values.size(), fields.size()) << "declined: " << row;
  for (std::size_t k = 0; k < fields.size(); ++k) {
    EXPECT_EQ(std::bit_cast<std::uint64_t>(values[k]),
              std::bit_cast<std::uint64_t>(from_chars_of(fields[k])))
        << fields[k] << " read as " << fmt::format("{}", values[k]);
  }
}

// A random plain field: 1 to 19 digits, some leading zeros now and then (at most 29 digits in
// all), a point among them or none, a sign or none, an exponent or none. (Over 31 bytes, it is
// cut back to its digits.)
std::string random_field(Rng& rng) {
  const std::size_t zeros = rng.next() % 4 == 0 ? rng.next() % 11 : 0;
  const std::size_t digits = zeros + 1 + rng.next() % 19;
  std::string field = rng.next() % 3 == 0 ? "-" : "";
  const std::size_t point = rng.next() % 2 == 0 ? 0 : 1 + rng.next() % digits;  // before digit k
  for (std::size_t k = 0; k < digits; ++k) {
    if (point != 0 && k == point && k != 0) field += '.';
    // Zeros in front, and now and then among the digits.
    field += static_cast<char>('0' + (k < zeros || rng.next() % 8 == 0 ? 0 : rng.next() % 10));
  }
  // An exponent now and then, as 'e', 'E', 'e+' or 'e-' and 1 to 3 digits (leading zeros too).
  if (rng.next() % 4 == 0) {
    const char* marks[] = {"e", "E", "e+", "e-"};
    field += marks[rng.next() % 4];
    const std::size_t exponent_digits = 1 + rng.next() % 3;
    for (std::size_t k = 0; k < exponent_digits; ++k) {
      field += static_cast<char>(
          '0' + (k == 0 && exponent_digits == 3 ? rng.next() % 2 : rng.next() % 10));
    }
  }
  return field;
}

TEST(PlainRow, GivesFromCharsBitsOnRandomDecimals) {
  SKIP_WITHOUT_PLAIN_ROWS();
  Rng rng(11);
  for (int row = 0; row < 20'000; ++row) {
    std::vector<std::string> fields(1 + rng.next() % 40);
    for (auto& f : fields) {
      f = random_field(rng);
      if (f.size() > 31) f.resize(f.find_first_of("eE"));
    }
    expect_from_chars_bits(fields);
  }
}

TEST(PlainRow, GivesFromCharsBitsOnTheFormsWritersGiveDoubles) {
  SKIP_WITHOUT_PLAIN_ROWS();
  // What the simulators and the CSV writer write (each double's shortest exact form, with an
  // exponent where that is shorter), the same as fixed decimals, and numpy.savetxt's default
  // %.18e: 19 digits and an exponent. Those of more than 31 bytes go the general way.
  Rng rng(12);
  std::vector<std::string> fields;
  for (int k = 0; k < 200'000; ++k) {
    const double scale = std::pow(10.0, static_cast<double>(rng.next() % 40) - 25.0);
    const double x = rng.uniform(-1.0, 1.0) * scale;
    char text[64];
    const auto form =
        k % 3 == 0 ? std::to_chars(text, text + sizeof text, x)
        : k % 3 == 1
            ? std::to_chars(text, text + sizeof text, x, std::chars_format::fixed)
            : std::to_chars(text, text + sizeof text, x, std::chars_format::scientific, 18);
    ASSERT_TRUE(form.ec == std::errc());
    std::string field(text, form.ptr);
    std::size_t digits = 0;
    for (char c : field.substr(0, field.find('e'))) digits += c >= '0' && c <= '9' ? 1 : 0;
    if (digits <= 19 && field.size() <= 31) fields.push_back(field);
    if (fields.size() == 25) {
      expect_from_chars_bits(fields);
      fields.clear();
    }
  }
}

// A decimal halfway between two doubles, which rounds to the even one, and the decimals one unit
// of its last digit above and below: in [2^52, 2^53) the doubles are 1 apart, so n + 0.5 is a
// tie; in [2^51, 2^52) they are 0.5 apart (ties at .25 and .75), and so on down to 2^49 (.0625).
std::array<std::string, 3> tie_and_neighbours(Rng& rng) {
  const int below = static_cast<int>(rng.next() % 4);  // the binade [2^(52 - below), ...)
  const std::uint64_t base = (std::uint64_t{1} << (52 - below)) + rng.next() % (1u << 30);
  const std::uint64_t ulp_units = std::uint64_t{1} << (below + 1);  // ulp / 2 in 2^-(below+1)
  // base + (2j + 1) / 2^(below + 1) for a random odd numerator below 2^(below + 1).
  const std::uint64_t odd = 2 * (rng.next() % (ulp_units / 2)) + 1;
  std::string fraction;
  std::uint64_t numerator = odd;
  for (int d = 0; d <= below; ++d) {  // odd / 2^(below + 1) in decimal: below + 1 digits
    numerator *= 10;
    fraction += static_cast<char>('0' + numerator / ulp_units);
    numerator %= ulp_units;
  }
  const std::string tie = fmt::format("{}.{}", base, fraction);
  // The neighbours: the last digit one up and one down (a fraction ending in 5 is never 0 or 9).
  std::string up = tie, down = tie;
  ++up.back();
  --down.back();
  return {tie, up, down};
}

TEST(PlainRow, GivesFromCharsBitsOnTiesAndTheirNeighbours) {
  SKIP_WITHOUT_PLAIN_ROWS();
  Rng rng(13);
  for (int k = 0; k < 20'000; ++k) {
    const auto [tie, up, down] = tie_and_neighbours(rng);
    // And each as numpy.savetxt would write it: one digit before the point, then an exponent.
    const auto scientific = [](const std::string& decimal) {
      const std::size_t point = decimal.find('.');
      std::string digits = decimal;
      digits.erase(point, 1);
      return fmt::format("{}.{}e+{:02}", digits.front(), std::string_view(digits).substr(1),
                         point - 1);
    };
    expect_from_chars_bits({tie, up, down, "-" + tie, scientific(tie), scientific(up),
                            fmt::format("-{}", scientific(down))});
  }
  // The integers about 2^53 and 2^64 (no point: one rounding by the conversion).
  expect_from_chars_bits({"9007199254740993", "9007199254740995", "9999999999999999999",
                          "9223372036854775808", "-9223372036854775807"});
  // Exact binary fractions, where the multiplication cannot tell and one division does.
  expect_from_chars_bits({"0.5", "0.25", "-0.125", "3.75", "0.0625", "1.0", "1.000", "-0.0", "0"});
  // The same as numpy.savetxt writes them: 19 digits, most of them trailing zeros.
  expect_from_chars_bits({"1.000000000000000000e+00", "5.000000000000000000e-01",
                          "-2.500000000000000000e+01", "1.250000000000000000e-01",
                          "9.007199254740992000e+15", "1.000000000000000000e+22",
                          "1.000000000000000000e+23", "6.103515625000000000e-05"});
  // Leading zeros do not count among the 19 digits: fractions down to 10^-29 in 31 bytes.
  expect_from_chars_bits({"0.0027800771048124714", "-0.000000001234567890123456789",
                          "0.00000000000000000000000000001", "00000000001234567890123456789",
                          "0.00000000000000000000000000005", "-0.0000000000000000000000000007"});
  // The smallest and longest values a plain field holds.
  expect_from_chars_bits({"0.000000000000000001", "-0.000000000000000009", "0.999999999999999999",
                          "999999999999999999.9", "1.234567890123456789", "0000000000000000001"});
}

// Fields that are not plain (history/plain_row.hpp).
const std::vector<std::string>& not_plain_fields() {
  static const std::vector<std::string> fields = {"",
                                                  "-",
                                                  ".5",
                                                  "5.",
                                                  "-.5",
                                                  "1.2.3",
                                                  "1e",
                                                  "1e+",
                                                  "e5",
                                                  "1e5.0",
                                                  "1e1234",
                                                  "1.e5",
                                                  "1e-5e3",
                                                  ".5e3",
                                                  "1e 5",
                                                  "1e--5",
                                                  "1e400",
                                                  "1e-400",
                                                  "+1",
                                                  " 1",
                                                  "1 ",
                                                  "--1",
                                                  "1-",
                                                  "0x10",
                                                  "inf",
                                                  "nan",
                                                  "1,",
                                                  "\t1",
                                                  "12345678901234567890",
                                                  "0.12345678901234567890",
                                                  "0.0000000000012345678901234567891",
                                                  "0.0000000000000000000000000000001",
                                                  "1_000"};
  return fields;
}

TEST(PlainRow, DeclinesEveryOtherRow) {
  SKIP_WITHOUT_PLAIN_ROWS();
  // Rows of 3 fields with one not plain, or of another count.
  for (const std::string& field : not_plain_fields()) {
    for (std::size_t at = 0; at < 3; ++at) {
      std::vector<std::string> fields = {"0.5", "-2", "3.25"};
      fields[at] = field;
      const std::string row = fields[0] + "," + fields[1] + "," + fields[2];
      EXPECT_TRUE(plain(row, 3).empty()) << "took '" << row << "'";
    }
  }
  EXPECT_TRUE(plain("1,2", 3).empty());
  EXPECT_TRUE(plain("1,2,3,4", 3).empty());
  EXPECT_TRUE(plain("", 1).empty());
  EXPECT_EQ(plain("1,2,3", 3), (std::vector<double>{1, 2, 3}));
  // A field of 40 digits after many fields that fit: the row is declined whole.
  std::string row;
  for (int k = 0; k < 30; ++k) row += "0.5,";
  EXPECT_TRUE(plain(row + std::string(40, '7'), 31).empty());
  EXPECT_EQ(plain(row + "7", 31).size(), 31u);
  // Actions must lie in [-1, 1]; senses need not.
  const ColumnRole roles[] = {ColumnRole::sense, ColumnRole::action};
  double sense = 0.0, action = 0.0;
  EXPECT_TRUE(detail::parse_plain_row("5,-1", 2, roles, &sense, &action));
  EXPECT_EQ(sense, 5.0);
  EXPECT_EQ(action, -1.0);
  EXPECT_FALSE(detail::parse_plain_row("5,-1.01", 2, roles, &sense, &action));
  EXPECT_FALSE(detail::parse_plain_row("5,2", 2, roles, &sense, &action));
}

// Skips a test on a machine where rows do not take the lane way, saying so.
#define SKIP_WITHOUT_LANE_ROWS()                                                                \
  if (!detail::lane_rows_available()) {                                                         \
    GTEST_SKIP() << "this machine lacks AVX-512 (F, BW, VL, VBMI, VBMI2, DQ, CD): rows do not " \
                    "take the lane way";                                                        \
  }

// What the lane way alone reads from a row: its senses and actions as the roles say, or nothing
// when it declines (taken false).
struct Lanes {
  bool taken = false;
  std::vector<double> senses, actions;
};

Lanes lanes(const std::string& row, const std::vector<ColumnRole>& roles) {
  Lanes out;
  const auto actions =
      static_cast<std::size_t>(std::count(roles.begin(), roles.end(), ColumnRole::action));
  // Values past the row's own would show as a write out of place: one more of each, marked.
  out.senses.assign(roles.size() - actions + 1, -7.0);
  out.actions.assign(actions + 1, -7.0);
  out.taken = detail::parse_lane_row(row, roles.size(), roles.data(), out.senses.data(),
                                     out.actions.data());
  EXPECT_EQ(out.senses.back(), -7.0) << row;
  EXPECT_EQ(out.actions.back(), -7.0) << row;
  out.senses.pop_back();
  out.actions.pop_back();
  return out;
}

// Checks that the lane way takes the row of these fields, with these roles (all senses when
// empty), and reads each field to from_chars's bits into its place.
void expect_lanes_take(const std::vector<std::string>& fields, std::vector<ColumnRole> roles = {}) {
  if (roles.empty()) roles.assign(fields.size(), ColumnRole::sense);
  std::string row;
  for (const auto& f : fields) row += (row.empty() ? "" : ",") + f;
  const Lanes read = lanes(row, roles);
  ASSERT_TRUE(read.taken) << "declined: " << row;
  std::size_t sense = 0, action = 0;
  for (std::size_t k = 0; k < fields.size(); ++k) {
    const double value =
        roles[k] == ColumnRole::action ? read.actions[action++] : read.senses[sense++];
    EXPECT_EQ(std::bit_cast<std::uint64_t>(value),
              std::bit_cast<std::uint64_t>(from_chars_of(fields[k])))
        << fields[k] << " (field " << k << " of " << fields.size() << ") read as "
        << fmt::format("{}", value);
  }
}

TEST(LaneRow, GivesFromCharsBitsOnRandomDecimals) {
  SKIP_WITHOUT_LANE_ROWS();
  // Rows of 1 to 70 fields, so that every count of fields in the last eight comes up; random
  // plain fields without their exponents (at most 31 bytes and 19 digits after leading zeros).
  Rng rng(21);
  for (int row = 0; row < 20'000; ++row) {
    std::vector<std::string> fields(1 + rng.next() % 70);
    for (auto& f : fields) {
      f = random_field(rng);
      f.resize(std::min(f.find_first_of("eE"), f.size()));
    }
    expect_lanes_take(fields);
  }
}

TEST(LaneRow, GivesFromCharsBitsOnTiesAndWhatWritersGiveDoubles) {
  SKIP_WITHOUT_LANE_ROWS();
  Rng rng(22);
  for (int k = 0; k < 10'000; ++k) {
    const auto [tie, up, down] = tie_and_neighbours(rng);
    expect_lanes_take({tie, up, down, "-" + tie, "-" + up, "-" + down, tie, up, down});
  }
  // Shortest and fixed forms of doubles across magnitudes, where they have no exponent.
  std::vector<std::string> fields;
  for (int k = 0; k < 200'000; ++k) {
    const double scale = std::pow(10.0, static_cast<double>(rng.next() % 30) - 20.0);
    const double x = rng.uniform(-1.0, 1.0) * scale;
    char text[64];
    const auto form = k % 2 == 0
                          ? std::to_chars(text, text + sizeof text, x)
                          : std::to_chars(text, text + sizeof text, x, std::chars_format::fixed);
    ASSERT_TRUE(form.ec == std::errc());
    const std::string field(text, form.ptr);
    const auto digits =
        std::count_if(field.begin(), field.end(), [](char c) { return c >= '0' && c <= '9'; });
    const auto leading = field.find_first_not_of("-0.");
    const auto significant =
        leading == std::string::npos
            ? 0
            : std::count_if(field.begin() + static_cast<std::ptrdiff_t>(leading), field.end(),
                            [](char c) { return c >= '0' && c <= '9'; });
    if (field.find('e') == std::string::npos && field.size() <= 31 && significant <= 19 &&
        digits > 0) {
      fields.push_back(field);
    }
    if (fields.size() == 23) {
      expect_lanes_take(fields);
      fields.clear();
    }
  }
  // Exact binary fractions (where the multiplication cannot tell), integers about 2^53 and 2^64,
  // zeros with signs, the longest fields.
  expect_lanes_take({"0.5", "0.25", "-0.125", "3.75", "0.0625", "1.0", "1.000", "-0.0", "0",
                     "9007199254740993", "9999999999999999999", "-9223372036854775807",
                     "0.00000000000000000000000000001", "00000000001234567890123456789",
                     "999999999999999999.9", "-0.000000001234567890123456789"});
}

TEST(LaneRow, PutsSensesAndActionsInTheirPlaces) {
  SKIP_WITHOUT_LANE_ROWS();
  // Random roles over 1 to 40 columns; actions in [-1, 1].
  Rng rng(23);
  for (int row = 0; row < 5'000; ++row) {
    std::vector<ColumnRole> roles(1 + rng.next() % 40);
    std::vector<std::string> fields;
    for (auto& role : roles) {
      role = rng.next() % 3 == 0 ? ColumnRole::action : ColumnRole::sense;
      const double x =
          role == ColumnRole::action ? rng.uniform(-1.0, 1.0) : rng.uniform(-1.0, 1.0) * 1000.0;
      fields.push_back(fmt::format("{:.15f}", x));
    }
    expect_lanes_take(fields, roles);
    // The same row with one action just outside [-1, 1] is declined.
    const auto action = std::find(roles.begin(), roles.end(), ColumnRole::action);
    if (action == roles.end()) continue;
    fields[static_cast<std::size_t>(action - roles.begin())] = row % 2 == 0 ? "1.0000001" : "-1.5";
    std::string text;
    for (const auto& f : fields) text += (text.empty() ? "" : ",") + f;
    EXPECT_FALSE(lanes(text, roles).taken) << text;
  }
  expect_lanes_take({"1", "-1", "0.5"},
                    {ColumnRole::action, ColumnRole::action, ColumnRole::action});
}

TEST(LaneRow, DeclinesWhatThePlainWayDeclinesAndExponentsAndTheLongestRows) {
  SKIP_WITHOUT_LANE_ROWS();
  const std::vector<ColumnRole> three(3, ColumnRole::sense);
  // Every field that is not plain, at the start, middle or end of rows of 3 and of 13.
  for (const std::string& field : not_plain_fields()) {
    for (std::size_t columns : {3u, 13u}) {
      for (std::size_t at : {std::size_t{0}, columns / 2, columns - 1}) {
        std::vector<std::string> fields(columns, "0.5");
        fields[at] = field;
        std::string row;
        for (const auto& f : fields) row += (row.empty() ? "" : ",") + f;
        EXPECT_FALSE(lanes(row, std::vector<ColumnRole>(columns, ColumnRole::sense)).taken)
            << "took '" << row << "'";
      }
    }
  }
  EXPECT_FALSE(lanes("1,2", three).taken);
  EXPECT_FALSE(lanes("1,2,3,4", three).taken);
  EXPECT_FALSE(lanes("", {ColumnRole::sense}).taken);
  EXPECT_FALSE(lanes("1,2,3,", three).taken);
  EXPECT_FALSE(lanes(",1,2", three).taken);
  // Exponents are the plain way's to read, not the lane way's.
  EXPECT_FALSE(lanes("1e5,2,3", three).taken);
  EXPECT_EQ(plain("1e5,2,3", 3), (std::vector<double>{1e5, 2, 3}));
  // A row of more than 4 096 fields, or of more than 65 535 bytes, goes to the plain way.
  std::string row;
  for (int k = 0; k < 4097; ++k) row += k == 0 ? "1" : ",1";
  EXPECT_FALSE(lanes(row, std::vector<ColumnRole>(4097, ColumnRole::sense)).taken);
  EXPECT_EQ(plain(row, 4097).size(), 4097u);
  expect_lanes_take(std::vector<std::string>(4096, "1"));
  row.clear();
  const std::string wide = "0.123456789012345678";  // 20 bytes and a comma
  for (int k = 0; k < 3121; ++k) row += (k == 0 ? "" : ",") + wide;
  ASSERT_GT(row.size(), 65535u);
  EXPECT_FALSE(lanes(row, std::vector<ColumnRole>(3121, ColumnRole::sense)).taken);
  EXPECT_EQ(plain(row, 3121).size(), 3121u);
  expect_lanes_take(std::vector<std::string>(3120, wide));
}

TEST(LaneRow, TakesTheCritterWorldsRows) {
  SKIP_WITHOUT_LANE_ROWS();
  // What critter simulate writes: the lane way takes the rows without an exponent, which are
  // nearly all of them, to the values written.
  SimulateOptions options;
  options.steps = 2000;
  options.seed = 8;
  CritterWorld world;
  const History simulated = simulate(world, options);
  TempDir dir;
  write_history(dir / "sim.csv", simulated, HistoryFormat::csv);
  const std::string text = test::read_file(dir / "sim.csv");
  std::vector<ColumnRole> roles(simulated.header.sense_count(), ColumnRole::sense);
  roles.resize(roles.size() + simulated.header.action_count(), ColumnRole::action);
  std::size_t taken = 0, with_exponents = 0, step = 0;
  for (std::size_t start = text.find('\n') + 1; start < text.size(); ++step) {
    const std::size_t end = text.find('\n', start);
    const std::string row = text.substr(start, end - start);
    start = end + 1;
    const Lanes read = lanes(row, roles);
    if (row.find('e') != std::string::npos) {
      ++with_exponents;
      EXPECT_FALSE(read.taken);
      continue;
    }
    ASSERT_TRUE(read.taken) << row;
    ++taken;
    const std::size_t n = simulated.header.sense_count(), m = simulated.header.action_count();
    EXPECT_TRUE(std::equal(read.senses.begin(), read.senses.end(),
                           simulated.senses.begin() + static_cast<std::ptrdiff_t>(step * n)))
        << "step " << step;
    EXPECT_TRUE(std::equal(read.actions.begin(), read.actions.end(),
                           simulated.actions.begin() + static_cast<std::ptrdiff_t>(step * m)))
        << "step " << step;
  }
  EXPECT_EQ(step, simulated.steps);
  EXPECT_GT(taken, 99 * simulated.steps / 100) << with_exponents << " rows with exponents";
}

// A history read whole, or the error it gives, with the plain way on or off.
struct Read {
  History history;
  std::string error;
};

Read read_with(const std::filesystem::path& path, bool plain_rows, std::size_t threads) {
  const bool before = detail::use_plain_rows(plain_rows);
  Read out;
  out.error = input_error_of([&] {
    auto reader = open_history(path);
    reader->set_threads(threads);
    out.history.header = reader->header();
    HistoryChunk chunk;
    while (reader->read(chunk, 1000)) {
      out.history.senses.insert(out.history.senses.end(), chunk.senses.begin(), chunk.senses.end());
      out.history.actions.insert(out.history.actions.end(), chunk.actions.begin(),
                                 chunk.actions.end());
      out.history.episodes.insert(out.history.episodes.end(), chunk.episodes.begin(),
                                  chunk.episodes.end());
      out.history.steps += chunk.steps;
    }
  });
  detail::use_plain_rows(before);
  return out;
}

TEST(PlainRow, TheReaderReadsTheSameValuesAndErrorsEitherWay) {
  SKIP_WITHOUT_PLAIN_ROWS();
  TempDir dir;
  // A simulated history, as critter simulate writes it.
  SimulateOptions options;
  options.steps = 3000;
  options.seed = 5;
  CritterWorld world;
  const History simulated = simulate(world, options);
  write_history(dir / "sim.csv", simulated, HistoryFormat::csv);
  // Rows of every kind among plain ones, and rows with errors in them.
  const std::string head = "s_a,s_b,a_c\n";
  const std::vector<std::string> texts = {
      head + "0.5,1,0.25\n 1.5 ,+2,-0.5\n1e3,2E-2,1\n3,4,0.125\n",
      head + "0.5,1,0.25\n1,2,1.5\n",
      head + "0.5,1,0.25\n1,x,0.5\n",
      head + "0.5,1,0.25\n1,2\n",
      head + "0.5,1,0.25\n1,2,3,4\n",
      head + "0.5,1,0.25\n1,,0.5\n",
      head + "0.5,1,0.25\n\n1,2,0.5\n",
      head + "0.5,1,0.25\r\n1,2,0.5\r\n",
      head + "0.5,1,0.25\n1,2,-1.0000000000000000001\n",
      head + "0.5,1,0.25\n1,99999999999999999999999,0\n",
      "s_a,episode,a_c\n0.5,1,0.25\n0.5,2,0.25\n",
      "t,s_a,a_c\n0,0.5,0.25\n1,0.5,0.25\n"};
  std::vector<std::filesystem::path> paths = {dir / "sim.csv"};
  for (std::size_t k = 0; k < texts.size(); ++k) {
    paths.push_back(dir / fmt::format("t{}.csv", k));
    write_file(paths.back(), texts[k]);
  }
  for (const auto& path : paths) {
    for (std::size_t threads : {1u, 2u}) {
      const Read general = read_with(path, false, threads);
      const Read fast = read_with(path, true, threads);
      EXPECT_EQ(fast.error, general.error) << path << ", " << threads << " threads";
      EXPECT_EQ(fast.history, general.history) << path << ", " << threads << " threads";
    }
  }
  // The simulated history read back is the one written.
  const Read fast = read_with(dir / "sim.csv", true, 2);
  EXPECT_EQ(fast.error, "<no exception>");
  EXPECT_EQ(fast.history.senses, simulated.senses);
  EXPECT_EQ(fast.history.actions, simulated.actions);
}

}  // namespace
}  // namespace critter
