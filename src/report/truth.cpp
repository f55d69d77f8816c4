// Truth files, parsed for the measures of the report.
#include <fmt/format.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "critter/error.hpp"
#include "critter/history.hpp"
#include "critter/report.hpp"
#include "util/json_value.hpp"

namespace critter {
namespace {

using nlohmann::json;

std::vector<double> numbers(const json& j, const char* key) {
  const auto& value = j.at(key);
  if (!value.is_array()) throw InputError(fmt::format("\"{}\" must be a list of numbers", key));
  return value.get<std::vector<double>>();
}

Truth truth_from(const json& j) {
  Truth truth;
  truth.world = j.value("world", "");
  const auto& senses = j.at("senses");
  for (std::size_t k = 0; k < senses.size(); ++k) {
    const auto& s = senses[k];
    TruthSense sense;
    sense.index = detail::json_value<std::size_t>(s.at("index"), "index");
    if (sense.index != k) {
      throw InputError(fmt::format("sense {} of the truth has index {}", k, sense.index));
    }
    sense.name = s.value("name", "");
    sense.modality = s.value("modality", sense.name);
    sense.dead = s.value("dead", false);
    if (s.contains("direction_deg")) sense.direction_deg = s["direction_deg"].get<double>();
    if (s.contains("position")) {
      const auto p = s["position"].get<std::vector<double>>();
      if (p.size() < 2) throw InputError(fmt::format("sense {}'s position needs x and y", k));
      sense.position = std::array<double, 2>{p[0], p[1]};
    }
    truth.senses.push_back(std::move(sense));
  }
  if (j.contains("motion")) {
    const auto& m = j["motion"];
    TruthMotion motion;
    motion.turn_deg = numbers(m, "turn_deg");
    motion.advance = numbers(m, "advance");
    if (m.contains("lateral")) motion.lateral = numbers(m, "lateral");
    motion.advance_forward_only = m.value("advance_forward_only", false);
    truth.motion = std::move(motion);
  }
  return truth;
}

}  // namespace

std::optional<Truth> parse_truth(std::string_view text, const std::string& where) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& error) {
    throw InputError(fmt::format("{}: not valid JSON: {}", where, error.what()));
  }
  // Critter's truth names its format (since 2026-12), or has a world's name and a list of senses.
  const bool ours =
      j.is_object() && (j.value("format", json()) == "critter-truth" ||
                        (!j.contains("format") && j.contains("world") && j["world"].is_string() &&
                         j.contains("senses") && j["senses"].is_array()));
  if (!ours) return std::nullopt;
  try {
    return truth_from(j);
  } catch (const json::exception& error) {
    throw InputError(fmt::format("{}: a malformed critter truth file: {}", where, error.what()));
  } catch (const InputError& error) {
    throw InputError(fmt::format("{}: a malformed critter truth file: {}", where, error.what()));
  }
}

std::optional<Truth> read_truth_for(const std::filesystem::path& history) {
  const auto path = truth_path_for(history);
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return parse_truth(text.str(), path.string());
}

}  // namespace critter
