#include "critter/world.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "critter/critter_world.hpp"
#include "critter/error.hpp"
#include "critter/eye_world.hpp"
#include "critter/laser_world.hpp"

namespace critter {

std::vector<std::string> world_names() {
  return {"critter", "tank", "eye", "laser"};
}

std::unique_ptr<World> make_world(std::string_view name) {
  if (name == "critter") return std::make_unique<CritterWorld>();
  if (name == "tank") {
    CritterWorldOptions options;
    options.motor = Motor::tank;
    return std::make_unique<CritterWorld>(options);
  }
  if (name == "eye") return std::make_unique<EyeWorld>();
  if (name == "laser") return std::make_unique<LaserWorld>();
  throw InputError(
      fmt::format("unknown world '{}'; the worlds are: {}", name, fmt::join(world_names(), ", ")));
}

}  // namespace critter
