// Sensory subgroups, Pierce (1991), §4.3: mcrt ("most closely related to") by thresholding the
// metric d, and the closure of those relations into equivalence classes (groups). The threshold
// sweep turns the paper's robustness claim ("a wide range of threshold values produces the same
// grouping") into a measurement: the groups at every threshold and the intervals over which they
// stay the same.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace critter {

using Groups = std::vector<std::vector<std::size_t>>;

// mcrt(i) = { j : d(i,j) < threshold } for every sensor i (i itself included, d(i,i) = 0),
// each list sorted. d is n x n, row-major.
Groups mcrt(const std::vector<double>& d, std::size_t n, double threshold);

// The closure of the mcrt relation: the connected components of "j in mcrt(i)". Each group is
// sorted and the groups are sorted by their first member.
Groups closure(const Groups& related);

// One stretch of thresholds [from, to) over which the closure stays the same.
struct SweepInterval {
  double from = 0.0;
  double to = 0.0;
  Groups groups;
  std::size_t largest = 0;  // members of the largest group
  friend bool operator==(const SweepInterval&, const SweepInterval&) = default;
};

// The closures for every threshold in [low, high), as the intervals between the thresholds at
// which they change. The closure at threshold th joins i and j when d(i,j) < th, so it changes
// just above the distances of a single-linkage merge.
std::vector<SweepInterval> threshold_sweep(const std::vector<double>& d, std::size_t n,
                                           double low = 0.0, double high = 1.5);

struct ThresholdChoice {
  double threshold = 0.0;
  std::size_t interval = 0;  // index into the sweep: the interval that holds the threshold
  std::string reason;
};

// The automatic threshold: the middle of the widest stable interval (width measured as
// log(to / from), since distances are ratios) whose largest group has at least min_group
// members. A stable interval is a run of consecutive intervals of the sweep over which the
// groups of at least min_group members stay the same: merges among smaller groups (a smell with
// a position) do not end it. The interval of one group of all sensors has no end; it is
// measured up to `diameter`, the largest distance between two sensors. So a set of sensors that
// chain together at distances far below its diameter (a retina, a laser fan: every sensor is
// close to its neighbours, far from the other end) is one group, while sensors of several
// modalities, whose last merge comes near the largest distance (the critter: 1.05 against
// 1.44), are not. When no group can reach min_group, the widest interval of the sweep, every
// merge ending one, which gives no sensorium. The reason says which.
ThresholdChoice choose_threshold(const std::vector<SweepInterval>& sweep, std::size_t n,
                                 std::size_t min_group, double diameter);

}  // namespace critter
