// Work on a few threads while the caller reads what comes next, its results taken in order
// (internal): how a pass over a history keeps every core busy with segments of its own.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <future>
#include <mutex>
#include <thread>
#include <vector>

namespace critter::detail {

// Threads that run the jobs given to them, oldest first. The destructor runs the jobs still
// queued and joins the threads.
class Workers {
 public:
  explicit Workers(std::size_t threads) {
    for (std::size_t k = 0; k < threads; ++k) threads_.emplace_back([this] { serve(); });
  }
  Workers(const Workers&) = delete;
  Workers& operator=(const Workers&) = delete;
  ~Workers() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    ready_.notify_all();
    for (auto& t : threads_) t.join();
  }

  // Queues job; the future ends with it, and get() throws what it threw.
  std::future<void> run(std::function<void()> job) {
    std::packaged_task<void()> task(std::move(job));
    auto done = task.get_future();
    {
      std::lock_guard lock(mutex_);
      queue_.push_back(std::move(task));
    }
    ready_.notify_one();
    return done;
  }

 private:
  void serve() {
    for (;;) {
      std::packaged_task<void()> task;
      {
        std::unique_lock lock(mutex_);
        ready_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
        if (queue_.empty()) return;
        task = std::move(queue_.front());
        queue_.pop_front();
      }
      task();
    }
  }

  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<std::packaged_task<void()>> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

// Runs a sequence of items through three steps: fill(slot) on the calling thread puts the next
// item into a slot and returns whether there was one; work(slot) runs on one of `threads`
// workers; done(slot) runs on the calling thread, item after item in the order they were filled.
// While up to `threads` items are worked on, the caller fills the next, in a slot of its own
// (threads + 1 slots, each reused once its item is done, so a slot may keep its storage). With
// threads <= 1 every step runs on the calling thread, one item after the other.
//
// Errors are those of a run on one thread: the first in item order is thrown (fill's of item k
// comes after work's of the items before k). When fill throws, every item filled before is still
// worked on (not done), since its error would come first; when work or done throws, the items
// being worked on are waited for. No work runs once in_order has returned.
template <class Slot, class Fill, class Work, class Done>
void in_order(std::size_t threads, Fill&& fill, Work&& work, Done&& done) {
  if (threads <= 1) {
    Slot slot;
    while (fill(slot)) {
      work(slot);
      done(slot);
    }
    return;
  }
  std::vector<Slot> slots(threads + 1);
  // The items being worked on, oldest first: the future of each and its slot.
  std::deque<std::pair<std::future<void>, Slot*>> running;
  const auto finish_oldest = [&] {
    auto [ended, slot] = std::move(running.front());
    running.pop_front();
    ended.get();
    done(*slot);
  };
  Workers workers(threads);
  bool filling = false;  // whether an error comes from fill (else from an item being finished)
  try {
    for (std::size_t k = 0;; ++k) {
      Slot& slot = slots[k % slots.size()];
      filling = true;
      if (!fill(slot)) break;
      filling = false;
      if (running.size() == threads) finish_oldest();
      running.emplace_back(workers.run([&work, &slot] { work(slot); }), &slot);
    }
    filling = false;
    while (!running.empty()) finish_oldest();
  } catch (...) {
    // Every item still being worked on uses a slot: wait for them all. They were filled after
    // an item that failed to finish, but before a fill that failed: then the earliest of their
    // errors comes first.
    std::exception_ptr first_error;
    for (auto& item : running) {
      try {
        item.first.get();
      } catch (...) {
        if (!first_error) first_error = std::current_exception();
      }
    }
    if (filling && first_error) std::rethrow_exception(first_error);
    throw;
  }
}

}  // namespace critter::detail
