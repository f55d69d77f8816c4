// Scaling senses in physical units to [-1, 1] before pass 1 and pass 2 (LearnOptions::normalize):
// each sensor's own range over the history, found while a pass reads it.
#pragma once

#include <cstddef>
#include <vector>

#include "critter/history.hpp"

namespace critter::detail {

// Every sensor's lowest and highest value over the steps added, in order.
class SenseRanges {
 public:
  explicit SenseRanges(std::size_t sense_count);
  void add(const HistoryChunk& chunk);
  const std::vector<double>& low() const { return low_; }
  const std::vector<double>& high() const { return high_; }
  // Whether any value lies outside [-1, 1].
  bool outside_unit_range() const;

 private:
  std::vector<double> low_, high_;
};

// Maps every sense c of a chunk from [low[c], high[c]] to [-1, 1] (a constant sensor to 0).
// Does nothing when low is empty.
void scale_senses(const std::vector<double>& low, const std::vector<double>& high,
                  HistoryChunk& chunk);

}  // namespace critter::detail
