#include "learn/normalization.hpp"

#include <algorithm>
#include <limits>

namespace critter::detail {

SenseRanges::SenseRanges(std::size_t sense_count)
    : low_(sense_count, std::numeric_limits<double>::infinity()),
      high_(sense_count, -std::numeric_limits<double>::infinity()) {}

void SenseRanges::add(const HistoryChunk& chunk) {
  const std::size_t ns = chunk.sense_count;
  for (std::size_t r = 0; r < chunk.steps; ++r) {
    for (std::size_t c = 0; c < ns; ++c) {
      low_[c] = std::min(low_[c], chunk.senses[r * ns + c]);
      high_[c] = std::max(high_[c], chunk.senses[r * ns + c]);
    }
  }
}

bool SenseRanges::outside_unit_range() const {
  return std::any_of(low_.begin(), low_.end(), [](double v) { return v < -1.0; }) ||
         std::any_of(high_.begin(), high_.end(), [](double v) { return v > 1.0; });
}

void scale_senses(const std::vector<double>& low, const std::vector<double>& high,
                  HistoryChunk& chunk) {
  if (low.empty()) return;
  const std::size_t ns = chunk.sense_count;
  for (std::size_t r = 0; r < chunk.steps; ++r) {
    for (std::size_t c = 0; c < ns; ++c) {
      double& v = chunk.senses[r * ns + c];
      const double span = high[c] - low[c];
      v = span > 0.0 ? 2.0 * (v - low[c]) / span - 1.0 : 0.0;
    }
  }
}

}  // namespace critter::detail
