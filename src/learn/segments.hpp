// The canonical order in which the learner adds up a history (internal).
//
// Floating-point sums are not associative: adding the same numbers in another grouping changes
// their last bits. So that a model is the same bit for bit however the history is shared out
// (threads, MPI ranks), every pass cuts the history into segments of segment_steps(width) steps,
// counted from the first step of the whole history. Each segment is accumulated from zero, and
// the segments' states are combined by one fixed tree that depends on the segment indices alone:
// two sibling nodes, aligned blocks [2^k i, 2^k (i + 1)) of segments, merge into their parent,
// and the roots left at the end (the binary decomposition of the segment count) merge from left
// to right. A worker that owns a contiguous range of segments builds the largest such blocks that
// lie within its range (SegmentTree, at most two per level), and whoever receives the blocks of
// all the ranges, pushed in order into one SegmentTree, completes the very same tree: the same
// merges of the same operands, so the same bits. It is also pairwise summation, whose rounding
// error grows with log(segments) rather than with their number.
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <utility>
#include <vector>

namespace critter::detail {

// The steps of a segment for a history of `width` numbers per step (senses and actions): 4096, a
// multiple of SenseStatistics' block, or for a very wide history the largest of 2048, 1024 and
// 512 whose values fit in 64 MB (pass 2 holds one segment per thread). Starting a segment
// costs a fresh state (a 1024-sense pass 1 allocates about 18 MB): long segments keep that cost
// small against the work of their steps.
constexpr std::size_t segment_steps(std::size_t width) {
  std::size_t steps = 4096;
  while (steps > 512 && steps * width * sizeof(double) > (std::size_t{64} << 20)) steps /= 2;
  return steps;
}

// Whether a pass over `senses` senses on `threads` threads adds its segments side by side, each
// state on one thread: up to 96 senses. Above, a state shares each block of its own among the
// threads, and segments side by side would each hold a state as large.
constexpr bool segments_side_by_side(std::size_t senses, std::size_t threads) {
  return threads > 1 && senses <= 96;
}

// A stack of tree nodes over consecutive segments. State: movable, with
// merge(const State& next), which adds the state of the steps that follow, and optionally
// settle(), called on a node's state once it is pushed: from then on it is only merged (or
// merged into), so it may drop what adding steps needs. A tree over n segments holds one node
// per set bit of n (at most log2(n) + 1); what each keeps is what makes the peak memory of a
// long history grow.
template <class State>
class SegmentTree {
 public:
  struct Node {
    std::size_t first = 0;  // segments [first, first + count), count a power of two
    std::size_t count = 1;
    State state;
  };

  // Pushes the node of segments [first, first + count), which must follow the last node pushed
  // (count a power of two, first a multiple of it), and merges siblings.
  void push(std::size_t first, std::size_t count, State state) {
    nodes_.push_back({first, count, std::move(state)});
    while (nodes_.size() >= 2) {
      Node& right = nodes_.back();
      Node& left = nodes_[nodes_.size() - 2];
      if (left.count != right.count || left.first % (2 * left.count) != 0) break;
      left.state.merge(right.state);
      left.count *= 2;
      if (merged_) merged_(right.state);
      nodes_.pop_back();
    }
    if constexpr (requires(State & s) { s.settle(); }) nodes_.back().state.settle();
  }

  // Called with each state merged into its left sibling, just before it is dropped: a pass may
  // take its storage for a later segment.
  void on_merged(std::function<void(State&)> merged) { merged_ = std::move(merged); }

  const std::vector<Node>& nodes() const { return nodes_; }
  std::vector<Node>& nodes() { return nodes_; }
  bool empty() const { return nodes_.empty(); }

  // The whole: the nodes merged from left to right (nothing when none was pushed).
  std::optional<State> result() && {
    if (nodes_.empty()) return std::nullopt;
    State whole = std::move(nodes_.front().state);
    for (std::size_t k = 1; k < nodes_.size(); ++k) whole.merge(nodes_[k].state);
    nodes_.clear();
    return whole;
  }

 private:
  std::vector<Node> nodes_;
  std::function<void(State&)> merged_;
};

}  // namespace critter::detail
