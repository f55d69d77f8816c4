// History CSV reading and writing. Reading is a hot path: the file is read in large blocks, and
// lines found with memchr. A row whose fields are all plain decimals is read with AVX-512 where
// the machine has it (history/plain_row.hpp); any other row, or one on another machine, has its
// fields found with memchr and its numbers parsed with std::from_chars, never iostreams, and that
// way also says what is wrong with a row.
#include <fmt/format.h>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <exception>
#include <future>
#include <mutex>
#include <optional>
#include <string_view>
#include <thread>
#include <unordered_map>
#include <utility>

#include "critter/error.hpp"
#include "history/history_internal.hpp"
#include "history/plain_row.hpp"
#include "util/atomic_file.hpp"
#include "util/cpu.hpp"
#include "util/file.hpp"
#include "util/in_order.hpp"

namespace critter::detail {
namespace {

constexpr std::size_t kBlockBytes = std::size_t{1} << 22;
constexpr std::size_t kFirstBytes = std::size_t{1} << 16;  // the buffer at first

// The line ends ('\n') among n bytes, eight at a time: a byte of w ^ "\n\n\n\n\n\n\n\n" is zero
// exactly where w holds a line end; ((x & 0x7f..) + 0x7f..) | x sets the top bit of every byte of
// x that is not zero, without carries between bytes; and multiplying the zero bytes' top bits,
// moved to the bottom, by 0x0101.. adds them up in the top byte (no popcount instruction in the
// default x86-64 target).
std::size_t line_ends_portable(const char* p, std::size_t n) {
  constexpr std::uint64_t kLow7 = 0x7f7f7f7f7f7f7f7fULL, kEnds = 0x0a0a0a0a0a0a0a0aULL;
  constexpr std::uint64_t kOnes = 0x0101010101010101ULL;
  std::size_t count = 0, k = 0;
  for (; k + 8 <= n; k += 8) {
    std::uint64_t w = 0;
    std::memcpy(&w, p + k, 8);
    const std::uint64_t x = w ^ kEnds;
    const std::uint64_t zero = ~(((x & kLow7) + kLow7) | x) & ~kLow7;
    count += static_cast<std::size_t>(((zero >> 7) * kOnes) >> 56);
  }
  for (; k < n; ++k) count += p[k] == '\n' ? 1 : 0;
  return count;
}

#if defined(__x86_64__)
// The same 64 bytes at a time with AVX-512 BW (a compare into a mask, then its popcount), 32 with
// AVX2. (Eight at a time, `critter info` on the critter world's CSV took 0.27 s against 0.25.)
__attribute__((target("avx512f,avx512bw,bmi2,popcnt"))) std::size_t line_ends_avx512(
    const char* p, std::size_t n) {
  const __m512i end = _mm512_set1_epi8('\n');
  std::size_t count = 0, k = 0;
  for (; k + 64 <= n; k += 64) {
    count += static_cast<std::size_t>(
        _mm_popcnt_u64(_mm512_cmpeq_epi8_mask(_mm512_loadu_si512(p + k), end)));
  }
  const __mmask64 tail = _bzhi_u64(~std::uint64_t{0}, static_cast<unsigned>(n - k));
  return count + static_cast<std::size_t>(_mm_popcnt_u64(
                     _mm512_cmpeq_epi8_mask(_mm512_maskz_loadu_epi8(tail, p + k), end)));
}

__attribute__((target("avx2,popcnt"))) std::size_t line_ends_avx2(const char* p, std::size_t n) {
  const __m256i end = _mm256_set1_epi8('\n');
  std::size_t count = 0, k = 0;
  for (; k + 32 <= n; k += 32) {
    const __m256i bytes = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(p + k));
    count += static_cast<std::size_t>(
        _mm_popcnt_u32(static_cast<unsigned>(_mm256_movemask_epi8(_mm256_cmpeq_epi8(bytes, end)))));
  }
  return count + line_ends_portable(p + k, n - k);
}
#endif

}  // namespace

// The widest of them this machine runs (chosen once, at run time).
std::size_t line_ends(const char* p, std::size_t n) {
#if defined(__x86_64__)
  const CpuFeatures& cpu = cpu_features();
  static const auto best = cpu.popcnt && cpu.avx512bw && cpu.bmi2 ? line_ends_avx512
                           : cpu.popcnt && cpu.avx2               ? line_ends_avx2
                                                                  : line_ends_portable;
  return best(p, n);
#else
  return line_ends_portable(p, n);
#endif
}

namespace {

std::string_view trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t')) text.remove_suffix(1);
  return text;
}

// Shows a field in a message, shortened when it is long.
std::string quoted(std::string_view field) {
  if (field.size() > 40) return fmt::format("'{}...'", printable(field.substr(0, 40)));
  return fmt::format("'{}'", printable(field));
}

class CsvHistoryReader final : public HistoryReader {
 public:
  explicit CsvHistoryReader(const std::filesystem::path& path) : HistoryReader(path) {
    file_.reset(std::fopen(path.c_str(), "rb"));
    if (file_ == nullptr) {
      throw InputError(
          fmt::format("cannot open history {}: {}", path.string(), std::strerror(errno)));
    }
    // The header needs little: the buffer starts at 64 KB (a small file's size), and grows to
    // kBlockBytes as rows are read here, or for a line longer than it. (Readers with threads hand
    // it to their blocks after the header; 4 MB zeroed and read first held up their start.)
    std::error_code unknown;
    const std::uintmax_t size = std::filesystem::file_size(path, unknown);
    if (!unknown) file_size_ = size;
    buffer_.resize(unknown ? kFirstBytes
                           : static_cast<std::size_t>(std::clamp<std::uintmax_t>(
                                 size + 1, std::uintmax_t{4096}, kFirstBytes)));
    read_header();
  }
  CsvHistoryReader(const CsvHistoryReader&) = delete;
  CsvHistoryReader& operator=(const CsvHistoryReader&) = delete;
  ~CsvHistoryReader() override {
    if (!producer_.joinable()) return;
    {
      const std::lock_guard lock(pipe_mutex_);
      stopping_ = true;
    }
    pipe_changed_.notify_all();
    producer_.join();
  }

  // Passes over rows by their line ends alone, as fast as lines are found: their values are not
  // parsed, so an error in them is left to whoever reads those rows (under mpirun, the process
  // whose range holds them). An empty line inside the history is an error here too, since
  // passing over it would miscount the rows.
  std::size_t skip(std::size_t steps) override {
    if (producer_.joinable()) return HistoryReader::skip(steps);  // rows already parsed ahead
    std::size_t passed = 0;
    std::string_view line;
    while (passed < steps && next_line(line)) {
      if (noted_blank(line)) continue;
      if (blank_lines_ != 0) throw blank_line_error(blank_lines_);
      ++passed;
    }
    steps_read_ += passed;
    return passed;
  }

  bool read(HistoryChunk& chunk, std::size_t max_steps) override {
    if (threads_ > 1 || producer_.joinable()) return read_parsed(chunk, max_steps);
    const std::size_t ns = header_.sense_count();
    const std::size_t na = header_.action_count();
    chunk.first = steps_read_;
    chunk.sense_count = ns;
    chunk.action_count = na;
    // Room for the rows grows as they come, so a wide file with few rows stays small; 2^19
    // values (4 MB) at first, so that the usual chunk of a narrow file is not copied as it grows.
    std::size_t room = std::min(max_steps, std::max<std::size_t>(1, (1u << 19) / (ns + na)));
    const std::size_t ne = header_.episodes ? 1 : 0;
    chunk.senses.resize(room * ns);
    chunk.actions.resize(room * na);
    chunk.episodes.resize(room * ne);
    std::size_t rows = 0;
    // The lines that lie whole in the buffer are gathered, then parsed (by several threads when
    // there are many), before the buffer is refilled.
    while (rows < max_steps) {
      pending_.clear();
      std::size_t blank_error = 0;
      std::string_view line;
      while (rows + pending_.size() < max_steps && buffered_line(line)) {
        if (noted_blank(line)) continue;
        if (blank_lines_ != 0) {
          blank_error = blank_lines_;  // reported after the rows before it, as they come first
          break;
        }
        pending_.push_back({line, line_});
      }
      if (!pending_.empty()) {
        if (rows + pending_.size() > room) {
          room = std::min(max_steps, std::max(2 * room, rows + pending_.size()));
          chunk.senses.resize(room * ns);
          chunk.actions.resize(room * na);
          chunk.episodes.resize(room * ne);
        }
        parse_rows(chunk.senses.data() + rows * ns, chunk.actions.data() + rows * na,
                   chunk.episodes.data() + rows * ne);
        rows += pending_.size();
      }
      if (blank_error != 0) throw blank_line_error(blank_error);
      if (pending_.empty()) {
        if (eof_) break;
        refill();
      }
    }
    chunk.steps = rows;
    chunk.senses.resize(rows * ns);
    chunk.actions.resize(rows * na);
    chunk.episodes.resize(rows * ne);
    steps_read_ += rows;
    if (rows == 0) check_length_at_end();
    return rows > 0;
  }

 private:
  struct Line {
    std::string_view text;
    std::size_t number;  // 1-based
  };

  // Whether line (the line_-th) is empty; the first of a run of empty lines is noted, for the
  // error when a row follows.
  bool noted_blank(std::string_view line) {
    if (!line.empty()) return false;
    if (blank_lines_ == 0) blank_lines_ = line_;
    return true;
  }

  InputError blank_line_error(std::size_t line) const {
    return InputError(path_, line, 0,
                      "empty line inside the history; remove it (only the end may be blank)");
  }

  // Parses the pending lines into consecutive rows (one thread; with more, read_parsed).
  void parse_rows(double* senses, double* actions, std::int64_t* episodes) const {
    const std::size_t ns = header_.sense_count(), na = header_.action_count();
    const std::size_t ne = header_.episodes ? 1 : 0;
    for (std::size_t k = 0; k < pending_.size(); ++k) {
      parse_row(pending_[k], senses + k * ns, actions + k * na, episodes + k * ne);
    }
  }

  // Parsing ahead, with more than one thread: from the first read on, a thread of its own (the
  // producer) reads blocks of whole lines of about kCsvParseBlockBytes, threads_ workers parse
  // them (util/in_order.hpp), and the producer queues their rows in file order, at most two
  // blocks ahead of read(). An error is the one a single thread meets first: a worker keeps the
  // first error of its block, and the producer, in file order, throws it after the rows of the
  // blocks before; read() throws it once those rows are handed out (the rows of the failing
  // block before its error are not).
  struct Block {
    std::vector<char> text;  // [0, bytes): whole lines, the last may end the file without an end
    std::size_t bytes = 0;
    std::size_t lines = 0;
    HistoryChunk rows;
    // What a worker finds, its lines numbered from 1: the first error, whether a line is not
    // blank, and the first line of the blank lines that end the block (0: none).
    std::exception_ptr error;
    bool any_row = false;
    std::size_t blank_at_end = 0;
  };
  struct Stopped {};  // the reader is being destroyed

  bool read_parsed(HistoryChunk& chunk, std::size_t max_steps) {
    if (!producer_.joinable()) producer_ = std::thread([this] { produce(); });
    if (offset_ == current_.steps) {
      std::unique_lock lock(pipe_mutex_);
      pipe_changed_.wait(lock, [&] { return !ready_.empty() || pipe_ended_; });
      if (ready_.empty()) {
        lock.unlock();
        if (pipe_error_) std::rethrow_exception(pipe_error_);
        chunk =
            HistoryChunk{steps_read_, 0, header_.sense_count(), header_.action_count(), {}, {}, {}};
        check_length_at_end();
        return false;
      }
      // Chunks handed back are kept for the producer, up to more than the pipeline and its caller
      // hold at once: a chunk dropped and made again would leave the threads' heaps fragmented.
      if (spare_rows_.size() < 8) spare_rows_.push_back(std::move(current_));
      current_ = std::move(ready_.front());
      ready_.pop_front();
      offset_ = 0;
      lock.unlock();
      pipe_changed_.notify_all();
    }
    const std::size_t rows = hand_out_rows(current_, offset_, max_steps, chunk);
    chunk.first = steps_read_;
    steps_read_ += rows;
    return true;
  }

  // The producer: from what the buffer holds after the header (and any skipped rows) on.
  void produce() {
    // What the buffer holds is the first text (the file's bytes from `offset` on); the buffer
    // itself is no longer needed.
    std::vector<char> carry;
    carry.swap(buffer_);
    carry.resize(end_);
    std::size_t carry_from = begin_;  // carry's text not yet in a block
    // (Where the file cannot tell its position, a pipe, blocks are counted from the carried text.)
    const off_t position = ::ftello(file_.get());
    std::uint64_t offset = position >= static_cast<off_t>(end_ - begin_)
                               ? static_cast<std::uint64_t>(position) - (end_ - begin_)
                               : 0;
    begin_ = end_ = 0;
    std::size_t next_line = line_ + 1;
    std::size_t blank = blank_lines_;  // the first blank line since the last row, 0 if none
    bool at_end = eof_;
    // The file's bytes not yet read, when its size is known (it may still grow or shrink).
    std::optional<std::uint64_t> unread;
    if (file_size_ && position >= 0) {
      unread = *file_size_ > static_cast<std::uintmax_t>(position)
                   ? *file_size_ - static_cast<std::uintmax_t>(position)
                   : 0;
    }
    // Appends to b up to `bytes` bytes in all, what was carried over first, then from the file
    // (fewer at its end). The text is made no larger than what is left to read (a small file's
    // block was a megabyte zeroed, most of the time of reading it); where that is not known, it
    // grows as the text comes, doubling from 64 KB.
    const auto gather = [&](Block& b, std::size_t bytes) {
      while (b.bytes < bytes) {
        if (b.bytes == b.text.size()) {
          const std::size_t most = std::max(bytes + bytes / 8, b.text.size() + 1);
          std::size_t grown = std::min(std::max(2 * b.text.size(), std::size_t{1} << 16), most);
          // What is left, and a byte more to find the end. (A file that grew since it was opened
          // holds more than it said; once that is read, the text doubles again.)
          const std::uint64_t left = unread ? (carry.size() - carry_from) + *unread : 0;
          if (left > 0) {
            grown = static_cast<std::size_t>(std::min<std::uint64_t>(b.bytes + left + 1, most));
          }
          // Exactly: resize alone would double the capacity.
          b.text.reserve(grown);
          b.text.resize(grown);
        }
        const std::size_t room = std::min(bytes, b.text.size()) - b.bytes;
        if (carry_from < carry.size()) {
          const std::size_t n = std::min(room, carry.size() - carry_from);
          std::copy_n(carry.begin() + static_cast<long>(carry_from), n,
                      b.text.begin() + static_cast<long>(b.bytes));
          b.bytes += n;
          carry_from += n;
          if (carry_from == carry.size()) {
            carry.clear();
            if (carry.capacity() > 2 * kCsvParseBlockBytes) std::vector<char>().swap(carry);
            carry_from = 0;
          }
          continue;
        }
        if (at_end) return;
        const std::size_t got = std::fread(b.text.data() + b.bytes, 1, room, file_.get());
        b.bytes += got;
        if (unread) *unread -= std::min<std::uint64_t>(*unread, got);
        if (got == 0) {
          if (std::ferror(file_.get()) != 0) {
            throw InputError(
                fmt::format("reading {} failed: {}", path_.string(), std::strerror(errno)));
          }
          at_end = true;
        }
      }
    };
    // A block ends at the last line end before a multiple of kCsvParseBlockBytes of the file (or
    // at the first after it, for a line that crosses it), or at the end of the file; what follows
    // its end is carried over to the next block.
    const auto fill = [&](Block& b) {
      {
        const std::lock_guard lock(pipe_mutex_);
        if (stopping_) return false;
        if (b.rows.senses.capacity() == 0 && !spare_rows_.empty()) {
          b.rows = std::move(spare_rows_.back());
          spare_rows_.pop_back();
        }
      }
      b.bytes = 0;
      // The first multiple at least half a block on (the block before ended just below one).
      const std::uint64_t target =
          ((offset + kCsvParseBlockBytes / 2) / kCsvParseBlockBytes + 1) * kCsvParseBlockBytes;
      gather(b, static_cast<std::size_t>(target - offset));
      if (b.bytes == 0) return false;
      const char* end = static_cast<const char*>(::memrchr(b.text.data(), '\n', b.bytes));
      for (std::size_t searched = 0; end == nullptr;) {
        // A line across the multiple: up to its end.
        searched = b.bytes;
        gather(b, b.bytes + kCsvParseBlockBytes);
        if (b.bytes == searched) break;  // the end of the file
        end = static_cast<const char*>(
            std::memchr(b.text.data() + searched, '\n', b.bytes - searched));
      }
      if (end != nullptr) {
        const auto keep = static_cast<std::size_t>(end - b.text.data()) + 1;
        const std::size_t excess = b.bytes - keep;
        if (!carry.empty()) {
          carry_from -= excess;  // all of it came from the carry
        } else {
          carry.assign(b.text.begin() + static_cast<long>(keep),
                       b.text.begin() + static_cast<long>(b.bytes));
          carry_from = 0;
        }
        b.bytes = keep;
      }
      offset += b.bytes;
      return true;
    };
    const auto work = [this](Block& b) { parse_block(b, 1); };
    const auto done = [&](Block& b) {
      const std::size_t first_line = next_line;
      next_line += b.lines;
      // A blank line before this block's first row, in a block before it, comes first.
      if (b.any_row && blank != 0) throw blank_line_error(blank);
      if (b.error) {
        // Again with the lines' own numbers, for the message.
        parse_block(b, first_line);
        std::rethrow_exception(b.error);
      }
      if (b.blank_at_end != 0 && (b.any_row || blank == 0)) {
        blank = first_line + b.blank_at_end - 1;
      } else if (b.any_row) {
        blank = 0;
      }
      if (b.rows.steps == 0) return;
      std::unique_lock lock(pipe_mutex_);
      pipe_changed_.wait(lock, [&] { return stopping_ || ready_.size() < 2; });
      if (stopping_) throw Stopped{};
      ready_.push_back(std::move(b.rows));
      b.rows = HistoryChunk{};
      lock.unlock();
      pipe_changed_.notify_all();
    };
    std::exception_ptr error;
    try {
      in_order<Block>(threads_, fill, work, done);
    } catch (const Stopped&) {
    } catch (...) {
      error = std::current_exception();
    }
    {
      const std::lock_guard lock(pipe_mutex_);
      pipe_ended_ = true;
      pipe_error_ = error;
    }
    pipe_changed_.notify_all();
  }

  // A worker's part: the rows of a block, and what its blank lines say, its first line numbered
  // `first_line`.
  void parse_block(Block& b, std::size_t first_line) const {
    const std::size_t ns = header_.sense_count(), na = header_.action_count();
    const std::size_t ne = header_.episodes ? 1 : 0;
    const char* cursor = b.text.data();
    const char* const end = cursor + b.bytes;
    b.lines = line_ends(cursor, b.bytes) + (b.bytes > 0 && end[-1] != '\n' ? 1 : 0);
    HistoryChunk& c = b.rows;
    c.sense_count = ns;
    c.action_count = na;
    // With a quarter to spare: blocks differ by some lines, and storage that grew by doubling
    // would be passed around between readers and passes at twice the size.
    const auto room = [&b](auto& values, std::size_t per_row) {
      const std::size_t need = b.lines * per_row;
      if (values.capacity() < need) values.reserve(need + need / 4);
      values.resize(need);
    };
    room(c.senses, ns);
    room(c.actions, na);
    room(c.episodes, ne);
    b.error = nullptr;
    b.any_row = false;
    std::size_t rows = 0, blank = 0, number = first_line;
    try {
      for (; cursor < end; ++number) {
        const char* newline = static_cast<const char*>(
            std::memchr(cursor, '\n', static_cast<std::size_t>(end - cursor)));
        const char* stop = newline != nullptr ? newline : end;
        std::string_view text(cursor, static_cast<std::size_t>(stop - cursor));
        cursor = stop + 1;
        if (!text.empty() && text.back() == '\r') text.remove_suffix(1);
        if (text.empty()) {
          if (blank == 0) blank = number - first_line + 1;
          continue;
        }
        b.any_row = true;
        if (blank != 0) throw blank_line_error(first_line + blank - 1);
        parse_row({text, number}, c.senses.data() + rows * ns, c.actions.data() + rows * na,
                  c.episodes.data() + rows * ne);
        ++rows;
        blank = 0;
      }
    } catch (...) {
      b.error = std::current_exception();
    }
    b.blank_at_end = blank;
    c.steps = rows;
    c.senses.resize(rows * ns);
    c.actions.resize(rows * na);
    c.episodes.resize(rows * ne);
  }

  // Sets line to the next line without its end-of-line characters, when it lies whole in the
  // buffer (or ends the file). False when the buffer must be refilled first, or at the end.
  bool buffered_line(std::string_view& line) {
    const char* start = buffer_.data() + begin_;
    const void* newline = std::memchr(start, '\n', end_ - begin_);
    if (newline != nullptr) {
      const auto length = static_cast<std::size_t>(static_cast<const char*>(newline) - start);
      line = std::string_view(start, length);
      begin_ += length + 1;
    } else if (eof_ && begin_ < end_) {
      line = std::string_view(start, end_ - begin_);
      begin_ = end_;
    } else {
      return false;
    }
    ++line_;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return true;
  }

  // The next line, refilling the buffer as needed. False at the end of the file.
  bool next_line(std::string_view& line) {
    while (!buffered_line(line)) {
      if (eof_) return false;
      refill();
    }
    return true;
  }

  // Moves the unread tail to the front of the buffer and reads more of the file after it. The
  // buffer doubles when the tail fills it (a line longer than it), and while it is below
  // kBlockBytes and the file holds more.
  void refill() {
    const std::size_t tail = end_ - begin_;
    if (begin_ > 0) std::memmove(buffer_.data(), buffer_.data() + begin_, tail);
    begin_ = 0;
    end_ = tail;
    if (end_ == buffer_.size() ||
        (buffer_.size() < kBlockBytes && (!file_size_ || *file_size_ >= buffer_.size()))) {
      buffer_.resize(2 * buffer_.size());
    }
    const std::size_t got =
        std::fread(buffer_.data() + end_, 1, buffer_.size() - end_, file_.get());
    end_ += got;
    if (got == 0) {
      if (std::ferror(file_.get()) != 0) {
        throw InputError(
            fmt::format("reading {} failed: {}", path_.string(), std::strerror(errno)));
      }
      eof_ = true;
    }
  }

  void read_header() {
    std::string_view line;
    if (!next_line(line)) {
      throw InputError(path_, 0, 0,
                       "the file is empty; a history CSV starts with a header line such as "
                       "'s_0,s_1,a_0'");
    }
    if (line.starts_with("\xEF\xBB\xBF")) line.remove_prefix(3);  // a UTF-8 byte order mark
    std::unordered_map<std::string, std::size_t> seen;
    std::size_t column = 0;
    for (;;) {
      const std::size_t comma = line.find(',');
      const std::string name(trim(line.substr(0, comma)));
      ++column;
      const ColumnRole role = classify_column(name, path_, line_, column);
      auto [it, inserted] = seen.emplace(name, column);
      if (!inserted) {
        throw InputError(path_, line_, column,
                         fmt::format("header column {} '{}' repeats column {}; every column needs "
                                     "its own name",
                                     column, name, it->second));
      }
      roles_.push_back(role);
      names_.push_back(name);
      if (role == ColumnRole::sense) header_.senses.push_back(name);
      if (role == ColumnRole::action) header_.actions.push_back(name);
      if (role == ColumnRole::episode) header_.episodes = true;
      if (comma == std::string_view::npos) break;
      line.remove_prefix(comma + 1);
    }
    if (header_.senses.empty()) {
      throw InputError(path_, line_, 0,
                       "the header has no sense column; name sense columns 's_<name>'");
    }
    plain_ = detail::plain_rows_available() &&
             std::all_of(roles_.begin(), roles_.end(), [](ColumnRole role) {
               return role == ColumnRole::sense || role == ColumnRole::action;
             });
  }

  [[noreturn]] void ragged(const Line& line) const {
    const std::size_t fields =
        static_cast<std::size_t>(std::count(line.text.begin(), line.text.end(), ',')) + 1;
    throw InputError(path_, line.number, 0,
                     fmt::format("the row has {} fields but the header has {}; every row needs one "
                                 "value per column",
                                 fields, roles_.size()));
  }

  void parse_row(const Line& line, double* senses, double* actions, std::int64_t* episode) const {
    if (plain_ &&
        detail::parse_plain_row(line.text, roles_.size(), roles_.data(), senses, actions)) {
      return;
    }
    const char* cursor = line.text.data();
    const char* const end = line.text.data() + line.text.size();
    const std::size_t columns = roles_.size();
    for (std::size_t column = 0; column < columns; ++column) {
      const bool last = column + 1 == columns;
      const ColumnRole role = roles_[column];
      if (role == ColumnRole::sense || role == ColumnRole::action) {
        // The usual field: a number that ends at the separator, with nothing to trim. Any other
        // field takes the general way below, which says what is wrong with it.
        double value = 0.0;
        const auto [stop, error] = std::from_chars(cursor, end, value);
        if (error == std::errc() && (last ? stop == end : stop != end && *stop == ',') &&
            std::isfinite(value)) {
          if (role == ColumnRole::sense) {
            *senses++ = value;
            cursor = stop + 1;
            continue;
          }
          if (value >= -1.0 && value <= 1.0) {
            *actions++ = value;
            cursor = stop + 1;
            continue;
          }
        }
      }
      const char* comma = static_cast<const char*>(
          std::memchr(cursor, ',', static_cast<std::size_t>(end - cursor)));
      if (last != (comma == nullptr)) ragged(line);
      const char* field_end = last ? end : comma;
      if (roles_[column] == ColumnRole::episode) {
        *episode = parse_label(cursor, field_end, column, line.number);
      } else if (roles_[column] != ColumnRole::ignored) {
        const double value = parse_number(cursor, field_end, column, line.number);
        if (roles_[column] == ColumnRole::sense) {
          *senses++ = value;
        } else {
          if (!(value >= -1.0 && value <= 1.0)) {
            throw InputError(path_, line.number, column + 1,
                             action_range_message(names_[column], value));
          }
          *actions++ = value;
        }
      }
      cursor = field_end + 1;
    }
  }

  // An episode label: an integer (of 64 bits).
  std::int64_t parse_label(const char* first, const char* last, std::size_t column,
                           std::size_t number) const {
    const std::string_view field =
        trim(std::string_view(first, static_cast<std::size_t>(last - first)));
    std::int64_t label = 0;
    const char* begin = field.data();
    if (!field.empty() && *begin == '+') ++begin;
    const auto [stop, error] = std::from_chars(begin, field.data() + field.size(), label);
    if (field.empty() || error != std::errc() || stop != field.data() + field.size()) {
      throw InputError(path_, number, column + 1,
                       fmt::format("column 'episode': {} is not an integer label; episodes are "
                                   "labelled by integers such as 0, 1, 2",
                                   quoted(field)));
    }
    return label;
  }

  double parse_number(const char* first, const char* last, std::size_t column,
                      std::size_t number) const {
    const char* begin = first;
    while (begin < last && (*begin == ' ' || *begin == '\t')) ++begin;
    const char* end = last;
    while (end > begin && (end[-1] == ' ' || end[-1] == '\t')) --end;
    if (begin < end && *begin == '+') ++begin;
    double value = 0.0;
    const auto [stop, error] = std::from_chars(begin, end, value);
    const std::string_view field(first, static_cast<std::size_t>(last - first));
    if (begin == end) {
      throw InputError(path_, number, column + 1,
                       fmt::format("column '{}' is empty; every value must be a finite decimal",
                                   names_[column]));
    }
    if (error == std::errc::result_out_of_range) {
      throw InputError(path_, number, column + 1,
                       fmt::format("column '{}': {} is out of the range of a double",
                                   names_[column], quoted(field)));
    }
    if (error != std::errc() || stop != end) {
      throw InputError(path_, number, column + 1,
                       fmt::format("column '{}': {} is not a number; values must be finite "
                                   "decimals such as 0.25 or -1e-3",
                                   names_[column], quoted(trim(field))));
    }
    if (!std::isfinite(value)) {
      throw InputError(path_, number, column + 1,
                       fmt::format("column '{}': {} is not finite; NaN and Inf are not allowed "
                                   "(drop or fill such steps first)",
                                   names_[column], quoted(trim(field))));
    }
    return value;
  }

  detail::UniqueFile file_;
  std::optional<std::uintmax_t> file_size_;  // when the file tells it (not a pipe)
  std::vector<char> buffer_;                 // text in [begin_, end_)
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  bool eof_ = false;
  std::size_t line_ = 0;         // number of the line last returned, 1-based
  std::size_t blank_lines_ = 0;  // first blank line seen since the last row, 0 if none
  std::vector<ColumnRole> roles_;
  // Whether rows are tried the plain way first (history/plain_row.hpp): every column a sense or
  // an action, on a machine that has the instructions.
  bool plain_ = false;
  std::vector<std::string> names_;
  std::vector<Line> pending_;  // lines gathered for parsing
  // Parsing ahead (read_parsed): the rows handed out from current_, row offset_ on; the blocks'
  // rows queued by the producer; storage for it to reuse; its end and error.
  HistoryChunk current_;
  std::size_t offset_ = 0;
  std::mutex pipe_mutex_;
  std::condition_variable pipe_changed_;
  std::deque<HistoryChunk> ready_;
  std::vector<HistoryChunk> spare_rows_;
  bool pipe_ended_ = false;
  bool stopping_ = false;
  std::exception_ptr pipe_error_;
  std::thread producer_;  // last: started once everything above exists
};

// Writes rows in batches: the values of up to kBatchValues are kept as they come. A full batch
// goes to a thread of its own, which formats it into text and then, once the batch before it is
// written, writes it. Up to one batch more than there are cores is in flight while the caller
// fills the next, so the cores stay busy without waiting for one another at every batch. The
// text is the same for any number of threads. An error of a batch's thread (a full disk) is
// thrown by a later write or by close, and no batch after it is written.
class CsvHistoryWriter final : public HistoryWriter {
 public:
  CsvHistoryWriter(const std::filesystem::path& path, const HistoryHeader& header)
      : file_(path), slots_(std::max(1u, std::thread::hardware_concurrency()) + 1) {
    header_ = header;
    path_ = path;
    std::string line;
    for (const auto* names : {&header.senses, &header.actions}) {
      for (const std::string& name : *names) {
        if (!line.empty()) line += ',';
        line += name;
      }
    }
    if (header.episodes) line += ",episode";
    line += '\n';
    file_.write(line);
    width_ = header.sense_count() + header.action_count();
    batch_rows_ = std::max<std::size_t>(1, kBatchValues / std::max<std::size_t>(1, width_));
    slots_[0].values.reserve(batch_rows_ * width_);
    slots_[0].episodes.reserve(batch_rows_);
  }

  CsvHistoryWriter(const CsvHistoryWriter&) = delete;
  CsvHistoryWriter& operator=(const CsvHistoryWriter&) = delete;

  ~CsvHistoryWriter() override {
    // Not closed: the file is left out (AtomicFile), and an error of a thread with it.
    failed_ = true;
    for (Slot& slot : slots_) {
      if (slot.thread.joinable()) slot.thread.join();
    }
  }

  void write(std::span<const double> senses, std::span<const double> actions,
             std::int64_t episode) override {
    check_step(senses, actions);
    if (error_) std::rethrow_exception(error_);
    Slot& slot = slots_[filling_];
    slot.values.insert(slot.values.end(), senses.begin(), senses.end());
    slot.values.insert(slot.values.end(), actions.begin(), actions.end());
    slot.episodes.push_back(episode);
    ++steps_written_;
    if (slot.episodes.size() == batch_rows_) hand_over();
  }

  void close() override {
    if (error_) std::rethrow_exception(error_);
    hand_over();
    for (std::size_t k = 0; k < slots_.size(); ++k) settle(slots_[(filling_ + k) % slots_.size()]);
    file_.commit();
  }

 private:
  // Up to this many values are formatted at once (2 MB of doubles, about 4 MB of text).
  static constexpr std::size_t kBatchValues = std::size_t{1} << 18;
  // Room for a value in its shortest form: a sign, 17 digits, a point and "e-308" are 24.
  static constexpr std::size_t kValueChars = 32;

  // A batch and the thread that formats and writes it.
  struct Slot {
    std::vector<double> values;          // its rows, senses then actions
    std::vector<std::int64_t> episodes;  // its episode labels
    std::vector<char> text;              // its rows as text; it only grows
    std::thread thread;                  // formats and writes it, while joinable
    std::exception_ptr error;            // what the thread threw
    // Set once the batch is written (or will never be): the next batch's thread waits for it.
    std::promise<void> written;
  };

  // A value in the shortest form that std::to_chars gives it. An integer below 10^4 in
  // magnitude is written by the integer conversion, which gives the same text (its fixed form is
  // never longer than "1e+00") for a tenth of the time; -0 keeps its sign.
  static char* shortest(char* at, double value) {
    if (value > -1e4 && value < 1e4) {
      const auto integer = static_cast<int>(value);
      if (integer == value && (integer != 0 || !std::signbit(value))) {
        return std::to_chars(at, at + kValueChars, integer).ptr;
      }
    }
    return std::to_chars(at, at + kValueChars, value).ptr;
  }

  // The rows of a slot's batch as text in its text; returns the length. A value with the bits of
  // the one above it in its column (a sensor that did not change) is copied from the row above.
  std::size_t format_rows(Slot& slot) const {
    const std::size_t rows = slot.episodes.size();
    // A value takes at most kValueChars characters and its separator one more; an episode
    // label at most 20 and a separator.
    const std::size_t room = rows * ((width_ + 1) * (kValueChars + 1) + 21);
    if (slot.text.size() < room) slot.text.resize(room);
    struct Above {
      std::uint64_t bits = 0;
      std::size_t at = 0, length = 0;  // its text, none while length is 0
    };
    std::vector<Above> above(width_);
    char* const text = slot.text.data();
    char* at = text;
    for (std::size_t row = 0; row < rows; ++row) {
      const double* value = slot.values.data() + row * width_;
      for (std::size_t k = 0; k < width_; ++k) {
        if (k > 0) *at++ = ',';
        std::uint64_t bits = 0;
        std::memcpy(&bits, value + k, sizeof bits);
        Above& a = above[k];
        char* const start = at;
        if (a.length != 0 && a.bits == bits) {
          std::memcpy(at, text + a.at, a.length);
          at += a.length;
        } else {
          at = shortest(at, value[k]);
          a.bits = bits;
        }
        a.at = static_cast<std::size_t>(start - text);
        a.length = static_cast<std::size_t>(at - start);
      }
      if (header_.episodes) {
        *at++ = ',';
        at = std::to_chars(at, at + 20, slot.episodes[row]).ptr;
      }
      *at++ = '\n';
    }
    return static_cast<std::size_t>(at - text);
  }

  // Waits for a slot's thread; the slot can then be filled again. Throws the first error of any
  // batch, now and at every call after it.
  void settle(Slot& slot) {
    if (slot.thread.joinable()) slot.thread.join();
    if (slot.error && !error_) error_ = slot.error;
    slot.error = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

  // Gives the filled batch to a thread of its own and settles the slot to be filled next.
  void hand_over() {
    Slot& slot = slots_[filling_];
    if (slot.episodes.empty()) return;
    std::future<void> before = std::move(before_);
    slot.written = std::promise<void>();
    before_ = slot.written.get_future();
    slot.thread = std::thread([this, &slot, before = std::move(before)]() mutable {
      try {
        const std::size_t length = format_rows(slot);
        if (before.valid()) before.wait();
        if (!failed_) file_.write(slot.text.data(), length);
      } catch (...) {
        failed_ = true;
        slot.error = std::current_exception();
      }
      slot.written.set_value();
    });
    filling_ = (filling_ + 1) % slots_.size();
    Slot& next = slots_[filling_];
    settle(next);
    next.values.clear();
    next.episodes.clear();
    next.values.reserve(batch_rows_ * width_);
    next.episodes.reserve(batch_rows_);
  }

  AtomicFile file_;
  std::size_t width_ = 0;
  std::size_t batch_rows_ = 1;
  std::vector<Slot> slots_;          // filled in turn
  std::size_t filling_ = 0;          // the slot that takes rows now
  std::future<void> before_;         // set once the last batch handed over is written
  std::atomic<bool> failed_{false};  // a batch failed or the writer is dropped: write no more
  std::exception_ptr error_;         // the first error of a batch, once it is known
};

}  // namespace

std::unique_ptr<HistoryReader> open_csv_history(const std::filesystem::path& path) {
  return std::make_unique<CsvHistoryReader>(path);
}

std::unique_ptr<HistoryWriter> create_csv_writer(const std::filesystem::path& path,
                                                 const HistoryHeader& header) {
  return std::make_unique<CsvHistoryWriter>(path, header);
}

}  // namespace critter::detail
