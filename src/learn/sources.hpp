// Where the learner's passes read a history from. Pass 1, its scaling passes and pass 2 each
// read the whole history from the first step: a source opens a fresh reader for each. A file
// source parses a CSV once: the first pass also keeps the values in a temporary binary file (the
// spill), which the later passes read.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "critter/history.hpp"

namespace critter::detail {

class HistorySource {
 public:
  virtual ~HistorySource() = default;
  // A reader from the first step.
  virtual std::unique_ptr<HistoryReader> open() = 0;
  // What the readers it gave have read so far: steps from the history files themselves (parsed,
  // for a CSV), and bytes from the spill (a binary copy of the history). A history in memory
  // counts neither.
  virtual std::uint64_t steps_from_files() const { return 0; }
  virtual std::uint64_t bytes_from_spill() const { return 0; }
};

// A history in memory (which must outlive the source), checked as it is read.
std::unique_ptr<HistorySource> memory_source(const HistoryView& history);

// History files, read in order as one history (open_histories). With threads > 1 a CSV is
// parsed ahead by that many threads, in blocks handed out in order (0: all cores). With spill,
// the first complete pass over histories holding a CSV is kept in a temporary file that later
// passes read; a spill that cannot be written (no temporary folder, a full disk) is dropped and
// the files are parsed again.
std::unique_ptr<HistorySource> file_source(std::vector<std::filesystem::path> paths, bool spill,
                                           std::size_t threads);

// Steps [first, first + count) of the history files, read in order as one history: the steps
// before are read and dropped (so the episode labels are those of the whole history), and the
// spill keeps the range alone. The reader stops after count steps, or at the end of the history.
std::unique_ptr<HistorySource> file_source_range(std::vector<std::filesystem::path> paths,
                                                 bool spill, std::size_t threads, std::size_t first,
                                                 std::size_t count);

// About how many steps the history files hold, to share them out: an NPY folder's from its
// header, a CSV file's from its non-empty lines (less the header). Exact for well-formed files;
// a malformed one is found when it is read.
std::size_t estimate_steps(std::span<const std::filesystem::path> paths);

}  // namespace critter::detail
