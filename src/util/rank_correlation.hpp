// Spearman's rank correlation (internal): the report's layout measures and the formation's test
// of whether a group is a ring use the same one.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <future>
#include <limits>
#include <numeric>
#include <vector>

#include "util/radix_sort.hpp"

namespace critter::detail {

// The rank of every value from 0, ties sharing the mean of their ranks: sorted by a radix sort
// of their keys (util/radix_sort.hpp), their indices beside them. The report ranks the
// n (n - 1) / 2 distances of a layout, 2.7 million for a 48 x 48 eye, which a comparison sort
// took 0.39 s for. (Equal values, 0 and -0 too, have equal keys and get one rank, as do NaNs of
// the same bits.) An index of 32 bits where it fits, the items packed to 12 bytes, and the
// scratch freed before the ranks are made: the two rankings of a rank correlation run at once,
// and at their peak they held 40-65 MB more than the comparison sort for the eye.
template <class Index>
std::vector<double> ranks_with(const std::vector<double>& values) {
  const std::size_t n = values.size();
  struct __attribute__((packed)) Item {
    std::uint64_t key;
    Index index;
  };
  auto items = items_for_sorting<Item>(n);
  {
    auto scratch = items_for_sorting<Item>(n);
    for (std::size_t k = 0; k < n; ++k) items[k] = {order_key(values[k]), static_cast<Index>(k)};
    radix_sort_by_key(items, scratch, n);
  }
  std::vector<double> out(n);
  for (std::size_t k = 0; k < n;) {
    std::size_t end = k;
    while (end + 1 < n && items[end + 1].key == items[k].key) ++end;
    const double rank = 0.5 * static_cast<double>(k + end);
    for (std::size_t m = k; m <= end; ++m) out[items[m].index] = rank;
    k = end + 1;
  }
  return out;
}

inline std::vector<double> ranks(const std::vector<double>& values) {
  return values.size() <= std::numeric_limits<std::uint32_t>::max()
             ? ranks_with<std::uint32_t>(values)
             : ranks_with<std::size_t>(values);
}

// Spearman rank correlation of two equally long samples (average ranks for ties); 0 when either
// is constant.
inline double rank_correlation(const std::vector<double>& a, const std::vector<double>& b) {
  // Many values (a layout's distances) are ranked on two threads, a's beside b's.
  std::future<std::vector<double>> of_b;
  if (b.size() >= (std::size_t{1} << 16)) {
    of_b = std::async(std::launch::async, [&b] { return ranks(b); });
  }
  const std::vector<double> ra = ranks(a), rb = of_b.valid() ? of_b.get() : ranks(b);
  const double n = static_cast<double>(a.size());
  const double ma = std::accumulate(ra.begin(), ra.end(), 0.0) / n;
  const double mb = std::accumulate(rb.begin(), rb.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    sab += (ra[k] - ma) * (rb[k] - mb);
    saa += (ra[k] - ma) * (ra[k] - ma);
    sbb += (rb[k] - mb) * (rb[k] - mb);
  }
  return saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
}

}  // namespace critter::detail
