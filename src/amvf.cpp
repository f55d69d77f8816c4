#include "critter/amvf.hpp"

#include <fmt/format.h>

#include <cmath>

#include "critter/error.hpp"

namespace critter {

ActionBoxes::ActionBoxes(std::size_t action_count, std::size_t per_component)
    : action_count_(action_count), per_component_(per_component), count_(1) {
  if (per_component == 0) throw InputError("boxes_per_component must be at least 1");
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

std::size_t ActionBoxes::box_of(std::span<const double> action) const {
  std::size_t box = 0;
  const auto n = static_cast<double>(per_component_);
  for (std::size_t k = 0; k < action_count_; ++k) {
    const double position = (action[k] + 1.0) * 0.5 * n;
    std::size_t index = position <= 0.0 ? 0 : static_cast<std::size_t>(position);
    if (index >= per_component_) index = per_component_ - 1;
    box = box * per_component_ + index;
  }
  return box;
}

std::vector<double> ActionBoxes::center(std::size_t box) const {
  std::vector<double> out(action_count_);
  const auto n = static_cast<double>(per_component_);
  for (std::size_t k = action_count_; k-- > 0;) {
    const std::size_t index = box % per_component_;
    box /= per_component_;
    // (2k + 1 - n) / n: exactly symmetric about 0, and exactly 0 in the middle.
    out[k] = (2.0 * static_cast<double>(index) + 1.0 - n) / n;
  }
  return out;
}

AmvfAccumulator::AmvfAccumulator(const MotionDetectors& detectors, std::size_t action_count,
                                 AmvfOptions options)
    : detectors_(&detectors),
      boxes_(action_count, options.boxes_per_component),
      scratch_(2 * detectors.size()) {}

void AmvfAccumulator::credit(std::span<const double> previous, std::span<const double> action,
                             std::span<const double> current) {
  detectors_->field(previous, current, scratch_);
  Box& box = sums_[boxes_.box_of(action)];
  if (box.sum.empty()) box.sum.assign(scratch_.size(), 0.0);
  double norm = 0.0;
  for (std::size_t k = 0; k < scratch_.size(); ++k) {
    box.sum[k] += scratch_[k];
    norm += scratch_[k] * scratch_[k];
  }
  box.squared_norms += norm;
  ++box.count;
  ++transitions_;
}

void AmvfAccumulator::add(std::span<const double> senses, std::span<const double> action) {
  if (action.size() != boxes_.action_count()) {
    throw InputError(fmt::format("a step has {} action components; the boxes are for {}",
                                 action.size(), boxes_.action_count()));
  }
  // The change from the last step to this one was produced by the last step's action.
  if (last_senses_.empty()) {
    first_senses_.assign(senses.begin(), senses.end());
  } else {
    credit(last_senses_, last_action_, senses);
  }
  last_senses_.assign(senses.begin(), senses.end());
  last_action_.assign(action.begin(), action.end());
}

void AmvfAccumulator::add(const HistoryChunk& chunk) {
  for (std::size_t row = 0; row < chunk.steps; ++row) add(chunk.sense(row), chunk.action(row));
}

void AmvfAccumulator::merge(const AmvfAccumulator& next) {
  if (next.last_senses_.empty()) return;
  if (last_senses_.empty()) {
    sums_ = next.sums_;
    transitions_ = next.transitions_;
    first_senses_ = next.first_senses_;
    last_senses_ = next.last_senses_;
    last_action_ = next.last_action_;
    return;
  }
  credit(last_senses_, last_action_, next.first_senses_);
  for (const auto& [id, box] : next.sums_) {
    Box& mine = sums_[id];
    if (mine.sum.empty()) mine.sum.assign(box.sum.size(), 0.0);
    for (std::size_t k = 0; k < box.sum.size(); ++k) mine.sum[k] += box.sum[k];
    mine.squared_norms += box.squared_norms;
    mine.count += box.count;
  }
  transitions_ += next.transitions_;
  last_senses_ = next.last_senses_;
  last_action_ = next.last_action_;
}

std::vector<double> AmvfAccumulator::mean_field(std::size_t box) const {
  const auto it = sums_.find(box);
  std::vector<double> out(2 * detectors_->size(), 0.0);
  if (it == sums_.end() || it->second.count == 0) return out;
  const double scale = 1.0 / static_cast<double>(it->second.count);
  for (std::size_t k = 0; k < out.size(); ++k) out[k] = it->second.sum[k] * scale;
  return out;
}

}  // namespace critter
