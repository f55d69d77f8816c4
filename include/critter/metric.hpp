// The intersensor distance metrics of Pierce (1991), §4.2, from the pass 1 statistics.
//
//   d1(i,j) = k1 sum_t |h(t,i) - h(t,j)|                 sensors alike moment by moment
//   d2(i,j) = k2 sum_x |D_i{h}(x) - D_j{h}(x)|           alike value distributions
//   d3(i,j) = k3 sum_x |D_i{dt h}(x) - D_j{dt h}(x)|     alike distributions of change
//   d       = sqrt(d1^2 + d2^2 + d3^2)
//
// Each k normalizes its metric so that the largest value over all pairs is 1 (the paper's
// scaling, histogram_scale "relative"), so the scale of every metric depends on which other
// sensors exist: when all sensors have the same distributions (a retina, a laser), the largest
// d2 and d3 are sampling noise scaled up to 1. histogram_scale "absolute" instead takes
// k2 = k3 = 1/2 on distributions divided by their totals: total-variation distances, 0 for equal
// and 1 for disjoint distributions, whatever the other sensors. It is not the default, because
// on the tank it joins the smell to the sonar ring (at 20 000 steps, seed 1: smell's d to its
// nearest sonar is 0.50 absolute, 0.55 relative, against 0.34 within the ring; d3 is scaled by
// 1.34 under "relative"), while the one-group rule of choose_threshold already keeps a
// retina's noise from splitting it. Degenerate cases: a metric whose every pair
// is 0 (identical sensors, or a single sensor) stays 0 rather than dividing by 0; a constant
// sensor is an ordinary sensor whose distributions have one occupied bin.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "critter/options.hpp"
#include "critter/sense_statistics.hpp"

namespace critter {

struct SensorDistances {
  std::size_t n = 0;
  // n x n, row-major, symmetric, zero on the diagonal, each in [0, 1] (d in [0, sqrt 3]).
  std::vector<double> d1, d2, d3, d;
  friend bool operator==(const SensorDistances&, const SensorDistances&) = default;

  double operator()(const std::vector<double>& m, std::size_t i, std::size_t j) const {
    return m[i * n + j];
  }
};

// How d2 and d3 are scaled: relative (the paper's: the largest pair is 1) or absolute (total
// variation).
enum class HistogramScale { absolute, relative };
template <>
inline constexpr std::array<std::string_view, 2> enum_names<HistogramScale> = {"absolute",
                                                                               "relative"};

struct MetricOptions {
  HistogramScale histogram_scale = HistogramScale::relative;
  friend bool operator==(const MetricOptions&, const MetricOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, MetricOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"histogram_scale",
                    "d2 and d3: relative (the paper's: largest pair 1) or absolute (total "
                    "variation)"},
        o.histogram_scale);
}

// The metrics of every pair of sensors. `live` (one flag per sensor, or empty for all) says which
// sensors count: the scale of each metric is set by the live pairs alone, so that a sensor that
// never changes cannot compress the distances of the others, and every entry with a sensor that
// is not live is capped at 1. Throws InputError when live has a size other than 0 or n. With
// missing readings (SenseStatistics::pair_counts), d1 compares each pair's mean |difference| over
// the steps at which both were present, and d2 and d3 compare distributions (counts over their
// totals). The histogram distances are computed on `threads` threads (0: all cores), the same
// bits for any count.
SensorDistances sensor_distances(const SenseStatistics& statistics,
                                 const MetricOptions& options = {},
                                 const std::vector<bool>& live = {}, std::size_t threads = 1);

// Scales a non-negative matrix so that its largest entry is 1; an all-zero matrix stays zero.
void normalize_to_unit_max(std::vector<double>& matrix);

}  // namespace critter
