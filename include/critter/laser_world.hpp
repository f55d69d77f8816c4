// A simulated laser range finder on the critter's body: the critter world's walls, obstacles,
// food disc and turn-and-advance motor, seen through a fan of range beams in physical units
// (cells) instead of the paper's 21 senses. It stands in for the real laser logs of issue 7:
// readings are not in [-1, 1], and a beam that meets nothing within max_range reads exactly
// max_range, the "no return" sentinel of a real scanner.
//
// Senses: beams k = 0 .. beams-1 at heading - fov/2 + k fov / (beams - 1), counterclockwise from
// the robot's right, as scanners order them. Motor: the critter's turn-and-advance.
#pragma once

#include <cstddef>
#include <vector>

#include "critter/critter_world.hpp"

namespace critter {

struct LaserWorldOptions {
  // Beams in the fan (2 to 4096).
  std::size_t beams = 180;
  // Angle the fan spans, degrees (at most 360).
  double fov_deg = 180.0;
  // Range beyond which a beam reports the sentinel max_range, cells.
  double max_range = 40.0;
  // The body, the world and the motor.
  CritterWorldOptions body;
  friend bool operator==(const LaserWorldOptions&, const LaserWorldOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, LaserWorldOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"beams", "Beams in the laser fan", 2, 4096}, o.beams);
  visit(OptionField{"fov_deg", "Angle the fan spans, degrees", 0, 360, true}, o.fov_deg);
  visit(OptionField{"max_range", "Range beyond which a beam reads this sentinel, cells", 0, 1e6,
                    true},
        o.max_range);
  visit(OptionField{"body", "The laser's body: the critter world's options"}, o.body);
}

class LaserWorld final : public World {
 public:
  // Throws InputError when an option is out of range.
  explicit LaserWorld(LaserWorldOptions options = {});

  std::string name() const override { return "laser"; }
  const HistoryHeader& header() const override { return header_; }
  void reset(std::uint64_t seed) override { body_.reset(seed); }
  void sense(std::span<double> out) const override;
  void act(std::span<const double> action) override { body_.act(action); }
  std::vector<double> state() const override { return body_.state(); }
  std::string truth() const override;
  std::string figure_svg(std::span<const std::vector<double>> path) const override {
    return body_.figure_svg(path);
  }

  // Beam k's direction relative to the heading, degrees counterclockwise.
  double beam_deg(std::size_t k) const { return beam_deg_[k]; }
  CritterWorld& body() { return body_; }

 private:
  LaserWorldOptions options_;
  CritterWorld body_;
  HistoryHeader header_;
  std::vector<double> beam_deg_;
};

}  // namespace critter
