// The critter world of Pierce (1991), §3: a critter wandering in a 100 x 100 world with
// obstacles and one food source.
//
// Senses, 21 components in the paper's order, each in [-1, 1]:
//   0       at-food: 1.0 inside the 7 x 7 square centred on the food, else 0.0
//   1..16   sonar k = 0..15 at heading - k * 22.5 deg (clockwise from the front): range to the
//           nearest wall, obstacle or food disc divided by sonar_range, 1.0 beyond it
//   17      smell: exp(-distance to the food centre / smell_falloff), 1.0 at the centre
//   18, 19  position x, y scaled from [0, size] to [-1, 1]
//   20      compass: heading w.r.t. east over 180 deg, in (-1, 1]
// Motor, turn-and-advance, (a0, a1) in [-1, 1]^2: turn counterclockwise by a0 * max_turn_deg
// (clockwise when negative), then advance a1 * max_advance cells along the new heading, not at
// all when a1 <= 0.
//
// The critter is a disc of radius body_radius that never enters a wall or an obstacle; the food
// is a small disc that the sonars see but the critter may walk over. What happens when a step
// would enter an obstacle is a choice (wall_contact): stop at the contact, slide along the face
// that was hit, or slide and turn along it (the default, which keeps a randomly wandering
// critter off the walls; the measurements are at wall_contact below).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "critter/options.hpp"
#include "critter/world.hpp"

namespace critter {

// An axis-aligned rectangle [x0, x1] x [y0, y1], in cells.
struct Rect {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  friend bool operator==(const Rect&, const Rect&) = default;
};
// Rectangles as options: "x0,y0,x1,y1;x0,y0,x1,y1;..." ("" for none).
void parse_option(const OptionField& field, std::string_view text, std::vector<Rect>& value);
std::string format_option(const std::vector<Rect>& value);
std::string option_kind(const std::vector<Rect>&);
void check_option(const OptionField& field, const std::vector<Rect>& value);

// What a step that would enter a wall or an obstacle does: stop at the contact; slide along the
// face, keeping the heading; or slide and turn the heading along the face (align).
enum class WallContact { slide, stop, align };
template <>
inline constexpr std::array<std::string_view, 3> enum_names<WallContact> = {"slide", "stop",
                                                                            "align"};

// The motor apparatus: the paper's turn-and-advance, or tank-style drive (§6 of the paper).
//   turn_and_advance  (a0, a1): turn a0 * max_turn_deg counterclockwise, then advance
//                     a1 * max_advance cells, none when a1 <= 0.
//   tank              (left, right) track speeds: turn (right - left) / 2 * max_turn_deg and
//                     advance (left + right) / 2 * max_advance cells (backwards when negative),
//                     half the turn before the advance and half after: equal speeds drive
//                     straight, opposite speeds turn in place, anything else drives an arc.
enum class Motor { turn_and_advance, tank };
template <>
inline constexpr std::array<std::string_view, 2> enum_names<Motor> = {"turn_and_advance", "tank"};

struct CritterWorldOptions {
  // The motor apparatus.
  Motor motor = Motor::turn_and_advance;
  // Side of the square world, cells.
  double size = 100.0;
  // Obstacles, inside the world. The default layout leaves corridors of at least 15 cells.
  std::vector<Rect> obstacles = {{30.0, 25.0, 45.0, 40.0},
                                 {60.0, 50.0, 70.0, 75.0},
                                 {15.0, 50.0, 25.0, 58.0},
                                 {72.0, 15.0, 85.0, 22.0}};
  // The food source: its centre, in cells (upper left, as in Figure 1 of the paper).
  double food_x = 20.0;
  double food_y = 82.0;
  // Side of the square around the food inside which at-food is 1.0, cells.
  double food_square = 7.0;
  // Radius of the disc that the sonars see at the food, cells.
  double food_radius = 1.0;
  // Distance at which a sonar reads 1.0, cells. Longer ranges make more sonar readings vary
  // with position; shorter ones saturate more often at 1.0 (measured on a random wander: range
  // 30, 36% of readings saturated; 40, 28%; 50, 22%; 60, 17%; 80, 9%).
  double sonar_range = 50.0;
  // Distance over which smell falls by a factor e, cells.
  double smell_falloff = 25.0;
  // Radius of the critter's body, cells; its centre stays this far from every surface.
  double body_radius = 1.0;
  // Largest turn of one step, degrees (a0 = +-1).
  double max_turn_deg = 22.5;
  // Largest advance of one step, cells (a1 = 1).
  double max_advance = 5.0;
  // What a step that would enter an obstacle or a wall does. Measured over 5 seeds x 20 000
  // steps of random wander (advancing steps that moved less than half their command; steps
  // touching a surface): stop 66% and 67%; slide 38% and 69%; align 1.5% and 13.6%
  // (bench/critter_wander). The walls alone cause most of it (slide with no obstacles: 37%), since
  // a random heading persists over about 50 cells, half the world. align is the default: it keeps
  // the critter off the walls and spreads it evenly (89 effective cells of 97 reachable, against 56
  // for slide), at the price of a heading change without a turn command on 7% of all steps.
  WallContact wall_contact = WallContact::align;
  friend bool operator==(const CritterWorldOptions&, const CritterWorldOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, CritterWorldOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"motor", "Motor: turn_and_advance or tank (--world tank sets tank)"}, o.motor);
  visit(OptionField{"size", "Side of the square world, cells", 10, 1e6}, o.size);
  visit(OptionField{"obstacles", "Obstacles x0,y0,x1,y1;... in cells (\"\" for none)"},
        o.obstacles);
  visit(OptionField{"food_x", "Food centre x, cells", 0, 1e6}, o.food_x);
  visit(OptionField{"food_y", "Food centre y, cells", 0, 1e6}, o.food_y);
  visit(OptionField{"food_square", "Side of the at-food square, cells", 0, 1e6, true},
        o.food_square);
  visit(OptionField{"food_radius", "Radius of the food disc the sonars see, cells", 0, 1e6, true},
        o.food_radius);
  visit(OptionField{"sonar_range", "Sonar range, cells", 0, 1e6, true}, o.sonar_range);
  visit(OptionField{"smell_falloff", "Smell falloff distance, cells", 0, 1e6, true},
        o.smell_falloff);
  visit(OptionField{"body_radius", "Critter body radius, cells", 0, 1e6, true}, o.body_radius);
  visit(OptionField{"max_turn_deg",
                    "Largest turn per step, degrees (critter, tank and laser: 22.5; eye: 10)", 0,
                    180},
        o.max_turn_deg);
  visit(OptionField{"max_advance", "Largest advance per step, cells", 0, 1e6}, o.max_advance);
  visit(OptionField{"wall_contact",
                    "At a wall or obstacle: stop, slide (keep heading) or align (slide and turn "
                    "along it)"},
        o.wall_contact);
}

// Counts kept while the critter moves, for documenting the world (never read by the learner).
struct CritterWorldStats {
  std::size_t steps = 0;
  // Steps with a positive advance command.
  std::size_t advancing = 0;
  // Advancing steps that moved less than half the commanded distance.
  std::size_t blocked = 0;
  // Advancing steps that touched a wall or an obstacle at all.
  std::size_t contact = 0;
  // Steps ended in each cell of a 10 x 10 partition of the world, row-major from (0, 0): how
  // evenly the wander covers the world.
  std::array<std::size_t, 100> occupancy{};
};

class CritterWorld final : public World {
 public:
  static constexpr std::size_t kSonars = 16;
  static constexpr std::size_t kSenses = 21;

  // Throws InputError when an option is out of range (non-positive sizes, an obstacle outside
  // the world or over the food centre).
  explicit CritterWorld(CritterWorldOptions options = {});

  // "critter", or "tank" for the tank-style motor.
  std::string name() const override { return options_.motor == Motor::tank ? "tank" : "critter"; }
  const HistoryHeader& header() const override { return header_; }
  void reset(std::uint64_t seed) override;
  void sense(std::span<double> out) const override;
  void act(std::span<const double> action) override;
  std::vector<double> state() const override { return {x_, y_, heading_}; }
  bool touched() const override { return touched_; }
  std::string truth() const override;
  std::string figure_svg(std::span<const std::vector<double>> path) const override;

  // Puts the critter at (x, y) with the heading in radians (counterclockwise from east).
  // Throws InputError when the body would overlap a wall or an obstacle.
  void place(double x, double y, double heading);
  // Whether a body centred at (x, y) overlaps a wall or an obstacle.
  bool blocked_at(double x, double y) const;
  // Range in cells along the absolute direction `angle` from (x, y) to the nearest surface,
  // not limited by sonar_range (infinite never: the walls close the world).
  double ray_distance(double x, double y, double angle) const;

  const CritterWorldOptions& options() const { return options_; }
  const CritterWorldStats& stats() const { return stats_; }

 private:
  // Moves by (dx, dy) as far as the walls and obstacles allow, sliding if so configured.
  // Returns whether any surface was touched.
  bool move(double dx, double dy);

  CritterWorldOptions options_;
  HistoryHeader header_;
  std::vector<Rect> inflated_;  // obstacles grown by the body radius
  double sonar_cos_[kSonars];   // cos and sin of -k * 22.5 deg, the sonar offsets
  double sonar_sin_[kSonars];
  double x_ = 50.0, y_ = 50.0, heading_ = 0.0;
  bool touched_ = false;  // the last act() met a wall or an obstacle
  CritterWorldStats stats_;
};

}  // namespace critter
