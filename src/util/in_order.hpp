// Work on a few threads while the next item is read, its results taken in order (internal): how
// a pass over a history keeps every core busy with segments of its own, and the CSV reader with
// blocks of its own.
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

// Every step on the calling thread, one item after the other.
template <class Slot, class Fill, class Work, class Done>
void alone(Fill& fill, Work& work, Done& done) {
  Slot slot;
  while (fill(slot)) {
    work(slot);
    done(slot);
  }
}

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
  if (threads <= 1) return alone<Slot>(fill, work, done);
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

// Storage handed from thread to thread: an item's input, given back once it is worked on, for
// the next item to fill. Items waiting to be done in order then keep only their results, and the
// inputs in use are those of the items being filled or worked on: one a thread at most with
// in_order_on_workers, and one more for in_order's caller.
template <class T>
class Recycled {
 public:
  // Storage given back before (empty when there is none).
  T take() {
    const std::lock_guard lock(mutex_);
    if (free_.empty()) return T{};
    T t = std::move(free_.back());
    free_.pop_back();
    return t;
  }
  void give(T&& t) {
    const std::lock_guard lock(mutex_);
    free_.push_back(std::move(t));
  }

 private:
  std::mutex mutex_;
  std::vector<T> free_;
};

// The same three steps with no thread of their own for fill and done: each of `threads` threads
// (the caller one of them) fills the next item, works on it, and then does whichever items are
// worked on and next in order, so a reader that hands out items no faster than they are worked
// on keeps no thread waiting for it. fill and done calls never overlap, and each runs in item
// order, but on any of the threads; up to 2 threads slots are in use (a slot may keep its
// storage). With threads <= 1 every step runs on the calling thread, one item after the other.
//
// Errors are those of a run on one thread, as in_order's: the first in item order is thrown
// (fill's of item k comes after work's and done's of the items before k). No item is filled once
// an error is met; the items being worked on are finished (and done, when they come before the
// error). No work runs once in_order_on_workers has returned.
template <class Slot, class Fill, class Work, class Done>
void in_order_on_workers(std::size_t threads, Fill&& fill, Work&& work, Done&& done) {
  if (threads <= 1) return alone<Slot>(fill, work, done);
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::vector<Slot> slots(2 * threads);
  std::vector<Slot*> free_slots;
  for (auto it = slots.rbegin(); it != slots.rend(); ++it) free_slots.push_back(&*it);
  // The items filled and not yet done, oldest first (item `first` at the front), and whether
  // each is worked on.
  std::deque<std::pair<Slot*, bool>> pending;
  std::size_t first = 0;
  bool ended = false;      // no item is to be filled: fill found none, or an error was met
  bool finishing = false;  // some thread is doing the items in order
  std::size_t error_at = kNone;
  std::exception_ptr error;
  std::mutex state;               // all the above
  std::condition_variable freed;  // a slot came free, or the items ended
  std::mutex serial;              // held by fill and done, and taken before `state`
  const auto fail = [&](std::size_t item, std::exception_ptr e) {  // with `state` held
    if (item < error_at) {
      error_at = item;
      error = std::move(e);
    }
    ended = true;
    freed.notify_all();
  };
  // Does the items worked on and next in order, until the next is not (or an error comes first).
  const auto finish = [&] {
    const std::lock_guard in_turn(serial);
    std::unique_lock lock(state);
    while (!pending.empty() && pending.front().second && first < error_at) {
      Slot* slot = pending.front().first;
      const std::size_t item = first;
      lock.unlock();
      std::exception_ptr failed;
      try {
        done(*slot);
      } catch (...) {
        failed = std::current_exception();
      }
      lock.lock();
      pending.pop_front();
      ++first;
      free_slots.push_back(slot);
      freed.notify_all();
      if (failed) fail(item, failed);
    }
    finishing = false;
  };
  const auto serve = [&] {
    for (;;) {
      Slot* slot = nullptr;
      {
        std::unique_lock lock(state);
        freed.wait(lock, [&] { return ended || !free_slots.empty(); });
        if (ended) return;
        slot = free_slots.back();
        free_slots.pop_back();
      }
      std::size_t item = 0;
      {
        const std::lock_guard in_turn(serial);
        {
          const std::lock_guard lock(state);
          if (ended) {
            free_slots.push_back(slot);
            freed.notify_all();
            return;
          }
          item = first + pending.size();
        }
        bool more = false;
        std::exception_ptr failed;
        try {
          more = fill(*slot);
        } catch (...) {
          failed = std::current_exception();
        }
        const std::lock_guard lock(state);
        if (failed || !more) {
          free_slots.push_back(slot);
          if (failed) {
            fail(item, failed);
          } else {
            ended = true;
            freed.notify_all();
          }
          return;
        }
        pending.emplace_back(slot, false);
      }
      std::exception_ptr failed;
      try {
        work(*slot);
      } catch (...) {
        failed = std::current_exception();
      }
      {
        const std::lock_guard lock(state);
        if (failed) {
          fail(item, failed);
          continue;  // the loop ends: `ended` is set
        }
        pending[item - first].second = true;
        if (finishing || item != first) continue;
        finishing = true;
      }
      finish();
    }
  };
  {
    std::vector<std::jthread> helpers;
    for (std::size_t k = 1; k < threads; ++k) helpers.emplace_back(serve);
    serve();
  }
  if (error) std::rethrow_exception(error);
}

}  // namespace critter::detail
