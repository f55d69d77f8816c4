// parse_double and parse_double_padded against std::from_chars, their reference: the same value
// bit for bit, the same end and the same error, on random and adversarial text. The padded
// parser sees each text followed by digits that it may read but must not count.
#include "util/decimal.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "util/rng.hpp"

namespace critter {
namespace {

// Whether parse_double and std::from_chars agree on text; counts the texts that are numbers.
class Agreement {
 public:
  void check(const std::string& text) {
    const char* first = text.data();
    const char* last = first + text.size();
    double expected = -7.25;  // what an error leaves
    const auto reference = std::from_chars(first, last, expected);
    ++checked_;
    if (reference.ec == std::errc()) ++numbers_;
    double got = -7.25;
    const auto result = detail::parse_double(first, last, got);
    compare(text, "parse_double", reference, expected, result, got, first);
    padded_.assign(text);
    padded_.append(detail::kDecimalPadding, checked_ % 2 == 0 ? '9' : '0');
    padded_[text.size() + checked_ % 3] = checked_ % 5 == 0 ? 'e' : '.';
    double padded_got = -7.25;
    const char* padded_first = padded_.data();
    const auto padded_result =
        detail::parse_double_padded(padded_first, padded_first + text.size(), padded_got);
    compare(text, "parse_double_padded", reference, expected, padded_result, padded_got,
            padded_first);
  }
  std::size_t checked() const { return checked_; }
  std::size_t numbers() const { return numbers_; }

 private:
  void compare(const std::string& text, const char* name, std::from_chars_result reference,
               double expected, std::from_chars_result result, double got, const char* first) {
    const auto reference_end = reference.ptr - text.data();
    if (result.ec != reference.ec || result.ptr - first != reference_end ||
        std::bit_cast<std::uint64_t>(got) != std::bit_cast<std::uint64_t>(expected)) {
      if (++failures_ <= 20) {
        ADD_FAILURE() << "'" << text << "': from_chars " << fmt::format("{}", expected) << " ec "
                      << static_cast<int>(reference.ec) << " end " << reference_end << ", " << name
                      << " " << fmt::format("{}", got) << " ec " << static_cast<int>(result.ec)
                      << " end " << (result.ptr - first);
      }
    }
  }

  std::size_t checked_ = 0, numbers_ = 0, failures_ = 0;
  std::string padded_;
};

// A double of random bits: every exponent, subnormals, zeros, inf and nan alike.
double random_bits(Rng& rng) {
  return std::bit_cast<double>(rng.next());
}

std::size_t below(Rng& rng, std::size_t n) {
  return static_cast<std::size_t>(rng.next() % n);
}

std::string shortest(double value) {
  char text[64];
  return std::string(text, std::to_chars(text, text + sizeof text, value).ptr);
}

TEST(ParseDouble, AgreesOnTheShortestTextOfRandomDoubles) {
  Rng rng(1);
  Agreement agreement;
  for (int k = 0; k < 400000; ++k) {
    agreement.check(shortest(random_bits(rng)));
    agreement.check(shortest(rng.uniform(-1.0, 1.0)));  // what critter's writer emits
    agreement.check(shortest(rng.uniform() * std::pow(10.0, rng.uniform(-30.0, 30.0))));
  }
  EXPECT_GT(agreement.numbers(), agreement.checked() * 99 / 100);
}

TEST(ParseDouble, AgreesOnEveryPrecisionAndNotation) {
  Rng rng(2);
  Agreement agreement;
  for (int k = 0; k < 60000; ++k) {
    const double value = k % 2 == 0 ? random_bits(rng) : rng.uniform(-2.0, 2.0);
    const int precision = 1 + static_cast<int>(below(rng, 25));
    agreement.check(fmt::format("{:.{}e}", value, precision));
    agreement.check(fmt::format("{:.{}E}", value, precision));
    agreement.check(fmt::format("{:.{}g}", value, precision));
    if (std::abs(value) < 1e30) agreement.check(fmt::format("{:.{}f}", value, precision));
  }
  EXPECT_GT(agreement.numbers(), agreement.checked() * 9 / 10);
}

// Random digit strings: long mantissas (past 19 digits), leading and trailing zeros, a point
// anywhere, exponents of every size.
TEST(ParseDouble, AgreesOnRandomDigitStrings) {
  Rng rng(3);
  Agreement agreement;
  for (int k = 0; k < 600000; ++k) {
    std::string text;
    if (below(rng, 4) == 0) text += '-';
    const std::size_t zeros = below(rng, 3) == 0 ? below(rng, 30) : 0;
    text.append(zeros, '0');
    const std::size_t digits = 1 + below(rng, below(rng, 4) == 0 ? 40 : 20);
    for (std::size_t d = 0; d < digits; ++d) text += static_cast<char>('0' + below(rng, 10));
    if (below(rng, 5) == 0) text.append(below(rng, 25), '0');
    if (below(rng, 3) != 0) text.insert(below(rng, text.size() + 1), 1, '.');
    if (below(rng, 2) == 0) {
      text += below(rng, 2) == 0 ? 'e' : 'E';
      const std::size_t sign = below(rng, 3);
      if (sign != 0) text += sign == 1 ? '-' : '+';
      const std::size_t range = std::size_t{1} << below(rng, 10);  // up to 512
      text += std::to_string(below(rng, range));
    }
    agreement.check(text);
  }
  EXPECT_GT(agreement.numbers(), agreement.checked() * 9 / 10);
}

// Points halfway between two neighbouring doubles (ties, broken to even) and just off them,
// written with few enough digits for the fast paths: integers above 2^53, and 2^52 + 0.5 and
// its like with one or two decimals.
TEST(ParseDouble, AgreesOnHalfwayPoints) {
  Rng rng(4);
  Agreement agreement;
  for (int k = 0; k < 100000; ++k) {
    // An integer midpoint between doubles in [2^53, 2^63), below 10^19.
    const int binade = 53 + static_cast<int>(below(rng, 10));
    const std::uint64_t ulp = std::uint64_t{1} << (binade - 52);
    const std::uint64_t low =
        (std::uint64_t{1} << binade) + (rng.next() >> (64 - binade)) / ulp * ulp;
    const std::uint64_t middle = low + ulp / 2;
    for (std::uint64_t m : {middle - 1, middle, middle + 1, low}) {
      agreement.check(std::to_string(m));
      // The same digits scaled by a power of ten and written back: m e-3 with the point moved.
      std::string digits = std::to_string(m);
      agreement.check(digits + "e" + std::to_string(below(rng, 30)));
      agreement.check(digits.substr(0, digits.size() - 3) + "." + digits.substr(digits.size() - 3));
    }
    // Midpoints with decimals: d + ulp/2 for d in [2^50, 2^53), ulp = 1/8, 1/4, 1/2.
    const int fraction_bits = 1 + static_cast<int>(below(rng, 3));
    const double base = std::ldexp(1.0, 52 - fraction_bits) +
                        std::ldexp(static_cast<double>(rng.next() >> 12), -fraction_bits);
    const double midpoint_fraction = std::ldexp(1.0, -fraction_bits - 1);
    for (int side = -1; side <= 1; ++side) {
      const double whole = std::floor(base);
      const double fraction = base - whole + midpoint_fraction;
      std::string text = fmt::format("{:.0f}", whole) +
                         fmt::format("{:.{}f}", fraction, fraction_bits + 1).substr(1);
      if (side != 0) text += side < 0 ? "0000001" : "9";
      agreement.check(text);
    }
  }
  EXPECT_EQ(agreement.numbers(), agreement.checked());
}

// The edges of the range: subnormals, the smallest normal, the largest double and just past it,
// underflow to zero, zeros with any exponent.
TEST(ParseDouble, AgreesAtTheEdgesOfTheRange) {
  Agreement agreement;
  for (const char* text : {"4.9406564584124654e-324",
                           "2.4703282292062327e-324",
                           "2.4703282292062328e-324",
                           "2e-324",
                           "1e-400",
                           "1e-310",
                           "2.2250738585072011e-308",
                           "2.2250738585072014e-308",
                           "2.2250738585072012e-308",
                           "1.7976931348623157e308",
                           "1.7976931348623158e308",
                           "1.7976931348623159e308",
                           "1e308",
                           "1e309",
                           "1e999",
                           "9e307",
                           "0e99999999999",
                           "-0",
                           "0",
                           "0.0",
                           "-0.0e-5",
                           "1e-342",
                           "1e-343",
                           "9999999999999999999e-343",
                           "9999999999999999999e289",
                           "1e308",
                           "8.98846567431158e307",
                           "1e22",
                           "1e23",
                           "9e22",
                           "9007199254740992",
                           "9007199254740993",
                           "9007199254740994",
                           "9007199254740995",
                           "123456789012345678e-17",
                           "0.1",
                           "0.2",
                           "0.3",
                           "1e-1",
                           "1"}) {
    agreement.check(text);
  }
  Rng rng(5);
  for (int k = 0; k < 200000; ++k) {
    // Doubles near the subnormal boundary and the top of the range, in the shortest text and
    // with 17 and 18 digits.
    const int exponent = k % 2 == 0 ? -1074 + static_cast<int>(below(rng, 80))
                                    : 1023 - static_cast<int>(below(rng, 40));
    const double value = std::ldexp(1.0 + rng.uniform(), exponent);
    agreement.check(shortest(value));
    agreement.check(fmt::format("{:.17e}", value));
    agreement.check(fmt::format("{:.18e}", value));
  }
}

// Text that is not a number, or is one only in part: every sign, point, exponent letter, inf and
// nan spelling, spaces, hex prefixes and separators, in random order.
TEST(ParseDouble, AgreesOnAdversarialText) {
  const std::string alphabet = "0123456789.eE+-xXinfatyINFATY() ,\t\r;";
  Rng rng(6);
  Agreement agreement;
  for (int k = 0; k < 800000; ++k) {
    std::string text;
    const std::size_t length = below(rng, 12);
    for (std::size_t c = 0; c < length; ++c) {
      // Mostly digits, so that long runs of them meet the other characters.
      text += below(rng, 2) == 0 ? static_cast<char>('0' + below(rng, 10))
                                 : alphabet[below(rng, alphabet.size())];
    }
    agreement.check(text);
  }
  for (const char* text : {"",
                           "-",
                           "+",
                           "+1",
                           "-+1",
                           ".",
                           "-.",
                           ".e1",
                           "1e",
                           "1e+",
                           "1e-",
                           "1E",
                           "1ex",
                           "1.e5",
                           ".5e-3",
                           "-.5",
                           "5.",
                           "0x10",
                           "0X1p3",
                           "inf",
                           "-inf",
                           "infinity",
                           "INF",
                           "infx",
                           "nan",
                           "-nan",
                           "nan(123)",
                           "nan(",
                           "NaN",
                           " 1",
                           "1 ",
                           "1,2",
                           "1e5,3",
                           "00000000000000000000001",
                           "1.00000000000000000000000000000001",
                           "0.0000000000000000000000000000001e30",
                           "12345678901234567890",
                           "1234567890123456789",
                           "18446744073709551615",
                           "18446744073709551616",
                           "1e-99999999999999999999",
                           "1e99999999999999999999"}) {
    agreement.check(text);
  }
  EXPECT_GT(agreement.checked(), 800000u);
}

}  // namespace
}  // namespace critter
