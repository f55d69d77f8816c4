// Pass 1 of the learner: the statistics of a sensory history that the intersensor metrics need
// (Pierce 1991, §4.1-4.2), kept as a streaming, mergeable accumulator.
//
// For every pair of sense components i, j it keeps the sum over time of |h(t,i) - h(t,j)|
// (metric d1); for every component c the value distribution D_c{h} (metric d2) and the
// distribution of the time derivative D_c{dt h}, dt h(t,c) = h(t,c) - h(t-1,c) (metric d3).
//
// Binning. Values are binned over [value_low, value_high] (default [-1, 1], the paper's range)
// into `bins` equal bins; derivatives over [-(high-low), +(high-low)] (default [-2, 2]) into the
// same number of bins, so a derivative bin is twice as wide as a value bin. A derivative near
// +-2, such as a compass wrapping from +180 to -180 degrees, is binned as it is: the learner does
// not know that a component is an angle, and such jumps are part of what tells that component
// apart. Values or derivatives outside their range fall into the end bins and are counted in
// out_of_range(c), never dropped.
//
// Missing readings. A value may be NaN: a reading that is missing (a "no return" sentinel that
// the learner was told to treat as missing, see LearnOptions::sentinel_mode). No statistic
// counts it: a value histogram skips it, a derivative histogram skips every change from or to
// it, and a pair sum skips the steps at which either sensor of the pair is missing; pair_counts()
// then says how many steps each pair was summed over. A history without NaN is summed exactly as
// before, by the same kernels.
//
// Determinism. Steps are processed in blocks of a fixed size whatever the chunks handed to
// add(), and each pair's sum is computed by one thread in one order, so the result depends only
// on the sequence of steps: not on chunking, nor on the thread count. A full block is binned and
// summed at once, its components and pairs dealt to the threads; the accessors count the steps
// still buffered without changing the blocks. merge() of the statistics
// of consecutive parts gives the statistics of the whole up to floating-point rounding of the
// pair sums (histograms and counts are exact).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "critter/history.hpp"
#include "critter/options.hpp"

namespace critter {

struct SenseStatisticsOptions {
  // Bins of each distribution (the paper's nb).
  std::size_t bins = 100;
  // The range of the value histograms. The derivative range is +-(value_high - value_low).
  double value_low = -1.0;
  double value_high = 1.0;
  friend bool operator==(const SenseStatisticsOptions&, const SenseStatisticsOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, SenseStatisticsOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(
      OptionField{"bins", "Bins of each value and change distribution (the paper's nb)", 1, 10000},
      o.bins);
  visit(OptionField{"value_low", "Low edge of the value histograms"}, o.value_low);
  visit(OptionField{"value_high", "High edge of the value histograms"}, o.value_high);
}

class SenseStatistics {
 public:
  // Steps buffered before their pair sums are computed.
  static constexpr std::size_t kBlockSteps = 512;

  // Throws InputError when bins is 0 or the value range is empty. threads: workers for the
  // binning and the pair sums (0: all cores); the result does not depend on it.
  SenseStatistics(std::size_t sense_count, SenseStatisticsOptions options = {},
                  std::size_t threads = 0);

  // Adds the steps of a chunk (sense_count columns), which follow the steps added so far.
  void add(const HistoryChunk& chunk);
  // Adds one step of the given episode: the derivative from the step before is counted only
  // when that step has the same label.
  void add(std::span<const double> senses, std::int64_t episode = 0);
  // Adds the statistics of the steps that come right after this one's (the derivative across
  // the boundary is counted when both sides are of one episode). Both must have the same sense
  // count and options.
  void merge(const SenseStatistics& next);
  // Back to the state of a new object of the same sense count and options, keeping the storage:
  // a pass that starts a state for every segment of the history reuses the memory of a state
  // merged away instead of mapping and zeroing fresh pages (a 2 304-sense state is 60 MB).
  void reset();
  // Frees the storage that only adding steps uses (two blocks of kBlockSteps steps, 2 *
  // sense_count * kBlockSteps doubles) when no step is buffered; the next step added takes it
  // again. For a state that is, for now, only merged or read: the learner's segment tree holds
  // one per level.
  void release_scratch();
  // The whole state as bytes, and a state set from such bytes, for another process of a
  // distributed run (the same build). unpack() keeps this object's thread count and throws
  // std::runtime_error when the bytes are not statistics of this sense count and binning.
  void pack(std::vector<std::byte>& out) const;
  void unpack(std::span<const std::byte> in);

  std::size_t sense_count() const { return sense_count_; }
  std::size_t steps() const { return steps_; }
  // 1 + the boundaries between steps of different episodes (0 before any step).
  std::size_t episodes() const { return steps_ == 0 ? 0 : boundaries_ + 1; }
  const SenseStatisticsOptions& options() const { return options_; }

  // Sum over t of |h(t,i) - h(t,j)|, a symmetric sense_count x sense_count matrix, row-major.
  std::vector<double> pair_sums() const;
  // Counts of D_c{h} and D_c{dt h}, bins values each.
  std::vector<std::uint64_t> value_histogram(std::size_t c) const;
  std::vector<std::uint64_t> delta_histogram(std::size_t c) const;
  // Values and derivatives of component c that lay outside their histogram range.
  std::uint64_t out_of_range(std::size_t c) const;
  // The smallest and largest value of component c (missing readings left out; +inf and -inf
  // when it has none). A component whose minimum equals its maximum never changed.
  double minimum(std::size_t c) const;
  double maximum(std::size_t c) const;
  // Whether some value was missing (NaN).
  bool has_missing() const;
  // The steps at which both components of each pair were present, a symmetric matrix like
  // pair_sums(); empty when no value was ever missing (then every pair has steps() of them).
  std::vector<double> pair_counts() const;

 private:
  // Adds the counts of the buffered steps of components [first, last) to values, deltas and
  // outside, which hold those components' rows (component c at row c - first).
  // (A buffered step that begins an episode has no derivative.)
  void bin_buffered(std::size_t first, std::size_t last, std::uint64_t* values,
                    std::uint64_t* deltas, std::uint64_t* outside) const;
  // The buffered steps of components [first, last) turned sense-major, row c at
  // out + (c - first) * stride.
  void transpose_buffer(std::size_t first, std::size_t last, double* out, std::size_t stride) const;
  void flush_block();
  // Adds the pair sums of a block (sense-major rows at block + c * stride) to sums and, when the
  // block holds a missing value, the joint counts to counts (allocated on first need) instead of
  // adding its steps to full.
  void accumulate(const double* block, std::size_t stride, std::size_t steps, double* sums,
                  std::vector<double>& counts, std::size_t& full) const;

  std::size_t sense_count_;
  SenseStatisticsOptions options_;
  std::size_t threads_;
  std::size_t steps_ = 0;
  std::vector<double> pairs_;  // upper triangle of the pair sums, row-major ns x ns
  std::vector<std::uint64_t> values_;
  std::vector<std::uint64_t> deltas_;
  std::vector<std::uint64_t> out_of_range_;
  std::vector<double> minimum_, maximum_;  // over the flushed blocks
  // Joint counts of the pairs (upper triangle) over the blocks that held a missing value, and
  // the steps of the blocks that did not; counts_ is empty until a missing value comes.
  std::vector<double> counts_;
  std::size_t full_steps_ = 0;
  std::vector<double> first_;         // the first step's senses, for merge
  std::vector<double> last_;          // the last step before the buffer, for the next derivative
  std::vector<double> buffer_;        // buffered steps as they came: buffer_[t * sense_count + c]
  std::vector<std::uint8_t> starts_;  // 1 for a buffered step whose episode differs from the last
  std::int64_t first_episode_ = 0;    // the labels of the first and the last step added
  std::int64_t last_episode_ = 0;
  std::size_t boundaries_ = 0;
  std::size_t block_steps_ = 0;
  std::vector<double> block_;  // a full buffer turned sense-major: block_[c * kBlockSteps + t]
};

}  // namespace critter
