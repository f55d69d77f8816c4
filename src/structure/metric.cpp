#include "critter/metric.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "critter/error.hpp"

namespace critter {
namespace {

// sum_x |p(x) - q(x)| for every pair of the histograms that `histogram(c)` returns, each
// divided by its total when `probabilities`.
template <typename Histogram>
std::vector<double> histogram_distances(std::size_t n, Histogram histogram, bool probabilities) {
  // Every histogram once, as doubles.
  std::vector<std::vector<double>> h(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto counts = histogram(i);
    h[i].assign(counts.begin(), counts.end());
    double total = 0.0;
    for (double v : h[i]) total += v;
    if (probabilities && total > 0.0) {
      for (double& v : h[i]) v /= total;
    }
  }
  std::vector<double> out(n * n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      double sum = 0.0;
      for (std::size_t x = 0; x < h[i].size(); ++x) sum += std::abs(h[i][x] - h[j][x]);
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

SensorDistances sensor_distances(const SenseStatistics& statistics, const MetricOptions& options) {
  const bool relative = options.histogram_scale == HistogramScale::relative;
  SensorDistances out;
  const std::size_t n = statistics.sense_count();
  out.n = n;
  out.d1 = statistics.pair_sums();
  for (std::size_t i = 0; i < n; ++i) out.d1[i * n + i] = 0.0;
  out.d2 = histogram_distances(
      n, [&](std::size_t c) { return statistics.value_histogram(c); }, !relative);
  out.d3 = histogram_distances(
      n, [&](std::size_t c) { return statistics.delta_histogram(c); }, !relative);
  normalize_to_unit_max(out.d1);
  if (relative) {
    normalize_to_unit_max(out.d2);
    normalize_to_unit_max(out.d3);
  } else {
    for (double& v : out.d2) v *= 0.5;
    for (double& v : out.d3) v *= 0.5;
  }
  out.d.resize(n * n);
  for (std::size_t k = 0; k < n * n; ++k) {
    out.d[k] = std::sqrt(out.d1[k] * out.d1[k] + out.d2[k] * out.d2[k] + out.d3[k] * out.d3[k]);
  }
  return out;
}

}  // namespace critter
