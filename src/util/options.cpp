#include "critter/options.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "critter/error.hpp"

namespace critter {
namespace {

// "a number greater than 0", "an integer from 1 to 10000": what a field takes, for messages.
std::string takes(const OptionField& field, std::string_view what) {
  const bool low = std::isfinite(field.low), high = std::isfinite(field.high);
  if (low && high && !field.low_open) {
    return fmt::format("{} from {} to {}", what, field.low, field.high);
  }
  std::string text(what);
  if (low)
    text += (field.low_open ? " greater than " : " of at least ") + fmt::format("{}", field.low);
  if (low && high) text += " and";
  if (high) text += fmt::format(" of at most {}", field.high);
  return text;
}

[[noreturn]] void bad_value(const OptionField& field, std::string_view what,
                            std::string_view text) {
  throw InputError(
      fmt::format("option {} takes {}, got '{}'", field.name, takes(field, what), text));
}

bool in_range(const OptionField& field, double value) {
  if (!std::isfinite(value)) return false;
  if (field.low_open ? !(value > field.low) : !(value >= field.low)) return false;
  return value <= field.high;
}

}  // namespace

void throw_unknown_name(std::string_view what, std::string_view text, const std::string_view* names,
                        std::size_t count) {
  std::string choices;
  for (std::size_t k = 0; k < count; ++k) choices += (k > 0 ? ", " : "") + std::string(names[k]);
  throw InputError(fmt::format("{} '{}' is not one of: {}", what, text, choices));
}

void parse_option(const OptionField& field, std::string_view text, bool& value) {
  for (std::string_view yes : {"true", "1", "yes", "on"}) {
    if (text == yes) {
      value = true;
      return;
    }
  }
  for (std::string_view no : {"false", "0", "no", "off"}) {
    if (text == no) {
      value = false;
      return;
    }
  }
  throw InputError(fmt::format("option {} takes true or false, got '{}'", field.name, text));
}

namespace {

// An unsigned field's range starts at 0 at the lowest.
OptionField unsigned_range(OptionField field) {
  if (!(field.low >= 0.0)) field.low = 0.0;
  return field;
}

}  // namespace

void parse_option(const OptionField& given, std::string_view text, std::size_t& value) {
  const OptionField field = unsigned_range(given);
  unsigned long long parsed = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (error != std::errc() || end != text.data() + text.size() ||
      !in_range(field, static_cast<double>(parsed))) {
    bad_value(field, "an integer", text);
  }
  value = static_cast<std::size_t>(parsed);
}

void parse_option(const OptionField& field, std::string_view text, double& value) {
  double parsed = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (error != std::errc() || end != text.data() + text.size() || !in_range(field, parsed)) {
    bad_value(field, "a number", text);
  }
  value = parsed;
}

void parse_option(const OptionField& field, std::string_view text, std::optional<double>& value) {
  if (text == "auto") {
    value.reset();
    return;
  }
  double parsed = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), parsed);
  if (error != std::errc() || end != text.data() + text.size() || !in_range(field, parsed)) {
    bad_value(field, "auto or a number", text);
  }
  value = parsed;
}

std::string format_option(bool value) {
  return value ? "true" : "false";
}
std::string format_option(std::size_t value) {
  return std::to_string(value);
}
std::string format_option(double value) {
  return fmt::format("{}", value);
}
std::string format_option(const std::optional<double>& value) {
  return value ? format_option(*value) : "auto";
}

std::string option_kind(const bool&) {
  return "true|false";
}
std::string option_kind(const std::size_t&) {
  return "integer";
}
std::string option_kind(const double&) {
  return "number";
}
std::string option_kind(const std::optional<double>&) {
  return "auto|number";
}

void check_option(const OptionField& field, double value) {
  if (!in_range(field, value)) bad_value(field, "a number", format_option(value));
}
void check_option(const OptionField& given, std::size_t value) {
  const OptionField field = unsigned_range(given);
  if (!in_range(field, static_cast<double>(value))) {
    bad_value(field, "an integer", format_option(value));
  }
}
void check_option(const OptionField& field, const std::optional<double>& value) {
  if (value && !in_range(field, *value)) bad_value(field, "auto or a number", format_option(value));
}

}  // namespace critter
