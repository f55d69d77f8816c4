// Work in order on threads (util/in_order.hpp), both ways (fill and done on the caller, or on the
// workers): items are done one after the other in the order they were filled, whatever the
// threads and however long each takes; no more than `threads` are worked on at once; and an
// error is the one a run on one thread would throw.
#include "util/in_order.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "util/rng.hpp"

namespace critter {
namespace {

struct Item {
  std::size_t index = 0;
  std::size_t result = 0;
  int pause_us = 0;
};

// Fills items 0, 1, ... count - 1, each with a pause of its own for work.
struct Numbers {
  std::size_t count;
  std::size_t next = 0;
  Rng rng{7};
  bool operator()(Item& item) {
    if (next == count) return false;
    item.index = next++;
    item.pause_us = static_cast<int>(rng.uniform(0.0, 300.0));
    return true;
  }
};

void pause(int us) {
  std::this_thread::sleep_for(std::chrono::microseconds(us));
}

// Where fill and done run: on the calling thread (in_order), or on the workers
// (in_order_on_workers).
enum class Way { caller, workers };
constexpr Way kWays[] = {Way::caller, Way::workers};

template <class Slot, class Fill, class Work, class Done>
void run(Way way, std::size_t threads, Fill&& fill, Work&& work, Done&& done) {
  if (way == Way::caller) {
    detail::in_order<Slot>(threads, fill, work, done);
  } else {
    detail::in_order_on_workers<Slot>(threads, fill, work, done);
  }
}

const char* name(Way way) {
  return way == Way::caller ? "in_order" : "in_order_on_workers";
}

TEST(InOrder, ItemsAreDoneInTheOrderTheyWereFilled) {
  for (const Way way : kWays) {
    for (std::size_t threads : {1u, 2u, 3u, 8u}) {
      std::vector<std::size_t> done;
      std::atomic<std::size_t> busy = 0, most_busy = 0;
      run<Item>(
          way, threads, Numbers{200},
          [&](Item& item) {
            const std::size_t now = ++busy;
            for (std::size_t seen = most_busy;
                 now > seen && !most_busy.compare_exchange_weak(seen, now);) {
            }
            pause(item.pause_us);
            item.result = item.index * item.index;
            --busy;
          },
          [&](Item& item) {
            EXPECT_EQ(item.result, item.index * item.index);
            done.push_back(item.index);
          });
      ASSERT_EQ(done.size(), 200u) << name(way) << threads;
      for (std::size_t k = 0; k < done.size(); ++k) EXPECT_EQ(done[k], k) << name(way) << threads;
      EXPECT_LE(most_busy.load(), std::max<std::size_t>(threads, 1)) << name(way) << threads;
    }
  }
}

// A slot keeps its storage from one item to the next: a slot that is filled again was done.
TEST(InOrder, ASlotIsFilledAgainOnlyOnceItsItemIsDone) {
  struct Slot {
    std::vector<int> data;
    bool in_use = false;
  };
  for (const Way way : kWays) {
    std::size_t filled = 0, done = 0;
    run<Slot>(
        way, 2,
        [&](Slot& slot) {
          EXPECT_FALSE(slot.in_use) << "slot filled again while its item " << filled << " is out";
          if (filled == 100) return false;
          slot.in_use = true;
          slot.data.assign(1000, static_cast<int>(filled++));
          return true;
        },
        [&](Slot& slot) {
          pause(static_cast<int>(slot.data[0] % 7) * 50);
          for (int& v : slot.data) v += 1;
        },
        [&](Slot& slot) {
          EXPECT_EQ(slot.data[999], static_cast<int>(done) + 1);
          slot.in_use = false;
          ++done;
        });
    EXPECT_EQ(done, 100u) << name(way);
  }
}

// Inputs given back once worked on (Recycled) are taken again by later fills: however many items
// wait to be done, no more inputs are made than there are threads (one more for in_order, whose
// caller fills while the threads work), each input is taken by one item at a time, and an item's
// own input reaches its work unchanged.
TEST(InOrder, RecycledInputsAreOneAThreadAtMost) {
  struct Slot {
    std::unique_ptr<std::vector<int>> input;
    std::size_t index = 0;
    std::size_t sum = 0;
  };
  for (const Way way : kWays) {
    for (std::size_t threads : {1u, 2u, 3u}) {
      detail::Recycled<std::unique_ptr<std::vector<int>>> spare;
      std::atomic<std::size_t> made = 0;
      std::size_t next = 0;
      std::vector<std::size_t> sums;
      run<Slot>(
          way, threads,
          [&](Slot& slot) {
            if (next == 300) return false;
            slot.input = spare.take();
            if (!slot.input) {
              slot.input = std::make_unique<std::vector<int>>();
              ++made;
            }
            slot.index = next++;
            slot.input->assign(100, static_cast<int>(slot.index));
            return true;
          },
          [&](Slot& slot) {
            // Early items pause longest, so that later ones wait to be done.
            pause(slot.index % 10 == 0 ? 400 : static_cast<int>(slot.index * 37 % 50));
            slot.sum = 0;
            for (int v : *slot.input) slot.sum += static_cast<std::size_t>(v);
            spare.give(std::move(slot.input));
          },
          [&](Slot& slot) { sums.push_back(slot.sum); });
      ASSERT_EQ(sums.size(), 300u) << name(way) << threads;
      for (std::size_t k = 0; k < sums.size(); ++k) EXPECT_EQ(sums[k], 100 * k) << k;
      EXPECT_GE(made.load(), 1u);
      const std::size_t most = threads + (way == Way::caller && threads > 1 ? 1 : 0);
      EXPECT_LE(made.load(), most) << name(way) << threads;
    }
  }
}

// Throws "work k" in the work of the items in `failing`, "fill k" when filling item k, "done k"
// when doing item k, and counts the works that ended. Every work begun has ended when in_order
// returns: none ends later.
std::string first_error(Way way, std::size_t threads, std::vector<std::size_t> failing,
                        std::size_t fill_fails_at, std::atomic<std::size_t>& ended,
                        std::size_t& filled, std::size_t done_fails_at = 99) {
  std::size_t next = 0;
  filled = 0;
  try {
    run<Item>(
        way, threads,
        [&](Item& item) {
          if (next == fill_fails_at) throw std::runtime_error("fill " + std::to_string(next));
          if (next == 50) return false;
          item.index = next++;
          ++filled;
          return true;
        },
        [&](Item& item) {
          // Later items end sooner, so that their errors come first in time.
          pause(static_cast<int>(600 - 10 * item.index));
          ++ended;
          for (std::size_t k : failing) {
            if (item.index == k) throw std::runtime_error("work " + std::to_string(k));
          }
        },
        [&](Item& item) {
          if (item.index == done_fails_at) {
            throw std::runtime_error("done " + std::to_string(item.index));
          }
        });
  } catch (const std::runtime_error& e) {
    const std::size_t at_return = ended;
    pause(2000);
    EXPECT_EQ(ended.load(), at_return) << "a work ended after in_order returned";
    return e.what();
  }
  return "";
}

TEST(InOrder, TheFirstErrorInItemOrderIsThrown) {
  for (const Way way : kWays) {
    for (std::size_t threads : {1u, 2u, 4u}) {
      std::atomic<std::size_t> ended = 0;
      std::size_t filled = 0;
      EXPECT_EQ(first_error(way, threads, {5, 6}, 99, ended, filled), "work 5")
          << name(way) << threads;
      EXPECT_LE(ended.load(), filled) << name(way) << threads;
      // A fill that fails comes after the works of the items before it.
      ended = 0;
      EXPECT_EQ(first_error(way, threads, {6}, 7, ended, filled), "work 6") << name(way) << threads;
      EXPECT_LE(ended.load(), filled) << name(way) << threads;
      ended = 0;
      // Every item filled before a failing fill is worked on: its error could come first.
      EXPECT_EQ(first_error(way, threads, {8}, 7, ended, filled), "fill 7") << name(way) << threads;
      EXPECT_EQ(ended.load(), filled) << name(way) << threads;
      EXPECT_EQ(filled, 7u) << name(way) << threads;
      ended = 0;
      // A done that fails comes after the work of its item, and before the works after it.
      EXPECT_EQ(first_error(way, threads, {6}, 99, ended, filled, 4), "done 4")
          << name(way) << threads;
      ended = 0;
      EXPECT_EQ(first_error(way, threads, {4}, 99, ended, filled, 4), "work 4")
          << name(way) << threads;
      ended = 0;
      EXPECT_EQ(first_error(way, threads, {}, 99, ended, filled), "") << name(way) << threads;
      EXPECT_EQ(filled, 50u) << name(way) << threads;
    }
  }
}

// An item's done comes before the works of the items after it, even when their errors come
// first in time: the first item's work is slow and its done fails, the second's work fails at once.
TEST(InOrder, AFailingDoneComesBeforeTheErrorsOfLaterItems) {
  for (const Way way : kWays) {
    for (std::size_t threads : {2u, 4u}) {
      std::size_t next = 0;
      std::string error;
      try {
        run<Item>(
            way, threads,
            [&](Item& item) {
              item.index = next++;
              return item.index < 4;
            },
            [](Item& item) {
              if (item.index == 0) pause(20000);
              if (item.index == 1) throw std::runtime_error("work 1");
            },
            [](Item& item) {
              if (item.index == 0) throw std::runtime_error("done 0");
            });
      } catch (const std::runtime_error& e) {
        error = e.what();
      }
      EXPECT_EQ(error, "done 0") << name(way) << threads;
    }
  }
}

// On the workers, fill and done run on any thread, but never two at once, and fill in order.
TEST(InOrder, OnTheWorkersFillAndDoneNeverOverlap) {
  for (std::size_t threads : {2u, 3u, 8u}) {
    std::atomic<int> inside = 0;
    std::atomic<bool> overlapped = false;
    std::vector<std::thread::id> fillers;
    const auto enter = [&] {
      if (inside.fetch_add(1) != 0) overlapped = true;
    };
    const auto leave = [&] { inside.fetch_sub(1); };
    std::size_t next = 0, done = 0;
    detail::in_order_on_workers<Item>(
        threads,
        [&](Item& item) {
          enter();
          pause(20);
          fillers.push_back(std::this_thread::get_id());
          const bool more = next < 300;
          item.index = next++;
          leave();
          return more;
        },
        [&](Item& item) { pause(static_cast<int>(item.index % 5) * 40); },
        [&](Item& item) {
          enter();
          EXPECT_EQ(item.index, done) << threads;
          ++done;
          pause(10);
          leave();
        });
    EXPECT_FALSE(overlapped.load()) << threads;
    EXPECT_EQ(done, 300u) << threads;
    // Items were filled on more than one thread: the workers read for themselves.
    std::sort(fillers.begin(), fillers.end());
    EXPECT_GT(std::unique(fillers.begin(), fillers.end()) - fillers.begin(), 1) << threads;
  }
}

}  // namespace
}  // namespace critter
