#include "critter/metric.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include "critter/error.hpp"
#include "util/threads.hpp"

namespace critter {
namespace {

// sum_x |p(x) - q(x)| for every pair of the histograms that `histogram(c)` returns, each
// divided by its total when `probabilities` (or when the totals differ, as they do when some
// readings are missing: then a count would also compare how often each sensor was present).
template <typename Histogram>
std::vector<double> histogram_distances(std::size_t n, Histogram histogram, bool probabilities,
                                        std::size_t threads) {
  // Every histogram once, as doubles.
  std::vector<std::vector<double>> h(n);
  std::vector<double> totals(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const auto counts = histogram(i);
    h[i].assign(counts.begin(), counts.end());
    for (double v : h[i]) totals[i] += v;
  }
  const bool differ =
      std::adjacent_find(totals.begin(), totals.end(), std::not_equal_to<>()) != totals.end();
  for (std::size_t i = 0; i < n; ++i) {
    if ((probabilities || differ) && totals[i] > 0.0) {
      for (double& v : h[i]) v /= totals[i];
    }
  }
  std::vector<double> out(n * n, 0.0);
  // Rows dealt out in turn (row i has n - i - 1 pairs), each pair summed alone.
  const std::size_t parts = detail::parts_for(threads, n);
  detail::run_on_threads(parts, [&](std::size_t part) {
    for (std::size_t i = part; i < n; i += parts) {
      for (std::size_t j = i + 1; j < n; ++j) {
        double sum = 0.0;
        for (std::size_t x = 0; x < h[i].size(); ++x) sum += std::abs(h[i][x] - h[j][x]);
        out[i * n + j] = out[j * n + i] = sum;
      }
    }
  });
  return out;
}

// Scales an n x n matrix so that its largest entry between two live sensors is 1 (all sensors
// when live is empty); entries with a sensor that is not live are capped at 1.
void normalize_among(std::vector<double>& matrix, std::size_t n, const std::vector<bool>& live) {
  if (live.empty()) {
    normalize_to_unit_max(matrix);
    return;
  }
  double largest = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (live[i] && live[j]) largest = std::max(largest, matrix[i * n + j]);
    }
  }
  if (!(largest > 0.0)) largest = 1.0;
  for (double& v : matrix) v = std::min(1.0, v / largest);
}

}  // namespace

void normalize_to_unit_max(std::vector<double>& matrix) {
  const double largest = matrix.empty() ? 0.0 : *std::max_element(matrix.begin(), matrix.end());
  if (largest > 0.0) {
    for (double& v : matrix) v /= largest;
  }
}

SensorDistances sensor_distances(const SenseStatistics& statistics, const MetricOptions& options,
                                 const std::vector<bool>& live, std::size_t threads) {
  threads = detail::thread_count(threads);
  const bool relative = options.histogram_scale == HistogramScale::relative;
  SensorDistances out;
  const std::size_t n = statistics.sense_count();
  out.n = n;
  if (!live.empty() && live.size() != n) {
    throw InputError(fmt::format("{} live flags for {} senses", live.size(), n));
  }
  out.d1 = statistics.pair_sums();
  // With missing readings, a pair's sum covers only the steps at which both were present: its
  // mean over them is what compares. A pair never present together is as far apart as any.
  const std::vector<double> counts = statistics.pair_counts();
  if (!counts.empty()) {
    double largest = 0.0;
    for (std::size_t k = 0; k < n * n; ++k) {
      out.d1[k] = counts[k] > 0.0 ? out.d1[k] / counts[k] : -1.0;
      largest = std::max(largest, out.d1[k]);
    }
    for (double& v : out.d1) v = v < 0.0 ? largest : v;
  }
  for (std::size_t i = 0; i < n; ++i) out.d1[i * n + i] = 0.0;
  out.d2 = histogram_distances(
      n, [&](std::size_t c) { return statistics.value_histogram(c); }, !relative, threads);
  out.d3 = histogram_distances(
      n, [&](std::size_t c) { return statistics.delta_histogram(c); }, !relative, threads);
  normalize_among(out.d1, n, live);
  if (relative) {
    normalize_among(out.d2, n, live);
    normalize_among(out.d3, n, live);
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
