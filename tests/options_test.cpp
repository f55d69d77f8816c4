#include "critter/options.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>

#include "critter/critter.hpp"
#include "test_util.hpp"

namespace critter {
namespace options_test {

// The number of fields of an aggregate: the most initializers it accepts. AnyField converts to
// a reference to anything, so that no member's own constructors make the brace list ambiguous.
// (Outside the anonymous namespace: its conversion is declared and never defined, which clang
// warns about for a function of internal linkage.)
struct AnyField {
  template <class T>
  operator T&() const;  // NOLINT: only in unevaluated braces
};
template <class T, class... Fields>
constexpr std::size_t field_count() {
  if constexpr (requires { T{Fields{}..., AnyField{}}; }) {
    return field_count<T, Fields..., AnyField>();
  } else {
    return sizeof...(Fields);
  }
}

}  // namespace options_test

namespace {

using options_test::field_count;
using test::input_error_of;

// The entries of a struct's own table (its nested structs counted once each).
template <class O>
std::size_t table_entries() {
  O options;
  std::size_t count = 0;
  for_each_field(options, [&](const OptionField&, auto&) { ++count; });
  return count;
}

TEST(Options, EveryFieldOfEveryOptionsStructHasATableEntry) {
  // A field added to a struct without an entry in its table fails here.
  EXPECT_EQ(table_entries<SenseStatisticsOptions>(), field_count<SenseStatisticsOptions>());
  EXPECT_EQ(table_entries<MetricOptions>(), field_count<MetricOptions>());
  EXPECT_EQ(table_entries<GroupingOptions>(), field_count<GroupingOptions>());
  EXPECT_EQ(table_entries<FormationOptions>(), field_count<FormationOptions>());
  EXPECT_EQ(table_entries<MotionOptions>(), field_count<MotionOptions>());
  EXPECT_EQ(table_entries<AmvfOptions>(), field_count<AmvfOptions>());
  EXPECT_EQ(table_entries<ActionSpaceOptions>(), field_count<ActionSpaceOptions>());
  EXPECT_EQ(table_entries<LearnOptions>(), field_count<LearnOptions>());
  EXPECT_EQ(table_entries<DiagnosisOptions>(), field_count<DiagnosisOptions>());
  EXPECT_EQ(table_entries<SimulateOptions>(), field_count<SimulateOptions>());
  EXPECT_EQ(table_entries<CarmenImportOptions>(), field_count<CarmenImportOptions>());
  EXPECT_EQ(table_entries<CritterWorldOptions>(), field_count<CritterWorldOptions>());
  EXPECT_EQ(table_entries<EyeWorldOptions>(), field_count<EyeWorldOptions>());
  EXPECT_EQ(table_entries<LaserWorldOptions>(), field_count<LaserWorldOptions>());
  EXPECT_EQ(table_entries<WorldOptions>(), field_count<WorldOptions>());
  // The counter itself: a struct of known size.
  struct Three {
    int a;
    double b;
    std::optional<double> c;
  };
  EXPECT_EQ(field_count<Three>(), 3u);
}

TEST(Options, FlagNamesAreUniqueWithinEveryCommand) {
  // LearnOptions and DiagnosisOptions share the learn command: no name twice.
  LearnOptions learn;
  DiagnosisOptions diagnosis;
  std::set<std::string> names;
  for (const auto& o : text_options(learn)) {
    EXPECT_TRUE(names.insert(std::string(o.field.name)).second) << o.field.name;
  }
  for (const auto& o : text_options(diagnosis)) {
    EXPECT_TRUE(names.insert(std::string(o.field.name)).second) << o.field.name;
  }
  // Every leaf has a line of help.
  for (const auto& o : text_options(learn)) EXPECT_FALSE(o.field.help.empty()) << o.field.name;
}

TEST(Options, TextParsesIntoTheFieldsAndDefaultsAreTheStructs) {
  LearnOptions o;
  const auto options = text_options(o);
  const auto find = [&](std::string_view name) -> const TextOption& {
    for (const auto& t : options) {
      if (t.field.name == name) return t;
    }
    throw std::runtime_error("no option " + std::string(name));
  };
  EXPECT_EQ(find("bins").defaults, std::vector<std::string>{"100"});
  EXPECT_EQ(find("threshold").defaults, std::vector<std::string>{"auto"});
  EXPECT_EQ(find("normalize").defaults, std::vector<std::string>{"auto"});
  EXPECT_EQ(find("radius").defaults, std::vector<std::string>{"0.3"});
  EXPECT_EQ(find("normalize").kind, "auto|none|minmax");
  EXPECT_EQ(find("threshold").group, "Groups (§4.3)");
  find("bins").parse("40");
  find("threshold").parse("0.55");
  find("normalize").parse("minmax");
  find("smooth").parse("false");
  find("radius").parse("0.25");
  EXPECT_EQ(o.statistics.bins, 40u);
  EXPECT_EQ(o.grouping.threshold, 0.55);
  EXPECT_EQ(o.normalize, Normalize::minmax);
  EXPECT_FALSE(o.action.smooth);
  EXPECT_EQ(o.motion.radius, 0.25);
  find("threshold").parse("auto");
  EXPECT_FALSE(o.grouping.threshold.has_value());
}

TEST(Options, BadValuesAreInputErrorsThatSayWhatTheOptionTakes) {
  LearnOptions o;
  const auto options = text_options(o);
  const auto parse = [&](std::string_view name, std::string_view text) {
    return input_error_of([&] {
      for (const auto& t : options) {
        if (t.field.name == name) t.parse(text);
      }
    });
  };
  // Negative numbers for unsigned fields, overflow, out of range, not a number.
  EXPECT_EQ(parse("bins", "-5"), "option bins takes an integer from 1 to 10000, got '-5'");
  EXPECT_EQ(parse("bins", "18446744073709551615"),
            "option bins takes an integer from 1 to 10000, got '18446744073709551615'");
  EXPECT_EQ(parse("bins", "0"), "option bins takes an integer from 1 to 10000, got '0'");
  EXPECT_EQ(parse("bins", "12x"), "option bins takes an integer from 1 to 10000, got '12x'");
  EXPECT_EQ(parse("threads", "-1"), "option threads takes an integer from 0 to 4096, got '-1'");
  EXPECT_EQ(parse("seed", "-1"), "option seed takes an integer of at least 0, got '-1'");
  EXPECT_EQ(parse("radius", "0"),
            "option radius takes a number greater than 0 and of at most 10, "
            "got '0'");
  EXPECT_EQ(parse("radius", "nan"),
            "option radius takes a number greater than 0 and of at most 10, got 'nan'");
  EXPECT_EQ(parse("value_low", "inf"), "option value_low takes a number, got 'inf'");
  EXPECT_EQ(parse("smooth", "maybe"), "option smooth takes true or false, got 'maybe'");
  EXPECT_EQ(parse("weighting", "heavy"),
            "weighting 'heavy' is not one of: count_over_spread, count, precision, none");
  EXPECT_EQ(parse("threshold", "-0.1"),
            "option threshold takes auto or a number from 0 to 1000000, got '-0.1'");
  // Nothing was changed by the failed parses.
  EXPECT_EQ(o, LearnOptions{});
}

TEST(Options, CheckOptionsCatchesWhatWasSetInCode) {
  LearnOptions o;
  check_options(o);  // the defaults are in range
  o.statistics.bins = 0;
  EXPECT_EQ(input_error_of([&] { check_options(o); }),
            "option bins takes an integer from 1 to 10000, got '0'");
  o = {};
  o.action.min_share = 1.5;
  EXPECT_EQ(input_error_of([&] { check_options(o); }),
            "option min_share takes a number from 0 to 1, got '1.5'");
  o = {};
  o.grouping.threshold = -1.0;
  EXPECT_EQ(input_error_of([&] { check_options(o); }),
            "option threshold takes auto or a number from 0 to 1000000, got '-1'");
  // learn() checks before it reads anything.
  History h;
  h.header.senses = {"s_a"};
  h.steps = 2;
  h.senses = {0.0, 1.0};
  o = {};
  o.motion.radius = -1.0;
  EXPECT_EQ(input_error_of([&] { learn(h, o); }),
            "option radius takes a number greater than 0 and of at most 10, got '-1'");
}

TEST(Options, OneWorldFlagSetsEveryFieldOfItsName) {
  // max_turn_deg is the critter's, the eye's and the laser body's, with their own defaults.
  WorldOptions o;
  const auto options = text_options(o);
  std::size_t found = 0;
  for (const auto& t : options) {
    if (t.field.name != "max_turn_deg") continue;
    ++found;
    EXPECT_EQ(t.defaults, (std::vector<std::string>{"22.5", "10"}));
    t.parse("5");
  }
  EXPECT_EQ(found, 1u);
  EXPECT_EQ(o.critter.max_turn_deg, 5.0);
  EXPECT_EQ(o.eye.max_turn_deg, 5.0);
  EXPECT_EQ(o.laser.body.max_turn_deg, 5.0);
  // The world made by name takes them.
  EXPECT_EQ(make_world("tank", o)->name(), "tank");
  EXPECT_EQ(input_error_of([&] { make_world("boat", o); }),
            "unknown world 'boat'; the worlds are: critter, tank, eye, laser");
}

TEST(Options, RectanglesReadAndWriteAsText) {
  std::vector<Rect> rects;
  const OptionField field{"obstacles"};
  parse_option(field, "1,2,3,4;5.5,6,7,8", rects);
  EXPECT_EQ(rects, (std::vector<Rect>{{1, 2, 3, 4}, {5.5, 6, 7, 8}}));
  EXPECT_EQ(format_option(rects), "1,2,3,4;5.5,6,7,8");
  parse_option(field, "", rects);
  EXPECT_TRUE(rects.empty());
  EXPECT_EQ(input_error_of([&] { parse_option(field, "1,2,3", rects); }),
            "option obstacles takes rectangles x0,y0,x1,y1 separated by ';', got '1,2,3'");
  EXPECT_EQ(format_option(CritterWorldOptions{}.obstacles),
            "30,25,45,40;60,50,70,75;15,50,25,58;72,15,85,22");
}

TEST(Options, EnumNamesRoundTrip) {
  EXPECT_EQ(to_string(Normalize::automatic), "auto");
  EXPECT_EQ(parse_enum<Normalize>("minmax", "normalize"), Normalize::minmax);
  EXPECT_EQ(to_string(WallContact::align), "align");
  EXPECT_EQ(parse_enum<Motor>("tank", "motor"), Motor::tank);
  EXPECT_EQ(input_error_of([] { parse_enum<Policy>("greedy", "policy"); }),
            "policy 'greedy' is not one of: uniform, forward, drive");
}

}  // namespace
}  // namespace critter
