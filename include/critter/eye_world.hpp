// The roving eye of Pierce (1991), §6 (future work): a square retina of photoreceptors looking
// down on a patterned surface, moved by a motor that translates it along its own two axes and
// rotates it about its centre. The paper predicts three primitive actions for it: two
// translations and one rotation.
//
// Surface: a seeded value-noise texture on the whole plane (no edge, no tiling: nothing repeats,
// so a travel never comes back to where it started). It is a sum of `octaves` layers; layer o
// has lattice spacing texture_scale / 2^o and amplitude 1 / 2^o, and its lattice values are
// drawn uniformly from [-1, 1] by hashing (texture_seed, o, lattice cell). Between lattice
// points the layer is interpolated with the quintic fade 6t^5 - 15t^4 + 10t^3, so the surface is
// smooth. Brightness is tanh(contrast * sum / sum of amplitudes), in (-1, 1).
//
// Senses: retina x retina photoreceptors, row-major from the eye's upper left. Receptor (r, c)
// sits at ((c - (n-1)/2) h, ((n-1)/2 - r) h) in the eye's frame (x to the eye's right, y to its
// top), h = field_of_view / (n - 1), and reads the brightness under it.
// Motor (a0, a1, a2) in [-1, 1]^3: move a0 * max_shift along the eye's x axis and a1 * max_shift
// along its y axis, then rotate a2 * max_turn_deg counterclockwise about the eye's centre.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "critter/options.hpp"
#include "critter/world.hpp"

namespace critter {

struct EyeWorldOptions {
  // Receptors per side of the square retina (2 to 64).
  std::size_t retina = 8;
  // Side of the retina on the surface, surface units.
  double field_of_view = 1.0;
  // Lattice spacing of the coarsest texture layer, surface units.
  double texture_scale = 2.0;
  // Texture layers, each at half the spacing and half the amplitude of the one before (1 to 8).
  std::size_t octaves = 4;
  // Brightness gain before the tanh.
  double contrast = 2.5;
  // Seeds the texture (the start pose and the actions come from the simulation's seed).
  std::uint64_t texture_seed = 1;
  // Largest translation of one step along each eye axis, surface units (a0 or a1 = +-1).
  double max_shift = 0.1;
  // Largest rotation of one step, degrees (a2 = +-1).
  double max_turn_deg = 10.0;
  friend bool operator==(const EyeWorldOptions&, const EyeWorldOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, EyeWorldOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"retina", "Receptors per side of the square retina (2 to 64)", 2, 64},
        o.retina);
  visit(OptionField{"field_of_view", "Side of the retina, surface units", 0, 1e6, true},
        o.field_of_view);
  visit(OptionField{"texture_scale", "Lattice spacing of the coarsest texture layer, surface units",
                    0, 1e6, true},
        o.texture_scale);
  visit(OptionField{"octaves", "Texture layers (1 to 8)", 1, 8}, o.octaves);
  visit(OptionField{"contrast", "Brightness gain before the tanh", 0, 1e6, true}, o.contrast);
  visit(OptionField{"texture_seed", "Seed of the texture"}, o.texture_seed);
  visit(OptionField{"max_shift", "Largest translation per step along each eye axis, surface units",
                    0, 1e6},
        o.max_shift);
  visit(OptionField{"max_turn_deg",
                    "Largest turn per step, degrees (critter, tank and laser: 22.5; eye: 10)", 0,
                    180},
        o.max_turn_deg);
}

class EyeWorld final : public World {
 public:
  // Throws InputError when an option is out of range.
  explicit EyeWorld(EyeWorldOptions options = {});

  std::string name() const override { return "eye"; }
  const HistoryHeader& header() const override { return header_; }
  // The eye starts at a position drawn from [-1000, 1000]^2 with a random heading.
  void reset(std::uint64_t seed) override;
  void sense(std::span<double> out) const override;
  void act(std::span<const double> action) override;
  // x, y and heading (radians, counterclockwise from the surface's x axis).
  std::vector<double> state() const override { return {x_, y_, heading_}; }
  std::string truth() const override;
  // The surface around the path, the path and the retina's outline at its last pose.
  std::string figure_svg(std::span<const std::vector<double>> path) const override;

  // Puts the eye's centre at (x, y) with the heading in radians.
  void place(double x, double y, double heading);
  // The brightness of the surface at a point, in (-1, 1).
  double brightness(double x, double y) const;
  // Receptor k's position in the eye's frame.
  double receptor_x(std::size_t k) const { return offset_x_[k]; }
  double receptor_y(std::size_t k) const { return offset_y_[k]; }

  const EyeWorldOptions& options() const { return options_; }

 private:
  // The texture layers' sum at a point, before the contrast and the tanh.
  double texture(double x, double y) const;
  double lattice(std::size_t octave, std::int64_t i, std::int64_t j) const;

  EyeWorldOptions options_;
  HistoryHeader header_;
  std::vector<double> offset_x_, offset_y_;
  double amplitude_sum_ = 1.0;
  double x_ = 0.0, y_ = 0.0, heading_ = 0.0;
  // Per-layer lattice values of the patch under the retina, refreshed by sense(): the retina
  // covers few lattice cells, so each is hashed once per step, not once per receptor.
  mutable std::vector<double> patch_;
  mutable std::vector<double> look_x_, look_y_;  // where each receptor looks
};

}  // namespace critter
