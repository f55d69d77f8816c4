// Pieces shared by the CSV and NPY history readers and writers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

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

// Hands out up to max_steps rows of `from`, row `offset` on, into `into`, and moves offset past
// them: all that is left by swapping the two chunks (no copy; `from` is then empty), else a copy.
// into.first is the first row's step. Returns the rows.
std::size_t hand_out_rows(HistoryChunk& from, std::size_t& offset, std::size_t max_steps,
                          HistoryChunk& into);

// The line ends ('\n') among n bytes, on the widest vector lanes this machine has.
std::size_t line_ends(const char* p, std::size_t n);

// A CSV reader with more than one thread (set_threads) parses blocks of about this many bytes of
// whole lines on its threads, while a thread of its own reads the next block, and hands the rows
// out in file order.
inline constexpr std::size_t kCsvParseBlockBytes = std::size_t{1} << 20;
std::unique_ptr<HistoryReader> open_csv_history(const std::filesystem::path& path);
std::unique_ptr<HistoryReader> open_npy_history(const std::filesystem::path& folder);
// The steps of an NPY history, from the header of its senses.npy.
std::size_t npy_history_steps(const std::filesystem::path& folder);
std::unique_ptr<HistoryWriter> create_csv_writer(const std::filesystem::path& path,
                                                 const HistoryHeader& header);
std::unique_ptr<HistoryWriter> create_npy_writer(const std::filesystem::path& folder,
                                                 const HistoryHeader& header);

// A whole 2-D float32 or float64 .npy file, as doubles in row-major order. `missing` ends the
// message when the file cannot be opened (what it is for); a malformed file gets the NPY
// reader's messages, naming the file.
// Integer arrays (<i4, <i8) are read the same way when `integers`, and only then.
struct NpyMatrix {
  std::size_t rows = 0, columns = 0;
  std::string dtype;  // "<f4", "<f8", "<i4" or "<i8"
  std::vector<double> values;
};
NpyMatrix read_npy_matrix(const std::filesystem::path& path, std::string_view missing,
                          bool integers = false);
// The bytes of a version 1.0 .npy file holding a rows x columns float32 (int32) array.
std::string npy_float32(std::size_t rows, std::size_t columns, std::span<const float> values);
std::string npy_int32(std::size_t rows, std::size_t columns, std::span<const std::int32_t> values);

}  // namespace critter::detail
