// Pass 2 over a range of segments (internal): the segment tree of the motion field sums
// (learn/segments.hpp), for one process of a distributed run or the whole history.
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "critter/amvf.hpp"
#include "learn/segments.hpp"

namespace critter::detail {

// One accumulator per set of detectors, merged together.
struct AmvfParts {
  std::vector<AmvfAccumulator> parts;
  void merge(const AmvfParts& next);
  void pack(std::vector<std::byte>& out) const;
  // Into parts made with the detectors, one accumulator each.
  void unpack(std::span<const std::byte> in);
};

// accumulate_amvf's work over steps that begin at segment first_segment, in segments of
// segment_steps: the nodes of the canonical tree over them (none when there are no detectors or
// no steps).
SegmentTree<AmvfParts> amvf_tree(std::span<const MotionDetectors> detectors,
                                 std::size_t sense_count, std::size_t action_count,
                                 const AmvfOptions& options,
                                 const std::function<bool(HistoryChunk&, std::size_t)>& read,
                                 std::size_t threads, const std::vector<double>& box_ranges,
                                 std::size_t first_segment, std::size_t segment_steps);

}  // namespace critter::detail
