#include "critter/laser_world.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "critter/error.hpp"

namespace critter {

LaserWorld::LaserWorld(LaserWorldOptions options)
    : options_(std::move(options)), body_(options_.body) {
  const auto& o = options_;
  if (o.beams < 2 || o.beams > 4096) {
    throw InputError(fmt::format("laser world option beams must be 2 to 4096, got {}", o.beams));
  }
  if (!(o.fov_deg > 0.0) || o.fov_deg > 360.0) {
    throw InputError(
        fmt::format("laser world option fov_deg must be in (0, 360], got {}", o.fov_deg));
  }
  if (!(o.max_range > 0.0) || !std::isfinite(o.max_range)) {
    throw InputError(
        fmt::format("laser world option max_range must be a positive number, got {}", o.max_range));
  }
  // A full circle does not repeat its first beam at the end.
  const double step = o.fov_deg >= 360.0 ? 360.0 / static_cast<double>(o.beams)
                                         : o.fov_deg / static_cast<double>(o.beams - 1);
  for (std::size_t k = 0; k < o.beams; ++k) {
    header_.senses.push_back(fmt::format("s_beam_{}", k));
    beam_deg_.push_back(-0.5 * o.fov_deg + step * static_cast<double>(k));
  }
  header_.actions = body_.header().actions;
}

void LaserWorld::sense(std::span<double> out) const {
  const auto state = body_.state();
  const double to_radians = std::numbers::pi / 180.0;
  for (std::size_t k = 0; k < beam_deg_.size(); ++k) {
    const double range =
        body_.ray_distance(state[0], state[1], state[2] + beam_deg_[k] * to_radians);
    out[k] = std::min(range, options_.max_range);
  }
}

std::string LaserWorld::truth() const {
  nlohmann::json truth = nlohmann::json::parse(body_.truth());
  nlohmann::json senses = nlohmann::json::array();
  for (std::size_t k = 0; k < beam_deg_.size(); ++k) {
    senses.push_back({{"index", k},
                      {"name", header_.senses[k]},
                      {"kind", "laser"},
                      {"modality", "laser"},
                      {"unit", "cells"},
                      {"direction_deg", beam_deg_[k]},
                      {"direction_rad", beam_deg_[k] * std::numbers::pi / 180.0}});
  }
  truth["world"] = name();
  truth["senses"] = senses;
  truth["parameters"]["beams"] = options_.beams;
  truth["parameters"]["fov_deg"] = options_.fov_deg;
  truth["parameters"]["max_range"] = options_.max_range;
  truth["parameters"]["sentinel"] = "a beam that meets nothing within max_range reads max_range";
  return truth.dump(2);
}

}  // namespace critter
