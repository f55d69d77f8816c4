#include <fmt/format.h>
#include <fmt/ranges.h>

#include "critter/error.hpp"
#include "critter/worlds.hpp"

namespace critter {

std::vector<std::string> world_names() {
  return {"critter", "tank", "eye", "laser"};
}

std::unique_ptr<World> make_world(std::string_view name, const WorldOptions& options) {
  if (name == "critter") return std::make_unique<CritterWorld>(options.critter);
  if (name == "tank") {
    CritterWorldOptions tank = options.critter;
    tank.motor = Motor::tank;
    return std::make_unique<CritterWorld>(tank);
  }
  if (name == "eye") return std::make_unique<EyeWorld>(options.eye);
  if (name == "laser") return std::make_unique<LaserWorld>(options.laser);
  throw InputError(
      fmt::format("unknown world '{}'; the worlds are: {}", name, fmt::join(world_names(), ", ")));
}

}  // namespace critter
