// Errors: bad user input raises InputError, whose message says what was wrong, where (file,
// line, column, value) and what to do. The command line prints it as one line and exits with 2.
#pragma once

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace critter {

// Bad input from a user: a malformed history file, an option out of range, an unknown name.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}

  // An error at a place in a file. line and column are 1-based; 0 leaves that part out. The
  // message reads "FILE:LINE:COLUMN: WHAT".
  InputError(const std::filesystem::path& file, std::size_t line, std::size_t column,
             const std::string& what);

  const std::string& file() const { return file_; }
  std::size_t line() const { return line_; }
  std::size_t column() const { return column_; }

 private:
  std::string file_;
  std::size_t line_ = 0;
  std::size_t column_ = 0;
};

}  // namespace critter
