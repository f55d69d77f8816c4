#include "critter/sense_statistics.hpp"

#include <fmt/format.h>

#include <unistd.h>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>

#include "critter/error.hpp"
#include "structure/pair_sums.hpp"
#include "util/cpu.hpp"
#include "util/pack.hpp"
#include "util/threads.hpp"

namespace critter {
namespace {

// Adds the pair sums of a block (sense-major, row c at block + c * stride, `steps` values) to
// the upper triangle of pairs, with threads only when the block holds enough work.
void accumulate_block(const double* block, std::size_t stride, std::size_t steps, std::size_t ns,
                      double* pairs, std::size_t threads) {
  detail::add_pair_sums(block, stride, steps, ns, pairs,
                        detail::pair_sum_threads(ns, steps, threads));
}

}  // namespace

SenseStatistics::SenseStatistics(std::size_t sense_count, SenseStatisticsOptions options,
                                 std::size_t threads)
    : sense_count_(sense_count), options_(options), threads_(detail::thread_count(threads)) {
  if (options_.bins == 0) throw InputError("bins must be at least 1");
  // The pairwise sums grow with the square of the senses: say so before trying.
  const double pairs = static_cast<double>(sense_count) * static_cast<double>(sense_count) * 8.0;
  const double memory = static_cast<double>(::sysconf(_SC_PHYS_PAGES)) *
                        static_cast<double>(::sysconf(_SC_PAGE_SIZE));
  if (memory > 0 && pairs > 0.5 * memory) {
    throw InputError(fmt::format(
        "pass 1 of {} senses needs {:.1f} GB for its pairwise sums ({} x {} doubles), more than "
        "half of this machine's {:.1f} GB of memory; learn fewer senses (a smaller retina, or a "
        "subset of the columns)",
        sense_count, pairs / 1e9, sense_count, sense_count, memory / 1e9));
  }
  if (!(options_.value_low < options_.value_high)) {
    throw InputError(
        fmt::format("the value range [{}, {}] is empty", options_.value_low, options_.value_high));
  }
  pairs_.assign(sense_count * sense_count, 0.0);
  values_.assign(sense_count * options_.bins, 0);
  deltas_.assign(sense_count * options_.bins, 0);
  out_of_range_.assign(sense_count, 0);
  minimum_.assign(sense_count, std::numeric_limits<double>::infinity());
  maximum_.assign(sense_count, -std::numeric_limits<double>::infinity());
  buffer_.assign(sense_count * kBlockSteps, 0.0);
  starts_.assign(kBlockSteps, 0);
  block_.assign(sense_count * kBlockSteps, 0.0);
}

void SenseStatistics::reset() {
  steps_ = 0;
  std::fill(pairs_.begin(), pairs_.end(), 0.0);
  std::fill(values_.begin(), values_.end(), 0);
  std::fill(deltas_.begin(), deltas_.end(), 0);
  std::fill(out_of_range_.begin(), out_of_range_.end(), 0);
  std::fill(minimum_.begin(), minimum_.end(), std::numeric_limits<double>::infinity());
  std::fill(maximum_.begin(), maximum_.end(), -std::numeric_limits<double>::infinity());
  counts_.clear();
  full_steps_ = 0;
  first_.clear();
  last_.clear();
  std::fill(buffer_.begin(), buffer_.end(), 0.0);
  std::fill(starts_.begin(), starts_.end(), 0);
  first_episode_ = 0;
  last_episode_ = 0;
  boundaries_ = 0;
  block_steps_ = 0;
  std::fill(block_.begin(), block_.end(), 0.0);
}

void SenseStatistics::release_scratch() {
  if (block_steps_ > 0) return;
  std::vector<double>().swap(buffer_);
  std::vector<double>().swap(block_);
}

namespace {

// The options' binning, in locals: read through the options while counts are stored, which might
// alias them, each was loaded and converted again at every step.
struct Binning {
  explicit Binning(const SenseStatisticsOptions& o)
      : bins(o.bins),
        nb(static_cast<double>(o.bins)),
        low(o.value_low),
        width(o.value_high - o.value_low),
        scale(nb / width),
        two_width(2.0 * width) {}
  std::size_t value_bin(double v, std::uint64_t& outside) const {
    return bin_of((v - low) * scale, outside);
  }
  // Derivatives are binned over [-width, width], width = value_high - value_low.
  std::size_t delta_bin(double delta, std::uint64_t& outside) const {
    return bin_of((delta + width) * nb / two_width, outside);
  }
  // The bin of a position measured in bins from the low edge; the top edge belongs to the last
  // bin. Anything outside goes to an end bin and is counted in outside.
  std::size_t bin_of(double position, std::uint64_t& outside) const {
    // (Through a signed integer: the conversion to an unsigned one tests for 2^63 and more.)
    if (position >= 0.0 && position < nb) {
      return static_cast<std::size_t>(static_cast<std::int64_t>(position));
    }
    if (!(position == nb)) ++outside;
    return position < 0.0 ? 0 : bins - 1;
  }
  std::size_t bins;
  double nb, low, width, scale, two_width;
};

void bin_delta(const SenseStatisticsOptions& o, double delta, std::uint64_t* deltas,
               std::uint64_t& outside) {
  ++deltas[Binning(o).delta_bin(delta, outside)];
}

// Bins the n values x[t * stride] of one component, and their derivatives, the first one taken
// from previous when there is one; a step t with starts[t] begins an episode: no derivative. A
// missing value (NaN) is not binned, nor is a derivative from or to it.
void bin_series(const SenseStatisticsOptions& o, const double* x, std::size_t n, std::size_t stride,
                const double* previous, const std::uint8_t* starts, std::uint64_t* values,
                std::uint64_t* deltas, std::uint64_t& outside) {
  const Binning binning(o);
  std::uint64_t out = 0;  // a local, for the same reason
  for (std::size_t t = 0; t < n; ++t) {
    const double v = x[t * stride];
    const double* before = t > 0 ? x + (t - 1) * stride : previous;
    if (std::isnan(v)) continue;
    ++values[binning.value_bin(v, out)];
    if (before != nullptr && starts[t] == 0 && !std::isnan(*before)) {
      ++deltas[binning.delta_bin(v - *before, out)];
    }
  }
  outside += out;
}

#if defined(__x86_64__)
// The bins of positions p (as doubles) where counted: p in [0, nb), else an end bin; nb where
// not counted. The counted ones not inside and not at the top edge are added to outside.
__attribute__((target("avx512f,popcnt"), always_inline)) inline __m256i lane_bins(
    __m512d p, __mmask8 counted, __m512d nb, __m512d last, std::uint64_t& outside) {
  const __m512d zero = _mm512_setzero_pd();
  const __mmask8 inside =
      _mm512_cmp_pd_mask(p, zero, _CMP_GE_OQ) & _mm512_cmp_pd_mask(p, nb, _CMP_LT_OQ);
  const __mmask8 edge = _mm512_cmp_pd_mask(p, nb, _CMP_EQ_OQ);
  outside += static_cast<std::uint64_t>(__builtin_popcount(counted & ~inside & ~edge & 0xff));
  const __m512d end = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(p, zero, _CMP_LT_OQ), last, zero);
  const __m512d at = _mm512_mask_blend_pd(inside, end, p);
  return _mm512_mask_cvttpd_epi32(_mm256_setzero_si256(), 0xff,
                                  _mm512_mask_blend_pd(counted, nb, at));
}

// The value and change bins of x[t] for t in [1, n) (one series, stride 1), 8 steps at a time
// with AVX-512, in value_bins[t] and change_bins[t]: binning.bins where the value or change is
// not counted. Those outside their range are added to outside. Steps with episode starts among
// them, and the tail, are left to the caller: the steps done end at the returned index. The
// same operations and comparisons as Binning's, on lanes.
__attribute__((target("avx512f,popcnt"))) std::size_t bin_lanes(
    const Binning& b, const double* x, std::size_t n, const std::uint8_t* starts,
    std::int32_t* value_bins, std::int32_t* change_bins, std::uint64_t& outside) {
  const __m512d nb = _mm512_set1_pd(b.nb);
  const __m512d last = _mm512_set1_pd(b.nb - 1.0), low = _mm512_set1_pd(b.low);
  const __m512d scale = _mm512_set1_pd(b.scale), width = _mm512_set1_pd(b.width);
  const __m512d two_width = _mm512_set1_pd(b.two_width);
  std::uint64_t out = 0;
  std::size_t t = 1;
  for (; t + 8 <= n; t += 8) {
    std::uint64_t any_start;
    __builtin_memcpy(&any_start, starts + t, sizeof any_start);
    if (any_start != 0) break;
    const __m512d v = _mm512_loadu_pd(x + t), before = _mm512_loadu_pd(x + t - 1);
    const __mmask8 seen = _mm512_cmp_pd_mask(v, v, _CMP_ORD_Q);
    const __mmask8 both = seen & _mm512_cmp_pd_mask(before, before, _CMP_ORD_Q);
    const __m512d position = _mm512_mul_pd(_mm512_sub_pd(v, low), scale);
    const __m512d change =
        _mm512_div_pd(_mm512_mul_pd(_mm512_add_pd(_mm512_sub_pd(v, before), width), nb), two_width);
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(value_bins + t),
                        lane_bins(position, seen, nb, last, out));
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(change_bins + t),
                        lane_bins(change, both, nb, last, out));
  }
  outside += out;
  return t;
}

#endif

// bin_series of one block's series (stride 1, at most SenseStatistics::kBlockSteps steps): the
// bins found on lanes, then counted.
void bin_block_series(const SenseStatisticsOptions& o, const double* x, std::size_t n,
                      const double* previous, const std::uint8_t* starts, std::uint64_t* values,
                      std::uint64_t* deltas, std::uint64_t& outside) {
  constexpr std::size_t kMost = SenseStatistics::kBlockSteps;
  if (n == 0 || n > kMost) {
    bin_series(o, x, n, 1, previous, starts, values, deltas, outside);
    return;
  }
  const Binning binning(o);
  std::array<std::int32_t, kMost> value_bins, change_bins;
  // Step 0 (whose change comes from previous), then lanes, then the rest one by one.
  bin_series(o, x, 1, 1, previous, starts, values, deltas, outside);
#if defined(__x86_64__)
  static const bool lanes = detail::cpu_features().avx512f && detail::cpu_features().popcnt;
  const std::size_t done =
      lanes ? bin_lanes(binning, x, n, starts, value_bins.data(), change_bins.data(), outside) : 1;
#else
  const std::size_t done = 1;
#endif
  // Counted here in two tables, for even and odd steps, each with a slot more for what is not
  // counted: a reading mostly stays in its bin from one step to the next, so that with one count
  // per bin each increment would wait for the one before (BM_Pass1Critter 81 ms that way, 75-78
  // ms this way).
  constexpr std::size_t kLocalBins = 1024;
  const std::size_t nb = binning.bins, slots = nb + 1;
  if (nb <= kLocalBins) {
    std::array<std::uint32_t, 2 * (kLocalBins + 1)> value_counts, change_counts;
    std::fill_n(value_counts.begin(), 2 * slots, 0u);
    std::fill_n(change_counts.begin(), 2 * slots, 0u);
    for (std::size_t t = 1; t < done; ++t) {
      const std::size_t half = (t & 1) * slots;
      ++value_counts[half + static_cast<std::size_t>(value_bins[t])];
      ++change_counts[half + static_cast<std::size_t>(change_bins[t])];
    }
    for (std::size_t b = 0; b < nb; ++b) {
      values[b] += value_counts[b] + value_counts[slots + b];
      deltas[b] += change_counts[b] + change_counts[slots + b];
    }
  } else {
    for (std::size_t t = 1; t < done; ++t) {
      const auto v = static_cast<std::size_t>(value_bins[t]);
      const auto c = static_cast<std::size_t>(change_bins[t]);
      if (v < nb) ++values[v];
      if (c < nb) ++deltas[c];
    }
  }
  if (done < n)
    bin_series(o, x + done, n - done, 1, x + done - 1, starts + done, values, deltas, outside);
}

// The extremes of n values x[t * stride], NaN left out, folded into low and high.
void extremes(const double* x, std::size_t n, std::size_t stride, double& low, double& high) {
  // In locals: low and high could alias x, so through the references every step would store
  // them and load them back (a fifth of pass 1's time on the critter world from NPY).
  double lo = low, hi = high;
  for (std::size_t t = 0; t < n; ++t) {
    const double v = x[t * stride];
    if (std::isnan(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  low = lo;
  high = hi;
}

bool any_missing(const double* x, std::size_t n) {
  return std::any_of(x, x + n, [](double v) { return std::isnan(v); });
}

// Runs work(first, last) over [0, n) split into `parts` contiguous ranges, one thread each.
template <typename Work>
void split(std::size_t n, std::size_t parts, const Work& work) {
  parts = std::max<std::size_t>(1, std::min(parts, n));
  detail::run_on_threads(parts, [&](std::size_t p) { work(n * p / parts, n * (p + 1) / parts); });
}

}  // namespace

void SenseStatistics::bin_buffered(std::size_t first, std::size_t last, std::uint64_t* values,
                                   std::uint64_t* deltas, std::uint64_t* outside) const {
  if (block_steps_ == 0) return;  // (the buffer may be released)
  const std::size_t nb = options_.bins;
  const bool has_previous = steps_ > block_steps_;
  for (std::size_t c = first; c < last; ++c) {
    const std::size_t row = c - first;
    bin_series(options_, buffer_.data() + c, block_steps_, sense_count_,
               has_previous ? &last_[c] : nullptr, starts_.data(), values + row * nb,
               deltas + row * nb, outside[row]);
  }
}

void SenseStatistics::transpose_buffer(std::size_t first, std::size_t last, double* out,
                                       std::size_t stride) const {
  // In 32 x 32 tiles, so that neither side touches more than 32 pages at once.
  constexpr std::size_t kTile = 32;
  for (std::size_t c0 = first; c0 < last; c0 += kTile) {
    const std::size_t c1 = std::min(last, c0 + kTile);
    for (std::size_t t0 = 0; t0 < block_steps_; t0 += kTile) {
      const std::size_t t1 = std::min(block_steps_, t0 + kTile);
      for (std::size_t c = c0; c < c1; ++c) {
        double* row = out + (c - first) * stride;
        for (std::size_t t = t0; t < t1; ++t) row[t] = buffer_[t * sense_count_ + c];
      }
    }
  }
}

void SenseStatistics::add(std::span<const double> senses, std::int64_t episode) {
  if (senses.size() != sense_count_) {
    throw InputError(fmt::format("a step has {} senses; these statistics are for {}", senses.size(),
                                 sense_count_));
  }
  if (steps_ == 0) {
    first_.assign(senses.begin(), senses.end());
    first_episode_ = episode;
  }
  if (buffer_.empty()) buffer_.assign(sense_count_ * kBlockSteps, 0.0);
  std::copy(senses.begin(), senses.end(), buffer_.begin() + block_steps_ * sense_count_);
  starts_[block_steps_] = steps_ > 0 && episode != last_episode_ ? 1 : 0;
  boundaries_ += starts_[block_steps_];
  last_episode_ = episode;
  ++steps_;
  if (++block_steps_ == kBlockSteps) flush_block();
}

void SenseStatistics::add(const HistoryChunk& chunk) {
  for (std::size_t row = 0; row < chunk.steps; ++row) add(chunk.sense(row), chunk.episode(row));
}

void SenseStatistics::flush_block() {
  if (block_steps_ == 0) return;
  const std::size_t ns = sense_count_, nb = options_.bins, threads = threads_;
  // Components are dealt to threads in ranges: each turns its rows sense-major and bins them.
  const bool has_previous = steps_ > block_steps_;
  if (block_.empty()) block_.assign(ns * kBlockSteps, 0.0);
  split(ns, std::min(threads, ns / 64), [&](std::size_t first, std::size_t last) {
    transpose_buffer(first, last, block_.data() + first * kBlockSteps, kBlockSteps);
    for (std::size_t c = first; c < last; ++c) {
      bin_block_series(options_, block_.data() + c * kBlockSteps, block_steps_,
                       has_previous ? &last_[c] : nullptr, starts_.data(), values_.data() + c * nb,
                       deltas_.data() + c * nb, out_of_range_[c]);
      extremes(block_.data() + c * kBlockSteps, block_steps_, 1, minimum_[c], maximum_[c]);
    }
  });
  accumulate(block_.data(), kBlockSteps, block_steps_, pairs_.data(), counts_, full_steps_);
  last_.assign(buffer_.begin() + (block_steps_ - 1) * ns, buffer_.begin() + block_steps_ * ns);
  block_steps_ = 0;
}

void SenseStatistics::accumulate(const double* block, std::size_t stride, std::size_t steps,
                                 double* sums, std::vector<double>& counts,
                                 std::size_t& full) const {
  const std::size_t ns = sense_count_;
  bool missing = false;
  for (std::size_t c = 0; c < ns && !missing; ++c) missing = any_missing(block + c * stride, steps);
  if (!missing) {
    accumulate_block(block, stride, steps, ns, sums, threads_);
    full += steps;
    return;
  }
  if (counts.empty()) counts.assign(ns * ns, 0.0);
  detail::add_masked_pair_sums(block, stride, steps, ns, sums, counts.data(),
                               detail::pair_sum_threads(ns, steps, threads_));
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
  const std::size_t ns = sense_count_;
  for (std::size_t k = 0; k < pairs_.size(); ++k) pairs_[k] += next.pairs_[k];
  if (!next.counts_.empty()) {
    if (counts_.empty()) counts_.assign(ns * ns, 0.0);
    for (std::size_t k = 0; k < counts_.size(); ++k) counts_[k] += next.counts_[k];
  }
  full_steps_ += next.full_steps_;
  if (next.block_steps_ > 0) {
    std::vector<double> rest(ns * next.block_steps_);
    next.transpose_buffer(0, ns, rest.data(), next.block_steps_);
    accumulate(rest.data(), next.block_steps_, next.block_steps_, pairs_.data(), counts_,
               full_steps_);
  }
  for (std::size_t c = 0; c < ns; ++c) {
    minimum_[c] = std::min(minimum_[c], next.minimum(c));
    maximum_[c] = std::max(maximum_[c], next.maximum(c));
  }
  for (std::size_t k = 0; k < values_.size(); ++k) values_[k] += next.values_[k];
  for (std::size_t k = 0; k < deltas_.size(); ++k) deltas_[k] += next.deltas_[k];
  for (std::size_t c = 0; c < ns; ++c) out_of_range_[c] += next.out_of_range_[c];
  next.bin_buffered(0, ns, values_.data(), deltas_.data(), out_of_range_.data());
  // The derivative across the boundary: next's first step minus this one's last, when both are
  // of one episode.
  if (next.first_episode_ == last_episode_) {
    for (std::size_t c = 0; c < ns; ++c) {
      if (std::isnan(next.first_[c]) || std::isnan(last_[c])) continue;
      bin_delta(options_, next.first_[c] - last_[c], deltas_.data() + c * options_.bins,
                out_of_range_[c]);
    }
  } else {
    ++boundaries_;
  }
  boundaries_ += next.boundaries_;
  steps_ += next.steps_;
  last_episode_ = next.last_episode_;
  if (next.block_steps_ > 0) {
    last_.assign(next.buffer_.begin() + (next.block_steps_ - 1) * ns,
                 next.buffer_.begin() + next.block_steps_ * ns);
  } else {
    last_ = next.last_;
  }
}

namespace {

// The upper triangle (i < j) of an ns x ns matrix, row by row, and back.
std::vector<double> upper_triangle(const std::vector<double>& m, std::size_t ns) {
  std::vector<double> out;
  if (m.empty()) return out;
  out.reserve(ns * (ns - 1) / 2);
  for (std::size_t i = 0; i < ns; ++i) {
    out.insert(out.end(), m.begin() + static_cast<long>(i * ns + i + 1),
               m.begin() + static_cast<long>((i + 1) * ns));
  }
  return out;
}

std::vector<double> from_upper_triangle(const std::vector<double>& t, std::size_t ns) {
  std::vector<double> m;
  if (t.empty()) return m;
  if (t.size() != ns * (ns - 1) / 2) throw std::runtime_error("a packed triangle has a bad size");
  m.assign(ns * ns, 0.0);
  std::size_t k = 0;
  for (std::size_t i = 0; i < ns; ++i) {
    for (std::size_t j = i + 1; j < ns; ++j) m[i * ns + j] = t[k++];
  }
  return m;
}

}  // namespace

void SenseStatistics::pack(std::vector<std::byte>& out) const {
  detail::Packer p(out);
  p.put(static_cast<std::uint64_t>(sense_count_));
  p.put(static_cast<std::uint64_t>(options_.bins));
  p.put(options_.value_low);
  p.put(options_.value_high);
  p.put(static_cast<std::uint64_t>(steps_));
  p.put(upper_triangle(pairs_, sense_count_));
  p.put(values_);
  p.put(deltas_);
  p.put(out_of_range_);
  p.put(minimum_);
  p.put(maximum_);
  p.put(upper_triangle(counts_, sense_count_));
  p.put(static_cast<std::uint64_t>(full_steps_));
  p.put(first_);
  p.put(last_);
  p.put(std::vector<double>(buffer_.begin(),
                            buffer_.begin() + static_cast<long>(block_steps_ * sense_count_)));
  p.put(std::vector<std::uint8_t>(starts_.begin(),
                                  starts_.begin() + static_cast<long>(block_steps_)));
  p.put(first_episode_);
  p.put(last_episode_);
  p.put(static_cast<std::uint64_t>(boundaries_));
}

void SenseStatistics::unpack(std::span<const std::byte> in) {
  detail::Unpacker u(in);
  const auto ns = u.get<std::uint64_t>(), bins = u.get<std::uint64_t>();
  const auto low = u.get<double>(), high = u.get<double>();
  if (ns != sense_count_ || bins != options_.bins || low != options_.value_low ||
      high != options_.value_high) {
    throw std::runtime_error("packed statistics of another sense count or binning");
  }
  steps_ = u.get<std::uint64_t>();
  std::vector<double> triangle;
  u.get(triangle);
  pairs_ = from_upper_triangle(triangle, ns);
  if (pairs_.empty()) pairs_.assign(ns * ns, 0.0);
  u.get(values_);
  u.get(deltas_);
  u.get(out_of_range_);
  u.get(minimum_);
  u.get(maximum_);
  u.get(triangle);
  counts_ = from_upper_triangle(triangle, ns);
  full_steps_ = u.get<std::uint64_t>();
  u.get(first_);
  u.get(last_);
  std::vector<double> buffered;
  std::vector<std::uint8_t> starts;
  u.get(buffered);
  u.get(starts);
  first_episode_ = u.get<std::int64_t>();
  last_episode_ = u.get<std::int64_t>();
  boundaries_ = u.get<std::uint64_t>();
  block_steps_ = starts.size();
  if (values_.size() != ns * bins || deltas_.size() != ns * bins || out_of_range_.size() != ns ||
      minimum_.size() != ns || maximum_.size() != ns || block_steps_ >= kBlockSteps ||
      buffered.size() != block_steps_ * ns || !u.done()) {
    throw std::runtime_error("packed statistics are malformed");
  }
  buffer_.assign(ns * kBlockSteps, 0.0);
  std::copy(buffered.begin(), buffered.end(), buffer_.begin());
  starts_.assign(kBlockSteps, 0);
  std::copy(starts.begin(), starts.end(), starts_.begin());
}

std::vector<double> SenseStatistics::pair_sums() const {
  std::vector<double> sums = pairs_;
  std::vector<double> counts = counts_;
  std::size_t full = full_steps_;
  std::vector<double> rest(sense_count_ * block_steps_);
  transpose_buffer(0, sense_count_, rest.data(), block_steps_);
  accumulate(rest.data(), block_steps_, block_steps_, sums.data(), counts, full);
  for (std::size_t i = 0; i < sense_count_; ++i) {
    for (std::size_t j = 0; j < i; ++j) sums[i * sense_count_ + j] = sums[j * sense_count_ + i];
  }
  return sums;
}

std::vector<double> SenseStatistics::pair_counts() const {
  if (!has_missing()) return {};
  // The buffered steps are counted as pair_sums() sums them (their sums are thrown away).
  std::vector<double> sums(pairs_.size(), 0.0);
  std::vector<double> counts = counts_;
  std::size_t full = full_steps_;
  std::vector<double> rest(sense_count_ * block_steps_);
  transpose_buffer(0, sense_count_, rest.data(), block_steps_);
  accumulate(rest.data(), block_steps_, block_steps_, sums.data(), counts, full);
  const std::size_t ns = sense_count_;
  for (std::size_t i = 0; i < ns; ++i) {
    counts[i * ns + i] = 0.0;
    for (std::size_t j = i + 1; j < ns; ++j) {
      counts[i * ns + j] += static_cast<double>(full);
      counts[j * ns + i] = counts[i * ns + j];
    }
  }
  return counts;
}

bool SenseStatistics::has_missing() const {
  return !counts_.empty() || any_missing(buffer_.data(), block_steps_ * sense_count_);
}

double SenseStatistics::minimum(std::size_t c) const {
  double low = minimum_[c], high = maximum_[c];
  if (block_steps_ > 0) extremes(buffer_.data() + c, block_steps_, sense_count_, low, high);
  return low;
}

double SenseStatistics::maximum(std::size_t c) const {
  double low = minimum_[c], high = maximum_[c];
  if (block_steps_ > 0) extremes(buffer_.data() + c, block_steps_, sense_count_, low, high);
  return high;
}

std::vector<std::uint64_t> SenseStatistics::value_histogram(std::size_t c) const {
  const std::size_t nb = options_.bins;
  std::vector<std::uint64_t> values(values_.begin() + c * nb, values_.begin() + (c + 1) * nb);
  std::vector<std::uint64_t> deltas(nb, 0);
  std::uint64_t outside = 0;
  bin_buffered(c, c + 1, values.data(), deltas.data(), &outside);
  return values;
}

std::vector<std::uint64_t> SenseStatistics::delta_histogram(std::size_t c) const {
  const std::size_t nb = options_.bins;
  std::vector<std::uint64_t> values(nb, 0);
  std::vector<std::uint64_t> deltas(deltas_.begin() + c * nb, deltas_.begin() + (c + 1) * nb);
  std::uint64_t outside = 0;
  bin_buffered(c, c + 1, values.data(), deltas.data(), &outside);
  return deltas;
}

std::uint64_t SenseStatistics::out_of_range(std::size_t c) const {
  std::vector<std::uint64_t> values(options_.bins, 0), deltas(options_.bins, 0);
  std::uint64_t outside = out_of_range_[c];
  bin_buffered(c, c + 1, values.data(), deltas.data(), &outside);
  return outside;
}

}  // namespace critter
