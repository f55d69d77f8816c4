// Decimal text to double, fast (internal). parse_double is a drop-in for std::from_chars(first,
// last, value) with chars_format::general: the same value bit for bit (correctly rounded), the
// same end pointer and the same error for every input. It decides the common cases itself
// (Clinger's exact fast path, then the Eisel-Lemire algorithm with a 128-bit table of powers of
// five) and hands the rest (more than 19 significant digits, results that are subnormal or out of
// range, inf, nan, a dangling exponent, anything malformed) to std::from_chars.
#pragma once

#include <charconv>

namespace critter::detail {

std::from_chars_result parse_double(const char* first, const char* last, double& value) noexcept;

}  // namespace critter::detail
