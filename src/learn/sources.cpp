#include "learn/sources.hpp"

#include <fcntl.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <system_error>
#include <thread>
#include <vector>

#include "critter/error.hpp"
#include "history/history_internal.hpp"

namespace critter::detail {
namespace {

class MemorySource final : public HistorySource {
 public:
  explicit MemorySource(const HistoryView& history) : history_(history) {}
  std::unique_ptr<HistoryReader> open() override { return open_history(history_); }

 private:
  HistoryView history_;
};

// A history parsed once and kept in a binary file, so that later passes need not parse text
// again: each chunk as it came, its senses (steps x senses doubles), then its actions, then its
// episode labels (8 bytes each, when the history has them), so that a chunk is written and read
// back as its arrays are, without rearranging. The file is anonymous, in the temporary
// directory: nothing is left of it when the process ends, however it ends.
class Spill {
 public:
  // A chunk's place in the file.
  struct Block {
    std::size_t steps;
    std::uint64_t offset;  // in bytes
  };

  // An unusable spill (no writable temporary directory) leaves ok() false.
  Spill() {
    std::error_code error;
    const auto folder = std::filesystem::temp_directory_path(error);
    if (error) return;
    fd_ = ::open(folder.c_str(), O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
    if (fd_ < 0) {
      // A filesystem without anonymous files: a named one, unlinked at once.
      std::string name = (folder / "critter-spill-XXXXXX").string();
      fd_ = ::mkostemp(name.data(), O_CLOEXEC);
      if (fd_ < 0) return;
      ::unlink(name.c_str());
    }
  }
  ~Spill() {
    if (fd_ < 0) return;
    // The file's last close frees its pages, some 10 ms for 10^6 critter steps: done on a thread
    // of its own, while the caller goes on (writes the model).
    try {
      std::thread([fd = fd_] { ::close(fd); }).detach();
    } catch (const std::system_error&) {
      ::close(fd_);
    }
  }
  Spill(const Spill&) = delete;
  Spill& operator=(const Spill&) = delete;

  bool ok() const { return fd_ >= 0 && !failed_; }
  // The chunk's arrays are written as they are, with no buffer between (a copy of every byte).
  void write(const HistoryChunk& chunk) {
    if (!ok() || chunk.steps == 0) return;
    const std::size_t ns = chunk.sense_count, na = chunk.action_count;
    const std::size_t labels = chunk.episodes.empty() ? 0 : chunk.steps;
    // The labels' bits, exactly: the ranks of a distributed run each spill their own steps, and
    // their labels must stay those of the whole history.
    std::array<::iovec, 3> parts = {
        ::iovec{const_cast<double*>(chunk.senses.data()), chunk.steps * ns * sizeof(double)},
        ::iovec{const_cast<double*>(chunk.actions.data()), chunk.steps * na * sizeof(double)},
        ::iovec{const_cast<std::int64_t*>(chunk.episodes.data()), labels * sizeof(std::int64_t)}};
    const std::size_t bytes = parts[0].iov_len + parts[1].iov_len + parts[2].iov_len;
    failed_ = !write_all(parts, bytes_);
    blocks_.push_back({chunk.steps, bytes_});
    bytes_ += bytes;
    steps_ += chunk.steps;
  }
  // Whether the whole history went in.
  bool finish() const { return ok(); }
  std::size_t steps() const { return steps_; }
  const std::vector<Block>& blocks() const { return blocks_; }
  std::uint64_t bytes() const { return bytes_; }
  int descriptor() const { return fd_; }

 private:
  // Writes the parts at byte `offset`, whatever the pieces the kernel takes at once; false on an
  // error (a full disk).
  bool write_all(std::array<::iovec, 3>& parts, std::uint64_t offset) {
    std::size_t first = 0;
    for (;;) {
      while (first < parts.size() && parts[first].iov_len == 0) ++first;
      if (first == parts.size()) return true;
      const ssize_t wrote =
          ::pwritev(fd_, parts.data() + first, static_cast<int>(parts.size() - first),
                    static_cast<off_t>(offset));
      if (wrote < 0 && errno == EINTR) continue;
      if (wrote <= 0) return false;
      offset += static_cast<std::uint64_t>(wrote);
      for (auto left = static_cast<std::size_t>(wrote); left > 0;) {
        const std::size_t part = std::min(left, parts[first].iov_len);
        parts[first].iov_base = static_cast<char*>(parts[first].iov_base) + part;
        parts[first].iov_len -= part;
        left -= part;
        if (parts[first].iov_len == 0) ++first;
      }
    }
  }

  int fd_ = -1;
  std::vector<Block> blocks_;
  std::uint64_t bytes_ = 0;
  std::size_t steps_ = 0;
  bool failed_ = false;
};

class SpillReader final : public HistoryReader {
 public:
  // Adds the bytes it reads to `bytes`.
  SpillReader(const Spill& spill, const HistoryHeader& header, const std::filesystem::path& source,
              std::uint64_t& bytes)
      : HistoryReader(source), spill_(spill), bytes_(bytes) {
    header_ = header;
  }
  // Hands out max_steps steps, fewer at the end, from as many blocks as they lie in: a pass that
  // asks for steps by the segment gets chunks of one size, which it fills without clearing
  // storage that grew again, nor copying pieces together.
  bool read(HistoryChunk& chunk, std::size_t max_steps) override {
    const std::size_t ns = header_.sense_count(), na = header_.action_count();
    const std::size_t ne = header_.episodes ? 1 : 0;
    const auto& blocks = spill_.blocks();
    const std::size_t steps = std::min(max_steps, spill_.steps() - steps_read_);
    chunk.first = steps_read_;
    chunk.steps = steps;
    chunk.sense_count = ns;
    chunk.action_count = na;
    chunk.senses.resize(steps * ns);
    chunk.actions.resize(steps * na);
    chunk.episodes.resize(steps * ne);
    if (steps == 0) return false;
    for (std::size_t done = 0; done < steps;) {
      const Spill::Block& block = blocks[block_];
      const std::size_t part = std::min(steps - done, block.steps - within_);
      const std::uint64_t actions = block.offset + block.steps * ns * sizeof(double);
      const std::uint64_t labels = actions + block.steps * na * sizeof(double);
      read_at(chunk.senses.data() + done * ns, part * ns * sizeof(double),
              block.offset + within_ * ns * sizeof(double));
      read_at(chunk.actions.data() + done * na, part * na * sizeof(double),
              actions + within_ * na * sizeof(double));
      read_at(chunk.episodes.data() + done * ne, part * ne * sizeof(std::int64_t),
              labels + within_ * ne * sizeof(std::int64_t));
      bytes_ += part * ((ns + na) * sizeof(double) + ne * sizeof(std::int64_t));
      done += part;
      within_ += part;
      if (within_ == block.steps) {
        ++block_;
        within_ = 0;
      }
    }
    steps_read_ += steps;
    return true;
  }

 private:
  void read_at(void* to, std::size_t bytes, std::uint64_t offset) const {
    auto* at = static_cast<char*>(to);
    while (bytes > 0) {
      const ssize_t got = ::pread(spill_.descriptor(), at, bytes, static_cast<off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) {
        throw std::runtime_error("the spill file of " + path_.string() + " could not be read back");
      }
      at += got;
      bytes -= static_cast<std::size_t>(got);
      offset += static_cast<std::uint64_t>(got);
    }
  }

  const Spill& spill_;
  std::uint64_t& bytes_;
  std::size_t block_ = 0;   // the block read from
  std::size_t within_ = 0;  // steps of it handed out
};

// A reader that hands out what `reader` reads and writes it to the spill; once the history is
// read to its end the spill is complete (or dropped when it could not be written).
class SpillingReader final : public HistoryReader {
 public:
  SpillingReader(std::unique_ptr<HistoryReader> reader, Spill& spill, bool& complete)
      : HistoryReader(reader->path()),
        reader_(std::move(reader)),
        spill_(spill),
        complete_(complete) {
    header_ = reader_->header();
  }
  bool read(HistoryChunk& chunk, std::size_t max_steps) override {
    if (!reader_->read(chunk, max_steps)) {
      complete_ = spill_.finish();
      return false;
    }
    spill_.write(chunk);
    steps_read_ = reader_->steps_read();
    return true;
  }

 private:
  std::unique_ptr<HistoryReader> reader_;
  Spill& spill_;
  bool& complete_;
};

// A reader that hands out what `reader` reads, adding its steps to `steps`.
class CountingReader final : public HistoryReader {
 public:
  CountingReader(std::unique_ptr<HistoryReader> reader, std::uint64_t& steps)
      : HistoryReader(reader->path()), reader_(std::move(reader)), steps_(steps) {
    header_ = reader_->header();
  }
  bool read(HistoryChunk& chunk, std::size_t max_steps) override {
    const bool more = reader_->read(chunk, max_steps);
    if (more) steps_ += chunk.steps;
    steps_read_ = reader_->steps_read();
    return more;
  }

 private:
  std::unique_ptr<HistoryReader> reader_;
  std::uint64_t& steps_;
};

// The steps [first, first + count) of a reader's history.
class RangeReader final : public HistoryReader {
 public:
  RangeReader(std::unique_ptr<HistoryReader> reader, std::size_t first, std::size_t count)
      : HistoryReader(reader->path()), reader_(std::move(reader)), skip_(first), count_(count) {
    header_ = reader_->header();
  }
  bool read(HistoryChunk& chunk, std::size_t max_steps) override {
    if (skip_ > 0) {
      if (reader_->skip(skip_) < skip_) count_ = 0;  // the history ends before the range
      skip_ = 0;
    }
    const std::size_t left = count_ - steps_read_;
    if (left == 0 || !reader_->read(chunk, std::min(max_steps, left))) {
      chunk.steps = 0;
      chunk.senses.clear();
      chunk.actions.clear();
      chunk.episodes.clear();
      return false;
    }
    chunk.first = steps_read_;
    steps_read_ += chunk.steps;
    return true;
  }

 private:
  std::unique_ptr<HistoryReader> reader_;
  std::size_t skip_;
  std::size_t count_;
};

class FileSource final : public HistorySource {
 public:
  FileSource(std::vector<std::filesystem::path> paths, bool spill, std::size_t threads,
             std::size_t first = 0, std::size_t count = std::numeric_limits<std::size_t>::max())
      : paths_(std::move(paths)),
        threads_(threads > 0 ? threads : std::thread::hardware_concurrency()),
        first_(first),
        count_(count) {
    if (paths_.empty()) throw InputError("no history given");
    any_csv_ = std::any_of(paths_.begin(), paths_.end(), [](const auto& path) {
      return history_format_of(path) == HistoryFormat::csv;
    });
    if (spill && any_csv_) spill_ = std::make_unique<Spill>();
  }

  std::uint64_t steps_from_files() const override { return steps_from_files_; }
  std::uint64_t bytes_from_spill() const override { return bytes_from_spill_; }
  std::unique_ptr<HistoryReader> open() override {
    if (complete_) {
      return std::make_unique<SpillReader>(*spill_, header_, paths_.front(), bytes_from_spill_);
    }
    auto reader = std::make_unique<CountingReader>(open_reader(), steps_from_files_);
    header_ = reader->header();
    // The first pass fills the spill; a later pass finds it complete, or parses again when the
    // spill failed or the first pass stopped early.
    if (spill_ && spill_->ok() && !started_) {
      started_ = true;
      return std::make_unique<SpillingReader>(std::move(reader), *spill_, complete_);
    }
    return reader;
  }

 private:
  // A CSV is parsed by threads_ threads; with more than one, it is parsed ahead of the pass, in
  // blocks handed out in order (kCsvParseBlockBytes). Binary files need neither. A range of the
  // steps passes over the steps before it by their line ends, without parsing them.
  std::unique_ptr<HistoryReader> open_reader() const {
    std::unique_ptr<HistoryReader> reader = open_histories(paths_);
    if (any_csv_ && threads_ > 1) reader->set_threads(threads_);
    if (first_ != 0 || count_ != std::numeric_limits<std::size_t>::max()) {
      reader = std::make_unique<RangeReader>(std::move(reader), first_, count_);
    }
    return reader;
  }

  std::vector<std::filesystem::path> paths_;
  bool any_csv_ = false;
  std::size_t threads_;
  std::unique_ptr<Spill> spill_;
  std::size_t first_, count_;
  HistoryHeader header_;
  bool started_ = false;
  bool complete_ = false;
  std::uint64_t steps_from_files_ = 0, bytes_from_spill_ = 0;
};

}  // namespace

std::unique_ptr<HistorySource> memory_source(const HistoryView& history) {
  return std::make_unique<MemorySource>(history);
}

std::unique_ptr<HistorySource> file_source(std::vector<std::filesystem::path> paths, bool spill,
                                           std::size_t threads) {
  return std::make_unique<FileSource>(std::move(paths), spill, threads);
}

std::unique_ptr<HistorySource> file_source_range(std::vector<std::filesystem::path> paths,
                                                 bool spill, std::size_t threads, std::size_t first,
                                                 std::size_t count) {
  return std::make_unique<FileSource>(std::move(paths), spill, threads, first, count);
}

namespace {

// The non-empty lines of a text file, but the first (the header): a CSV history's rows.
std::size_t csv_rows(const std::filesystem::path& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), std::fclose);
  if (file == nullptr) return 0;  // reading it will say why
  std::vector<char> block(1 << 20);
  std::size_t lines = 0;
  bool in_line = false;
  for (std::size_t n; (n = std::fread(block.data(), 1, block.size(), file.get())) > 0;) {
    for (std::size_t k = 0; k < n; ++k) {
      if (block[k] == '\n') {
        lines += in_line ? 1 : 0;
        in_line = false;
      } else if (block[k] != '\r') {
        in_line = true;
      }
    }
  }
  lines += in_line ? 1 : 0;
  return lines > 0 ? lines - 1 : 0;
}

}  // namespace

std::size_t estimate_steps(std::span<const std::filesystem::path> paths) {
  std::size_t steps = 0;
  for (const auto& path : paths) {
    if (history_format_of(path) == HistoryFormat::csv) {
      steps += csv_rows(path);
    } else {
      steps += npy_history_steps(path.extension() == ".npy" ? path.parent_path() : path);
    }
  }
  return steps;
}

}  // namespace critter::detail
