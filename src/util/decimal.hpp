// Decimal text to double, fast (internal). parse_double is a drop-in for std::from_chars(first,
// last, value) with chars_format::general: the same value bit for bit (correctly rounded), the
// same end pointer and the same error for every input. It decides the common cases itself
// (Clinger's exact fast path, then the Eisel-Lemire algorithm with a 128-bit table of powers of
// five) and hands the rest (more than 19 significant digits, results that are subnormal or out of
// range, inf, nan, a dangling exponent, anything malformed) to std::from_chars.
#pragma once

#include <charconv>
#include <cstddef>

namespace critter::detail {

std::from_chars_result parse_double(const char* first, const char* last, double& value) noexcept;

// The bytes parse_double_padded may read past last.
inline constexpr std::size_t kDecimalPadding = 32;

// parse_double for text followed by kDecimalPadding readable bytes: it reads whole words, also
// past last, and never lets a byte past last count. Faster, and the same results.
std::from_chars_result parse_double_padded(const char* first, const char* last,
                                           double& value) noexcept;

}  // namespace critter::detail
