// Options as JSON, through their field tables: the "parameters" block of model.json and
// diagnosis.json, and reading it back.
#pragma once

#include <fmt/format.h>

#include <nlohmann/json.hpp>
#include <string>

#include "critter/error.hpp"
#include "critter/options.hpp"

namespace critter::detail {

inline nlohmann::json option_json(bool value) {
  return value;
}
inline nlohmann::json option_json(std::size_t value) {
  return value;
}
inline nlohmann::json option_json(double value) {
  return value;
}
inline nlohmann::json option_json(const std::optional<double>& value) {
  return value ? nlohmann::json(*value) : nlohmann::json("auto");
}
template <NamedEnum E>
nlohmann::json option_json(E value) {
  return std::string(to_string(value));
}

// Reads one value; InputError naming `where` and the field when the JSON has the wrong type or
// the value is out of range.
template <class T>
void option_from_json(const nlohmann::json& json, const OptionField& field,
                      const std::string& where, T& value) {
  const auto wrong = [&](const char* what) {
    throw InputError(
        fmt::format("{}: parameter {} must be {}, got {}", where, field.name, what, json.dump()));
  };
  if constexpr (std::is_same_v<T, bool>) {
    if (!json.is_boolean()) wrong("true or false");
    value = json.get<bool>();
  } else if constexpr (std::is_same_v<T, std::size_t>) {
    if (!json.is_number_unsigned()) wrong("an integer of at least 0");
    value = json.get<std::size_t>();
  } else if constexpr (std::is_same_v<T, double>) {
    if (!json.is_number()) wrong("a number");
    value = json.get<double>();
  } else if constexpr (std::is_same_v<T, std::optional<double>>) {
    if (json.is_string() && json.get<std::string>() == "auto") {
      value.reset();
    } else if (json.is_number()) {
      value = json.get<double>();
    } else {
      wrong("\"auto\" or a number");
    }
  } else {
    if (!json.is_string()) wrong("a name");
    value = parse_enum<T>(json.get<std::string>(), field.name);
  }
  check_option(field, value);
}

// The fields of an options struct that belong in "parameters", by name.
template <class O>
requires HasFields<O> nlohmann::json options_json(const O& options) {
  nlohmann::json out = nlohmann::json::object();
  for_each_leaf(options, [&](const OptionField& field, const auto& member) {
    if (field.parameter) out[std::string(field.name)] = option_json(member);
  });
  return out;
}

// Sets every field named in `json` (a "parameters" block); fields it does not name keep their
// values.
template <class O>
requires HasFields<O>
void options_from_json(const nlohmann::json& json, const std::string& where, O& options) {
  if (!json.is_object()) throw InputError(where + ": \"parameters\" must be an object");
  for_each_leaf(options, [&](const OptionField& field, auto& member) {
    const auto found = json.find(std::string(field.name));
    if (field.parameter && found != json.end()) option_from_json(*found, field, where, member);
  });
}

}  // namespace critter::detail
