// Decimal to double. A number is read as w * 10^q with w the (at most 19) significant digits as
// an integer and q the decimal exponent; then
// - Clinger's fast path: w <= 2^53 and |q| <= 22 make w and 10^|q| exact doubles, so one
//   correctly rounded multiplication or division gives the correctly rounded result;
// - otherwise Eisel-Lemire: w, shifted to fill 64 bits, times a 128-bit truncation T of 5^q
//   (scaled into [2^127, 2^128)) is a 192-bit z whose top 54 bits are the rounded mantissa and
//   its rounding bit. Since T is at most 1 below the true scaled power, the true product lies in
//   [z, z + 2^64); when no rounding boundary (a point halfway between two doubles) lies within
//   that range, every value in it rounds alike and z decides. (Most often the product with T's
//   high word alone decides, by the same argument with 2^128.) For 0 <= q <= 55 the table is exact
//   and so is z, and ties are broken to even as they should.
// What neither decides goes to std::from_chars, the reference this file must agree with.
#include "util/decimal.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <vector>

#if defined(__SSE2__) && defined(__x86_64__)
#include <emmintrin.h>
#endif

namespace critter::detail {
namespace {

__extension__ typedef unsigned __int128 u128;  // NOLINT(modernize-use-using)

constexpr int kMinPower = -342;  // below 10^-342 even 19 digits are under the least subnormal
constexpr int kMaxPower = 308;   // above 10^308 every nonzero value overflows

struct Power {
  std::uint64_t high = 0, low = 0;  // T = high * 2^64 + low, in [2^127, 2^128)
  int binary_exponent = 0;          // 5^q = T * 2^binary_exponent, T truncated
  bool exact = false;               // T * 2^binary_exponent is 5^q exactly
};

// A nonnegative integer of any size, as 32-bit limbs from the least significant; just enough
// arithmetic to build the table once.
class Big {
 public:
  explicit Big(std::uint32_t value) : limbs_{value} {}

  void multiply(std::uint32_t factor) {
    std::uint64_t carry = 0;
    for (auto& limb : limbs_) {
      const std::uint64_t product = std::uint64_t{limb} * factor + carry;
      limb = static_cast<std::uint32_t>(product);
      carry = product >> 32;
    }
    if (carry != 0) limbs_.push_back(static_cast<std::uint32_t>(carry));
  }
  void shift_left_one() {
    std::uint32_t carry = 0;
    for (auto& limb : limbs_) {
      const std::uint32_t next = limb >> 31;
      limb = (limb << 1) | carry;
      carry = next;
    }
    if (carry != 0) limbs_.push_back(carry);
  }
  // Bits needed to write the number (it is never zero here).
  int bits() const {
    return static_cast<int>(32 * limbs_.size()) - std::countl_zero(limbs_.back());
  }
  bool bit(int index) const {
    const auto limb = static_cast<std::size_t>(index / 32);
    return limb < limbs_.size() && ((limbs_[limb] >> (index % 32)) & 1u) != 0;
  }
  bool at_least(const Big& other) const {
    if (bits() != other.bits()) return bits() > other.bits();
    for (std::size_t k = limbs_.size(); k-- > 0;) {
      if (limbs_[k] != other.limbs_[k]) return limbs_[k] > other.limbs_[k];
    }
    return true;
  }
  void subtract(const Big& other) {  // *this >= other
    std::int64_t borrow = 0;
    for (std::size_t k = 0; k < limbs_.size(); ++k) {
      std::int64_t difference = std::int64_t{limbs_[k]} - borrow -
                                (k < other.limbs_.size() ? std::int64_t{other.limbs_[k]} : 0);
      borrow = difference < 0 ? 1 : 0;
      limbs_[k] = static_cast<std::uint32_t>(difference + (borrow << 32));
    }
    while (limbs_.size() > 1 && limbs_.back() == 0) limbs_.pop_back();
  }
  static Big power_of_two(int exponent) {
    Big result(1);
    for (int k = 0; k < exponent; ++k) result.shift_left_one();
    return result;
  }

 private:
  std::vector<std::uint32_t> limbs_;
};

void put_bit(Power& power, bool bit) {
  power.high = (power.high << 1) | (power.low >> 63);
  power.low = (power.low << 1) | (bit ? 1u : 0u);
}

using PowerTable = std::array<Power, kMaxPower - kMinPower + 1>;

PowerTable make_powers() {
  PowerTable table{};
  // q >= 0: the leading 128 bits of 5^q.
  Big five(1);
  for (int q = 0; q <= kMaxPower; ++q) {
    Power& power = table[static_cast<std::size_t>(q - kMinPower)];
    const int bits = five.bits();
    for (int k = bits - 1; k >= bits - 128; --k) put_bit(power, k >= 0 && five.bit(k));
    power.binary_exponent = bits - 128;
    power.exact = bits <= 128;
    five.multiply(5);
  }
  // q < 0: floor(2^(bits + 127) / 5^-q) by long division, bits being the length of 5^-q.
  Big divisor(5);
  for (int q = -1; q >= kMinPower; --q) {
    Power& power = table[static_cast<std::size_t>(q - kMinPower)];
    const int bits = divisor.bits();
    Big remainder = Big::power_of_two(bits - 1);
    for (int k = 0; k < 128; ++k) {
      remainder.shift_left_one();
      const bool bit = remainder.at_least(divisor);
      if (bit) remainder.subtract(divisor);
      put_bit(power, bit);
    }
    power.binary_exponent = -(bits + 127);
    divisor.multiply(5);
  }
  return table;
}

const PowerTable& powers() {
  static const PowerTable table = make_powers();
  return table;
}

constexpr std::array<double, 23> kExactPowers = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                                 1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                                 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

bool is_digit(char c) {
  return static_cast<unsigned char>(c - '0') < 10;
}

constexpr std::array<std::uint64_t, 9> kPowersOfTen = {1,      10,      100,      1000,     10000,
                                                       100000, 1000000, 10000000, 100000000};

// The eight bytes at text as a little-endian word: the first byte is the lowest.
inline std::uint64_t load_word(const char* text) {
  std::uint64_t word;
  std::memcpy(&word, text, 8);
  if constexpr (std::endian::native != std::endian::little) word = __builtin_bswap64(word);
  return word;
}

// How many of the word's bytes, from the lowest, are ASCII digits before the first that is not.
// A byte is a digit when its high nibble is 3 and adding 6 leaves it 3; a carry out of a byte
// comes only from one that is no digit, so it cannot hide the first such byte.
inline int leading_digits(std::uint64_t word) {
  constexpr std::uint64_t kHigh = 0xF0F0F0F0F0F0F0F0u, kThrees = 0x3030303030303030u;
  const std::uint64_t odd =
      ((word & kHigh) ^ kThrees) | (((word + 0x0606060606060606u) & kHigh) ^ kThrees);
  return odd == 0 ? 8 : std::countr_zero(odd) / 8;
}

// The value of the first n (0 to 8) digit bytes of word, the lowest byte the leading digit.
inline std::uint64_t digits_value(std::uint64_t word, int n) {
  word -= 0x3030303030303030u;
  // The digits to the top, zeros (leading zeros of the number) below; in two steps, as a shift
  // by 64 would be undefined.
  word = (word << (4 * (8 - n))) << (4 * (8 - n));
  word = (word * 10 + (word >> 8)) & 0x00FF00FF00FF00FFu;    // pairs
  word = (word * 100 + (word >> 16)) & 0x0000FFFF0000FFFFu;  // fours
  return (word * 10000 + (word >> 32)) & 0xFFFFFFFFu;        // eight
}

// Appends the run of digits at p to w (modulo 2^64 past 19 digits), advancing p past it. Words
// are read within [first, last) only: near the end, the last eight bytes shifted down.
inline void read_digits(const char* first, const char*& p, const char* last, std::uint64_t& w) {
  for (;;) {
    std::uint64_t word;
    if (last - p >= 8) {
      word = load_word(p);
    } else if (last - first >= 8 && p != last) {
      word = load_word(last - 8) >> (8 * (8 - (last - p)));  // zero bytes past the end
    } else {
      break;
    }
    const int n = leading_digits(word);
    if (n == 0) return;
    w = w * kPowersOfTen[static_cast<std::size_t>(n)] + digits_value(word, n);
    p += n;
    if (n < 8) return;
  }
  while (p != last && is_digit(*p)) {
    w = w * 10 + static_cast<std::uint64_t>(*p - '0');
    ++p;
  }
}

// Eisel-Lemire: the double nearest w * 10^q (w > 0), or false when undecided or when it is
// subnormal or out of range.
inline bool eisel_lemire(std::uint64_t w, int q, bool negative, double& value) {
  if (q < kMinPower || q > kMaxPower) return false;
  const Power& power = powers()[static_cast<std::size_t>(q - kMinPower)];
  const int shift = std::countl_zero(w);
  const std::uint64_t wide = w << shift;
  // z = high:middle:low lies in [2^190, 2^192); its round bit is bit `cut` of high. The product
  // with the table's high word alone is at most 2^128 below z, which matters only when the bits
  // below the round bit are all ones or it is a tie in the making: then the low word is added.
  const u128 upper = u128{wide} * power.high;
  std::uint64_t high = static_cast<std::uint64_t>(upper >> 64);
  std::uint64_t middle = static_cast<std::uint64_t>(upper), low = 0;
  int cut = static_cast<int>(high >> 63) + 9;
  std::uint64_t half = std::uint64_t{1} << cut;
  std::uint64_t rest = high & (2 * half - 1);  // round bit and below
  const bool refine = power.exact || rest == half - 1 || rest == half;
  if (refine) {
    const u128 lower = u128{wide} * power.low;
    const u128 middle_sum = u128{middle} + (lower >> 64);
    low = static_cast<std::uint64_t>(lower);
    middle = static_cast<std::uint64_t>(middle_sum);
    high += static_cast<std::uint64_t>(middle_sum >> 64);
    cut = static_cast<int>(high >> 63) + 9;
    half = std::uint64_t{1} << cut;
    rest = high & (2 * half - 1);
  }
  std::uint64_t mantissa = high >> (cut + 1);
  bool up = (rest & half) != 0;
  if (power.exact) {
    if (up && rest == half && middle == 0 && low == 0) up = (mantissa & 1) != 0;  // a tie
  } else if (refine && ((rest == half - 1 && middle == ~std::uint64_t{0}) ||
                        (rest == half && middle == 0 && low == 0))) {
    return false;  // a halfway point may lie between z and the true product
  }
  mantissa += up ? 1 : 0;
  int exponent = power.binary_exponent + q - shift + 128 + cut + 1;  // value = mantissa * 2^this
  if (mantissa == std::uint64_t{1} << 53) {
    mantissa >>= 1;
    ++exponent;
  }
  const int biased = exponent + 52 + 1023;
  if (biased < 1 || biased > 2046) return false;
  const std::uint64_t bits = (negative ? std::uint64_t{1} << 63 : 0) |
                             (static_cast<std::uint64_t>(biased) << 52) |
                             (mantissa & ((std::uint64_t{1} << 52) - 1));
  value = std::bit_cast<double>(bits);
  return true;
}

// The digits of a run at p that lie before last and within the word loaded there.
inline int digits_in(std::uint64_t word, std::ptrdiff_t room) {
  return static_cast<int>(
      std::min<std::ptrdiff_t>(leading_digits(word), std::clamp<std::ptrdiff_t>(room, 0, 8)));
}

#if defined(__SSE2__) && defined(__x86_64__)
// The value of sixteen digit lanes (0 to 9 each), lane 0 the leading digit.
inline std::uint64_t sixteen_digits(__m128i digits) {
  const __m128i zero = _mm_setzero_si128();
  const __m128i tens = _mm_setr_epi16(10, 1, 10, 1, 10, 1, 10, 1);
  const __m128i pairs = _mm_packs_epi32(_mm_madd_epi16(_mm_unpacklo_epi8(digits, zero), tens),
                                        _mm_madd_epi16(_mm_unpackhi_epi8(digits, zero), tens));
  const __m128i fours = _mm_madd_epi16(pairs, _mm_setr_epi16(100, 1, 100, 1, 100, 1, 100, 1));
  const __m128i eights = _mm_madd_epi16(_mm_packs_epi32(fours, fours),
                                        _mm_setr_epi16(10000, 1, 10000, 1, 10000, 1, 10000, 1));
  const auto both = static_cast<std::uint64_t>(_mm_cvtsi128_si64(eights));
  return (both & 0xFFFFFFFFu) * 100000000u + (both >> 32);
}

// The decimals after the point at p appended to w, which holds `held` digits, with SSE2: the run
// of digits is found in 32 bytes at once and its first 16 converted at once (a shorter run as if
// followed by zeros, which the returned shift of the point makes up for). With more than 3 digits
// held, or more than 19 in all, the decimals are read the general way.
inline std::int64_t read_decimals_padded(const char* first, const char*& p, const char* last,
                                         std::uint64_t& w, std::size_t held) {
  const __m128i zeros = _mm_set1_epi8('0'), nine = _mm_set1_epi8(9);
  const __m128i low = _mm_sub_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)), zeros);
  const __m128i high =
      _mm_sub_epi8(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16)), zeros);
  const auto digit_lanes = [&](__m128i lanes) {  // bytes 0 to 9 are digits
    return static_cast<std::uint32_t>(
        _mm_movemask_epi8(_mm_cmpeq_epi8(_mm_min_epu8(lanes, nine), lanes)));
  };
  const std::uint32_t mask = digit_lanes(low) | (digit_lanes(high) << 16);
  const auto run = std::min<std::ptrdiff_t>(std::countr_one(mask), last - p);
  if (held > 3 || static_cast<std::size_t>(run) + held > 19) {
    const char* const start = p;
    read_digits(first, p, last, w);
    return p - start;
  }
  const __m128i keep =
      _mm_cmpgt_epi8(_mm_set1_epi8(static_cast<char>(std::min<std::ptrdiff_t>(run, 16))),
                     _mm_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15));
  const int tail = run > 16 ? static_cast<int>(run) - 16 : 0;  // at most 3
  w = (w * 10000000000000000u + sixteen_digits(_mm_and_si128(low, keep))) *
          kPowersOfTen[static_cast<std::size_t>(tail)] +
      digits_value(load_word(p + 16), tail);
  p += run;
  return 16 + tail;
}
#else
// read_digits for text followed by readable padding: the first 24 digits from three words
// without a branch, which is where a shortest double's 15 to 18 decimals fall.
inline void read_digits_padded(const char* first, const char*& p, const char* last,
                               std::uint64_t& w) {
  const std::ptrdiff_t room = last - p;
  const std::uint64_t a = load_word(p), b = load_word(p + 8), c = load_word(p + 16);
  const int na = digits_in(a, room);
  const int nb = digits_in(b, room - 8) & -static_cast<int>(na == 8);
  const int nc = digits_in(c, room - 16) & -static_cast<int>(nb == 8);
  w = w * kPowersOfTen[static_cast<std::size_t>(na)] + digits_value(a, na);
  w = w * kPowersOfTen[static_cast<std::size_t>(nb)] + digits_value(b, nb);
  w = w * kPowersOfTen[static_cast<std::size_t>(nc)] + digits_value(c, nc);
  p += na + nb + nc;
  if (nc == 8) read_digits(first, p, last, w);
}

inline std::int64_t read_decimals_padded(const char* first, const char*& p, const char* last,
                                         std::uint64_t& w, std::size_t) {
  const char* const start = p;
  read_digits_padded(first, p, last, w);
  return p - start;
}
#endif

template <bool kPadded>
std::from_chars_result parse(const char* first, const char* last, double& value) noexcept {
  const char* p = first;
  const bool negative = p != last && *p == '-';
  if (negative) ++p;
  const char* const digits = p;
  std::uint64_t w = 0;
  if constexpr (kPadded) {
    if (last - p >= 2 && is_digit(p[0]) && !is_digit(p[1])) {  // one digit, the usual case
      w = static_cast<std::uint64_t>(p[0] - '0');
      ++p;
    } else {
      const std::uint64_t word = load_word(p);
      const int n = digits_in(word, last - p);
      w = digits_value(word, n);
      p += n;
      if (n == 8) read_digits(first, p, last, w);
    }
  } else {
    read_digits(first, p, last, w);
  }
  std::size_t count = static_cast<std::size_t>(p - digits);
  std::int64_t shift = 0;  // the number is w * 10^(exponent - shift)
  if (p != last && *p == '.') {
    const char* const start = ++p;
    if constexpr (kPadded) {
      shift = read_decimals_padded(first, p, last, w, count);
    } else {
      read_digits(first, p, last, w);
      shift = p - start;
    }
    count += static_cast<std::size_t>(p - start);
  }
  if (count == 0) return std::from_chars(first, last, value);  // inf, nan, or not a number
  if (count > 19) {
    std::size_t zeros = 0;  // leading zeros are not significant
    for (const char* s = digits; s != p && (*s == '0' || *s == '.'); ++s) zeros += *s == '0';
    if (count - zeros > 19) return std::from_chars(first, last, value);
  }
  std::int64_t exponent = 0;
  if (p != last && (*p | 0x20) == 'e') {
    const char* e = p + 1;
    const bool negative_exponent = e != last && *e == '-';
    if (e != last && (*e == '-' || *e == '+')) ++e;
    if (e == last || !is_digit(*e)) return std::from_chars(first, last, value);
    for (; e != last && is_digit(*e); ++e) {
      if (exponent < 100000) exponent = exponent * 10 + (*e - '0');
    }
    exponent = negative_exponent ? -exponent : exponent;
    p = e;
  }
  const std::int64_t q = exponent - shift;
  if (q == 0 && w <= (std::uint64_t{1} << 53)) {  // an integer, zero included
    const auto magnitude = static_cast<double>(w);
    value = negative ? -magnitude : magnitude;
    return {p, std::errc()};
  }
  if (w == 0) {
    value = negative ? -0.0 : 0.0;
    return {p, std::errc()};
  }
  if (q >= kMinPower && q <= kMaxPower && eisel_lemire(w, static_cast<int>(q), negative, value)) {
    return {p, std::errc()};
  }
  if (w <= (std::uint64_t{1} << 53) && q >= -22 && q <= 22) {  // near a halfway point
    const auto exact = static_cast<double>(w);
    const double magnitude = q >= 0 ? exact * kExactPowers[static_cast<std::size_t>(q)]
                                    : exact / kExactPowers[static_cast<std::size_t>(-q)];
    value = negative ? -magnitude : magnitude;
    return {p, std::errc()};
  }
  return std::from_chars(first, last, value);
}

}  // namespace

std::from_chars_result parse_double(const char* first, const char* last, double& value) noexcept {
  return parse<false>(first, last, value);
}

std::from_chars_result parse_double_padded(const char* first, const char* last,
                                           double& value) noexcept {
  return parse<true>(first, last, value);
}

}  // namespace critter::detail
