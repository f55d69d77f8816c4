// The World interface: a robot that senses and acts. The simulators (the paper's critter world,
// and later the tank and the roving eye) implement it, and so does anything that the turn/travel
// diagnosis (Pierce 1991, §4.8) must drive. The learner never sees a World: it sees histories.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "critter/history.hpp"

namespace critter {

class World {
 public:
  virtual ~World() = default;

  // The world's name as given to `--world`.
  virtual std::string name() const = 0;
  // Names of the sense and action components, in history column order.
  virtual const HistoryHeader& header() const = 0;
  std::size_t sense_count() const { return header().sense_count(); }
  std::size_t action_count() const { return header().action_count(); }

  // Puts the robot in a start state drawn from the seed (the same seed, the same start).
  virtual void reset(std::uint64_t seed) = 0;
  // Writes the current sense vector (sense_count() values) into out.
  virtual void sense(std::span<double> out) const = 0;
  // Carries out one motor command: action_count() values, each in [-1, 1] (InputError
  // otherwise).
  virtual void act(std::span<const double> action) = 0;

  // Truth that only tests, scoring, figures and reports may read, never the learner.
  // The pose or other hidden state, as numbers (the critter: x, y, heading in radians).
  virtual std::vector<double> state() const = 0;
  // Whether the last act() met a wall or an obstacle, as a bumper would tell a controller: for
  // the policies that react to it (Policy::drive), never the learner. A world without walls
  // never meets one.
  virtual bool touched() const { return false; }
  // The truth file, as JSON text: every sense's kind and geometry, every action's meaning, the
  // parameters. The report's measures read "format": "critter-truth", "world", "senses" (each
  // with "index", "name", "modality", and "direction_deg" or "position" where it has one) and
  // "motion" ("turn_deg", "advance", "lateral" coefficients per action component,
  // "advance_forward_only"); anything else is free.
  virtual std::string truth() const = 0;
  // A picture of the world with the path of states given (Figure 1 of the paper), as SVG.
  virtual std::string figure_svg(std::span<const std::vector<double>> path) const = 0;
};

}  // namespace critter
