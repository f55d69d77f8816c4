#include "critter/sense_statistics.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <thread>

#include "critter/error.hpp"

namespace critter {
namespace {

constexpr std::size_t kLanes = 8;

// Sum over t < steps of |a[t] - b[t]|, in kLanes independent lanes added in a fixed order, so
// the compiler vectorizes it and every instruction set gives the same bits (no FMA: a
// subtraction, an absolute value and an addition, each exactly rounded).
__attribute__((target_clones("avx512f", "avx2", "default"))) double abs_difference_sum(
    const double* a, const double* b, std::size_t steps) {
  double lane[kLanes] = {};
  std::size_t t = 0;
  for (; t + kLanes <= steps; t += kLanes) {
    for (std::size_t k = 0; k < kLanes; ++k) lane[k] += std::abs(a[t + k] - b[t + k]);
  }
  for (std::size_t k = 0; t < steps; ++t, ++k) lane[k] += std::abs(a[t] - b[t]);
  double sum = 0.0;
  for (std::size_t k = 0; k < kLanes; ++k) sum += lane[k];
  return sum;
}

std::size_t thread_count(std::size_t requested) {
  if (requested > 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

// Adds the pair sums of a block (sense-major, row c at block + c * stride, `steps` values) to
// the upper triangle of pairs. Rows i are dealt to threads round-robin; each pair is summed by
// one thread in one order, so the thread count does not change the result.
void accumulate_block(const double* block, std::size_t stride, std::size_t steps, std::size_t ns,
                      double* pairs, std::size_t threads) {
  auto rows = [&](std::size_t first, std::size_t step) {
    for (std::size_t i = first; i < ns; i += step) {
      const double* a = block + i * stride;
      for (std::size_t j = i + 1; j < ns; ++j) {
        pairs[i * ns + j] += abs_difference_sum(a, block + j * stride, steps);
      }
    }
  };
  // Threads pay off only when a block holds enough work.
  const std::size_t work = ns * ns * steps / 2;
  threads = std::min(threads, std::max<std::size_t>(1, work / (1u << 20)));
  if (threads <= 1) {
    rows(0, 1);
    return;
  }
  std::vector<std::thread> workers;
  for (std::size_t w = 1; w < threads; ++w) workers.emplace_back(rows, w, threads);
  rows(0, threads);
  for (auto& worker : workers) worker.join();
}

}  // namespace

SenseStatistics::SenseStatistics(std::size_t sense_count, SenseStatisticsOptions options)
    : sense_count_(sense_count), options_(options) {
  if (options_.bins == 0) throw InputError("bins must be at least 1");
  if (!(options_.value_low < options_.value_high)) {
    throw InputError(
        fmt::format("the value range [{}, {}] is empty", options_.value_low, options_.value_high));
  }
  pairs_.assign(sense_count * sense_count, 0.0);
  values_.assign(sense_count * options_.bins, 0);
  deltas_.assign(sense_count * options_.bins, 0);
  out_of_range_.assign(sense_count, 0);
  block_.assign(sense_count * kBlockSteps, 0.0);
}

// The bin of a position measured in bins from the low edge; the top edge belongs to the last
// bin. Anything outside goes to an end bin and is counted in outside.
std::size_t SenseStatistics::bin_of(double position, std::uint64_t& outside) const {
  const auto nb = static_cast<double>(options_.bins);
  if (position >= 0.0 && position < nb) return static_cast<std::size_t>(position);
  if (!(position == nb)) ++outside;
  return position < 0.0 ? 0 : options_.bins - 1;
}

void SenseStatistics::bin_delta(std::size_t c, double delta) {
  const double width = options_.value_high - options_.value_low;
  const double position = (delta + width) * static_cast<double>(options_.bins) / (2.0 * width);
  ++deltas_[c * options_.bins + bin_of(position, out_of_range_[c])];
}

void SenseStatistics::bin_step(const double* senses) {
  const double scale =
      static_cast<double>(options_.bins) / (options_.value_high - options_.value_low);
  for (std::size_t c = 0; c < sense_count_; ++c) {
    const double position = (senses[c] - options_.value_low) * scale;
    ++values_[c * options_.bins + bin_of(position, out_of_range_[c])];
    if (steps_ > 0) bin_delta(c, senses[c] - last_[c]);
  }
}

void SenseStatistics::add(std::span<const double> senses) {
  if (senses.size() != sense_count_) {
    throw InputError(fmt::format("a step has {} senses; these statistics are for {}", senses.size(),
                                 sense_count_));
  }
  bin_step(senses.data());
  if (steps_ == 0) first_.assign(senses.begin(), senses.end());
  last_.assign(senses.begin(), senses.end());
  for (std::size_t c = 0; c < sense_count_; ++c) block_[c * kBlockSteps + block_steps_] = senses[c];
  ++steps_;
  if (++block_steps_ == kBlockSteps) flush_block();
}

void SenseStatistics::add(const HistoryChunk& chunk) {
  for (std::size_t row = 0; row < chunk.steps; ++row) add(chunk.sense(row));
}

void SenseStatistics::flush_block() {
  if (block_steps_ == 0) return;
  accumulate_block(block_.data(), kBlockSteps, block_steps_, sense_count_, pairs_.data(),
                   thread_count(options_.threads));
  block_steps_ = 0;
}

void SenseStatistics::merge(const SenseStatistics& next) {
  if (next.sense_count_ != sense_count_ || next.options_.bins != options_.bins ||
      next.options_.value_low != options_.value_low ||
      next.options_.value_high != options_.value_high) {
    throw InputError("merge: the statistics have different sense counts or binning");
  }
  if (next.steps_ == 0) return;
  if (steps_ == 0) {
    *this = next;
    return;
  }
  flush_block();
  for (std::size_t k = 0; k < pairs_.size(); ++k) pairs_[k] += next.pairs_[k];
  accumulate_block(next.block_.data(), kBlockSteps, next.block_steps_, sense_count_, pairs_.data(),
                   thread_count(options_.threads));
  for (std::size_t k = 0; k < values_.size(); ++k) values_[k] += next.values_[k];
  for (std::size_t k = 0; k < deltas_.size(); ++k) deltas_[k] += next.deltas_[k];
  for (std::size_t c = 0; c < sense_count_; ++c) out_of_range_[c] += next.out_of_range_[c];
  // The derivative across the boundary: next's first step minus this one's last.
  for (std::size_t c = 0; c < sense_count_; ++c) bin_delta(c, next.first_[c] - last_[c]);
  steps_ += next.steps_;
  last_ = next.last_;
}

std::vector<double> SenseStatistics::pair_sums() const {
  std::vector<double> sums = pairs_;
  accumulate_block(block_.data(), kBlockSteps, block_steps_, sense_count_, sums.data(),
                   thread_count(options_.threads));
  for (std::size_t i = 0; i < sense_count_; ++i) {
    for (std::size_t j = 0; j < i; ++j) sums[i * sense_count_ + j] = sums[j * sense_count_ + i];
  }
  return sums;
}

std::span<const std::uint64_t> SenseStatistics::value_histogram(std::size_t c) const {
  return {values_.data() + c * options_.bins, options_.bins};
}

std::span<const std::uint64_t> SenseStatistics::delta_histogram(std::size_t c) const {
  return {deltas_.data() + c * options_.bins, options_.bins};
}

std::vector<double> naive_pair_sums(const History& history) {
  const std::size_t ns = history.header.sense_count();
  std::vector<double> sums(ns * ns, 0.0);
  for (std::size_t t = 0; t < history.steps; ++t) {
    const double* s = history.senses.data() + t * ns;
    for (std::size_t i = 0; i < ns; ++i) {
      for (std::size_t j = 0; j < ns; ++j) sums[i * ns + j] += std::abs(s[i] - s[j]);
    }
  }
  return sums;
}

}  // namespace critter
