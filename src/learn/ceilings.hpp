// What this machine does now, for the ceilings that `learn --timings` sets a pass's work against
// (internal). Each is measured on the spot in some tens of milliseconds, since this kind of
// machine's speed drifts within minutes.
#pragma once

#include <cstddef>
#include <filesystem>
#include <span>

#include "critter/learn.hpp"
#include "critter/sense_statistics.hpp"

namespace critter::detail {

// Pair-steps per second of pass 1's pair-sum kernel on a block of ns senses (at most 512) by
// 512 steps held in the cache, on the threads pass 1 gives such a block: the most pass 1's d1
// sums can do here.
double pair_kernel_speed(std::size_t ns, std::size_t threads);

// Steps per second of pass 1's statistics of ns senses on `threads` threads, as pass 1 runs them
// (detail::segments_side_by_side): a state adding the same chunk of 512 steps over and over,
// its values binned, summed in pairs and their extremes kept; times the threads when segments
// are added side by side. Random values in [0, 1]; the reading, the ranges and the action
// magnitudes are not in it. Above 512 senses a block no longer fits in the cache, as in pass 1:
// measuring it takes 0.08 s at 1 024 senses, 0.3 s at 2 304 and 0.9 s (and 190 MB) at 4 096.
double statistics_speed(std::size_t ns, const SenseStatisticsOptions& options, std::size_t threads);

// Bytes per second that memcpy moves between two buffers of 64 MB: the most that reading a
// spill back (copied from the page cache) can do.
double memory_copy_speed();

// Steps per second of reading history files (open_histories: a CSV parsed, an NPY folder
// copied): one reader on one thread reading their first `steps` steps over and over, times
// `threads` (a CSV is parsed on that many). 0 when the files cannot be read.
double history_reading_speed(std::span<const std::filesystem::path> paths, std::size_t steps,
                             std::size_t threads);
// The steps history_reading_speed is given for a history of `width` numbers a step: 20 000, or
// fewer for a wide history (2^21 values, at least 64 steps).
constexpr std::size_t history_reading_steps(std::size_t width) {
  const std::size_t steps = (std::size_t{1} << 21) / (width > 0 ? width : 1);
  return steps < 64 ? 64 : steps > 20000 ? 20000 : steps;
}

// Steps per second of pass 2's motion fields on `threads` threads: one thread adding the same
// chunk of 512 steps, over and over, to one accumulator per sensorium of the model (its own
// motion detectors and action boxes), times the threads, among which pass 2 shares its
// segments out.
// Random senses in [0, 1] and actions in [-1, 1]; the reading and scaling of the history are
// not in it. 0 for a model without sensoria or actions.
double motion_field_speed(const Model& model, std::size_t threads);

}  // namespace critter::detail
