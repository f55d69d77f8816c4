// Sorting by a 64-bit key, least significant digit first (internal): what the report's ranks and
// the threshold sweep's pairs are sorted by, millions of them for a large sensor array, where a
// comparison sort was most of the time of their stages.
#pragma once

#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace critter::detail {

// A key whose unsigned order is the order of the doubles: 0 and -0 have the same key, the
// negatives' bits are flipped and the positives' sign bit set (NaNs sort beyond the infinities).
inline std::uint64_t order_key(double value) {
  const auto bits = std::bit_cast<std::uint64_t>(value == 0.0 ? 0.0 : value);
  constexpr std::uint64_t kSign = std::uint64_t{1} << 63;
  return (bits & kSign) != 0 ? ~bits : bits | kSign;
}

// Storage for n items, left uninitialized until written (zeroing it took as long as the sort).
template <class Item>
std::unique_ptr<Item[]> items_for_sorting(std::size_t n) {
  return std::make_unique_for_overwrite<Item[]>(n);
}

// Sorts items[0, n) by their member `key`, stably: 11 bits a pass, through `scratch` (as long),
// a pass that every key shares skipped. The sorted items may end in either array; items points
// to them on return.
template <class Item>
void radix_sort_by_key(std::unique_ptr<Item[]>& items, std::unique_ptr<Item[]>& scratch,
                       std::size_t n) {
  if (n < 2) return;
  constexpr unsigned kDigitBits = 11;
  constexpr std::size_t kBuckets = std::size_t{1} << kDigitBits;
  std::vector<std::size_t> counts(kBuckets);
  for (unsigned shift = 0; shift < 64; shift += kDigitBits) {
    std::fill(counts.begin(), counts.end(), 0);
    for (std::size_t k = 0; k < n; ++k) ++counts[(items[k].key >> shift) & (kBuckets - 1)];
    if (counts[(items[0].key >> shift) & (kBuckets - 1)] == n) continue;
    std::size_t at = 0;
    for (std::size_t& c : counts) at += std::exchange(c, at);
    for (std::size_t k = 0; k < n; ++k) {
      scratch[counts[(items[k].key >> shift) & (kBuckets - 1)]++] = items[k];
    }
    items.swap(scratch);
  }
}

}  // namespace critter::detail
