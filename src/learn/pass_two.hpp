// What pass 2 adds its steps with, as learn makes it from a model (internal): shared by learn and
// by the ceiling that `learn --timings` sets pass 2 against, so that both time the same work.
#pragma once

#include <span>
#include <vector>

#include "actions/amvf_tree.hpp"
#include "critter/amvf.hpp"
#include "critter/learn.hpp"
#include "critter/motion.hpp"

namespace critter::detail {

// One set of motion detectors per sensorium.
inline std::vector<MotionDetectors> pass_two_detectors(const Model& model) {
  std::vector<MotionDetectors> detectors;
  for (const auto& s : model.sensoria) {
    detectors.emplace_back(s.formation, model.options.motion, s.motion_levels);
  }
  return detectors;
}

// The model's amvf options with the boxes per component pass 1 chose.
inline AmvfOptions pass_two_amvf(const Model& model) {
  AmvfOptions amvf = model.options.amvf;
  amvf.boxes_per_component = model.boxes_per_component;
  return amvf;
}

// One empty accumulator per set of detectors (which must outlive them).
inline AmvfParts pass_two_parts(const Model& model, std::span<const MotionDetectors> detectors) {
  AmvfParts parts;
  for (const auto& d : detectors) {
    parts.parts.emplace_back(d, model.header.action_count(), pass_two_amvf(model),
                             model.box_ranges);
  }
  return parts;
}

}  // namespace critter::detail
