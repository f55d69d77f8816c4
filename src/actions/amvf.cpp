#include "critter/amvf.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <thread>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "actions/amvf_tree.hpp"
#include "actions/motion_lanes.hpp"
#include "critter/error.hpp"
#include "util/in_order.hpp"
#include "util/pack.hpp"
#include "util/threads.hpp"

namespace critter {

ActionBoxes::ActionBoxes(std::size_t action_count, std::size_t per_component,
                         std::vector<double> ranges)
    : action_count_(action_count),
      per_component_(per_component),
      count_(1),
      ranges_(std::move(ranges)) {
  if (per_component == 0) throw InputError("boxes_per_component must be at least 1");
  if (ranges_.empty()) ranges_.assign(action_count, 1.0);
  if (ranges_.size() != action_count) {
    throw InputError(
        fmt::format("{} box ranges for {} action components", ranges_.size(), action_count));
  }
  for (double r : ranges_) {
    if (!(r > 0.0 && r <= 1.0)) throw InputError(fmt::format("box range {} is not in (0, 1]", r));
  }
  for (std::size_t k = 0; k < action_count; ++k) {
    count_ *= per_component;
    if (count_ > 10'000'000) {
      throw InputError(
          fmt::format("{} action components with {} boxes each make more than 10^7 "
                      "boxes; use fewer boxes per component",
                      action_count, per_component));
    }
  }
}

std::vector<double> ActionBoxes::center(std::size_t box) const {
  std::vector<double> out(action_count_);
  const auto n = static_cast<double>(per_component_);
  for (std::size_t k = action_count_; k-- > 0;) {
    const std::size_t index = box % per_component_;
    box /= per_component_;
    // (2k + 1 - n) / n: exactly symmetric about 0, and exactly 0 in the middle.
    out[k] = ranges_[k] * ((2.0 * static_cast<double>(index) + 1.0 - n) / n);
  }
  return out;
}

std::vector<std::size_t> ActionBoxes::intervals(std::size_t box) const {
  std::vector<std::size_t> out(action_count_);
  for (std::size_t k = action_count_; k-- > 0;) {
    out[k] = box % per_component_;
    box /= per_component_;
  }
  return out;
}

namespace {
// The grids among which ActionMagnitudes::boxes_per_component chooses, the paper's first.
constexpr std::array<std::size_t, 3> kGrids = {kPaperBoxesPerComponent, 9, 7};
constexpr std::size_t kMostGridComponents = 4;
}  // namespace

ActionMagnitudes::ActionMagnitudes(std::size_t action_count)
    : action_count_(action_count), bins_(action_count * kBins, 0) {
  if (action_count == 0 || action_count > kMostGridComponents) return;
  for (std::size_t per : kGrids) {
    grids_.emplace_back(action_count, per);
    grid_counts_.emplace_back(grids_.back().count(), 0);
  }
}

namespace {

// ActionMagnitudes::count's loop over `rows` actions of na components, with na (and so the number
// of grids) fixed where it is known (kAnyCount: given at run time), so that the loops unroll.
constexpr std::size_t kAnyCount = 0;

template <std::size_t kCount>
void count_magnitudes(const double* actions, std::size_t rows, std::size_t na, std::uint64_t* bins,
                      std::size_t bin_count, std::span<std::uint64_t* const> grid_counts) {
  // Up to kMostGridComponents components have every grid.
  static_assert(kCount <= kMostGridComponents);
  std::size_t grids = grid_counts.size();
  if constexpr (kCount != kAnyCount) {
    na = kCount;
    grids = kGrids.size();
  }
  // Positions are clamped to the last bin before they are truncated, which gives that bin to
  // the same positions as clamping the bin would, and lets a signed conversion (one
  // instruction) take the place of an unsigned one.
  const auto bin = [](double position, double last) {
    return static_cast<std::size_t>(static_cast<std::int64_t>(std::min(position, last)));
  };
  for (std::size_t r = 0; r < rows; ++r) {
    const double* action = actions + r * na;
    for (std::size_t k = 0; k < na; ++k) {
      const double position = std::abs(action[k]) * static_cast<double>(bin_count);
      ++bins[k * bin_count + bin(position, static_cast<double>(bin_count - 1))];
    }
    // ActionBoxes::box_of of each grid, whose ranges are all 1.
    for (std::size_t g = 0; g < grids; ++g) {
      const std::size_t per = kGrids[g];
      const auto n = static_cast<double>(per);
      std::size_t box = 0;
      for (std::size_t k = 0; k < na; ++k) {
        const double position = (action[k] + 1.0) * 0.5 * n;
        box = box * per + (position <= 0.0 ? 0 : bin(position, static_cast<double>(per - 1)));
      }
      ++grid_counts[g][box];
    }
  }
}

}  // namespace

void ActionMagnitudes::count(const double* actions, std::size_t rows) {
  // Every pointer and size in locals: a store into the counts could otherwise be taken to change
  // them, and each would be loaded again after every count.
  std::array<std::uint64_t*, kGrids.size()> counts{};
  for (std::size_t g = 0; g < grids_.size(); ++g) counts[g] = grid_counts_[g].data();
  const std::span<std::uint64_t* const> grids(counts.data(), grids_.size());
  std::uint64_t* const bins = bins_.data();
  switch (action_count_) {
    case 1:
      return count_magnitudes<1>(actions, rows, 1, bins, kBins, grids);
    case 2:
      return count_magnitudes<2>(actions, rows, 2, bins, kBins, grids);
    case 3:
      return count_magnitudes<3>(actions, rows, 3, bins, kBins, grids);
    default:
      return count_magnitudes<kAnyCount>(actions, rows, action_count_, bins, kBins, grids);
  }
}

std::size_t ActionMagnitudes::boxes_per_component() const {
  for (std::size_t g = 0; g < grids_.size(); ++g) {
    std::vector<std::uint64_t> used;
    for (std::uint64_t c : grid_counts_[g]) {
      if (c > 0) used.push_back(c);
    }
    // Actions spread over the whole action space, or the paper's boxes.
    if (g == 0 && 10 * used.size() < 9 * grid_counts_[g].size()) return kGrids[0];
    if (used.empty()) continue;
    std::nth_element(used.begin(), used.begin() + static_cast<long>(used.size() / 2), used.end());
    if (used[used.size() / 2] >= kStepsPerBox) return kGrids[g];
  }
  return grids_.empty() ? kGrids[0] : kGrids.back();
}

void ActionMagnitudes::add(const HistoryChunk& chunk) {
  const std::size_t na = action_count_;
  if (chunk.steps == 0 || na == 0) return;
  // Each action is counted once the next step shows it produced something: the one kept from
  // before, then every row but the last, which is kept.
  if (!pending_.empty()) count(pending_.data(), 1);
  count(chunk.actions.data(), chunk.steps - 1);
  const auto last = chunk.action(chunk.steps - 1);
  pending_.assign(last.begin(), last.end());
}

void ActionMagnitudes::merge(const ActionMagnitudes& next) {
  if (next.pending_.empty()) return;
  // This part's last action produced next's first step.
  if (!pending_.empty()) count(pending_.data(), 1);
  for (std::size_t k = 0; k < bins_.size(); ++k) bins_[k] += next.bins_[k];
  for (std::size_t g = 0; g < grid_counts_.size(); ++g) {
    for (std::size_t b = 0; b < grid_counts_[g].size(); ++b) {
      grid_counts_[g][b] += next.grid_counts_[g][b];
    }
  }
  pending_ = next.pending_;
}

void ActionMagnitudes::pack(std::vector<std::byte>& out) const {
  detail::Packer p(out);
  p.put(bins_);
  p.put(pending_);
  for (const auto& counts : grid_counts_) p.put(counts);
}

void ActionMagnitudes::unpack(std::span<const std::byte> in) {
  detail::Unpacker u(in);
  u.get(bins_);
  u.get(pending_);
  bool grids_fit = true;
  for (std::size_t g = 0; g < grid_counts_.size(); ++g) {
    u.get(grid_counts_[g]);
    grids_fit = grids_fit && grid_counts_[g].size() == grids_[g].count();
  }
  if (bins_.size() != action_count_ * kBins || !grids_fit ||
      (!pending_.empty() && pending_.size() != action_count_) || !u.done()) {
    throw std::runtime_error("packed action magnitudes are malformed");
  }
}

std::vector<double> ActionMagnitudes::box_ranges(std::size_t per_component) const {
  std::vector<double> out(action_count_, 1.0);
  if (per_component == 0) return out;
  // The last box begins at 1 - 2 / per_component: bins from there on.
  const double edge = 1.0 - 2.0 / static_cast<double>(per_component);
  const auto first_last = static_cast<std::size_t>(std::ceil(edge * static_cast<double>(kBins)));
  for (std::size_t k = 0; k < action_count_; ++k) {
    const std::uint64_t* bins = bins_.data() + k * kBins;
    std::uint64_t total = 0, reaching = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
      total += bins[b];
      reaching += b >= first_last ? bins[b] : 0;
    }
    // At least 2% reach the last box (reaching / total >= 1 / 50): the paper's boxes.
    if (total == 0 || 50 * reaching >= total) continue;
    const auto rank = static_cast<std::uint64_t>(std::ceil(0.98 * static_cast<double>(total)));
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBins; ++b) {
      seen += bins[b];
      if (seen >= rank) {
        out[k] = static_cast<double>(b + 1) / static_cast<double>(kBins);
        break;
      }
    }
  }
  return out;
}

AmvfAccumulator::AmvfAccumulator(const MotionDetectors& detectors, std::size_t action_count,
                                 AmvfOptions options, std::vector<double> box_ranges)
    : detectors_(&detectors),
      boxes_(
          action_count,
          options.boxes_per_component == 0 ? kPaperBoxesPerComponent : options.boxes_per_component,
          std::move(box_ranges)),
      scratch_(2 * detectors.size()) {}

void AmvfAccumulator::credit(std::span<const double> previous, std::span<const double> action,
                             std::span<const double> current) {
  detectors_->field(previous, current, scratch_);
  Box& box = sums_[boxes_.box_of(action)];
  if (box.sum.empty()) box.sum.assign(scratch_.size(), 0.0);
  double norm = 0.0;
  for (std::size_t k = 0; k < scratch_.size(); ++k) {
    // A unit whose motion is missing (NaN, both values) is counted as missing, not as still.
    if (std::isnan(scratch_[k])) {
      if (box.missing.empty()) box.missing.assign(scratch_.size() / 2, 0);
      if (k % 2 == 0) ++box.missing[k / 2];
      continue;
    }
    box.sum[k] += scratch_[k];
    norm += scratch_[k] * scratch_[k];
  }
  box.squared_norms += norm;
  ++box.count;
  ++transitions_;
}

void AmvfAccumulator::add(std::span<const double> senses, std::span<const double> action,
                          std::int64_t episode) {
  if (action.size() != boxes_.action_count()) {
    throw InputError(fmt::format("a step has {} action components; the boxes are for {}",
                                 action.size(), boxes_.action_count()));
  }
  // The change from the last step to this one was produced by the last step's action.
  if (last_senses_.empty()) {
    first_senses_.assign(senses.begin(), senses.end());
    first_episode_ = episode;
  } else if (episode == last_episode_) {
    credit(last_senses_, last_action_, senses);
  }
  last_senses_.assign(senses.begin(), senses.end());
  last_action_.assign(action.begin(), action.end());
  last_episode_ = episode;
}

namespace {

// Adds the fields of transitions [0, steps) to their boxes' sums: value k of transition t,
// values[k * stride + t], to sums[t][k] for k < count, where sums[t] is not null. Each sum takes
// its values in the order of the transitions, so the bits are those of adding step by step.
void add_fields_portable(const double* values, std::size_t stride, std::size_t count,
                         std::size_t steps, double* const* sums) {
  for (std::size_t t = 0; t < steps; ++t) {
    double* sum = sums[t];
    if (sum == nullptr) continue;
    for (std::size_t k = 0; k < count; ++k) sum[k] += values[k * stride + t];
  }
}

#if defined(__x86_64__)
// The same, on tiles of eight values of eight transitions: eight rows' lanes, turned into each
// transition's eight values (steps rounded up to eight are read; sums past steps must be null).
//
// (GCC 12's unmasked AVX-512 intrinsics pass an "undefined" vector as their masked-off source,
// which -Wmaybe-uninitialized takes for a read of an uninitialized value.)
#if !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
__attribute__((target("avx512f"))) void add_fields_avx512(const double* values, std::size_t stride,
                                                          std::size_t count, std::size_t steps,
                                                          double* const* sums) {
  const std::size_t whole = count / 8 * 8;
  for (std::size_t t = 0; t < steps; t += 8) {
    double* const* tile_sums = sums + t;
    for (std::size_t k = 0; k < whole; k += 8) {
      const double* tile = values + k * stride + t;
      __m512d row[8];
      for (std::size_t j = 0; j < 8; ++j) row[j] = _mm512_loadu_pd(tile + j * stride);
      // Pairs of rows, then pairs of pairs, then the halves: row j lane i goes to lane j of
      // column i.
      __m512d pair[8], quad[8];
      for (std::size_t j = 0; j < 8; j += 2) {
        pair[j] = _mm512_unpacklo_pd(row[j], row[j + 1]);      // lanes 0, 2, 4, 6
        pair[j + 1] = _mm512_unpackhi_pd(row[j], row[j + 1]);  // lanes 1, 3, 5, 7
      }
      for (std::size_t j = 0; j < 2; ++j) {
        // Of rows 0-3 and of rows 4-7: lanes {0, 4} and {2, 6} (j = 0), or {1, 5} and {3, 7}.
        quad[j] = _mm512_shuffle_f64x2(pair[j], pair[j + 2], 0x88);
        quad[j + 2] = _mm512_shuffle_f64x2(pair[j], pair[j + 2], 0xdd);
        quad[j + 4] = _mm512_shuffle_f64x2(pair[j + 4], pair[j + 6], 0x88);
        quad[j + 6] = _mm512_shuffle_f64x2(pair[j + 4], pair[j + 6], 0xdd);
      }
      __m512d column[8];
      for (std::size_t j = 0; j < 2; ++j) {
        column[j] = _mm512_shuffle_f64x2(quad[j], quad[j + 4], 0x88);
        column[j + 4] = _mm512_shuffle_f64x2(quad[j], quad[j + 4], 0xdd);
        column[j + 2] = _mm512_shuffle_f64x2(quad[j + 2], quad[j + 6], 0x88);
        column[j + 6] = _mm512_shuffle_f64x2(quad[j + 2], quad[j + 6], 0xdd);
      }
      for (std::size_t i = 0; i < 8; ++i) {
        double* sum = tile_sums[i];
        if (sum == nullptr) continue;
        _mm512_storeu_pd(sum + k, _mm512_add_pd(_mm512_loadu_pd(sum + k), column[i]));
      }
    }
    for (std::size_t i = 0; i < 8; ++i) {
      double* sum = tile_sums[i];
      if (sum == nullptr) continue;
      for (std::size_t k = whole; k < count; ++k) sum[k] += values[k * stride + t + i];
    }
  }
}
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

void add_fields(const double* values, std::size_t stride, std::size_t count, std::size_t steps,
                double* const* sums) {
#if defined(__x86_64__)
  if (detail::motion_lanes() == 8) return add_fields_avx512(values, stride, count, steps, sums);
#endif
  add_fields_portable(values, stride, count, steps, sums);
}

}  // namespace

void AmvfAccumulator::add(const HistoryChunk& chunk) {
  std::size_t row = 0;
  // The first step of all, and a chunk with the wrong action count, step by step.
  if (last_senses_.empty() || chunk.action_count != boxes_.action_count()) {
    if (chunk.steps > 0) add(chunk.sense(0), chunk.action(0), chunk.episode(0));
    row = 1;
  }
  const std::size_t ns = chunk.sense_count, na = chunk.action_count;
  // Blocks of transitions whose fields, with the detectors' units as rows, fit a 256 KB cache.
  const std::size_t units = std::max<std::size_t>(detectors_->size(), 1);
  const std::size_t block = std::clamp<std::size_t>(16384 / units / 8 * 8, 8, 256);
  // The boxes met lately, by their ids' last bits: every box, when there are at most 4096. (Local:
  // merge and unpack replace the boxes.)
  std::vector<std::pair<std::size_t, Box*>> cache(
      std::min<std::size_t>(std::bit_ceil(boxes_.count()), 4096));
  const auto box_for = [&](std::size_t id) -> Box& {
    auto& [cached, box] = cache[id & (cache.size() - 1)];
    if (box == nullptr || cached != id) {
      box = &sums_[id];
      cached = id;
      if (box->sum.empty()) box->sum.assign(2 * detectors_->size(), 0.0);
    }
    return *box;
  };
  // The blocks' fields, made in room of this thread's: pass 2 makes new accumulators for every
  // segment, and room of their own was allocated and cleared again each time.
  thread_local MotionDetectors::Fields fields;
  thread_local std::vector<double*> sums;  // each transition's box's sums (null: not credited)
  while (row < chunk.steps) {
    const std::size_t steps = std::min(block, chunk.steps - row);
    const std::span<const double> previous =
        row == 0 ? std::span<const double>(last_senses_) : chunk.sense(row - 1);
    const std::span<const double> rows(chunk.senses.data() + row * ns, steps * ns);
    if (!detectors_->fields(previous, rows, ns, steps, fields)) {
      // A missing reading or motion: field() tells which, step by step.
      for (std::size_t r = row; r < row + steps; ++r) {
        add(chunk.sense(r), chunk.action(r), chunk.episode(r));
      }
      row += steps;
      continue;
    }
    const std::size_t values = 2 * detectors_->size(), stride = fields.stride;
    const double* norms = fields.values.data() + values * stride;
    std::int64_t episode = last_episode_;
    const double* action = last_action_.data();
    // Each transition's box, then their fields added to the boxes' sums all at once.
    sums.assign((steps + 7) / 8 * 8, nullptr);  // the fields' rows hold as many lanes
    for (std::size_t t = 0; t < steps; ++t) {
      const std::int64_t now = chunk.episode(row + t);
      if (now == episode) {
        Box& box = box_for(boxes_.box_of({action, na}));
        sums[t] = box.sum.data();
        box.squared_norms += norms[t];
        ++box.count;
        ++transitions_;
      }
      episode = now;
      action = chunk.actions.data() + (row + t) * na;
    }
    add_fields(fields.values.data(), stride, values, steps, sums.data());
    row += steps;
    const std::size_t last = row - 1;
    last_senses_.assign(chunk.sense(last).begin(), chunk.sense(last).end());
    last_action_.assign(chunk.action(last).begin(), chunk.action(last).end());
    last_episode_ = chunk.episode(last);
  }
}

void AmvfAccumulator::merge(const AmvfAccumulator& next) {
  if (next.last_senses_.empty()) return;
  if (last_senses_.empty()) {
    sums_ = next.sums_;
    transitions_ = next.transitions_;
    first_senses_ = next.first_senses_;
    last_senses_ = next.last_senses_;
    last_action_ = next.last_action_;
    first_episode_ = next.first_episode_;
    last_episode_ = next.last_episode_;
    return;
  }
  if (next.first_episode_ == last_episode_) credit(last_senses_, last_action_, next.first_senses_);
  for (const auto& [id, box] : next.sums_) {
    Box& mine = sums_[id];
    if (mine.sum.empty()) mine.sum.assign(box.sum.size(), 0.0);
    for (std::size_t k = 0; k < box.sum.size(); ++k) mine.sum[k] += box.sum[k];
    mine.squared_norms += box.squared_norms;
    mine.count += box.count;
    if (!box.missing.empty()) {
      if (mine.missing.empty()) mine.missing.assign(box.missing.size(), 0);
      for (std::size_t u = 0; u < box.missing.size(); ++u) mine.missing[u] += box.missing[u];
    }
  }
  transitions_ += next.transitions_;
  last_senses_ = next.last_senses_;
  last_action_ = next.last_action_;
  last_episode_ = next.last_episode_;
}

void AmvfAccumulator::pack(std::vector<std::byte>& out) const {
  detail::Packer p(out);
  p.put(static_cast<std::uint64_t>(transitions_));
  p.put(first_senses_);
  p.put(last_senses_);
  p.put(last_action_);
  p.put(first_episode_);
  p.put(last_episode_);
  p.put(static_cast<std::uint64_t>(sums_.size()));
  for (const auto& [id, box] : sums_) {
    p.put(static_cast<std::uint64_t>(id));
    p.put(static_cast<std::uint64_t>(box.count));
    p.put(box.sum);
    p.put(box.squared_norms);
    p.put(box.missing);
  }
}

void AmvfAccumulator::unpack(std::span<const std::byte> in) {
  detail::Unpacker u(in);
  transitions_ = u.get<std::uint64_t>();
  u.get(first_senses_);
  u.get(last_senses_);
  u.get(last_action_);
  first_episode_ = u.get<std::int64_t>();
  last_episode_ = u.get<std::int64_t>();
  sums_.clear();
  const auto boxes = u.get<std::uint64_t>();
  for (std::uint64_t k = 0; k < boxes; ++k) {
    const auto id = u.get<std::uint64_t>();
    Box& box = sums_[id];
    box.count = u.get<std::uint64_t>();
    u.get(box.sum);
    u.get(box.squared_norms);
    u.get(box.missing);
    if (id >= boxes_.count() || box.sum.size() != scratch_.size() ||
        (!box.missing.empty() && box.missing.size() != scratch_.size() / 2)) {
      throw std::runtime_error("packed motion field sums are malformed");
    }
  }
  if (last_action_.size() != (last_senses_.empty() ? 0 : boxes_.action_count()) || !u.done()) {
    throw std::runtime_error("packed motion field sums are malformed");
  }
}

std::vector<double> AmvfAccumulator::mean_field(std::size_t box) const {
  const auto it = sums_.find(box);
  std::vector<double> out(2 * detectors_->size(), 0.0);
  if (it == sums_.end() || it->second.count == 0) return out;
  const Box& sums = it->second;
  if (sums.missing.empty()) {
    const double scale = 1.0 / static_cast<double>(sums.count);
    for (std::size_t k = 0; k < out.size(); ++k) out[k] = sums.sum[k] * scale;
    return out;
  }
  // Each unit's mean over the steps at which its motion was seen.
  for (std::size_t k = 0; k < out.size(); ++k) {
    const std::size_t seen = sums.count - sums.missing[k / 2];
    out[k] = seen > 0 ? sums.sum[k] / static_cast<double>(seen) : 0.0;
  }
  return out;
}

namespace detail {

void AmvfParts::merge(const AmvfParts& next) {
  for (std::size_t a = 0; a < parts.size(); ++a) parts[a].merge(next.parts[a]);
}

void AmvfParts::pack(std::vector<std::byte>& out) const {
  Packer p(out);
  for (const auto& part : parts) {
    p.put_nested([&](Bytes& into) { part.pack(into); });
  }
}

void AmvfParts::unpack(std::span<const std::byte> in) {
  Unpacker u(in);
  for (auto& part : parts) part.unpack(u.get_view());
  if (!u.done()) throw std::runtime_error("packed motion field sums are malformed");
}

SegmentTree<AmvfParts> amvf_tree(std::span<const MotionDetectors> detectors,
                                 std::size_t sense_count, std::size_t action_count,
                                 const AmvfOptions& options,
                                 const std::function<bool(HistoryChunk&, std::size_t)>& read,
                                 std::size_t threads, const std::vector<double>& box_ranges,
                                 std::size_t first_segment, std::size_t segment_steps) {
  SegmentTree<AmvfParts> tree;
  if (detectors.empty()) return tree;
  const std::size_t ns = sense_count;
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  // Fills a segment with the next segment_steps steps (fewer at the end of the history); a read
  // that returns them all at once goes straight into the segment.
  HistoryChunk more;
  auto fill = [&](HistoryChunk& segment) {
    segment.steps = 0;
    while (segment.steps < segment_steps) {
      HistoryChunk& into = segment.steps == 0 ? segment : more;
      if (!read(into, segment_steps - segment.steps)) break;
      if (into.sense_count != ns || into.action_count != action_count) {
        throw InputError(fmt::format(
            "a chunk has {} senses and {} action components; the detectors are for {} and {}",
            into.sense_count, into.action_count, ns, action_count));
      }
      if (&into == &more) {
        segment.senses.insert(segment.senses.end(), more.senses.begin(),
                              more.senses.begin() + static_cast<long>(more.steps * ns));
        segment.actions.insert(segment.actions.end(), more.actions.begin(),
                               more.actions.begin() + static_cast<long>(more.steps * action_count));
        segment.episodes.insert(segment.episodes.end(), more.episodes.begin(), more.episodes.end());
        segment.steps += more.steps;
      }
    }
    return segment.steps;
  };
  // A segment, read by whichever thread is free, while up to `threads` - 1 segments before it are
  // credited, each on a thread of its own.
  struct Slot {
    HistoryChunk segment;
    AmvfParts parts;
    std::size_t index = 0;
  };
  std::size_t index = first_segment;
  bool more_to_read = true;
  // A segment's steps go back once credited: one waiting for the one ahead of it to be done
  // keeps its sums alone.
  Recycled<HistoryChunk> spare_segments;
  in_order_on_workers<Slot>(
      threads,
      [&](Slot& slot) {
        if (!more_to_read) return false;
        slot.segment = spare_segments.take();
        const std::size_t steps = fill(slot.segment);
        more_to_read = steps == segment_steps;
        slot.index = index++;
        slot.parts.parts.clear();
        for (const auto& d : detectors) {
          slot.parts.parts.emplace_back(d, action_count, options, box_ranges);
        }
        return steps > 0;
      },
      [&](Slot& slot) {
        for (auto& part : slot.parts.parts) part.add(slot.segment);
        spare_segments.give(std::move(slot.segment));
      },
      [&](Slot& slot) { tree.push(slot.index, 1, std::move(slot.parts)); });
  return tree;
}

}  // namespace detail

std::vector<AmvfAccumulator> accumulate_amvf(
    std::span<const MotionDetectors> detectors, std::size_t sense_count, std::size_t action_count,
    const AmvfOptions& options, const std::function<bool(HistoryChunk&, std::size_t)>& read,
    std::size_t threads, const std::vector<double>& box_ranges) {
  auto whole = detail::amvf_tree(detectors, sense_count, action_count, options, read, threads,
                                 box_ranges, 0, detail::segment_steps(sense_count + action_count))
                   .result();
  if (whole) return std::move(whole->parts);
  std::vector<AmvfAccumulator> empty;
  for (const auto& d : detectors) empty.emplace_back(d, action_count, options, box_ranges);
  return empty;
}

}  // namespace critter
