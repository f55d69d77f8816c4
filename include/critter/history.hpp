// Sensorimotor histories (Pierce 1991, §4.1: "the history" h(t, c)) and the files that hold them.
//
// A history is a sequence of steps t = 0..T-1. Step t holds the sense vector s_t (ns real
// numbers) observed at t and the action a_t (na numbers in [-1, 1]) taken right after it, which
// produced s_{t+1}; the last step's action is not used. Two file formats hold histories (the
// contracts in DESIGN.md):
//
//   CSV  a header line of column names, then one row per step. `s_<name>` is a sense component,
//        `a_<name>` an action component, `t` or `time` is ignored, `episode` (at most one) holds
//        integer episode labels; anything else is an error. Sense index k is the k-th `s_`
//        column.
//   NPY  a folder with senses.npy (T x ns) and actions.npy (T x na), float32 or float64, C
//        order, little-endian. Names default to s_0.. and a_0..; an optional names.json in the
//        folder ({"senses": [...], "actions": [...]}) gives other names, an optional
//        episodes.npy (T integers, int32 or int64) the episode labels.
//
// Episodes: where the label changes from step t to step t + 1, the change from s_t to s_{t+1} is
// not a consequence of a_t (the robot was carried elsewhere, another run began): no statistic
// pairs the two steps. A history without labels is one episode.
//
// Readers stream: they hand out chunks of steps, so memory does not grow with T. Every problem
// with a file raises InputError naming the file, line (or array index), column and value.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace critter {

enum class HistoryFormat { csv, npy };

// The names of a history's components, prefixes included ("s_sonar_3", "a_turn").
struct HistoryHeader {
  std::vector<std::string> senses;
  std::vector<std::string> actions;
  // Whether the steps carry episode labels (an `episode` column, episodes.npy).
  bool episodes = false;

  std::size_t sense_count() const { return senses.size(); }
  std::size_t action_count() const { return actions.size(); }
  friend bool operator==(const HistoryHeader&, const HistoryHeader&) = default;
};

// Consecutive steps first .. first + steps - 1, row-major.
struct HistoryChunk {
  std::size_t first = 0;
  std::size_t steps = 0;
  std::size_t sense_count = 0;
  std::size_t action_count = 0;
  std::vector<double> senses;   // steps x sense_count
  std::vector<double> actions;  // steps x action_count
  // The episode label of each step when the history has labels, else empty.
  std::vector<std::int64_t> episodes;

  // The label of a row: 0 for a history without labels.
  std::int64_t episode(std::size_t row) const { return episodes.empty() ? 0 : episodes[row]; }
  std::span<const double> sense(std::size_t row) const {
    return {senses.data() + row * sense_count, sense_count};
  }
  std::span<const double> action(std::size_t row) const {
    return {actions.data() + row * action_count, action_count};
  }
};

// Steps per chunk when a caller does not say.
inline constexpr std::size_t kDefaultChunkSteps = 4096;

class HistoryReader {
 public:
  virtual ~HistoryReader() = default;

  const HistoryHeader& header() const { return header_; }
  const std::filesystem::path& path() const { return path_; }
  // Steps handed out so far.
  std::size_t steps_read() const { return steps_read_; }

  // Replaces chunk's contents with the next steps, at most max_steps (> 0) of them. Returns
  // false, with chunk.steps == 0, once the history is exhausted. Throws InputError on malformed
  // data, and at the end when the whole history held fewer than 2 steps.
  virtual bool read(HistoryChunk& chunk, std::size_t max_steps = kDefaultChunkSteps) = 0;
  // Passes over the next `steps` steps (fewer at the end) as read() would, without handing them
  // out, and returns how many it passed. An NPY reader seeks past them and a CSV reader finds
  // their line ends, both leaving their values unchecked (a process of `mpirun` that learns a
  // later range of the steps: the processes before it read those); the others read them.
  virtual std::size_t skip(std::size_t steps);

  // Threads that read() may use to parse text; 0 means all cores, the default is 1. The values
  // read and the errors do not depend on it. With more than one, a CSV reader parses ahead from
  // its first read on: a thread of its own reads blocks of whole lines, the threads parse them,
  // and read() hands their rows out in file order.
  void set_threads(std::size_t threads);

 protected:
  HistoryReader(std::filesystem::path path) : path_(std::move(path)) {}
  // Throws the "empty" or "single step" error once the end is reached with fewer than 2 steps.
  void check_length_at_end() const;

  std::filesystem::path path_;
  HistoryHeader header_;
  std::size_t steps_read_ = 0;
  std::size_t threads_ = 1;
};

// The format a path names: a ".csv" file is CSV; a folder, or a file named "*.npy", is the NPY
// pair (the folder, or the folder holding the file). Throws InputError for anything else.
HistoryFormat history_format_of(const std::filesystem::path& path);

// Opens a history for streaming. The header is read and checked at once.
std::unique_ptr<HistoryReader> open_history(const std::filesystem::path& path);

// Opens several history files as one history, read in the order given, in which each file is an
// episode of its own (or, with labels, its own episodes): the labels handed out count the
// episodes from 0. Every file must have the same sense and action names in the same order
// (InputError naming the file and its first differing column). One file opens as open_history.
std::unique_ptr<HistoryReader> open_histories(std::span<const std::filesystem::path> paths);

// A reader that reads `reader` ahead on a thread of its own, in chunks of chunk_steps, holding
// at most two chunks ready: while the caller works on one chunk the next is read and parsed. It
// hands out the same steps, and throws the same errors after the same steps, as `reader`.
std::unique_ptr<HistoryReader> prefetch_history(std::unique_ptr<HistoryReader> reader,
                                                std::size_t chunk_steps = kDefaultChunkSteps);

// The truth file that a simulator writes beside a history: "run.csv" -> "run.truth.json"; for the
// NPY folder "run" -> "run/truth.json".
std::filesystem::path truth_path_for(const std::filesystem::path& history_path);

// Checks the component names of a header against the CSV contract (prefixes, no duplicates, at
// least one sense). Throws InputError naming the file and column.
void check_header(const HistoryHeader& header, const std::filesystem::path& file);

class HistoryWriter {
 public:
  virtual ~HistoryWriter() = default;
  // Appends one step with its episode label (written when the header has episodes). senses and
  // actions must have the header's sizes; values must be finite and actions in [-1, 1]
  // (InputError otherwise), so that every written file reads back.
  virtual void write(std::span<const double> senses, std::span<const double> actions,
                     std::int64_t episode) = 0;
  void write(std::span<const double> senses, std::span<const double> actions) {
    write(senses, actions, 0);
  }
  // Finishes the file(s) and moves them into place. A writer destroyed without close() leaves
  // no file behind.
  virtual void close() = 0;
  std::size_t steps_written() const { return steps_written_; }

 protected:
  void check_step(std::span<const double> senses, std::span<const double> actions) const;

  HistoryHeader header_;
  std::filesystem::path path_;
  std::size_t steps_written_ = 0;
};

// Creates a writer. For NPY, path is the folder (created if missing) that receives senses.npy,
// actions.npy and names.json; values are written as float64. CSV values are written in their
// shortest exact decimal form, so a CSV -> NPY -> CSV round trip gives the same file.
std::unique_ptr<HistoryWriter> create_history_writer(const std::filesystem::path& path,
                                                     const HistoryHeader& header,
                                                     HistoryFormat format);

// A whole history in memory.
struct History {
  HistoryHeader header;
  std::size_t steps = 0;
  std::vector<double> senses;   // steps x ns, row-major
  std::vector<double> actions;  // steps x na
  // steps episode labels when header.episodes, else empty.
  std::vector<std::int64_t> episodes;
  // The truth file of a simulated history (JSON text, see World::truth), empty when there is
  // none. Only tests, scoring and reports read it, never the learner.
  std::string truth;
  friend bool operator==(const History&, const History&) = default;
};

// A writer that appends the steps to `history`, whose header must be set, checking them as the
// file writers do. close() does nothing.
std::unique_ptr<HistoryWriter> create_memory_writer(History& history);

// A history in memory that something else owns (a History, or a numpy array), laid out as
// History's: senses steps x sense_count, actions steps x action_count, row-major. It must
// outlive every use of the view.
struct HistoryView {
  const HistoryHeader* header = nullptr;
  std::size_t steps = 0;
  std::span<const double> senses;
  std::span<const double> actions;
  // steps labels when header->episodes, else empty.
  std::span<const std::int64_t> episodes;

  HistoryView() = default;
  HistoryView(const HistoryHeader& h, std::size_t t, std::span<const double> s,
              std::span<const double> a, std::span<const std::int64_t> e = {})
      : header(&h), steps(t), senses(s), actions(a), episodes(e) {}
  HistoryView(const History& h)  // NOLINT: a History is a view of itself
      : header(&h.header),
        steps(h.steps),
        senses(h.senses),
        actions(h.actions),
        episodes(h.episodes) {}
};

// A reader over a history in memory. It checks what it hands out as the file readers do (the
// header against the CSV contract, array sizes, finite values, actions in [-1, 1], at least 2
// steps), naming the row and the column in every error; `name` stands for the file in the
// messages.
std::unique_ptr<HistoryReader> open_history(const HistoryView& history,
                                            const std::string& name = "history");

// Reads a whole history (CSV or an NPY folder), with its truth file when one lies beside it.
History read_history(const std::filesystem::path& path);
// Writes a history (all or nothing), and its truth file beside it when it has one.
void write_history(const std::filesystem::path& path, const History& history, HistoryFormat format);
void write_history(const std::filesystem::path& path, const HistoryView& history,
                   HistoryFormat format, const std::string& truth = "");

}  // namespace critter
