// Running one piece of work per thread (internal).
#pragma once

#include <algorithm>
#include <cstddef>
#include <thread>
#include <vector>

namespace critter::detail {

// A requested thread count, 0 meaning every core (at least 1).
inline std::size_t thread_count(std::size_t requested) {
  if (requested > 0) return requested;
  return std::max(1u, std::thread::hardware_concurrency());
}

// How many parts to share `items` out among on `threads` threads: as many as the threads, but
// each part at least 64 items (fewer items make one part).
inline std::size_t parts_for(std::size_t threads, std::size_t items) {
  return std::clamp<std::size_t>(threads, 1, std::max<std::size_t>(items / 64, 1));
}

// Runs work(k) for every k < count, each on a thread of its own (k = 0 on the calling thread),
// and returns when all are done. work must not throw.
template <typename Work>
void run_on_threads(std::size_t count, const Work& work) {
  std::vector<std::thread> workers;
  for (std::size_t k = 1; k < count; ++k) workers.emplace_back([&work, k] { work(k); });
  if (count > 0) work(std::size_t{0});
  for (auto& worker : workers) worker.join();
}

}  // namespace critter::detail
