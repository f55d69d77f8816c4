// The built-in worlds by name, with the options of all of them: what `--world NAME` and its
// flags, and critter.simulate("NAME", **options) in Python, make.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "critter/critter_world.hpp"
#include "critter/eye_world.hpp"
#include "critter/laser_world.hpp"
#include "critter/options.hpp"
#include "critter/world.hpp"

namespace critter {

// The options of every built-in world. A flag sets every field of its name: --max_turn_deg the
// critter's, the eye's and the laser body's (whose defaults differ), --sonar_range the
// critter's and the laser body's.
struct WorldOptions {
  // The critter world and the tank (whose motor make_world sets).
  CritterWorldOptions critter;
  EyeWorldOptions eye;
  // The laser's body is a critter of its own, set by the same flags.
  LaserWorldOptions laser;
  friend bool operator==(const WorldOptions&, const WorldOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, WorldOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"critter", "Critter and tank worlds (and the laser's body)"}, o.critter);
  visit(OptionField{"eye", "Eye world"}, o.eye);
  visit(OptionField{"laser", "Laser world"}, o.laser);
}

// The names make_world knows: critter, tank, eye, laser.
std::vector<std::string> world_names();
// A world by name. Throws InputError for an unknown name, listing the known, and for options
// out of range.
std::unique_ptr<World> make_world(std::string_view name, const WorldOptions& options = {});

}  // namespace critter
