// Spearman's rank correlation (internal): the report's layout measures and the formation's test
// of whether a group is a ring use the same one.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <future>
#include <numeric>
#include <utility>
#include <vector>

namespace critter::detail {

// The rank of every value from 0, ties sharing the mean of their ranks. The values are sorted
// with their indices beside them, not the indices by the values they point to: the report ranks
// the n (n - 1) / 2 distances of a layout, 2.7 million for a 48 x 48 eye, and looking each value
// up missed the cache at every comparison. (Equal values get one rank whatever their order.)
inline std::vector<double> ranks(const std::vector<double>& values) {
  std::vector<std::pair<double, std::size_t>> sorted(values.size());
  for (std::size_t k = 0; k < values.size(); ++k) sorted[k] = {values[k], k};
  std::sort(sorted.begin(), sorted.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<double> out(values.size());
  for (std::size_t k = 0; k < sorted.size();) {
    std::size_t end = k;
    while (end + 1 < sorted.size() && sorted[end + 1].first == sorted[k].first) ++end;
    const double rank = 0.5 * static_cast<double>(k + end);
    for (std::size_t m = k; m <= end; ++m) out[sorted[m].second] = rank;
    k = end + 1;
  }
  return out;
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
