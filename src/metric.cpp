#include "critter/metric.hpp"

#include <algorithm>
#include <cmath>

namespace critter {
namespace {

// sum_x |p(x) - q(x)| for every pair of the histograms that `histogram(c)` returns.
template <typename Histogram>
std::vector<double> histogram_distances(std::size_t n, Histogram histogram) {
  std::vector<double> out(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto p = histogram(i);
    for (std::size_t j = i + 1; j < n; ++j) {
      const auto q = histogram(j);
      double sum = 0.0;
      for (std::size_t x = 0; x < p.size(); ++x) {
        sum += std::abs(static_cast<double>(p[x]) - static_cast<double>(q[x]));
      }
      out[i * n + j] = out[j * n + i] = sum;
    }
  }
  return out;
}

}  // namespace

void normalize_to_unit_max(std::vector<double>& matrix) {
  const double largest = matrix.empty() ? 0.0 : *std::max_element(matrix.begin(), matrix.end());
  if (largest > 0.0) {
    for (double& v : matrix) v /= largest;
  }
}

SensorDistances sensor_distances(const SenseStatistics& statistics) {
  SensorDistances out;
  const std::size_t n = statistics.sense_count();
  out.n = n;
  out.d1 = statistics.pair_sums();
  for (std::size_t i = 0; i < n; ++i) out.d1[i * n + i] = 0.0;
  out.d2 = histogram_distances(n, [&](std::size_t c) { return statistics.value_histogram(c); });
  out.d3 = histogram_distances(n, [&](std::size_t c) { return statistics.delta_histogram(c); });
  normalize_to_unit_max(out.d1);
  normalize_to_unit_max(out.d2);
  normalize_to_unit_max(out.d3);
  out.d.resize(n * n);
  for (std::size_t k = 0; k < n * n; ++k) {
    out.d[k] = std::sqrt(out.d1[k] * out.d1[k] + out.d2[k] * out.d2[k] + out.d3[k] * out.d3[k]);
  }
  return out;
}

}  // namespace critter
