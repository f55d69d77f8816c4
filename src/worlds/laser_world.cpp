#include "critter/laser_world.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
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
  masked_.assign(o.beams, false);
  if (o.masked > o.beams) {
    throw InputError(
        fmt::format("laser world option masked: cannot mask {} beams of {}", o.masked, o.beams));
  }
  for (std::size_t k : masked_at_ends(o.masked, o.beams)) masked_[k] = true;
  for (std::size_t k : o.masked_beams.beams) {
    if (k >= o.beams) {
      throw InputError(fmt::format("laser world: masked beam {} does not exist ({} beams: 0 to {})",
                                   k, o.beams, o.beams - 1));
    }
    masked_[k] = true;
  }
  no_return_ = o.sentinel == LaserSentinel::zero ? 0.0 : o.max_range;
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
    if (masked_[k]) {
      out[k] = 0.0;
      continue;
    }
    const double range =
        body_.ray_distance(state[0], state[1], state[2] + beam_deg_[k] * to_radians);
    out[k] = range < options_.max_range ? range : no_return_;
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
    // A masked beam never changes: it belongs to no modality the learner can find.
    if (masked_[k]) {
      senses.back()["masked"] = true;
      senses.back()["dead"] = true;
    }
  }
  std::vector<std::size_t> masked;
  for (std::size_t k = 0; k < masked_.size(); ++k) {
    if (masked_[k]) masked.push_back(k);
  }
  truth["world"] = name();
  truth["senses"] = senses;
  truth["parameters"]["beams"] = options_.beams;
  truth["parameters"]["fov_deg"] = options_.fov_deg;
  truth["parameters"]["max_range"] = options_.max_range;
  truth["parameters"]["sentinel"] = std::string(to_string(options_.sentinel));
  truth["parameters"]["sentinel_value"] = no_return_;
  truth["parameters"]["sentinel_note"] =
      options_.sentinel == LaserSentinel::zero
          ? "a beam that meets nothing within max_range reads 0"
          : "a beam that meets nothing within max_range reads max_range";
  truth["parameters"]["masked"] = masked;
  return truth.dump(2);
}

std::vector<std::size_t> masked_at_ends(std::size_t count, std::size_t beams) {
  if (count > beams) throw InputError(fmt::format("cannot mask {} beams of {}", count, beams));
  std::vector<std::size_t> out;
  const std::size_t first = (count + 1) / 2;
  for (std::size_t k = 0; k < first; ++k) out.push_back(k);
  for (std::size_t k = beams - (count - first); k < beams; ++k) out.push_back(k);
  return out;
}

void parse_option(const OptionField& field, std::string_view text, BeamList& value) {
  std::vector<std::size_t> out;
  const auto index = [&](std::string_view digits, std::string_view part) {
    std::size_t k = 0;
    const auto [end, error] = std::from_chars(digits.data(), digits.data() + digits.size(), k);
    if (digits.empty() || error != std::errc() || end != digits.data() + digits.size()) {
      throw InputError(fmt::format(
          "option {}: '{}' is neither a beam index nor a range such as 0-24", field.name, part));
    }
    return k;
  };
  std::string_view rest = text;
  while (!rest.empty()) {
    const std::size_t comma = rest.find(',');
    const std::string_view part = rest.substr(0, comma);
    rest = comma == std::string_view::npos ? std::string_view() : rest.substr(comma + 1);
    const std::size_t dash = part.find('-');
    if (dash == std::string_view::npos) {
      out.push_back(index(part, part));
      continue;
    }
    const std::size_t from = index(part.substr(0, dash), part);
    const std::size_t to = index(part.substr(dash + 1), part);
    if (to < from) {
      throw InputError(fmt::format("option {}: the range '{}' runs backwards", field.name, part));
    }
    if (to - from >= 1u << 20) {
      throw InputError(fmt::format("option {}: the range '{}' is too long", field.name, part));
    }
    for (std::size_t k = from; k <= to; ++k) out.push_back(k);
  }
  value.beams = std::move(out);
}

std::string format_option(const BeamList& value) {
  // Runs written as ranges.
  std::string text;
  const auto& b = value.beams;
  for (std::size_t k = 0; k < b.size();) {
    std::size_t last = k;
    while (last + 1 < b.size() && b[last + 1] == b[last] + 1) ++last;
    if (!text.empty()) text += ',';
    text += last == k ? std::to_string(b[k]) : fmt::format("{}-{}", b[k], b[last]);
    k = last + 1;
  }
  return text;
}

std::string option_kind(const BeamList&) {
  return "beam list";
}

}  // namespace critter
