// Running one piece of work per thread (internal).
#pragma once

#include <cstddef>
#include <thread>
#include <vector>

namespace critter::detail {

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
