#include "learn/normalization.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <utility>

#include "critter/error.hpp"
#include "util/pack.hpp"

namespace critter::detail {

SenseRanges::SenseRanges(std::size_t sense_count)
    : low_(sense_count, std::numeric_limits<double>::infinity()),
      high_(sense_count, -std::numeric_limits<double>::infinity()) {}

void SenseRanges::add(const HistoryChunk& chunk) {
  const std::size_t ns = low_.size();
  for (std::size_t r = 0; r < chunk.steps; ++r) {
    const double* row = chunk.senses.data() + r * ns;
    for (std::size_t c = 0; c < ns; ++c) {
      low_[c] = std::min(low_[c], row[c]);
      high_[c] = std::max(high_[c], row[c]);
    }
  }
}

void SenseRanges::merge(const SenseRanges& other) {
  for (std::size_t c = 0; c < low_.size(); ++c) {
    low_[c] = std::min(low_[c], other.low_[c]);
    high_[c] = std::max(high_[c], other.high_[c]);
  }
}

void SenseRanges::pack(std::vector<std::byte>& out) const {
  Packer p(out);
  p.put(low_);
  p.put(high_);
}

void SenseRanges::unpack(std::span<const std::byte> in) {
  const std::size_t ns = low_.size();
  Unpacker u(in);
  u.get(low_);
  u.get(high_);
  if (low_.size() != ns || high_.size() != ns || !u.done()) {
    throw std::runtime_error("packed sense ranges are malformed");
  }
}

bool SenseRanges::outside_unit_range() const {
  return std::any_of(low_.begin(), low_.end(), [](double v) { return v < -1.0; }) ||
         std::any_of(high_.begin(), high_.end(), [](double v) { return v > 1.0; });
}

namespace {

void fold(SenseHistograms::Region& region, double value) {
  if (region.count == 0) {
    region.low = region.high = value;
  } else {
    region.low = std::min(region.low, value);
    region.high = std::max(region.high, value);
  }
  ++region.count;
}

void fold(SenseHistograms::Region& region, const SenseHistograms::Region& more) {
  if (more.count == 0) return;
  if (region.count == 0) {
    region = more;
    return;
  }
  region.low = std::min(region.low, more.low);
  region.high = std::max(region.high, more.high);
  region.count += more.count;
}

}  // namespace

SenseHistograms::SenseHistograms(const SenseRanges& ranges)
    : senses_(ranges.sense_count()), scales_(ranges.sense_count(), 0.0) {
  constexpr double kWidths = static_cast<double>(kBins + 2 * kZoneBins);
  for (std::size_t c = 0; c < senses_.size(); ++c) {
    Sense& s = senses_[c];
    s.min = ranges.low()[c];
    s.max = ranges.high()[c];
    if (!(s.min < s.max)) continue;  // never changes: nothing to bin
    const double zone = (s.max - s.min) * static_cast<double>(kZoneBins) / kWidths;
    s.bottom_edge = s.min + zone;
    s.top_edge = s.max - zone;
    s.bins.assign(kBins, 0);
    scales_[c] = static_cast<double>(kBins) / (s.top_edge - s.bottom_edge);
  }
}

void SenseHistograms::add(const HistoryChunk& chunk) {
  const std::size_t ns = senses_.size();
  // Row by row, as the chunk lies in memory.
  for (std::size_t r = 0; r < chunk.steps; ++r) {
    const double* row = chunk.senses.data() + r * ns;
    for (std::size_t c = 0; c < ns; ++c) {
      Sense& s = senses_[c];
      if (s.bins.empty()) continue;
      const double v = row[c];
      if (v >= s.top_edge) {
        fold(s.top, v);
      } else if (v <= s.bottom_edge) {
        fold(s.bottom, v);
      } else {
        fold(s.inner, v);
        const double position = (v - s.bottom_edge) * scales_[c];
        ++s.bins[std::min(kBins - 1, static_cast<std::size_t>(std::max(0.0, position)))];
      }
    }
  }
}

void SenseHistograms::merge(const SenseHistograms& other) {
  for (std::size_t c = 0; c < senses_.size(); ++c) {
    Sense& s = senses_[c];
    const Sense& o = other.senses_[c];
    fold(s.bottom, o.bottom);
    fold(s.inner, o.inner);
    fold(s.top, o.top);
    for (std::size_t k = 0; k < s.bins.size(); ++k) s.bins[k] += o.bins[k];
  }
}

void SenseHistograms::pack(std::vector<std::byte>& out) const {
  Packer p(out);
  for (const Sense& s : senses_) {
    p.put(s.bottom);
    p.put(s.inner);
    p.put(s.top);
    p.put(s.bins);
  }
}

void SenseHistograms::unpack(std::span<const std::byte> in) {
  // The edges come from the ranges this object was made with; only the counts travel.
  Unpacker u(in);
  for (Sense& s : senses_) {
    const std::size_t bins = s.bins.size();
    u.get(s.bottom);
    u.get(s.inner);
    u.get(s.top);
    u.get(s.bins);
    if (s.bins.size() != bins) throw std::runtime_error("packed histograms are malformed");
  }
  if (!u.done()) throw std::runtime_error("packed histograms are malformed");
}

namespace {

// The readings in the four zone widths of fine bins next to an end zone, inside it.
std::uint64_t next_to(const SenseHistograms::Sense& s, bool top) {
  const std::size_t bins = std::min(s.bins.size(), 4 * SenseHistograms::kZoneBins);
  std::uint64_t sum = 0;
  for (std::size_t k = 0; k < bins; ++k) sum += s.bins[top ? s.bins.size() - 1 - k : k];
  return sum;
}

// The fine bins that the readings outside one end zone fill (the other zone counts as one).
std::size_t filled_without(const SenseHistograms::Sense& s, bool top) {
  auto filled = static_cast<std::size_t>(
      std::count_if(s.bins.begin(), s.bins.end(), [](std::uint64_t n) { return n > 0; }));
  filled += (top ? s.bottom.count : s.top.count) > 0 ? 1 : 0;
  return filled;
}

enum class Zone { none, bottom, top };

// The exact extremes of a sensor's readings outside the end zones left out.
std::pair<double, double> extremes_without(const SenseHistograms::Sense& s, bool without_bottom,
                                           bool without_top) {
  double low = std::numeric_limits<double>::infinity();
  double high = -std::numeric_limits<double>::infinity();
  const std::pair<const SenseHistograms::Region*, bool> zones[] = {
      {&s.bottom, without_bottom}, {&s.inner, false}, {&s.top, without_top}};
  for (const auto& [region, left_out] : zones) {
    if (left_out || region->count == 0) continue;
    low = std::min(low, region->low);
    high = std::max(high, region->high);
  }
  return {low, high};
}

// The readings of a sensor outside the end zones left out, as cells (count, from, to): the
// bottom zone, the fine bins, the top zone; with their exact extremes.
class Readings {
 public:
  Readings(const SenseHistograms::Sense& s, bool without_bottom, bool without_top) {
    std::tie(first_, last_) = extremes_without(s, without_bottom, without_top);
    if (!without_bottom && s.bottom.count > 0) {
      cells_.push_back({s.bottom.count, s.bottom.low, s.bottom.high});
    }
    const double width = (s.top_edge - s.bottom_edge) / static_cast<double>(s.bins.size());
    for (std::size_t k = 0; k < s.bins.size(); ++k) {
      if (s.bins[k] == 0) continue;
      cells_.push_back({s.bins[k], s.bottom_edge + width * static_cast<double>(k),
                        s.bottom_edge + width * static_cast<double>(k + 1)});
    }
    if (!without_top && s.top.count > 0) cells_.push_back({s.top.count, s.top.low, s.top.high});
    for (const Cell& cell : cells_) count_ += cell.count;
  }

  double first() const { return first_; }
  double last() const { return last_; }

  // The value of rank r (1-based), exact at both ends, interpolated within its cell between.
  double value_of_rank(std::uint64_t r) const {
    if (r <= 1) return first_;
    if (r >= count_) return last_;
    std::uint64_t before = 0;
    for (const Cell& cell : cells_) {
      if (before + cell.count >= r) {
        const double within =
            (static_cast<double>(r - before) - 0.5) / static_cast<double>(cell.count);
        return std::clamp(cell.from + within * (cell.to - cell.from), first_, last_);
      }
      before += cell.count;
    }
    return last_;
  }

  // The quantile p by nearest rank.
  double quantile(double p) const {
    if (count_ == 0) return first_;
    return value_of_rank(std::clamp<std::uint64_t>(
        static_cast<std::uint64_t>(std::ceil(p * static_cast<double>(count_))), 1, count_));
  }

 private:
  struct Cell {
    std::uint64_t count;
    double from, to;
  };
  std::vector<Cell> cells_;
  std::uint64_t count_ = 0;
  double first_ = 0.0, last_ = 0.0;  // from extremes_without
};

}  // namespace

std::vector<SenseScaling> find_sentinels(const SenseHistograms& histograms) {
  std::vector<SenseScaling> out(histograms.sense_count());
  for (std::size_t c = 0; c < out.size(); ++c) {
    const auto& s = histograms.sense(c);
    if (s.bins.empty()) continue;  // never changes
    const std::uint64_t total = s.bottom.count + s.inner.count + s.top.count;
    const std::size_t widths = SenseHistograms::kBins / SenseHistograms::kZoneBins + 2;
    const auto spike = [&](const SenseHistograms::Region& zone, bool top) {
      return zone.count >= 3 && zone.count * widths >= total && zone.count >= next_to(s, top) &&
             filled_without(s, top) >= 32;
    };
    const bool top = spike(s.top, true), bottom = spike(s.bottom, false);
    Zone end = top ? Zone::top : bottom ? Zone::bottom : Zone::none;
    if (top && bottom) {
      // Of two spikes, the one that stands out more from the readings next to it (its count over
      // theirs): a "no return" is unrelated to what the sensor reads near it, while a pile of
      // real near readings (a robot that stood against a wall) has many readings just beyond it.
      // By count, the choice flipped between neighbouring beams whose two spikes were about as
      // large, and so did their scales (3 times apart). As sharp (nothing next to either): the
      // larger.
      const auto sharpness = [&](const SenseHistograms::Region& zone, bool at_top) {
        const std::uint64_t next = next_to(s, at_top);
        return next == 0 ? std::numeric_limits<double>::infinity()
                         : static_cast<double>(zone.count) / static_cast<double>(next);
      };
      const double above = sharpness(s.top, true), below = sharpness(s.bottom, false);
      if (above != below) {
        end = above > below ? Zone::top : Zone::bottom;
      } else {
        end = s.top.count >= s.bottom.count ? Zone::top : Zone::bottom;
      }
    }
    if (end == Zone::none) continue;
    // The readings left must not all be one value: a sensor of two levels has no sentinel.
    const auto [low, high] = extremes_without(s, end == Zone::bottom, end == Zone::top);
    if (!(low < high)) continue;
    const auto& zone = end == Zone::top ? s.top : s.bottom;
    SenseScaling& scaling = out[c];
    scaling.sentinel = end == Zone::top ? s.max : s.min;
    scaling.sentinel_edge = end == Zone::top ? s.top_edge : s.bottom_edge;
    scaling.sentinel_share = static_cast<double>(zone.count) / static_cast<double>(total);
  }
  return out;
}

std::vector<SenseScaling> robust_scaling(const SenseHistograms& histograms,
                                         std::vector<SenseScaling> sentinels, double fence) {
  if (!(fence >= 0.0) || !std::isfinite(fence)) {
    throw InputError(fmt::format("fence must be a number >= 0, got {}", fence));
  }
  if (sentinels.size() != histograms.sense_count()) {
    throw InputError(fmt::format("{} sentinel records for {} senses", sentinels.size(),
                                 histograms.sense_count()));
  }
  for (std::size_t c = 0; c < sentinels.size(); ++c) {
    const auto& s = histograms.sense(c);
    SenseScaling& out = sentinels[c];
    out.kind = ScalingKind::robust;
    if (s.bins.empty()) {
      out.low = out.high = s.min;
      continue;
    }
    Zone without = Zone::none;
    if (out.sentinel) without = *out.sentinel >= out.sentinel_edge ? Zone::top : Zone::bottom;
    const Readings ordinary(s, without == Zone::bottom, without == Zone::top);
    const double first = ordinary.first(), last = ordinary.last();
    // The quartiles (nearest rank) and Tukey's fences.
    const double q1 = ordinary.quantile(0.25), q3 = ordinary.quantile(0.75);
    out.low = std::max(first, q1 - fence * (q3 - q1));
    out.high = std::min(last, q3 + fence * (q3 - q1));
    if (!(out.low < out.high)) {
      out.low = first;
      out.high = last;
    }
  }
  return sentinels;
}

void apply_scaling(const std::vector<SenseScaling>& scaling, SentinelMode mode,
                   HistoryChunk& chunk) {
  if (scaling.empty()) return;
  const std::size_t ns = chunk.sense_count;
  if (scaling.size() != ns) {
    throw InputError(
        fmt::format("{} normalization records for a history of {} senses", scaling.size(), ns));
  }
  // Each sensor's map, decided once per chunk rather than per value.
  enum class Map { keep, zero, linear, clipped };
  struct Sensor {
    Map map;
    double low, span;
    const SenseScaling* masked;  // the sensor's scaling when its sentinel becomes NaN
  };
  std::vector<Sensor> sensors(ns);
  for (std::size_t c = 0; c < ns; ++c) {
    const SenseScaling& s = scaling[c];
    const double span = s.high - s.low;
    Map map = Map::keep;
    if (s.kind != ScalingKind::none) {
      map = !(span > 0.0) ? Map::zero : s.kind == ScalingKind::robust ? Map::clipped : Map::linear;
    }
    sensors[c] = {map, s.low, span, mode == SentinelMode::missing && s.sentinel ? &s : nullptr};
  }
  for (std::size_t r = 0; r < chunk.steps; ++r) {
    double* row = chunk.senses.data() + r * ns;
    for (std::size_t c = 0; c < ns; ++c) {
      const Sensor& s = sensors[c];
      double& v = row[c];
      if (s.masked != nullptr && s.masked->is_sentinel(v)) {
        v = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      switch (s.map) {
        case Map::keep:
          break;
        case Map::zero:
          v = 0.0;
          break;
        case Map::linear:
          v = 2.0 * (v - s.low) / s.span - 1.0;
          break;
        case Map::clipped:
          v = std::clamp(2.0 * (v - s.low) / s.span - 1.0, -1.0, 1.0);
          break;
      }
    }
  }
}

bool scaling_changes_values(const std::vector<SenseScaling>& scaling, SentinelMode mode) {
  return std::any_of(scaling.begin(), scaling.end(), [&](const SenseScaling& s) {
    return s.kind != ScalingKind::none || (mode == SentinelMode::missing && s.sentinel);
  });
}

}  // namespace critter::detail
