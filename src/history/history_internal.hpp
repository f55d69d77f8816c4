// Pieces shared by the CSV and NPY history readers and writers.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "critter/history.hpp"

namespace critter::detail {

enum class ColumnRole { sense, action, episode, ignored };

// The offset of the first byte of text that is not part of well-formed UTF-8, or npos.
std::size_t invalid_utf8_at(std::string_view text);

// text with every byte that is not printable ASCII written as \xHH: a piece of a file made fit
// for a message or a JSON string, whatever it holds.
std::string printable(std::string_view text);

// The role of a header column from its name, or InputError naming the file and the 1-based
// column when the name breaks the contract.
ColumnRole classify_column(std::string_view name, const std::filesystem::path& file,
                           std::size_t line, std::size_t column);

// The message for an action value outside [-1, 1].
std::string action_range_message(std::string_view name, double value);

std::unique_ptr<HistoryReader> open_csv_history(const std::filesystem::path& path);
std::unique_ptr<HistoryReader> open_npy_history(const std::filesystem::path& folder);
// The steps of an NPY history, from the header of its senses.npy.
std::size_t npy_history_steps(const std::filesystem::path& folder);
std::unique_ptr<HistoryWriter> create_csv_writer(const std::filesystem::path& path,
                                                 const HistoryHeader& header);
std::unique_ptr<HistoryWriter> create_npy_writer(const std::filesystem::path& folder,
                                                 const HistoryHeader& header);

}  // namespace critter::detail
