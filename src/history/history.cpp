#include "critter/history.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <thread>
#include <unordered_map>

#include "critter/error.hpp"
#include "history/history_internal.hpp"
#include "util/atomic_file.hpp"

namespace critter {
namespace detail {

std::size_t invalid_utf8_at(std::string_view text) {
  std::size_t i = 0;
  while (i < text.size()) {
    const auto lead = static_cast<unsigned char>(text[i]);
    std::size_t length = 0;
    unsigned char low = 0x80;  // the range of the first continuation byte
    unsigned char high = 0xBF;
    if (lead < 0x80) {
      length = 1;
    } else if (lead >= 0xC2 && lead <= 0xDF) {
      length = 2;
    } else if (lead >= 0xE0 && lead <= 0xEF) {
      length = 3;
      if (lead == 0xE0) low = 0xA0;   // no overlong forms
      if (lead == 0xED) high = 0x9F;  // no surrogates
    } else if (lead >= 0xF0 && lead <= 0xF4) {
      length = 4;
      if (lead == 0xF0) low = 0x90;
      if (lead == 0xF4) high = 0x8F;  // nothing above U+10FFFF
    } else {
      return i;
    }
    if (length > text.size() - i) return i;
    for (std::size_t k = 1; k < length; ++k) {
      const auto byte = static_cast<unsigned char>(text[i + k]);
      if (byte < (k == 1 ? low : 0x80) || byte > (k == 1 ? high : 0xBF)) return i;
    }
    i += length;
  }
  return std::string_view::npos;
}

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte < 0x7F) {
      out += c;
    } else {
      out += fmt::format("\\x{:02X}", byte);
    }
  }
  return out;
}

ColumnRole classify_column(std::string_view name, const std::filesystem::path& file,
                           std::size_t line, std::size_t column) {
  if (name.find('\0') != std::string_view::npos) {
    throw InputError(
        file, line, column,
        fmt::format("header column {} holds a NUL byte; column names are text", column));
  }
  if (const std::size_t bad = invalid_utf8_at(name); bad != std::string_view::npos) {
    throw InputError(file, line, column,
                     fmt::format("header column {} is not UTF-8 text (byte 0x{:02X} at its byte "
                                 "{}); write column names in UTF-8",
                                 column, static_cast<unsigned char>(name[bad]), bad + 1));
  }
  if (name.empty()) {
    throw InputError(file, line, column,
                     fmt::format("header column {} has no name; name every column "
                                 "('s_<name>' for a sense, 'a_<name>' for an action)",
                                 column));
  }
  if (name == "t" || name == "time") return ColumnRole::ignored;
  if (name == "episode") return ColumnRole::episode;
  const bool sense = name.starts_with("s_");
  const bool action = name.starts_with("a_");
  if (!sense && !action) {
    throw InputError(file, line, column,
                     fmt::format("header column {} '{}' is neither a sense ('s_<name>'), an action "
                                 "('a_<name>'), 'episode' nor 't'/'time'; rename or remove it",
                                 column, name));
  }
  if (name.size() == 2) {
    throw InputError(file, line, column,
                     fmt::format("header column {} '{}' has nothing after its prefix; write a name "
                                 "such as '{}0'",
                                 column, name, name));
  }
  return sense ? ColumnRole::sense : ColumnRole::action;
}

std::string action_range_message(std::string_view name, double value) {
  return fmt::format("action '{}' is {}, outside [-1, 1]; scale actions into [-1, 1]", name, value);
}

namespace {

// Rows [first, first + count) of `from` into `into`, copied, numbered from their place in it.
void copy_rows(const HistoryChunk& from, std::size_t first, std::size_t count, HistoryChunk& into) {
  const std::size_t ns = from.sense_count, na = from.action_count;
  into.first = from.first + first;
  into.steps = count;
  into.sense_count = ns;
  into.action_count = na;
  const auto begin = static_cast<long>(first), end = static_cast<long>(first + count);
  into.senses.assign(from.senses.begin() + begin * static_cast<long>(ns),
                     from.senses.begin() + end * static_cast<long>(ns));
  into.actions.assign(from.actions.begin() + begin * static_cast<long>(na),
                      from.actions.begin() + end * static_cast<long>(na));
  if (from.episodes.empty()) {
    into.episodes.clear();
  } else {
    into.episodes.assign(from.episodes.begin() + begin, from.episodes.begin() + end);
  }
}

}  // namespace

std::size_t hand_out_rows(HistoryChunk& from, std::size_t& offset, std::size_t max_steps,
                          HistoryChunk& into) {
  const std::size_t rows = std::min(max_steps, from.steps - offset);
  if (offset == 0 && rows == from.steps) {
    std::swap(into, from);
    from.steps = offset = 0;
    return rows;
  }
  if (offset == 0 && from.steps - rows <= rows) {
    // The first part is the larger: the chunk itself is handed out, cut short, and its rest is
    // copied into the storage `into` held. (Copying the part handed out would copy the rest
    // later as well, when it is handed out from an offset.)
    std::swap(into, from);
    copy_rows(into, rows, into.steps - rows, from);
    into.steps = rows;
    into.senses.resize(rows * into.sense_count);
    into.actions.resize(rows * into.action_count);
    if (!into.episodes.empty()) into.episodes.resize(rows);
    return rows;
  }
  copy_rows(from, offset, rows, into);
  offset += rows;
  return rows;
}

}  // namespace detail

void HistoryReader::check_length_at_end() const {
  if (steps_read_ == 0) {
    throw InputError(path_, 0, 0, "the history holds no steps; it needs at least 2");
  }
  if (steps_read_ == 1) {
    throw InputError(path_, 0, 0,
                     "the history holds a single step; it needs at least 2 (a change needs two "
                     "observations)");
  }
}

HistoryFormat history_format_of(const std::filesystem::path& path) {
  const std::string extension = path.extension().string();
  if (extension == ".csv") return HistoryFormat::csv;
  if (extension == ".npy" || std::filesystem::is_directory(path)) return HistoryFormat::npy;
  throw InputError(fmt::format(
      "{}: not a history: give a .csv file or a folder holding senses.npy and actions.npy",
      path.string()));
}

std::size_t HistoryReader::skip(std::size_t steps) {
  HistoryChunk scratch;
  std::size_t passed = 0;
  while (passed < steps && read(scratch, std::min(steps - passed, kDefaultChunkSteps))) {
    passed += scratch.steps;
  }
  return passed;
}

void HistoryReader::set_threads(std::size_t threads) {
  threads_ = threads > 0 ? threads : std::max(1u, std::thread::hardware_concurrency());
}

std::unique_ptr<HistoryReader> open_history(const std::filesystem::path& path) {
  if (history_format_of(path) == HistoryFormat::csv) return detail::open_csv_history(path);
  return detail::open_npy_history(path.extension() == ".npy" ? path.parent_path() : path);
}

namespace {

// The first column where two headers differ, for the message; the headers must differ.
std::string first_difference(const HistoryHeader& first, const HistoryHeader& other) {
  std::vector<std::string> a = first.senses, b = other.senses;
  a.insert(a.end(), first.actions.begin(), first.actions.end());
  b.insert(b.end(), other.actions.begin(), other.actions.end());
  std::size_t k = 0;
  while (k < a.size() && k < b.size() && a[k] == b[k]) ++k;
  if (k == a.size()) return fmt::format("it has {} more columns, from '{}'", b.size() - k, b[k]);
  if (k == b.size()) return fmt::format("it lacks the columns from '{}' on", a[k]);
  return fmt::format("its column {} is '{}' where the first file has '{}'", k + 1, b[k], a[k]);
}

// Files read one after the other; the labels count episodes from 0 over all of them.
class ConcatenatedReader final : public HistoryReader {
 public:
  explicit ConcatenatedReader(std::span<const std::filesystem::path> paths)
      : HistoryReader(paths.front()), paths_(paths.begin(), paths.end()) {
    current_ = open_history(paths_.front());
    header_ = current_->header();
    header_.episodes = true;
    // Every header is checked before any step is read.
    for (std::size_t k = 1; k < paths_.size(); ++k) {
      const HistoryHeader other = open_history(paths_[k])->header();
      if (other.senses != header_.senses || other.actions != header_.actions) {
        throw InputError(fmt::format(
            "{}: its columns differ from those of {}, the first file: {}; every file of one "
            "history needs the same sense and action names in the same order",
            paths_[k].string(), paths_.front().string(), first_difference(header_, other)));
      }
    }
  }

  bool read(HistoryChunk& chunk, std::size_t max_steps) override {
    current_->set_threads(threads_);
    while (!current_->read(chunk, max_steps)) {
      if (++file_ == paths_.size()) {
        chunk.first = steps_read_;
        chunk.episodes.clear();
        return false;
      }
      current_ = open_history(paths_[file_]);
      current_->set_threads(threads_);
      new_file_ = true;
    }
    // Each file's labels, or its one episode, become the next ordinals.
    chunk.episodes.resize(chunk.steps);
    for (std::size_t r = 0; r < chunk.steps; ++r) {
      const std::int64_t label = current_->header().episodes ? chunk.episodes[r] : 0;
      if (new_file_ || label != label_) {
        if (steps_read_ + r > 0) ++ordinal_;
        label_ = label;
        new_file_ = false;
      }
      chunk.episodes[r] = ordinal_;
    }
    chunk.first = steps_read_;
    steps_read_ += chunk.steps;
    return true;
  }

 private:
  std::vector<std::filesystem::path> paths_;
  std::unique_ptr<HistoryReader> current_;
  std::size_t file_ = 0;
  bool new_file_ = true;
  std::int64_t label_ = 0;
  std::int64_t ordinal_ = 0;
};

}  // namespace

std::unique_ptr<HistoryReader> open_histories(std::span<const std::filesystem::path> paths) {
  if (paths.empty()) throw InputError("no history given");
  if (paths.size() == 1) return open_history(paths.front());
  return std::make_unique<ConcatenatedReader>(paths);
}

std::filesystem::path truth_path_for(const std::filesystem::path& history_path) {
  if (history_path.extension() == ".csv") {
    std::filesystem::path truth = history_path;
    return truth.replace_extension(".truth.json");
  }
  const std::filesystem::path folder =
      history_path.extension() == ".npy" ? history_path.parent_path() : history_path;
  return folder / "truth.json";
}

void check_header(const HistoryHeader& header, const std::filesystem::path& file) {
  std::unordered_map<std::string_view, std::size_t> seen;
  std::size_t column = 0;
  auto check = [&](const std::string& name, detail::ColumnRole expected) {
    ++column;
    if (detail::classify_column(name, file, 0, column) != expected) {
      throw InputError(
          file, 0, column,
          fmt::format("'{}' is listed as {} but its prefix says otherwise", name,
                      expected == detail::ColumnRole::sense ? "a sense" : "an action"));
    }
    auto [it, inserted] = seen.emplace(name, column);
    if (!inserted) {
      throw InputError(file, 0, column,
                       fmt::format("column {} '{}' repeats column {}; every column needs its "
                                   "own name",
                                   column, name, it->second));
    }
  };
  for (const std::string& name : header.senses) check(name, detail::ColumnRole::sense);
  for (const std::string& name : header.actions) check(name, detail::ColumnRole::action);
  if (header.senses.empty()) {
    throw InputError(file, 0, 0, "the history has no sense component ('s_<name>' column)");
  }
}

void HistoryWriter::check_step(std::span<const double> senses,
                               std::span<const double> actions) const {
  if (senses.size() != header_.sense_count() || actions.size() != header_.action_count()) {
    throw InputError(
        fmt::format("{}: step {} has {} senses and {} actions; the header has {} and {}",
                    path_.string(), steps_written_, senses.size(), actions.size(),
                    header_.sense_count(), header_.action_count()));
  }
  for (std::size_t k = 0; k < senses.size(); ++k) {
    if (!std::isfinite(senses[k])) {
      throw InputError(fmt::format("{}: step {}: sense '{}' is {}; values must be finite",
                                   path_.string(), steps_written_, header_.senses[k], senses[k]));
    }
  }
  for (std::size_t k = 0; k < actions.size(); ++k) {
    if (!(actions[k] >= -1.0 && actions[k] <= 1.0)) {
      throw InputError(fmt::format("{}: step {}: {}", path_.string(), steps_written_,
                                   detail::action_range_message(header_.actions[k], actions[k])));
    }
  }
}

std::unique_ptr<HistoryWriter> create_history_writer(const std::filesystem::path& path,
                                                     const HistoryHeader& header,
                                                     HistoryFormat format) {
  check_header(header, path);
  if (format == HistoryFormat::csv) return detail::create_csv_writer(path, header);
  return detail::create_npy_writer(path, header);
}

namespace {

class MemoryReader final : public HistoryReader {
 public:
  MemoryReader(const HistoryView& history, const std::string& name)
      : HistoryReader(name), history_(history) {
    if (history.header == nullptr) throw InputError(name + ": the history has no header");
    header_ = *history.header;
    check_header(header_, path_);
    const std::size_t ns = header_.sense_count(), na = header_.action_count();
    if (history.senses.size() != history.steps * ns ||
        history.actions.size() != history.steps * na) {
      throw InputError(fmt::format(
          "{}: {} steps need {} sense values ({} x {}) and {} action values ({} x {}); got {} "
          "and {}",
          name, history.steps, history.steps * ns, history.steps, ns, history.steps * na,
          history.steps, na, history.senses.size(), history.actions.size()));
    }
    if (header_.episodes && history.episodes.size() != history.steps) {
      throw InputError(fmt::format("{}: {} steps need {} episode labels; got {}", name,
                                   history.steps, history.steps, history.episodes.size()));
    }
  }

  bool read(HistoryChunk& chunk, std::size_t max_steps) override {
    const std::size_t ns = header_.sense_count(), na = header_.action_count();
    const std::size_t rows = std::min(max_steps, history_.steps - steps_read_);
    chunk.first = steps_read_;
    chunk.steps = rows;
    chunk.sense_count = ns;
    chunk.action_count = na;
    const auto senses = history_.senses.subspan(steps_read_ * ns, rows * ns);
    const auto actions = history_.actions.subspan(steps_read_ * na, rows * na);
    for (std::size_t k = 0; k < senses.size(); ++k) {
      if (!std::isfinite(senses[k])) {
        throw InputError(fmt::format(
            "{}: row {}, column {} ('{}'): the sense is {}; values "
            "must be finite",
            path_.string(), steps_read_ + k / ns, k % ns, header_.senses[k % ns], senses[k]));
      }
    }
    for (std::size_t k = 0; k < actions.size(); ++k) {
      if (!(actions[k] >= -1.0 && actions[k] <= 1.0)) {
        throw InputError(
            fmt::format("{}: row {}, column {} ('{}'): {}", path_.string(), steps_read_ + k / na,
                        k % na, header_.actions[k % na],
                        detail::action_range_message(header_.actions[k % na], actions[k])));
      }
    }
    chunk.senses.assign(senses.begin(), senses.end());
    chunk.actions.assign(actions.begin(), actions.end());
    if (header_.episodes) {
      const auto labels = history_.episodes.subspan(steps_read_, rows);
      chunk.episodes.assign(labels.begin(), labels.end());
    } else {
      chunk.episodes.clear();
    }
    steps_read_ += rows;
    if (rows == 0) check_length_at_end();
    return rows > 0;
  }

 private:
  HistoryView history_;
};

}  // namespace

std::unique_ptr<HistoryReader> open_history(const HistoryView& history, const std::string& name) {
  return std::make_unique<MemoryReader>(history, name);
}

History read_history(const std::filesystem::path& path) {
  auto reader = open_history(path);
  History history;
  history.header = reader->header();
  HistoryChunk chunk;
  while (reader->read(chunk)) {
    history.senses.insert(history.senses.end(), chunk.senses.begin(), chunk.senses.end());
    history.actions.insert(history.actions.end(), chunk.actions.begin(), chunk.actions.end());
    history.episodes.insert(history.episodes.end(), chunk.episodes.begin(), chunk.episodes.end());
    history.steps += chunk.steps;
  }
  const auto truth = truth_path_for(path);
  std::error_code error;
  if (std::filesystem::is_regular_file(truth, error)) {
    std::ifstream in(truth, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    if (!in && !in.eof()) throw InputError(truth, 0, 0, "cannot read the truth file");
    history.truth = text.str();
  }
  return history;
}

void write_history(const std::filesystem::path& path, const History& history,
                   HistoryFormat format) {
  write_history(path, HistoryView(history), format, history.truth);
}

void write_history(const std::filesystem::path& path, const HistoryView& history,
                   HistoryFormat format, const std::string& truth) {
  if (history.header == nullptr) throw InputError(path.string() + ": the history has no header");
  auto writer = create_history_writer(path, *history.header, format);
  const std::size_t ns = history.header->sense_count();
  const std::size_t na = history.header->action_count();
  if (history.senses.size() != history.steps * ns || history.actions.size() != history.steps * na ||
      history.episodes.size() != (history.header->episodes ? history.steps : 0)) {
    throw InputError(
        fmt::format("{}: the history's arrays do not hold {} steps of {} senses and "
                    "{} actions{}",
                    path.string(), history.steps, ns, na,
                    history.header->episodes ? " with their episode labels" : ""));
  }
  for (std::size_t t = 0; t < history.steps; ++t) {
    writer->write(history.senses.subspan(t * ns, ns), history.actions.subspan(t * na, na),
                  history.episodes.empty() ? 0 : history.episodes[t]);
  }
  std::optional<AtomicFile> truth_file;
  if (!truth.empty()) {
    truth_file.emplace(truth_path_for(path));
    truth_file->write(truth);
  }
  writer->close();
  if (truth_file) truth_file->commit();
}

namespace {

class MemoryWriter final : public HistoryWriter {
 public:
  explicit MemoryWriter(History& history) : history_(history) {
    header_ = history.header;
    path_ = "memory";
  }
  void write(std::span<const double> senses, std::span<const double> actions,
             std::int64_t episode) override {
    check_step(senses, actions);
    history_.senses.insert(history_.senses.end(), senses.begin(), senses.end());
    history_.actions.insert(history_.actions.end(), actions.begin(), actions.end());
    if (header_.episodes) history_.episodes.push_back(episode);
    ++history_.steps;
    ++steps_written_;
  }
  void close() override {}

 private:
  History& history_;
};

}  // namespace

std::unique_ptr<HistoryWriter> create_memory_writer(History& history) {
  check_header(history.header, "memory");
  return std::make_unique<MemoryWriter>(history);
}

}  // namespace critter
