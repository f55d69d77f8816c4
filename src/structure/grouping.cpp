#include "critter/grouping.hpp"
#include "util/math.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <optional>

#include "critter/error.hpp"
#include "util/radix_sort.hpp"

namespace critter {
namespace {

// Union-find over n elements, with path halving.
class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) {
    std::iota(parent_.begin(), parent_.end(), std::size_t{0});
  }
  std::size_t find(std::size_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  // Joins the sets of a and b; false when they were one already.
  bool join(std::size_t a, std::size_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return false;
    parent_[std::max(a, b)] = std::min(a, b);
    return true;
  }
  // The sets, each in increasing order, by increasing first member (a set's root is its least
  // member, since join makes the lesser root the parent).
  Groups groups() {
    const std::size_t n = parent_.size();
    roots_.resize(n);
    slot_.assign(n, 0);
    std::size_t count = 0;
    for (std::size_t x = 0; x < n; ++x) {
      roots_[x] = find(x);
      if (roots_[x] == x) slot_[x] = count++;
    }
    sizes_.assign(count, 0);
    for (std::size_t x = 0; x < n; ++x) ++sizes_[slot_[roots_[x]]];
    Groups out(count);
    for (std::size_t k = 0; k < count; ++k) out[k].reserve(sizes_[k]);
    for (std::size_t x = 0; x < n; ++x) out[slot_[roots_[x]]].push_back(x);
    return out;
  }

 private:
  std::vector<std::size_t> parent_;
  std::vector<std::size_t> roots_, slot_, sizes_;  // scratch of groups()
};

std::size_t largest_group(const Groups& groups) {
  std::size_t largest = 0;
  for (const auto& g : groups) largest = std::max(largest, g.size());
  return largest;
}

}  // namespace

Groups mcrt(const std::vector<double>& d, std::size_t n, double threshold) {
  Groups out(n);
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      if (i == j || d[i * n + j] < threshold) out[i].push_back(j);
    }
  }
  return out;
}

Groups closure(const Groups& related) {
  DisjointSets sets(related.size());
  for (std::size_t i = 0; i < related.size(); ++i) {
    for (std::size_t j : related[i]) sets.join(i, j);
  }
  return sets.groups();
}

std::vector<SweepInterval> threshold_sweep(const std::vector<double>& d, std::size_t n, double low,
                                           double high) {
  // The pairs by distance, then i, then j: made in the order of (i, j) and sorted stably by the
  // distance's key (util/radix_sort.hpp; 2.7 million pairs for a 48 x 48 eye).
  // (24 bytes each, two arrays of them: 127 MB for the eye's pairs while they are sorted. A
  // sensor's index fits in 32 bits: d holds n^2 values.)
  struct Pair {
    std::uint64_t key;
    double distance;
    std::uint32_t i, j;
  };
  const std::size_t count = n > 1 ? n * (n - 1) / 2 : 0;
  auto pairs = detail::items_for_sorting<Pair>(count);
  {
    std::size_t at = 0;
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        pairs[at++] = {detail::order_key(d[i * n + j]), d[i * n + j], static_cast<std::uint32_t>(i),
                       static_cast<std::uint32_t>(j)};
      }
    }
    auto scratch = detail::items_for_sorting<Pair>(count);
    detail::radix_sort_by_key(pairs, scratch, count);
  }
  DisjointSets sets(n);
  std::size_t k = 0;
  const auto join_below = [&](double limit, bool inclusive) {
    while (k < count && (pairs[k].distance < limit || (inclusive && pairs[k].distance == limit))) {
      sets.join(pairs[k].i, pairs[k].j);
      ++k;
    }
  };
  // At threshold th the closure joins every pair with d < th.
  join_below(low, false);
  std::vector<SweepInterval> sweep;
  double from = low;
  for (;;) {
    // The next distance at which a pair joins two different groups ends the interval.
    while (k < count && pairs[k].distance < high &&
           sets.find(pairs[k].i) == sets.find(pairs[k].j)) {
      ++k;
    }
    const double to = k < count && pairs[k].distance < high ? pairs[k].distance : high;
    if (to > from) {
      SweepInterval interval{from, to, sets.groups(), 0};
      interval.largest = largest_group(interval.groups);
      sweep.push_back(std::move(interval));
    }
    if (to >= high) break;
    // Above `to`, every pair at that distance is joined.
    join_below(to, true);
    from = to;
  }
  return sweep;
}

ThresholdChoice choose_threshold(const std::vector<SweepInterval>& sweep, std::size_t n,
                                 std::size_t min_group, double diameter) {
  if (sweep.empty()) throw InputError("--threshold auto: the threshold sweep is empty");
  // Widths are measured on a log scale, log(to / from): distances are ratios, and an interval
  // from 0.35 to 0.65 holds together as much as one from 0.9 to 1.7. An interval from 0 is
  // infinitely wide; it holds only single sensors, which min_group leaves out. The one group of
  // all sensors never ends; it counts up to the diameter, the largest distance of all.
  const auto everything = [&](const SweepInterval& s) { return s.largest == n && n > 1; };
  // Stable: the groups of at least `smallest` members stay as they are. Merges among smaller
  // groups (a smell and a position) do not end a stable interval, so consecutive intervals of
  // the sweep with the same large groups are one; with smallest 0, every merge ends one.
  struct Run {
    std::size_t first = 0, last = 0;  // sweep intervals [first, last]
    double from = 0.0, to = 0.0;
  };
  const auto large_groups = [](const SweepInterval& s, std::size_t smallest) {
    Groups large;
    for (const auto& g : s.groups) {
      if (g.size() >= smallest) large.push_back(g);
    }
    return large;
  };
  const auto runs_of = [&](std::size_t smallest) {
    std::vector<Run> runs;
    Groups before;
    for (std::size_t k = 0; k < sweep.size(); ++k) {
      Groups large = large_groups(sweep[k], std::max<std::size_t>(smallest, 1));
      if (smallest > 0 && !runs.empty() && large == before) {
        runs.back().last = k;
        runs.back().to = sweep[k].to;
      } else {
        runs.push_back({k, k, sweep[k].from, sweep[k].to});
      }
      before = std::move(large);
    }
    return runs;
  };
  const auto run_width = [&](const Run& r) {
    if (r.from <= 0.0) return std::numeric_limits<double>::infinity();
    if (everything(sweep[r.last])) return diameter > r.from ? math::log(diameter / r.from) : 0.0;
    return math::log(r.to / r.from);
  };
  // The widest stable interval whose largest group has at least `smallest` members.
  const auto pick = [&](std::size_t smallest) {
    const std::vector<Run> runs = runs_of(smallest);
    std::optional<Run> best;
    for (const Run& r : runs) {
      if (sweep[r.last].largest < smallest) continue;
      if (!best || run_width(r) > run_width(*best)) best = r;
    }
    return best;
  };
  std::string why;
  std::optional<Run> best = pick(min_group);
  if (best) {
    why = fmt::format("the widest stable interval whose largest group has at least {} members",
                      min_group);
    if (everything(sweep[best->last])) {
      why += fmt::format(
          ": one group of all sensors, from the last merge up to the largest distance, {:.4f}",
          diameter);
    }
  } else {
    best = pick(0);
    why = fmt::format(
        "no threshold gives a group of min_group = {} members, so no sensorium; "
        "the widest stable interval",
        min_group);
  }
  // The one group of all sensors ends at the diameter when that lies inside the sweep.
  const SweepInterval& end = sweep[best->last];
  const double to =
      everything(end) && diameter > end.from && diameter < end.to ? diameter : best->to;
  ThresholdChoice choice;
  choice.threshold = 0.5 * (best->from + to);
  // The sweep interval that holds the threshold, whose groups are the ones chosen.
  choice.interval = best->first;
  while (choice.interval < best->last && sweep[choice.interval].to <= choice.threshold) {
    ++choice.interval;
  }
  const auto& s = sweep[choice.interval];
  choice.reason = fmt::format("middle of [{:.4f}, {:.4f}), {} ({} groups, the largest of {})",
                              best->from, to, why, s.groups.size(), s.largest);
  return choice;
}

}  // namespace critter
