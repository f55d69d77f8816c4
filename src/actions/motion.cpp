#include "critter/motion.hpp"
#include "util/math.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "actions/motion_lanes.hpp"
#include "critter/error.hpp"
#include "critter/sense_statistics.hpp"
#include "util/cpu.hpp"

namespace critter {

namespace {

// Links from unit i to `to` (distance, unit), weighted by 1 / distance and normalized.
template <class Link>
std::vector<Link> links_to(const std::vector<Point>& p, std::size_t i,
                           const std::vector<std::pair<double, std::size_t>>& to) {
  std::vector<Link> links;
  double total = 0.0;
  for (const auto& [distance, j] : to) {
    const double dx = p[j][0] - p[i][0], dy = p[j][1] - p[i][1];
    links.push_back({j, 1.0 / distance, 1.0 / distance, dx / distance, dy / distance});
    total += 1.0 / distance;
  }
  for (Link& link : links) link.weight /= total;
  return links;
}

// The helpers below return vectors, and are always inlined into functions of one instruction
// set: no call returns a vector, so GCC's warning on the ABI of vector results does not apply.
// (To the end of the file: the templates are instantiated there.)
#pragma GCC diagnostic ignored "-Wpsabi"

// Vectors of W doubles, the lanes of the block kernel.
template <std::size_t W>
struct Lanes {
  // typedef, not using: GCC drops the attribute from a dependent alias declaration.
  typedef double V __attribute__((vector_size(8 * W)));
};

template <std::size_t W>
__attribute__((always_inline)) inline typename Lanes<W>::V load(const double* p) {
  typename Lanes<W>::V v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}

template <class V>
__attribute__((always_inline)) inline void store(double* p, const V& v) {
  __builtin_memcpy(p, &v, sizeof v);
}

// Transitions of one block: a multiple of every lane count, so no block has a tail.
constexpr std::size_t kBlockLanes = 8;

// One level's fields of `lanes` transitions, W at a time: unit i's readings are
// src[i * stride + t] for t = 0..lanes, its x and y go to rows 2i and 2i + 1 of out (written
// when `first`, else added to). The same operations in the same order as add_field, on lanes.
// Returns the sum of every change times 0, NaN where some change is not finite.
template <std::size_t W, class Link>
__attribute__((always_inline)) inline typename Lanes<W>::V level_fields(
    const std::vector<std::vector<Link>>& links, bool average, double gain, const double* src,
    std::size_t stride, std::size_t lanes, double* out, std::size_t out_stride, bool first) {
  using V = typename Lanes<W>::V;
  V bad = {};
  for (std::size_t i = 0; i < links.size(); ++i) {
    const double* own = src + i * stride;
    double* x = out + 2 * i * out_stride;
    double* y = x + out_stride;
    for (std::size_t t = 0; t < lanes; t += W) {
      const V before = load<W>(own + t), now = load<W>(own + t + 1);
      const V et = now - before;
      bad += et * 0.0;
      V vx = {}, vy = {};
      for (const Link& link : links[i]) {
        const double* other = src + link.to * stride;
        V difference = load<W>(other + t + 1) - now;
        if (average) difference = 0.5 * (difference + load<W>(other + t) - before);
        const V v = -et * difference * link.inverse_distance * link.weight * gain;
        vx += v * link.ux;
        vy += v * link.uy;
      }
      // field() starts from zeros: 0 + vx, as there.
      store(x + t, (first ? V{} : load<W>(x + t)) + vx);
      store(y + t, (first ? V{} : load<W>(y + t)) + vy);
    }
  }
  return bad;
}

// All levels' fields of a block (see MotionDetectors::fields), W lanes at a time; false when
// some change or value is not finite.
template <std::size_t W, class Link, class Level>
__attribute__((always_inline)) inline bool block_fields(const std::vector<std::vector<Link>>& links,
                                                        const std::vector<Level>& coarse,
                                                        bool average, std::size_t lanes,
                                                        std::size_t stride, const double* columns,
                                                        double* blurred, double* out,
                                                        std::size_t out_stride) {
  using V = typename Lanes<W>::V;
  V bad = level_fields<W>(links, average, 1.0, columns, stride, lanes, out, out_stride, true);
  const std::size_t n = links.size();
  for (const Level& level : coarse) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto& members = level.blur[i];
      const auto count = static_cast<double>(members.size());
      // Readings t = 0..lanes: the last vector starts at lanes.
      for (std::size_t t = 0; t <= lanes; t += W) {
        V sum = {};
        for (std::size_t j : members) sum += load<W>(columns + j * stride + t);
        store(blurred + i * stride + t, sum / count);
      }
    }
    bad += level_fields<W>(level.links, average, level.gain, blurred, stride, lanes, out,
                           out_stride, false);
  }
  // Each transition's squared norm, summed in field()'s order, in the row after the values: not
  // finite when some value is not (or is too large to square).
  double* norms = out + 2 * n * out_stride;
  for (std::size_t t = 0; t < lanes; t += W) {
    V norm = {};
    for (std::size_t k = 0; k < 2 * n; ++k) {
      const V v = load<W>(out + k * out_stride + t);
      norm += v * v;
    }
    store(norms + t, norm);
    bad += norm * 0.0;
  }
  for (std::size_t w = 0; w < W; ++w) {
    if (std::isnan(bad[w])) return false;
  }
  return true;
}

// Each instruction set's kernel, chosen at run time (as in pair_sums.cpp).
template <class Link, class Level>
__attribute__((target("avx512f"))) bool block_fields_avx512(
    const std::vector<std::vector<Link>>& links, const std::vector<Level>& coarse, bool average,
    std::size_t lanes, std::size_t stride, const double* columns, double* blurred, double* out,
    std::size_t out_stride) {
  return block_fields<8>(links, coarse, average, lanes, stride, columns, blurred, out, out_stride);
}

template <class Link, class Level>
__attribute__((target("avx2"))) bool block_fields_avx2(const std::vector<std::vector<Link>>& links,
                                                       const std::vector<Level>& coarse,
                                                       bool average, std::size_t lanes,
                                                       std::size_t stride, const double* columns,
                                                       double* blurred, double* out,
                                                       std::size_t out_stride) {
  return block_fields<4>(links, coarse, average, lanes, stride, columns, blurred, out, out_stride);
}

template <class Link, class Level>
bool block_fields_portable(const std::vector<std::vector<Link>>& links,
                           const std::vector<Level>& coarse, bool average, std::size_t lanes,
                           std::size_t stride, const double* columns, double* blurred, double* out,
                           std::size_t out_stride) {
  return block_fields<2>(links, coarse, average, lanes, stride, columns, blurred, out, out_stride);
}

std::size_t widest_motion_lanes() {
  return detail::cpu_features().avx512f ? 8 : detail::cpu_features().avx2 ? 4 : 2;
}

std::atomic<std::size_t> chosen_lanes{widest_motion_lanes()};

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

}  // namespace

MotionDetectors::MotionDetectors(const Formation& formation, const MotionOptions& options,
                                 std::size_t levels)
    : sensors_(formation.sensors) {
  if (!(options.radius > 0.0)) {
    throw InputError(fmt::format("motion radius must be positive, got {}", options.radius));
  }
  average_ = options.spatial_gradient == SpatialGradient::average;
  const auto& p = formation.positions;
  links_.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    // The units within the radius, nearest first (ties by index), at most max_neighbours.
    std::vector<std::pair<double, std::size_t>> near;
    for (std::size_t j = 0; j < p.size(); ++j) {
      const double distance = math::hypot(p[j][0] - p[i][0], p[j][1] - p[i][1]);
      if (j != i && distance < options.radius && distance > 0.0) near.emplace_back(distance, j);
    }
    std::sort(near.begin(), near.end());
    if (options.max_neighbours > 0 && near.size() > options.max_neighbours) {
      near.resize(options.max_neighbours);
    }
    links_[i] = links_to<Link>(p, i, near);
    isolated_ += links_[i].empty() ? 1 : 0;
  }
  if (levels == 0) levels = std::max<std::size_t>(options.levels, 1);
  if (levels > kMaxLevels) {
    throw InputError(fmt::format("motion levels must be at most {}, got {}", kMaxLevels, levels));
  }
  if (levels > 1) build_coarse(p, options.max_neighbours, levels);
}

void MotionDetectors::build_coarse(const std::vector<Point>& p, std::size_t max_neighbours,
                                   std::size_t levels) {
  // The spacing: the median distance from a unit to its nearest neighbour.
  std::vector<double> nearest;
  for (std::size_t i = 0; i < p.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < p.size(); ++j) {
      const double distance = math::hypot(p[j][0] - p[i][0], p[j][1] - p[i][1]);
      if (j != i && distance > 0.0) best = std::min(best, distance);
    }
    if (std::isfinite(best)) nearest.push_back(best);
  }
  if (nearest.empty()) return;
  const double spacing = median_of(nearest);
  const std::size_t most = max_neighbours > 0 ? max_neighbours : 8;
  for (std::size_t k = 1; k < levels; ++k) {
    const double scale = spacing * static_cast<double>(std::size_t{1} << k);
    Level level;
    // Blurring a step edge over s spacings divides its gradient by s, and so the response of
    // -E_t E_x to it; weighting level k by its scale gives every level the same say.
    level.gain = static_cast<double>(std::size_t{1} << k);
    level.blur.resize(p.size());
    level.links.resize(p.size());
    for (std::size_t i = 0; i < p.size(); ++i) {
      std::vector<std::pair<double, std::size_t>> inside, ring;
      for (std::size_t j = 0; j < p.size(); ++j) {
        const double distance = math::hypot(p[j][0] - p[i][0], p[j][1] - p[i][1]);
        if (distance < 0.5 * scale) inside.emplace_back(distance, j);
        if (distance >= scale && distance < 2.0 * scale) ring.emplace_back(distance, j);
      }
      std::sort(inside.begin(), inside.end());
      if (inside.size() > kMaxBlur) inside.resize(kMaxBlur);
      for (const auto& member : inside) level.blur[i].push_back(member.second);
      std::sort(ring.begin(), ring.end());
      if (ring.size() > most) ring.resize(most);
      level.links[i] = links_to<Link>(p, i, ring);
    }
    coarse_.push_back(std::move(level));
  }
}

void MotionDetectors::add_field(const std::vector<std::vector<Link>>& links, bool average,
                                std::span<const double> previous, std::span<const double> current,
                                std::span<double> field, double gain) {
  for (std::size_t i = 0; i < links.size(); ++i) {
    const double et = current[i] - previous[i];
    double vx = 0.0, vy = 0.0;
    bool seen = links[i].empty();
    for (const Link& link : links[i]) {
      double difference = current[link.to] - current[i];
      if (average) difference = 0.5 * (difference + previous[link.to] - previous[i]);
      const double v = -et * difference * link.inverse_distance * link.weight * gain;
      // A link with a missing reading at either end, at either frame, sees nothing.
      if (std::isnan(v)) continue;
      seen = true;
      vx += v * link.ux;
      vy += v * link.uy;
    }
    if (seen && !std::isnan(et)) {
      field[2 * i] += vx;
      field[2 * i + 1] += vy;
    } else {
      field[2 * i] = field[2 * i + 1] = std::numeric_limits<double>::quiet_NaN();
    }
  }
}

void MotionDetectors::field(std::span<const double> previous, std::span<const double> current,
                            std::span<double> field) const {
  // The sensorium's own values, then each coarser level's blurred ones.
  thread_local std::vector<double> before, now, blurred_before, blurred_now;
  const std::size_t n = sensors_.size();
  before.resize(n);
  now.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    before[i] = previous[sensors_[i]];
    now[i] = current[sensors_[i]];
  }
  std::fill(field.begin(), field.begin() + static_cast<long>(2 * n), 0.0);
  add_field(links_, average_, before, now, field);
  blurred_before.resize(n);
  blurred_now.resize(n);
  for (const Level& level : coarse_) {
    for (std::size_t i = 0; i < n; ++i) {
      // The mean of the members' readings; a missing one makes the blurred value missing.
      double b = 0.0, c = 0.0;
      for (std::size_t j : level.blur[i]) {
        b += before[j];
        c += now[j];
      }
      const double members = static_cast<double>(level.blur[i].size());
      blurred_before[i] = b / members;
      blurred_now[i] = c / members;
    }
    add_field(level.links, average_, blurred_before, blurred_now, field, level.gain);
  }
}

bool MotionDetectors::fields(std::span<const double> previous, std::span<const double> rows,
                             std::size_t sense_count, std::size_t steps, Fields& out) const {
  const std::size_t n = sensors_.size();
  const std::size_t lanes = (steps + kBlockLanes - 1) / kBlockLanes * kBlockLanes;
  // Readings 0..lanes of each unit, and room for the last vector of a blur to start at lanes.
  const std::size_t stride = lanes + kBlockLanes;
  out.steps = steps;
  // Rows a few lanes longer than the block: rows 2 KB apart would share a handful of cache sets.
  out.stride = lanes + kBlockLanes;
  out.values.resize((2 * n + 1) * out.stride);
  out.columns.resize(n * stride);
  if (!coarse_.empty()) out.blurred.resize(n * stride);
  if (steps == 0) return true;
  for (std::size_t i = 0; i < n; ++i) out.columns[i * stride] = previous[sensors_[i]];
  for (std::size_t t = 0; t < steps; ++t) {
    const double* row = rows.data() + t * sense_count;
    for (std::size_t i = 0; i < n; ++i) out.columns[i * stride + t + 1] = row[sensors_[i]];
  }
  // Past the last step the readings stay as they were: still, finite when the last are.
  for (std::size_t i = 0; i < n; ++i) {
    double* column = out.columns.data() + i * stride;
    std::fill(column + steps + 1, column + stride, column[steps]);
  }
  const std::size_t width = chosen_lanes.load(std::memory_order_relaxed);
  const auto kernel = width == 8   ? block_fields_avx512<Link, Level>
                      : width == 4 ? block_fields_avx2<Link, Level>
                                   : block_fields_portable<Link, Level>;
  return kernel(links_, coarse_, average_, lanes, stride, out.columns.data(), out.blurred.data(),
                out.values.data(), out.stride);
}

std::vector<double> MotionDetectors::response(std::span<const double> flow) const {
  std::vector<double> out(2 * links_.size(), 0.0);
  const auto add = [&](const std::vector<std::vector<Link>>& links) {
    for (std::size_t i = 0; i < links.size(); ++i) {
      for (const Link& link : links[i]) {
        const double along = flow[2 * i] * link.ux + flow[2 * i + 1] * link.uy;
        out[2 * i] += link.weight * along * link.ux;
        out[2 * i + 1] += link.weight * along * link.uy;
      }
    }
  };
  add(links_);
  for (const Level& level : coarse_) add(level.links);
  return out;
}

std::size_t motion_levels(const Formation& formation, const SenseStatistics& statistics) {
  const auto& p = formation.positions;
  const std::size_t n = p.size(), ns = statistics.sense_count();
  if (n < 3 || statistics.steps() < 2) return 1;
  const std::vector<double> sums = statistics.pair_sums();
  const std::vector<double> counts = statistics.pair_counts();
  const double steps = static_cast<double>(statistics.steps());
  const auto& o = statistics.options();
  const double width = 2.0 * (o.value_high - o.value_low) / static_cast<double>(o.bins);
  // Distances in the layout, once (n x n).
  std::vector<double> distance(n * n);
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < n; ++j) {
      const double d = math::hypot(p[j][0] - p[i][0], p[j][1] - p[i][1]);
      distance[i * n + j] = d;
      if (j != i && d > 0.0) nearest[i] = std::min(nearest[i], d);
    }
  }
  std::erase_if(nearest, [](double d) { return !std::isfinite(d); });
  const double spacing = median_of(nearest);
  if (!(spacing > 0.0)) return 1;
  std::vector<double> shifts;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t si = formation.sensors[i];
    // The mean size of a change of unit i from one step to the next, from its histogram.
    const auto deltas = statistics.delta_histogram(si);
    double total = 0.0, size = 0.0;
    for (std::size_t b = 0; b < deltas.size(); ++b) {
      const double centre = -(o.value_high - o.value_low) + (static_cast<double>(b) + 0.5) * width;
      total += static_cast<double>(deltas[b]);
      size += static_cast<double>(deltas[b]) * std::abs(centre);
    }
    if (total == 0.0) continue;
    const double change = size / total;
    // How far away the nearest unit is whose readings differ from i's by as much as i's change
    // in a step (the farthest unit when none does): how far the pattern moves in a typical step.
    double nearest_alike = std::numeric_limits<double>::infinity(), farthest = 0.0;
    for (std::size_t j = 0; j < n; ++j) {
      const double d = distance[i * n + j];
      if (j == i || !(d > 0.0)) continue;
      farthest = std::max(farthest, d);
      const std::size_t sj = formation.sensors[j];
      const double c = counts.empty() ? steps : counts[si * ns + sj];
      if (d < nearest_alike && c > 0.0 && sums[si * ns + sj] / c >= change) nearest_alike = d;
    }
    shifts.push_back((std::isfinite(nearest_alike) ? nearest_alike : farthest) / spacing);
  }
  const double shift = median_of(shifts);
  // A pattern that moves at most a spacing a step is what the paper's detectors measure.
  std::size_t levels = 1;
  if (shift <= 1.0) return levels;
  // Else enough levels that the coarsest one's links (out to 2^levels spacings) reach 1.5 times
  // the typical shift, as far as the layout (largest distance 1) holds links that long. The
  // typical shift is that of a mean step; the fastest motions move farther (twice as far, were
  // the motions spread evenly up to the fastest). Links out to the typical shift alone (the rule
  // until 2026-12-21) left the 180-beam laser's turns of 0.73 and 0.91 equally strong; twice
  // it took two of the five real logs one level too far (docs/method.md).
  while (levels < MotionDetectors::kMaxLevels &&
         static_cast<double>(std::size_t{1} << levels) < 1.5 * shift &&
         static_cast<double>(std::size_t{1} << (levels + 1)) * spacing <= 1.0) {
    ++levels;
  }
  return levels;
}

namespace detail {

bool motion_lanes_available(std::size_t lanes) {
  return lanes == 2 || (lanes == 4 && cpu_features().avx2) ||
         (lanes == 8 && cpu_features().avx512f);
}

std::size_t motion_lanes() {
  return chosen_lanes.load(std::memory_order_relaxed);
}

std::size_t use_motion_lanes(std::size_t lanes) {
  if (lanes == 0) lanes = widest_motion_lanes();
  if (!motion_lanes_available(lanes)) {
    throw std::logic_error("use_motion_lanes: this processor cannot run that many lanes");
  }
  return chosen_lanes.exchange(lanes);
}

}  // namespace detail

}  // namespace critter
