// Options as the command line, the Python module and model.json's "parameters" block see them.
//
// Every options struct of critter has a field table right beside it: a function
//
//   template <class O, class Visit> void for_each_field(O& options, Visit&& visit)
//
// (O is the struct, const or not) that calls visit(field, member) once for each of its fields,
// in order, where `field` is an OptionField (the name, a line of help, the range of a number)
// and `member` the field itself. A field that is itself an options struct is visited the same
// way and has a table of its own. The defaults are those written in the struct. The flags of
// the command line (--name), the keywords of the Python module and the keys of "parameters"
// are the names of these tables, so that no name is written twice.
//
// Choices are enums whose names (enum_names<E>, in the order of the enumerators, which start at
// 0) are what the command line, Python and model.json read and write.
#pragma once

#include <algorithm>
#include <array>
#include <concepts>
#include <cstddef>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace critter {

struct OptionField {
  // The flag (--name), the Python keyword and the key in "parameters".
  std::string_view name = {};
  // What it does, in a line.
  std::string_view help = {};
  // A number must lie in [low, high] (in (low, high] when low_open), and be finite.
  double low = -std::numeric_limits<double>::infinity();
  double high = std::numeric_limits<double>::infinity();
  bool low_open = false;
  // Written to model.json's "parameters" (false for what changes nothing in a model, such as
  // the thread count).
  bool parameter = true;
};

// The names of an enum's values, index = value. Specialized beside every enum of the options.
template <class E>
inline constexpr std::array<std::string_view, 0> enum_names{};

template <class E>
concept NamedEnum = std::is_enum_v<E> &&(enum_names<E>.size() > 0);

template <NamedEnum E>
std::string_view to_string(E value) {
  return enum_names<E>.at(static_cast<std::size_t>(value));
}

// The enum value named `text`; InputError naming `what`, the text and the choices otherwise.
[[noreturn]] void throw_unknown_name(std::string_view what, std::string_view text,
                                     const std::string_view* names, std::size_t count);
template <NamedEnum E>
E parse_enum(std::string_view text, std::string_view what) {
  const auto& names = enum_names<E>;
  for (std::size_t k = 0; k < names.size(); ++k) {
    if (names[k] == text) return static_cast<E>(k);
  }
  throw_unknown_name(what, text, names.data(), names.size());
}

namespace detail {
struct IgnoreField {
  template <class T>
  void operator()(const OptionField&, T&) const {}
};
}  // namespace detail

// Whether a type is an options struct with a field table.
template <class O>
concept HasFields = std::is_class_v<O> && requires(O& options) {
  for_each_field(options, detail::IgnoreField{});
};

// Option values as text, as the command line gives them: "true" or "false"; a decimal integer;
// a number; "auto" or a number for an optional number; an enum's name. parse_option throws
// InputError naming the option, what it takes and the text when the text is not such a value
// or lies outside the field's range.
void parse_option(const OptionField& field, std::string_view text, bool& value);
void parse_option(const OptionField& field, std::string_view text, std::size_t& value);
void parse_option(const OptionField& field, std::string_view text, double& value);
void parse_option(const OptionField& field, std::string_view text, std::optional<double>& value);
template <NamedEnum E>
void parse_option(const OptionField& field, std::string_view text, E& value) {
  value = parse_enum<E>(text, field.name);
}
std::string format_option(bool value);
std::string format_option(std::size_t value);
std::string format_option(double value);
std::string format_option(const std::optional<double>& value);
template <NamedEnum E>
std::string format_option(E value) {
  return std::string(to_string(value));
}
// What a field of this type takes, for help: "true|false", "integer", "number", "auto|number",
// or the names of an enum.
std::string option_kind(const bool&);
std::string option_kind(const std::size_t&);
std::string option_kind(const double&);
std::string option_kind(const std::optional<double>&);
template <NamedEnum E>
std::string option_kind(const E&) {
  std::string kind;
  for (std::string_view name : enum_names<E>) {
    if (!kind.empty()) kind += '|';
    kind += name;
  }
  return kind;
}

// InputError when a number lies outside the field's range (or is not finite); the message is
// the one parse_option gives for the same value.
void check_option(const OptionField& field, double value);
void check_option(const OptionField& field, std::size_t value);
void check_option(const OptionField& field, const std::optional<double>& value);
inline void check_option(const OptionField&, bool) {}
template <NamedEnum E>
void check_option(const OptionField&, E) {}

// Calls visit(field, member) for every field that is not itself an options struct, recursing
// into those that are, in table order.
template <class O, class Visit>
requires HasFields<std::remove_const_t<O>>
void for_each_leaf(O& options, Visit&& visit) {
  for_each_field(options, [&](const OptionField& field, auto& member) {
    if constexpr (HasFields<std::remove_const_t<std::remove_reference_t<decltype(member)>>>) {
      for_each_leaf(member, visit);
    } else {
      visit(field, member);
    }
  });
}

// Checks every number of an options struct (and of those it holds) against its range.
template <class O>
requires HasFields<O>
void check_options(const O& options) {
  for_each_leaf(options,
                [](const OptionField& field, const auto& member) { check_option(field, member); });
}

// A leaf field of an options struct, type-erased: what a command line or a binding needs. Leaves
// of the same name in different parts of a struct (WorldOptions' max_turn_deg of the critter
// and of the eye) are one option that sets them all.
struct TextOption {
  OptionField field;
  // The help of the nested options struct the field belongs to ("" at the top level), for
  // headings.
  std::string_view group;
  std::string kind;  // option_kind
  // format_option of each field's value when the list was made, as far as they differ.
  std::vector<std::string> defaults;
  // Parses text into every field of the name in the struct the list was made from (which must
  // outlive the list).
  std::function<void(std::string_view)> parse;
};

namespace detail {

template <class O>
void add_text_options(O& options, std::string_view group, std::vector<TextOption>& out) {
  for_each_field(options, [&](const OptionField& field, auto& member) {
    if constexpr (HasFields<std::remove_reference_t<decltype(member)>>) {
      add_text_options(member, field.help, out);
    } else {
      auto parse = [field, &member](std::string_view text) { parse_option(field, text, member); };
      const std::string value = format_option(member);
      for (TextOption& seen : out) {
        if (seen.field.name != field.name) continue;
        seen.parse = [first = std::move(seen.parse), parse](std::string_view text) {
          first(text);
          parse(text);
        };
        if (std::find(seen.defaults.begin(), seen.defaults.end(), value) == seen.defaults.end()) {
          seen.defaults.push_back(value);
        }
        return;
      }
      out.push_back({field, group, option_kind(member), {value}, parse});
    }
  });
}

}  // namespace detail

template <class O>
requires HasFields<O> std::vector<TextOption> text_options(O& options) {
  std::vector<TextOption> out;
  detail::add_text_options(options, "", out);
  return out;
}

}  // namespace critter
