// Values read from a JSON document that a user may have written: whole numbers are checked before
// they are converted, because nlohmann's get<std::size_t>() casts a float (2.2e19) or a negative
// integer without a check, and a float beyond the range of the type is undefined behaviour.
#pragma once

#include <fmt/format.h>

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "critter/error.hpp"

namespace critter::detail {

template <class T>
struct is_vector : std::false_type {};
template <class T>
struct is_vector<std::vector<T>> : std::true_type {};

template <class T>
struct is_pair : std::false_type {};
template <class A, class B>
struct is_pair<std::pair<A, B>> : std::true_type {};

// `value` as a T; InputError naming `key` when it has the wrong type or does not fit. Counts and
// indices (unsigned types) must be written as integers of at least 0, an int as an integer
// within int's range; vectors and pairs are checked element by element.
template <class T>
T json_value(const nlohmann::json& value, std::string_view key) {
  if constexpr (std::is_same_v<T, bool>) {
    if (!value.is_boolean()) {
      throw InputError(fmt::format("\"{}\" must be true or false, not {}", key, value.dump()));
    }
    return value.get<bool>();
  } else if constexpr (std::is_integral_v<T> && std::is_unsigned_v<T>) {
    if (!value.is_number_unsigned() || value.get<std::uint64_t>() > std::numeric_limits<T>::max()) {
      throw InputError(
          fmt::format("\"{}\" must be a whole number of at least 0, not {}", key, value.dump()));
    }
    return static_cast<T>(value.get<std::uint64_t>());
  } else if constexpr (std::is_integral_v<T>) {
    const bool fits =
        (value.is_number_unsigned() &&
         value.get<std::uint64_t>() <= static_cast<std::uint64_t>(std::numeric_limits<T>::max())) ||
        (value.is_number_integer() && !value.is_number_unsigned() &&
         value.get<std::int64_t>() >= std::numeric_limits<T>::min() &&
         value.get<std::int64_t>() <= std::numeric_limits<T>::max());
    if (!fits) {
      throw InputError(fmt::format("\"{}\" must be a whole number from {} to {}, not {}", key,
                                   std::numeric_limits<T>::min(), std::numeric_limits<T>::max(),
                                   value.dump()));
    }
    return static_cast<T>(value.get<std::int64_t>());
  } else if constexpr (is_vector<T>::value) {
    if (!value.is_array()) {
      throw InputError(fmt::format("\"{}\" must be a list, not {}", key, value.dump()));
    }
    T out;
    out.reserve(value.size());
    for (const auto& element : value) {
      out.push_back(json_value<typename T::value_type>(element, key));
    }
    return out;
  } else if constexpr (is_pair<T>::value) {
    if (!value.is_array() || value.size() != 2) {
      throw InputError(fmt::format("\"{}\" must be a pair [a, b], not {}", key, value.dump()));
    }
    return {json_value<typename T::first_type>(value[0], key),
            json_value<typename T::second_type>(value[1], key)};
  } else {
    return value.get<T>();
  }
}

// json_value of `object[key]`, or `fallback` when the object has no such key.
template <class T>
T json_value_or(const nlohmann::json& object, const char* key, T fallback) {
  const auto found = object.find(key);
  return found == object.end() ? fallback : json_value<T>(*found, key);
}

}  // namespace critter::detail
