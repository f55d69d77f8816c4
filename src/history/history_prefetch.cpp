// A reader that reads ahead on a thread of its own: while the caller works on one chunk, the
// next is read (and, for a CSV, parsed).
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "critter/history.hpp"
#include "history/history_internal.hpp"

namespace critter {
namespace {

class PrefetchReader final : public HistoryReader {
 public:
  PrefetchReader(std::unique_ptr<HistoryReader> inner, std::size_t chunk_steps)
      : HistoryReader(inner->path()), inner_(std::move(inner)), chunk_steps_(chunk_steps) {
    header_ = inner_->header();
    worker_ = std::thread([this] { run(); });
  }
  ~PrefetchReader() override {
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    worker_.join();
  }
  PrefetchReader(const PrefetchReader&) = delete;
  PrefetchReader& operator=(const PrefetchReader&) = delete;

  bool read(HistoryChunk& chunk, std::size_t max_steps) override {
    if (offset_ == current_.steps) {
      if (ended_ || !next(current_)) {
        chunk =
            HistoryChunk{steps_read_, 0, header_.sense_count(), header_.action_count(), {}, {}, {}};
        return false;
      }
      offset_ = 0;
    }
    const std::size_t rows = detail::hand_out_rows(current_, offset_, max_steps, chunk);
    steps_read_ += rows;
    return true;
  }

 private:
  struct Item {
    HistoryChunk chunk;
    bool more = false;
    std::exception_ptr error;
  };

  // The worker: reads chunks until the end, an error or the reader's destruction, keeping at
  // most two ready.
  void run() {
    for (;;) {
      Item item;
      {
        // The storage of a chunk handed out before, so that a chunk is neither allocated nor
        // zeroed afresh.
        const std::lock_guard lock(mutex_);
        if (!spare_.empty()) {
          item.chunk = std::move(spare_.back());
          spare_.pop_back();
        }
      }
      try {
        item.more = inner_->read(item.chunk, chunk_steps_);
      } catch (...) {
        item.error = std::current_exception();
      }
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return stop_ || ready_.size() < 2; });
      if (stop_) return;
      const bool last = !item.more;
      ready_.push_back(std::move(item));
      changed_.notify_all();
      if (last) return;
    }
  }

  // The next chunk from the worker into out; false at the end. Rethrows the worker's error where
  // the steps before it end, as the inner reader would have thrown it.
  bool next(HistoryChunk& out) {
    Item item;
    {
      std::unique_lock lock(mutex_);
      changed_.wait(lock, [&] { return !ready_.empty(); });
      item = std::move(ready_.front());
      ready_.pop_front();
      if (spare_.size() < 2) spare_.push_back(std::move(out));
    }
    changed_.notify_all();
    if (item.error) {
      ended_ = true;
      std::rethrow_exception(item.error);
    }
    if (!item.more) {
      ended_ = true;
      return false;
    }
    out = std::move(item.chunk);
    return true;
  }

  std::unique_ptr<HistoryReader> inner_;
  std::size_t chunk_steps_;
  HistoryChunk current_;    // the chunk being handed out, from row offset_
  std::size_t offset_ = 0;  // rows of current_ handed out
  bool ended_ = false;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<Item> ready_;
  std::vector<HistoryChunk> spare_;  // chunks done with, for the worker to read into
  bool stop_ = false;
  std::thread worker_;  // last: started once everything above exists
};

}  // namespace

std::unique_ptr<HistoryReader> prefetch_history(std::unique_ptr<HistoryReader> reader,
                                                std::size_t chunk_steps) {
  return std::make_unique<PrefetchReader>(std::move(reader), chunk_steps);
}

}  // namespace critter
