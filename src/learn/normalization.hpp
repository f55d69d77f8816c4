// How the learner scales each sense before pass 1 and pass 2 (LearnOptions::normalize), and how
// it finds the readings a sensor repeats at an end of its range (a laser's "no return", a
// saturated sonar): the records of model.json's "normalization" (SenseScaling, learn.hpp).
//
// Pierce's metrics assume senses in [-1, 1]. Real sensors read physical units, and their largest
// or smallest reading is often not a measurement: a laser writes "no return" as its maximum
// range (81.83 m on the Intel lab's SICK, while its median range is 2 m) or as 0, a sonar
// saturates at its range. Mapping [min, max] to [-1, 1] lets that one reading set the scale and
// squeezes what the sensor ordinarily reads into a sliver. So each sense is scaled from what it
// ordinarily reads, and the reading it repeats at an end is found and kept out of the scale.
//
// Kinds of scaling (ScalingKind):
//   none    the values as they are (low -1, high 1: the identity).
//   minmax  [min, max] -> [-1, 1] (a sensor that never changes -> 0).
//   robust  [low, high] -> [-1, 1], values beyond clipped to -1 and 1 (saturation), where low
//           and high are Tukey's fences of the ordinary readings (the sentinel's left out):
//           low = max(min, Q1 - k IQR), high = min(max, Q3 + k IQR), with Q1 and Q3 the
//           quartiles (nearest rank), IQR = Q3 - Q1 and k = fence (1.5, Tukey's inner fences).
//           A sensor whose fences do not enclose a range (a bumper that is 0 on more than three
//           quarters of the steps) gets its ordinary [min, max].
//
// Why quartiles and not a high quantile or the ordinary [min, max]: neighbouring sensors of one
// array (a laser's beams) must get nearly the same map, or d1 between them measures the
// mismatch of their maps instead of their readings. A range from the extremes or from the 1st
// and 99th percentiles depends on a handful of readings in the tails (a door one beam sees and
// the next does not) and varies from beam to beam; the quartiles come from the bulk and do not
// (docs/method.md has the measurements).
//
// Sentinels. Two streaming, mergeable passes find them. Pass "ranges" keeps every sensor's exact
// minimum and maximum (SenseRanges). Pass "sentinels" (SenseHistograms) then bins the values of
// each sensor over [min, max]: an end zone at each end, 1/256 of the range wide, and 4 064 fine
// bins between, with the exact extremes and counts of the three regions. Real scanners write
// "no return" with jitter (the Duke log: 8.183, 8.187 and 8.191 m in one beam; Acapulco: 51.14
// to 51.16 m, once 51.25), which the zone holds and an exact value would not. An end zone is a
// sentinel when it is a spike: at least 3 readings and at least 1/256 of all (denser than the
// sensor's readings spread evenly over its range would be), at least as many as the four zone
// widths next to it inside hold (its density at least 4 times theirs: a sensor's ordinary
// readings thin out smoothly towards its ends, as a laser's near ranges do), and the readings
// outside it are not a few levels (they fill at least 32 fine bins; a sensor of few levels keeps
// its end levels). Of two spikes, the one that stands out more from the four zone widths next to
// it (its count over theirs: a "no return" has no relation to the readings near it, a pile of
// real near readings has many just beyond it); as sharp, the one with more readings.
//
// What a sentinel becomes (SentinelMode):
//   saturate (the default): it is kept out of the quartiles and then maps beyond the end of the
//            range, to -1 or 1, like a sonar beyond its range. Pass 1 and pass 2 see it as that
//            value.
//   missing: it is a missing reading (NaN after scaling): no pair sum, histogram, derivative or
//            motion detector counts it (see SenseStatistics and MotionDetectors).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "critter/history.hpp"
#include "critter/learn.hpp"

namespace critter::detail {

// Every sensor's exact lowest and highest value over the steps added.
class SenseRanges {
 public:
  explicit SenseRanges(std::size_t sense_count);
  void add(const HistoryChunk& chunk);
  // Adds the ranges of other steps (in any order: the result is the same).
  void merge(const SenseRanges& other);
  // The state as bytes and back (see SenseStatistics::pack).
  void pack(std::vector<std::byte>& out) const;
  void unpack(std::span<const std::byte> in);
  std::size_t sense_count() const { return low_.size(); }
  const std::vector<double>& low() const { return low_; }
  const std::vector<double>& high() const { return high_; }
  // Whether any value lies outside [-1, 1].
  bool outside_unit_range() const;

 private:
  std::vector<double> low_, high_;
};

// The fine histogram of every sensor over its [min, max]: two end zones and kBins bins between,
// with the exact extremes and counts of each of the three regions. Exact counts, so merge() of
// the histograms of any split of the steps gives those of the whole.
class SenseHistograms {
 public:
  static constexpr std::size_t kBins = 4064;
  // A zone is as wide as 16 bins: 1/256 of the range.
  static constexpr std::size_t kZoneBins = 16;

  explicit SenseHistograms(const SenseRanges& ranges);
  void add(const HistoryChunk& chunk);
  void merge(const SenseHistograms& other);
  void pack(std::vector<std::byte>& out) const;
  void unpack(std::span<const std::byte> in);

  struct Region {
    std::uint64_t count = 0;
    double low = 0.0, high = 0.0;  // exact extremes of its readings (when count > 0)
  };

  struct Sense {
    double min = 0.0, max = 0.0;
    double bottom_edge = 0.0, top_edge = 0.0;  // readings <= bottom_edge, >= top_edge: zones
    Region bottom, inner, top;
    std::vector<std::uint64_t> bins;  // kBins over (bottom_edge, top_edge); empty when constant
  };
  const Sense& sense(std::size_t c) const { return senses_[c]; }
  std::size_t sense_count() const { return senses_.size(); }

 private:
  std::vector<Sense> senses_;
  std::vector<double> scales_;  // bins per unit of each sensor
};

// The sentinel of each sensor, if it has one (kind none, low and high left at their defaults).
std::vector<SenseScaling> find_sentinels(const SenseHistograms& histograms);

// Robust scaling: low and high Tukey's fences of each sensor's ordinary readings (its sentinel's
// left out), from the histograms, with quartiles interpolated within their fine bin and exact at
// the ends; a constant sensor gets low = high = its value. `sentinels` are find_sentinels'
// answer; the result keeps them. Throws InputError unless fence is a number >= 0.
std::vector<SenseScaling> robust_scaling(const SenseHistograms& histograms,
                                         std::vector<SenseScaling> sentinels, double fence);

// Scales the senses of a chunk in place: each value through its sensor's map, a sentinel to NaN
// when mode is missing. Does nothing when scaling is empty.
void apply_scaling(const std::vector<SenseScaling>& scaling, SentinelMode mode,
                   HistoryChunk& chunk);

// Whether apply_scaling would change any value.
bool scaling_changes_values(const std::vector<SenseScaling>& scaling, SentinelMode mode);

}  // namespace critter::detail
