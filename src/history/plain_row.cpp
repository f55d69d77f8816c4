#include "history/plain_row.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <charconv>
#include <cstdint>
#include <system_error>
#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "util/cpu.hpp"

namespace critter::detail {
namespace {

std::atomic<bool> g_plain_rows{true};
std::atomic<bool> g_lane_rows{true};

#if defined(__x86_64__)
#define CRITTER_PLAIN_ROWS 1

#define CRITTER_PLAIN_TARGET "avx512f,avx512bw,avx512vl,avx512vbmi,avx512vbmi2,avx2,bmi,bmi2,popcnt"

bool machine_has_them() {
  const CpuFeatures& cpu = cpu_features();
  return cpu.avx512f && cpu.avx512bw && cpu.avx512vl && cpu.avx512vbmi && cpu.avx512vbmi2 &&
         cpu.bmi && cpu.bmi2 && cpu.popcnt;
}

// w / 10^k rounded to the nearest double, for 1 <= k <= 30 and 0 < w < 2^64, by two 64 x 64-bit
// multiplications: w, shifted left until its top bit is set (by z places), times the 128 bits
// r_k = floor(2^(127 + b) / 10^k) + 1, b the bit length of 10^k (r_k lies in [2^127, 2^128), as no
// 10^k is a power of two), is T + e, T = w 2^z 2^(127 + b) / 10^k the exact product and
// 0 < e < 2^64. T lies in [2^190, 2^192); the top 54 bits of the product are T's, and T has bits
// below them, whenever the 73 or 74 bits of the product between them and its low 64 are not all
// zero (they can only have come from T, e being below 2^64). The value is then those 54 bits
// rounded up or down by the last of them (no tie: T has more below), times a power of two.
// Otherwise (T exact, as for 0.5, or, about once in 2^73, within 2^64 of a point where those bits
// change) they cannot be told.
struct Reciprocal {
  std::uint64_t high = 0, low = 0;  // r_k
  int bits = 0;                     // of 10^k
};

__extension__ using Wide = unsigned __int128;  // (__extension__: GCC's and Clang's own type)

// Every k a plain field can have after its point (it has at most 31 bytes).
constexpr std::size_t kMostAfterPoint = 30;

constexpr std::array<Reciprocal, kMostAfterPoint + 1> reciprocals() {
  std::array<Reciprocal, kMostAfterPoint + 1> out{};
  Wide power = 1;  // 10^k < 2^100
  for (std::size_t k = 0; k < out.size(); ++k) {
    int bits = 0;
    while ((power >> bits) != 0) ++bits;
    if (k > 0) {
      // floor(2^(127 + bits) / 10^k) by long division, a bit at a time: the remainder stays below
      // 10^k, and the quotient below 2^128.
      Wide remainder = 0, quotient = 0;
      for (int bit = 127 + bits; bit >= 0; --bit) {
        remainder = 2 * remainder + (bit == 127 + bits ? 1 : 0);
        quotient = 2 * quotient;
        if (remainder >= power) {
          remainder -= power;
          quotient += 1;
        }
      }
      quotient += 1;
      out[k] = {static_cast<std::uint64_t>(quotient >> 64), static_cast<std::uint64_t>(quotient),
                bits};
    }
    power *= 10;
  }
  return out;
}

constexpr auto kReciprocals = reciprocals();

// 10^k for the 19 digits w can have.
constexpr std::array<std::uint64_t, 20> kIntegerPowersOfTen = [] {
  std::array<std::uint64_t, 20> out{};
  out[0] = 1;
  for (std::size_t k = 1; k < out.size(); ++k) out[k] = 10 * out[k - 1];
  return out;
}();

// 10^k, exact in a double for k <= 22.
constexpr double kPowersOfTen[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                   1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

// The bits of w / 10^k as above, and in told whether they could be told.
__attribute__((target(CRITTER_PLAIN_TARGET), always_inline)) inline std::uint64_t
divided_by_power_of_ten(std::uint64_t w, std::uint64_t k, bool& told) {
  const int zeros = __builtin_clzll(w | 1);
  const std::uint64_t shifted = w << zeros;
  const Reciprocal& r = kReciprocals[k];
  // The top 128 of the product's 192 bits: the low half's product adds its carry. (By mulx and
  // add-with-carry: GCC took the sum of 128-bit products through the stack.)
  unsigned long long high_of_high = 0, high_of_low = 0, middle = 0;
  const unsigned long long low_of_high = _mulx_u64(shifted, r.high, &high_of_high);
  _mulx_u64(shifted, r.low, &high_of_low);
  unsigned long long high = 0;
  _addcarry_u64(_addcarry_u64(0, low_of_high, high_of_low, &middle), high_of_high, 0, &high);
  const auto top = static_cast<int>(high >> 63);  // whether T reaches 2^191
  const int below = 9 + top;                      // bits of high below the 54
  told = ((high & ((std::uint64_t{1} << below) - 1)) | middle) != 0;
  std::uint64_t mantissa = high >> below;
  mantissa = (mantissa + (mantissa & 1)) >> 1;     // in [2^52, 2^53]
  const int exponent = top + 11 - zeros - r.bits;  // value = mantissa 2^exponent
  // The exponent field one below, plus the mantissa with its leading bit: a mantissa rounded up
  // to 2^53 carries into the exponent, as it should.
  return (static_cast<std::uint64_t>(exponent + 52 + 1022) << 52) + mantissa;
}

// The exponent of a field's e-part, the text after its 'e' (1 to 3 digits after an optional
// sign), or false.
inline bool exponent_of(const char* p, const char* end, int& exponent) {
  const bool minus = p < end && *p == '-';
  if (p < end && (*p == '-' || *p == '+')) ++p;
  if (p == end || end - p > 3) return false;
  int e = 0;
  for (; p < end; ++p) {
    if (*p < '0' || *p > '9') return false;
    e = 10 * e + (*p - '0');
  }
  exponent = minus ? -e : e;
  return true;
}

// The bits of w 10^q, read from the text [first, last), whose digits end at `end` (its 'e', or
// last), where need be: where the multiplication cannot tell, as for 0.5, or q > 0. When w and
// 10^|q| are exact doubles, one division or multiplication rounds once (Clinger's fast path);
// otherwise std::from_chars reads the text.
// (Its bits come back in the result, not through a reference: a reference would keep the caller's
// bits in memory on the usual path too.)
struct Rare {
  bool ok;
  std::uint64_t bits;
};
__attribute__((noinline)) Rare rare_value(const char* first, const char* end, const char* last,
                                          std::uint64_t w, std::int64_t q) {
  // Trailing zeros dropped first (found in the text, then divided out at once):
  // 1.000000000000000000e+00, as numpy.savetxt writes 1, is the integer 1.
  int zeros = 0;
  for (const char* c = end; c > first && (c[-1] == '0' || c[-1] == '.'); --c) {
    zeros += c[-1] == '0' ? 1 : 0;
  }
  if (w != 0 && zeros > 0) {
    w /= kIntegerPowersOfTen[zeros];
    q += zeros;
  }
  if (q == 0) return {true, std::bit_cast<std::uint64_t>(static_cast<double>(w))};
  if (w <= (std::uint64_t{1} << 53) && q >= -22 && q <= 22) {
    const double exact = static_cast<double>(w);
    return {true, std::bit_cast<std::uint64_t>(q < 0 ? exact / kPowersOfTen[-q]
                                                     : exact * kPowersOfTen[q])};
  }
  double value = 0.0;
  const auto [stop, error] = std::from_chars(first, last, value);
  if (error != std::errc() || stop != last) return {false, 0};
  return {true, std::bit_cast<std::uint64_t>(value)};
}

// Steps (3) and (4) of plain_field: the value of a field's n digits (0 to 9 each, packed at the
// bottom of `packed`) times 10^q, with the sign of a '-' in front, or false. The field's text
// [p, p + length) and where its digits end (e_at) are for the rare values.
__attribute__((target(CRITTER_PLAIN_TARGET), always_inline)) inline bool digits_value(
    __m256i packed, unsigned n, std::int64_t q, const char* p, std::uint32_t negative,
    std::uint64_t e_at, std::size_t length, std::uint64_t& bits) {
  const __m256i iota = _mm256_setr_epi8(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16,
                                        17, 18, 19, 20, 21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31);
  const __m256i aligned = _mm256_maskz_permutexvar_epi8(
      static_cast<__mmask32>(~std::uint64_t{0} << (32 - n)),
      _mm256_add_epi8(iota, _mm256_set1_epi8(static_cast<char>(n))), packed);
  const __m256i pairs = _mm256_maddubs_epi16(aligned, _mm256_set1_epi16(0x010A));  // 10, 1
  const __m256i fours = _mm256_madd_epi16(pairs, _mm256_set1_epi32(0x00010064));   // 100, 1
  const __m256i eights = _mm256_madd_epi16(_mm256_packus_epi32(fours, fours),
                                           _mm256_set1_epi32(0x00012710));  // 10000, 1
  // Eights 1, 4 and 5: digits 8-15, 16-23 and 24-31 of the 32. With zeros in 0-7 and at most
  // three digits in 8-15, at most 19 are not leading zeros: w is below 10^19.
  const auto top = static_cast<std::uint32_t>(_mm256_extract_epi32(eights, 1));
  if (_mm256_extract_epi32(eights, 0) != 0 || top > 999) return false;
  const auto low =
      static_cast<std::uint64_t>(_mm_cvtsi128_si64(_mm256_extracti128_si256(eights, 1)));
  const std::uint64_t w = top * std::uint64_t{10'000'000'000'000'000} +
                          (low & 0xffffffffu) * std::uint64_t{100'000'000} + (low >> 32);
  bool told = true;
  if (q == 0 || w == 0) {
    // The integer w, rounded once by the conversion.
    bits = std::bit_cast<std::uint64_t>(static_cast<double>(w));
  } else if (q < 0 && q >= -static_cast<std::int64_t>(kMostAfterPoint)) [[likely]] {
    bits = divided_by_power_of_ten(w, static_cast<std::uint64_t>(-q), told);
  } else {
    told = false;
  }
  if (!told) [[unlikely]] {
    const Rare rare = rare_value(p + negative, p + e_at, p + length, w, q);
    if (!rare.ok) return false;
    bits = rare.bits;
  }
  bits |= static_cast<std::uint64_t>(negative) << 63;
  return true;
}

// The bits of a plain field's value with the field's sign, or false when the field is not plain
// (history/plain_row.hpp) or its value cannot be told here, in four steps. (1) Its bytes (at most
// 31) are compared with '0'..'9', '.', '-' and 'e' or 'E': before an 'e' every byte must be a
// digit or the point, a '-' only in front; after it, the exponent. (2) The digits before the 'e'
// are packed together and moved to the end of 32 bytes, zeros in front. (3) Multiplying and
// adding neighbours turns the 32 digits into four numbers of eight, of which the last three make
// the digits' integer w (which must lie below 10^19). (4) The value is w 10^q, q the exponent less
// the digits after the point: w itself for q = 0, for -30 <= q < 0 w / 10^-q exactly rounded
// (divided_by_power_of_ten), and where that cannot tell, or for 0 < q <= 22, one division or
// multiplication when w and 10^|q| are exact doubles, its trailing zeros dropped; std::from_chars's
// otherwise (no field of the critter world's, nor of numpy.savetxt's copy of it).
__attribute__((target(CRITTER_PLAIN_TARGET), always_inline)) inline bool plain_field(
    const char* p, std::size_t length, std::uint64_t& bits) {
  if (length == 0 || length > 31) return false;
  const std::uint32_t field = _bzhi_u32(~0u, static_cast<unsigned>(length));
  const __m256i bytes = _mm256_maskz_loadu_epi8(field, p);
  const __m256i values = _mm256_sub_epi8(bytes, _mm256_set1_epi8('0'));
  const std::uint32_t all_digits = _mm256_cmplt_epu8_mask(values, _mm256_set1_epi8(10)) & field;
  const std::uint32_t all_points = _mm256_cmpeq_epi8_mask(bytes, _mm256_set1_epi8('.')) & field;
  const std::uint32_t negative = _mm256_cmpeq_epi8_mask(bytes, _mm256_set1_epi8('-')) & 1u;
  std::uint32_t mantissa = field;  // the bytes before the 'e'
  std::uint64_t e_at = length;     // where the 'e' is
  int exponent = 0;
  if ((all_digits | all_points | negative) != field) {
    // Another byte: the field is plain only if it is the first 'e' and an exponent follows.
    const std::uint32_t es = (_mm256_cmpeq_epi8_mask(bytes, _mm256_set1_epi8('e')) |
                              _mm256_cmpeq_epi8_mask(bytes, _mm256_set1_epi8('E'))) &
                             field;
    if (es == 0) return false;
    e_at = _tzcnt_u32(es);
    mantissa = _bzhi_u32(field, static_cast<unsigned>(e_at));
    if (((all_digits | all_points | negative) & mantissa) != mantissa ||
        !exponent_of(p + e_at + 1, p + length, exponent)) {
      return false;
    }
  }
  const std::uint32_t digits = all_digits & mantissa;
  const std::uint32_t points = all_points & mantissa;
  if (digits == 0) return false;
  const auto n = static_cast<unsigned>(__builtin_popcount(digits));
  std::uint64_t after = 0;  // digits after the point
  if (points != 0) {
    if ((points & (points - 1)) != 0) return false;
    const std::uint64_t at = _tzcnt_u32(points);
    if (at == negative || at + 1 == e_at) return false;
    after = e_at - 1 - at;
  }
  const __m256i packed = _mm256_maskz_compress_epi8(digits, values);
  const std::int64_t q = exponent - static_cast<std::int64_t>(after);
  return digits_value(packed, n, q, p, negative, e_at, length, bits);
}

// Puts a field's value into the next sense or action (an action must lie in [-1, 1]) as its
// role says.
__attribute__((always_inline)) inline bool put(std::uint64_t bits, ColumnRole role, double*& senses,
                                               double*& actions) {
  const auto value = std::bit_cast<double>(bits);
  if (role == ColumnRole::action) {
    if (!(value >= -1.0 && value <= 1.0)) return false;
    *actions++ = value;
  } else {
    *senses++ = value;
  }
  return true;
}

// Reads a field alone into the next sense or action.
__attribute__((target(CRITTER_PLAIN_TARGET), always_inline)) inline bool store(
    const char* p, std::size_t length, ColumnRole role, double*& senses, double*& actions) {
  std::uint64_t bits = 0;
  return plain_field(p, length, bits) && put(bits, role, senses, actions);
}

// A field that begins `from` bytes into a window of 64 (whose digits, points and minus signs are
// the masks' bits, and whose bytes less '0' are `values`), read into the next sense or action.
// The usual field (an optional '-', digits and a point) takes its masks from the window's, and
// its digits are packed out of `values`; any other goes to store, which reads it alone.
__attribute__((target(CRITTER_PLAIN_TARGET), always_inline)) inline bool window_field(
    const char* window, std::size_t from, std::size_t length, std::uint64_t digit_bits,
    std::uint64_t point_bits, std::uint64_t minus_bits, __m512i values, ColumnRole role,
    double*& senses, double*& actions) {
  if (length == 0 || length > 31) return false;
  const std::uint64_t field = _bzhi_u64(~std::uint64_t{0}, static_cast<unsigned>(length)) << from;
  const std::uint64_t digits = digit_bits & field, points = point_bits & field;
  const std::uint64_t negative = (minus_bits >> from) & 1u;
  if ((digits | points | (negative << from)) != field) {
    return store(window + from, length, role, senses, actions);
  }
  if (digits == 0) return false;
  std::uint64_t after = 0;  // digits after the point
  if (points != 0) {
    if ((points & (points - 1)) != 0) return false;
    const std::uint64_t at = _tzcnt_u64(points) - from;
    if (at == negative || at + 1 == length) return false;
    after = length - 1 - at;
  }
  const auto n = static_cast<unsigned>(__builtin_popcountll(digits));
  const __m512i all = _mm512_maskz_compress_epi8(digits, values);
  __m256i packed;  // its low half (through memory in the source: GCC 12's cast trips a warning)
  __builtin_memcpy(&packed, &all, sizeof packed);
  std::uint64_t bits = 0;
  return digits_value(packed, n, -static_cast<std::int64_t>(after), window + from,
                      static_cast<std::uint32_t>(negative), length, length, bits) &&
         put(bits, role, senses, actions);
}

// The row in windows of 64 bytes, each beginning where a field does: one load and four compares
// give the commas, digits, points and minus signs of every field that ends in the window, which
// are read independently of each other (no field waits for the one before to find its end). The
// next window begins at the first field that did not end in this one.
__attribute__((target(CRITTER_PLAIN_TARGET))) bool parse_fields(const char* text, std::size_t size,
                                                                std::size_t columns,
                                                                const ColumnRole* roles,
                                                                double* senses, double* actions) {
  std::size_t column = 0;
  for (std::size_t at = 0;;) {
    const std::size_t left = size - at;
    const __mmask64 in_row = left >= 64 ? ~std::uint64_t{0} : _bzhi_u64(~std::uint64_t{0}, left);
    const char* window = text + at;
    // Bytes past the row are loaded as zeros: neither commas, digits, points nor signs.
    const __m512i bytes = _mm512_maskz_loadu_epi8(in_row, window);
    const __m512i values = _mm512_sub_epi8(bytes, _mm512_set1_epi8('0'));
    std::uint64_t commas = _mm512_cmpeq_epi8_mask(bytes, _mm512_set1_epi8(','));
    const std::uint64_t digits = _mm512_cmplt_epu8_mask(values, _mm512_set1_epi8(10));
    const std::uint64_t points = _mm512_cmpeq_epi8_mask(bytes, _mm512_set1_epi8('.'));
    const std::uint64_t minuses = _mm512_cmpeq_epi8_mask(bytes, _mm512_set1_epi8('-'));
    std::size_t from = 0;
    for (; commas != 0; commas = _blsr_u64(commas)) {
      const std::size_t end = _tzcnt_u64(commas);
      if (column + 1 >= columns || !window_field(window, from, end - from, digits, points, minuses,
                                                 values, roles[column], senses, actions)) {
        return false;
      }
      ++column;
      from = end + 1;
    }
    if (left <= 64) {
      return column + 1 == columns && window_field(window, from, left - from, digits, points,
                                                   minuses, values, roles[column], senses, actions);
    }
    if (from == 0) return false;  // a field of more than 64 bytes
    at += from;
  }
}

// The lane way: a row whose bytes are all commas, digits, points and minus signs (no exponents),
// read eight fields at a time. A field's digits are moved into a 32-byte lane of their own, two
// fields to a vector, and the eight fields' integers and divisions by powers of ten are worked out
// in the eight 64-bit lanes of one vector, as divided_by_power_of_ten does them one at a time.
// Nothing waits on where a field ends: the commas' places are all found first.
//
// GCC 12's unmasked AVX-512 intrinsics pass an "undefined" vector as the masked-off source, which
// -Wmaybe-uninitialized takes for a read of an uninitialized value once they are inlined here.
#if !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#define CRITTER_LANE_TARGET CRITTER_PLAIN_TARGET ",avx512dq,avx512cd,lzcnt"

bool machine_has_lanes() {
  const CpuFeatures& cpu = cpu_features();
  return machine_has_them() && cpu.avx512dq && cpu.avx512cd && cpu.lzcnt;
}

// Places in a row are 16-bit, and its fields' ends are kept on the stack.
constexpr std::size_t kMostLaneBytes = 65535;
constexpr std::size_t kMostLaneColumns = 4096;
constexpr std::size_t kLanes = 8;  // fields converted together

// r_k's halves for k = 0 to 31 (k = 0 and 31 are never looked up), and the bit lengths of 10^k.
struct LaneTables {
  alignas(64) std::uint64_t high[32];
  alignas(64) std::uint64_t low[32];
  alignas(64) std::uint8_t bits[64];
};

constexpr LaneTables lane_tables() {
  LaneTables t{};
  for (std::size_t k = 0; k < kReciprocals.size(); ++k) {
    t.high[k] = kReciprocals[k].high;
    t.low[k] = kReciprocals[k].low;
    t.bits[k] = static_cast<std::uint8_t>(kReciprocals[k].bits);
  }
  return t;
}

constexpr LaneTables kLaneTables = lane_tables();

// The field "0", for the lanes past a row's last field.
alignas(32) constexpr char kLaneZero[32] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                                            0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, '0'};

static_assert(sizeof(ColumnRole) == sizeof(int), "roles are loaded eight at a time as ints");

// table[k] in each lane, for k below 32.
__attribute__((target(CRITTER_LANE_TARGET), always_inline)) inline __m512i look_up(
    const std::uint64_t* table, __m512i k) {
  const __m512i first =
      _mm512_permutex2var_epi64(_mm512_load_si512(table), k, _mm512_load_si512(table + 8));
  const __m512i second =
      _mm512_permutex2var_epi64(_mm512_load_si512(table + 16), k, _mm512_load_si512(table + 24));
  return _mm512_mask_blend_epi64(_mm512_test_epi64_mask(k, _mm512_set1_epi64(16)), first, second);
}

// a b in each lane, as its high and low 64 bits, from four 32 x 32-bit products.
__attribute__((target(CRITTER_LANE_TARGET), always_inline)) inline void multiply_wide(
    __m512i a, __m512i b, __m512i& high, __m512i& low) {
  const __m512i low32 = _mm512_set1_epi64(0xffffffff);
  const __m512i a_high = _mm512_srli_epi64(a, 32), b_high = _mm512_srli_epi64(b, 32);
  const __m512i p00 = _mm512_mul_epu32(a, b), p01 = _mm512_mul_epu32(a, b_high);
  const __m512i p10 = _mm512_mul_epu32(a_high, b), p11 = _mm512_mul_epu32(a_high, b_high);
  // Bits 32 to 95 less the high halves of p01 and p10: below 3 x 2^32, so no carry is lost.
  const __m512i middle =
      _mm512_add_epi64(_mm512_add_epi64(_mm512_srli_epi64(p00, 32), _mm512_and_si512(p01, low32)),
                       _mm512_and_si512(p10, low32));
  high =
      _mm512_add_epi64(_mm512_add_epi64(p11, _mm512_srli_epi64(p01, 32)),
                       _mm512_add_epi64(_mm512_srli_epi64(p10, 32), _mm512_srli_epi64(middle, 32)));
  low = _mm512_or_si512(_mm512_slli_epi64(middle, 32), _mm512_and_si512(p00, low32));
}

// Fields first to first + lanes - 1 of a row (lanes <= 8) whose ends are ends[first] on, into the
// next senses and actions; false where one is not plain or cannot be told here.
__attribute__((target(CRITTER_LANE_TARGET), always_inline)) inline bool lane_group(
    const char* text, const std::uint16_t* ends, std::size_t first, unsigned lanes,
    const ColumnRole* roles, double*& senses, double*& actions) {
  const __m512i iota = _mm512_set_epi8(
      63, 62, 61, 60, 59, 58, 57, 56, 55, 54, 53, 52, 51, 50, 49, 48, 47, 46, 45, 44, 43, 42, 41,
      40, 39, 38, 37, 36, 35, 34, 33, 32, 31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18,
      17, 16, 15, 14, 13, 12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  const __m512i one = _mm512_set1_epi64(1);
  const auto live = static_cast<__mmask8>(_bzhi_u32(0xff, lanes));
  const char* field_end[kLanes];
  std::uint32_t length[kLanes];
#pragma GCC unroll 8
  for (unsigned i = 0; i < kLanes; ++i) {
    const std::size_t f = first + i;
    if (i < lanes) {
      const std::uint32_t start = f == 0 ? 0u : ends[f - 1] + 1u;
      field_end[i] = text + ends[f];
      length[i] = ends[f] - start;
    } else {
      field_end[i] = kLaneZero + sizeof kLaneZero;
      length[i] = 1;
    }
  }
  // (2a) Two fields to a vector: each field's bytes at the end of its 32-byte lane, zeros in
  // front; its digits moved up over its point, then turned into four numbers of eight digits.
  std::uint64_t bad = 0;
  std::uint64_t after = 0;     // digits after the point, a byte per field
  std::uint32_t negative = 0;  // the fields with a '-'
  __m512i eights[kLanes / 2];
#pragma GCC unroll 4
  for (unsigned pair = 0; pair < kLanes / 2; ++pair) {
    const unsigned a = 2 * pair, b = a + 1;
    bad |= static_cast<std::uint64_t>(length[a] - 1u > 30u || length[b] - 1u > 30u);
    const std::uint32_t la = std::min(length[a], 31u), lb = std::min(length[b], 31u);
    const auto range_a = static_cast<std::uint32_t>(~std::uint64_t{0} << (32 - la));
    const auto range_b = static_cast<std::uint32_t>(~std::uint64_t{0} << (32 - lb));
    const __m256i text_a = _mm256_maskz_loadu_epi8(range_a, field_end[a] - 32);
    const __m256i text_b = _mm256_maskz_loadu_epi8(range_b, field_end[b] - 32);
    const __m512i bytes = _mm512_inserti64x4(_mm512_castsi256_si512(text_a), text_b, 1);
    const __m512i values = _mm512_sub_epi8(bytes, _mm512_set1_epi8('0'));
    const std::uint64_t digits = _mm512_cmplt_epu8_mask(values, _mm512_set1_epi8(10));
    const std::uint64_t points = _mm512_cmpeq_epi8_mask(bytes, _mm512_set1_epi8('.'));
    const std::uint64_t minuses = _mm512_cmpeq_epi8_mask(bytes, _mm512_set1_epi8('-'));
    const std::uint64_t range = range_a | static_cast<std::uint64_t>(range_b) << 32;
    // (No lane's bit 0 is in its field, so no shift below carries a digit from one lane into
    // the other's field.) A '-' only in front and a digit after it; a point between digits.
    bad |= minuses & ((range << 1) | ~(digits >> 1));
    bad |= points & ~((digits >> 1) & (digits << 1));
    const auto points_a = static_cast<std::uint32_t>(points);
    const auto points_b = static_cast<std::uint32_t>(points >> 32);
    bad |= (points_a & (points_a - 1)) | (points_b & (points_b - 1));  // one point at most
    // A field's bytes are only digits, points and '-' (parse_lanes saw to it), so a field that
    // passes has a digit.
    const auto digits_a =
        static_cast<unsigned>(__builtin_popcount(static_cast<std::uint32_t>(digits)));
    const auto digits_b = static_cast<unsigned>(__builtin_popcountll(digits >> 32));
    const std::uint64_t keep =
        static_cast<std::uint32_t>(~std::uint64_t{0} << (32 - digits_a)) |
        static_cast<std::uint64_t>(static_cast<std::uint32_t>(~std::uint64_t{0} << (32 - digits_b)))
            << 32;
    // The digits before a point move up one place, into the point's: the bits up to the point,
    // none without one (lzcnt of 0 is 32). The digits after it are as many as its lzcnt.
    const auto lead_a = static_cast<unsigned>(_lzcnt_u32(points_a));
    const auto lead_b = static_cast<unsigned>(_lzcnt_u32(points_b));
    const std::uint64_t skip =
        (std::uint64_t{0xffffffff} >> lead_a) | (std::uint64_t{0xffffffff} >> lead_b) << 32;
    const __m512i index = _mm512_mask_sub_epi8(iota, skip, iota, _mm512_set1_epi8(1));
    const __m512i aligned = _mm512_maskz_permutexvar_epi8(keep, index, values);
    const __m512i pairs = _mm512_maddubs_epi16(aligned, _mm512_set1_epi16(0x010A));  // 10, 1
    const __m512i fours = _mm512_madd_epi16(pairs, _mm512_set1_epi32(0x00010064));   // 100, 1
    eights[pair] = _mm512_madd_epi16(_mm512_packus_epi32(fours, fours),
                                     _mm512_set1_epi32(0x00012710));  // 10000, 1
    after |= std::uint64_t{lead_a & 31u} << (8 * a) | std::uint64_t{lead_b & 31u} << (8 * b);
    negative |= static_cast<std::uint32_t>((minuses & 0xffffffffu) != 0) << a |
                static_cast<std::uint32_t>((minuses >> 32) != 0) << b;
  }
  // (2b) Each field's eights in the lanes of two vectors: eights 0 and 1 (the first must be 0,
  // the second below 1 000: at most 19 digits after leading zeros), and eights 2 and 3.
  const __m512i gather = _mm512_setr_epi64(0, 4, 8, 12, 2, 6, 10, 14);
  const __m512i first_four = _mm512_permutex2var_epi64(eights[0], gather, eights[1]);
  const __m512i last_four = _mm512_permutex2var_epi64(eights[2], gather, eights[3]);
  const __m512i front = _mm512_shuffle_i64x2(first_four, last_four, 0x44);
  const __m512i back = _mm512_shuffle_i64x2(first_four, last_four, 0xee);
  const __m512i low32 = _mm512_set1_epi64(0xffffffff);
  const __m512i second = _mm512_srli_epi64(front, 32);
  bad |= _mm512_test_epi64_mask(front, low32) |
         _mm512_cmpgt_epu64_mask(second, _mm512_set1_epi64(999));
  if (bad != 0) return false;
  const __m512i hundred_million = _mm512_set1_epi64(100'000'000);
  const __m512i w = _mm512_add_epi64(
      _mm512_mullo_epi64(_mm512_add_epi64(_mm512_mul_epu32(second, hundred_million),
                                          _mm512_and_si512(back, low32)),
                         hundred_million),
      _mm512_srli_epi64(back, 32));
  // (2c) w / 10^k where k > 0 and w > 0 (divided_by_power_of_ten), and w itself otherwise.
  const __m512i k = _mm512_cvtepu8_epi64(_mm_cvtsi64_si128(static_cast<long long>(after)));
  const __mmask8 divide = _mm512_test_epi64_mask(w, w) & _mm512_test_epi64_mask(k, k);
  const __m512i zeros = _mm512_lzcnt_epi64(_mm512_or_si512(w, one));
  const __m512i shifted = _mm512_sllv_epi64(w, zeros);
  const __m512i bits_of_power =
      _mm512_maskz_permutexvar_epi8(0x0101010101010101, k, _mm512_load_si512(kLaneTables.bits));
  __m512i high_of_high, low_of_high, high_of_low, low_of_low;
  multiply_wide(shifted, look_up(kLaneTables.high, k), high_of_high, low_of_high);
  multiply_wide(shifted, look_up(kLaneTables.low, k), high_of_low, low_of_low);
  const __m512i middle = _mm512_add_epi64(low_of_high, high_of_low);
  const __m512i high = _mm512_mask_add_epi64(
      high_of_high, _mm512_cmplt_epu64_mask(middle, low_of_high), high_of_high, one);
  const __m512i top = _mm512_srli_epi64(high, 63);
  const __m512i below = _mm512_add_epi64(top, _mm512_set1_epi64(9));
  const __m512i under = _mm512_sub_epi64(_mm512_sllv_epi64(one, below), one);
  const __mmask8 told = _mm512_test_epi64_mask(
      _mm512_or_si512(_mm512_and_si512(high, under), middle), _mm512_set1_epi64(-1));
  __m512i mantissa = _mm512_srlv_epi64(high, below);
  mantissa = _mm512_srli_epi64(_mm512_add_epi64(mantissa, _mm512_and_si512(mantissa, one)), 1);
  // The exponent field is (top + 11 - zeros - bits) + 52 + 1022, one below, as above.
  const __m512i exponent =
      _mm512_sub_epi64(_mm512_add_epi64(top, _mm512_set1_epi64(11 + 52 + 1022)),
                       _mm512_add_epi64(zeros, bits_of_power));
  __m512i value =
      _mm512_mask_blend_epi64(divide, _mm512_castpd_si512(_mm512_cvtepu64_pd(w)),
                              _mm512_add_epi64(_mm512_slli_epi64(exponent, 52), mantissa));
  const auto rare = static_cast<unsigned>(divide & ~told & live);
  if (rare != 0) [[unlikely]] {
    alignas(64) std::uint64_t ws[kLanes], values[kLanes];
    _mm512_store_si512(ws, w);
    _mm512_store_si512(values, value);
    for (unsigned i = 0; i < kLanes; ++i) {
      if ((rare >> i & 1u) == 0) continue;
      const char* p = field_end[i] - length[i];
      const Rare r = rare_value(p + (negative >> i & 1u), field_end[i], field_end[i], ws[i],
                                -static_cast<std::int64_t>(after >> (8 * i) & 0xff));
      if (!r.ok) return false;
      values[i] = r.bits;
    }
    value = _mm512_load_si512(values);
  }
  value = _mm512_mask_or_epi64(value, static_cast<__mmask8>(negative), value,
                               _mm512_set1_epi64(static_cast<long long>(std::uint64_t{1} << 63)));
  // (2d) Into the senses and actions, in their order; an action must lie in [-1, 1].
  const __m512d numbers = _mm512_castsi512_pd(value);
  const __mmask8 is_action =
      _mm256_mask_cmpeq_epi32_mask(live, _mm256_maskz_loadu_epi32(live, roles + first),
                                   _mm256_set1_epi32(static_cast<int>(ColumnRole::action)));
  if (is_action == 0) {
    _mm512_mask_storeu_pd(senses, live, numbers);
    senses += lanes;
  } else {
    const __mmask8 within =
        _mm512_cmp_pd_mask(_mm512_abs_pd(numbers), _mm512_set1_pd(1.0), _CMP_LE_OQ);
    if ((is_action & ~within) != 0) return false;
    const auto is_sense = static_cast<__mmask8>(live & ~is_action);
    const auto sense_count = static_cast<unsigned>(__builtin_popcount(is_sense));
    const auto action_count = static_cast<unsigned>(__builtin_popcount(is_action));
    _mm512_mask_storeu_pd(senses, static_cast<__mmask8>(_bzhi_u32(0xff, sense_count)),
                          _mm512_maskz_compress_pd(is_sense, numbers));
    _mm512_mask_storeu_pd(actions, static_cast<__mmask8>(_bzhi_u32(0xff, action_count)),
                          _mm512_maskz_compress_pd(is_action, numbers));
    senses += sense_count;
    actions += action_count;
  }
  return true;
}

__attribute__((target(CRITTER_LANE_TARGET))) bool parse_lanes(const char* text, std::size_t size,
                                                              std::size_t columns,
                                                              const ColumnRole* roles,
                                                              double* senses, double* actions) {
  if (size > kMostLaneBytes || columns == 0 || columns > kMostLaneColumns) return false;
  // (1) Where each field ends (a comma's place, or the row's size), and that every byte is a
  // comma, '-', '.' or a digit: 0x2c to 0x39 but '/'.
  std::uint16_t ends[kMostLaneColumns + 32];
  std::size_t count = 0;
  const __m512i places =
      _mm512_set_epi16(31, 30, 29, 28, 27, 26, 25, 24, 23, 22, 21, 20, 19, 18, 17, 16, 15, 14, 13,
                       12, 11, 10, 9, 8, 7, 6, 5, 4, 3, 2, 1, 0);
  for (std::size_t at = 0; at < size; at += 64) {
    const std::size_t left = size - at;
    const __mmask64 in_row = left >= 64 ? ~std::uint64_t{0} : _bzhi_u64(~std::uint64_t{0}, left);
    const __m512i bytes = _mm512_maskz_loadu_epi8(in_row, text + at);
    const std::uint64_t kinds =
        _mm512_cmplt_epu8_mask(_mm512_sub_epi8(bytes, _mm512_set1_epi8(',')),
                               _mm512_set1_epi8(14)) &
        ~_mm512_cmpeq_epi8_mask(bytes, _mm512_set1_epi8('/'));
    if ((kinds & in_row) != in_row) return false;
    const std::uint64_t commas = _mm512_cmpeq_epi8_mask(bytes, _mm512_set1_epi8(','));
    const auto low = static_cast<std::uint32_t>(commas);
    const auto high = static_cast<std::uint32_t>(commas >> 32);
    const auto in_low = static_cast<std::size_t>(__builtin_popcount(low));
    const auto in_high = static_cast<std::size_t>(__builtin_popcount(high));
    if (count + in_low + in_high >= columns) return false;
    const __m512i base = _mm512_add_epi16(places, _mm512_set1_epi16(static_cast<short>(at)));
    _mm512_storeu_si512(ends + count, _mm512_maskz_compress_epi16(low, base));
    count += in_low;
    _mm512_storeu_si512(ends + count, _mm512_maskz_compress_epi16(
                                          high, _mm512_add_epi16(base, _mm512_set1_epi16(32))));
    count += in_high;
  }
  if (count + 1 != columns) return false;
  ends[count] = static_cast<std::uint16_t>(size);

  // (2) Eight fields at a time (the last group may have fewer).
  std::size_t first = 0;
  for (; first + kLanes <= columns; first += kLanes) {
    if (!lane_group(text, ends, first, kLanes, roles, senses, actions)) return false;
  }
  return first == columns || lane_group(text, ends, first, static_cast<unsigned>(columns - first),
                                        roles, senses, actions);
}
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

}  // namespace

bool plain_rows_available() {
#if defined(CRITTER_PLAIN_ROWS)
  static const bool machine = machine_has_them();
  return machine && g_plain_rows.load(std::memory_order_relaxed);
#else
  return false;
#endif
}

bool lane_rows_available() {
#if defined(CRITTER_PLAIN_ROWS)
  static const bool machine = machine_has_lanes();
  return machine && g_lane_rows.load(std::memory_order_relaxed);
#else
  return false;
#endif
}

bool use_plain_rows(bool on) {
  return g_plain_rows.exchange(on);
}

bool use_lane_rows(bool on) {
  return g_lane_rows.exchange(on);
}

bool parse_plain_row(std::string_view text, std::size_t columns, const ColumnRole* roles,
                     double* senses, double* actions) {
#if defined(CRITTER_PLAIN_ROWS)
  return (lane_rows_available() &&
          parse_lanes(text.data(), text.size(), columns, roles, senses, actions)) ||
         parse_fields(text.data(), text.size(), columns, roles, senses, actions);
#else
  (void)text, (void)columns, (void)roles, (void)senses, (void)actions;
  return false;
#endif
}

bool parse_lane_row(std::string_view text, std::size_t columns, const ColumnRole* roles,
                    double* senses, double* actions) {
#if defined(CRITTER_PLAIN_ROWS)
  return parse_lanes(text.data(), text.size(), columns, roles, senses, actions);
#else
  (void)text, (void)columns, (void)roles, (void)senses, (void)actions;
  return false;
#endif
}

}  // namespace critter::detail
