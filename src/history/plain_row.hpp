// The CSV reader's way through the usual row (internal): every field a plain decimal, read with
// AVX-512 where the machine has it, the fields that end in each 64 bytes found at once. Any other
// row, and any row on a machine without it, goes the general way (history_csv.cpp), which also says
// what is wrong with a row.
#pragma once

#include <cstddef>
#include <string_view>

#include "history/history_internal.hpp"

namespace critter::detail {

// Whether parse_plain_row can run here: the machine has AVX-512 (F, BW, VL, VBMI and VBMI2) and
// the way has not been switched off.
bool plain_rows_available();

// Switches the way on or off for the whole process (tests and benchmarks compare the two ways on
// the same files); returns whether it was on. It starts on.
bool use_plain_rows(bool on);

// Reads `text`, one CSV row without its line end, when it holds exactly `columns` fields and each
// is plain: at most 31 bytes, an optional '-', then digits, of which at most 19 follow the leading
// zeros, with at most one '.', which has a digit on each side, then an exponent or none ('e' or
// 'E', an optional sign and 1 to 3 digits, as in 2.5e-05). Every role must be a sense or an
// action: field c goes to *senses++ or, when roles[c] is an action, to *actions++, and an action
// must lie in [-1, 1]. The values are std::from_chars's, bit for bit. Returns false for any other
// row, after writing some of its values or none: the general way then reads it from its start.
// Call only where plain_rows_available().
bool parse_plain_row(std::string_view text, std::size_t columns, const ColumnRole* roles,
                     double* senses, double* actions);

// Whether parse_plain_row tries the lane way first: the machine has AVX-512 DQ and CD besides,
// and the way has not been switched off.
bool lane_rows_available();

// Switches the lane way on or off for the whole process; returns whether it was on. It starts on.
bool use_lane_rows(bool on);

// The lane way alone, which parse_plain_row tries first: it reads only rows whose bytes are all
// commas, digits, points and '-' (plain fields without exponents) of at most 65 535 bytes and
// 4 096 fields, eight fields at a time, to the same values; it declines any other row. Call only
// where lane_rows_available().
bool parse_lane_row(std::string_view text, std::size_t columns, const ColumnRole* roles,
                    double* senses, double* actions);

}  // namespace critter::detail
