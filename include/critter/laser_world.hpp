// A simulated laser range finder on the critter's body: the critter world's walls, obstacles,
// food disc and turn-and-advance motor, seen through a fan of range beams in physical units
// (cells) instead of the paper's 21 senses. It stands in for the real laser logs of issue 7:
// readings are not in [-1, 1], and a beam that meets nothing within max_range reads a "no return"
// sentinel, as a real scanner does: exactly max_range (sentinel max, the default) or 0 (sentinel
// zero). Beams may also be masked off (always 0), as a scanner's beams that look at the robot's
// own frame are: the truth file lists them, the learner has to find them.
//
// Senses: beams k = 0 .. beams-1 at heading - fov/2 + k fov / (beams - 1), counterclockwise from
// the robot's right, as scanners order them. Motor: the critter's turn-and-advance.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "critter/critter_world.hpp"

namespace critter {

// What a beam that meets nothing within max_range reads: max_range, or 0.
enum class LaserSentinel { max, zero };
template <>
inline constexpr std::array<std::string_view, 2> enum_names<LaserSentinel> = {"max", "zero"};

// Beam indices, as options: a list such as "0-24,300,657-681" (ranges inclusive; "" for none).
struct BeamList {
  std::vector<std::size_t> beams;
  friend bool operator==(const BeamList&, const BeamList&) = default;
};
// Throws InputError naming the part that is neither an index nor a range.
void parse_option(const OptionField& field, std::string_view text, BeamList& value);
std::string format_option(const BeamList& value);
std::string option_kind(const BeamList&);
inline void check_option(const OptionField&, const BeamList&) {}

struct LaserWorldOptions {
  // Beams in the fan (2 to 4096).
  std::size_t beams = 180;
  // Angle the fan spans, degrees (at most 360).
  double fov_deg = 180.0;
  // Range beyond which a beam reports the sentinel, cells.
  double max_range = 40.0;
  // What a beam that meets nothing within max_range reads.
  LaserSentinel sentinel = LaserSentinel::max;
  // Beams masked off (always 0), as a scanner's window hides them: the first ceil(masked / 2)
  // and the last floor(masked / 2) of the fan (masked_at_ends), and those of masked_beams.
  std::size_t masked = 0;
  BeamList masked_beams;
  // The body, the world and the motor.
  CritterWorldOptions body;
  friend bool operator==(const LaserWorldOptions&, const LaserWorldOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, LaserWorldOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"beams", "Beams in the laser fan", 2, 4096}, o.beams);
  visit(OptionField{"fov_deg", "Angle the fan spans, degrees", 0, 360, true}, o.fov_deg);
  visit(OptionField{"max_range", "Range beyond which a beam reads the no-return sentinel, cells", 0,
                    1e6, true},
        o.max_range);
  visit(OptionField{"sentinel", "What a beam with no return reads: max (max_range) or zero (0)"},
        o.sentinel);
  visit(OptionField{"masked",
                    "Beams masked off (always 0): the first N/2 and the last N/2 of the fan", 0,
                    4096},
        o.masked);
  visit(OptionField{"masked_beams",
                    "Further masked beams, a list such as 0-24,300,657-681 (\"\" for none)"},
        o.masked_beams);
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
  bool touched() const override { return body_.touched(); }
  std::string truth() const override;
  std::string figure_svg(std::span<const std::vector<double>> path) const override {
    return body_.figure_svg(path);
  }

  // Beam k's direction relative to the heading, degrees counterclockwise.
  double beam_deg(std::size_t k) const { return beam_deg_[k]; }
  CritterWorld& body() { return body_; }
  // Whether beam k is masked off.
  bool masked(std::size_t k) const { return masked_[k]; }

 private:
  LaserWorldOptions options_;
  CritterWorld body_;
  HistoryHeader header_;
  std::vector<double> beam_deg_;
  std::vector<bool> masked_;
  double no_return_ = 0.0;  // what a beam reads when it meets nothing
};

// The beams a scanner's window hides at both ends of its fan: the first ceil(count / 2) and the
// last floor(count / 2) of `beams`. Throws InputError when count exceeds beams.
std::vector<std::size_t> masked_at_ends(std::size_t count, std::size_t beams);

}  // namespace critter
