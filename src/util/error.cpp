#include "critter/error.hpp"

#include <fmt/format.h>

namespace critter {
namespace {

std::string place(const std::filesystem::path& file, std::size_t line, std::size_t column) {
  std::string where = file.string();
  // A column is shown only with its line: "file:0:3" would read as line 3.
  if (line > 0) where += fmt::format(":{}", line);
  if (line > 0 && column > 0) where += fmt::format(":{}", column);
  return where;
}

}  // namespace

InputError::InputError(const std::filesystem::path& file, std::size_t line, std::size_t column,
                       const std::string& what)
    : std::runtime_error(place(file, line, column) + ": " + what),
      file_(file.string()),
      line_(line),
      column_(column) {}

}  // namespace critter
