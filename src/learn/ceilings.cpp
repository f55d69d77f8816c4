#include "learn/ceilings.hpp"

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <exception>
#include <vector>

#include "critter/history.hpp"
#include "critter/sense_statistics.hpp"
#include "learn/pass_two.hpp"
#include "learn/segments.hpp"
#include "structure/pair_sums.hpp"
#include "util/rng.hpp"

namespace critter::detail {
namespace {

using Clock = std::chrono::steady_clock;

// The best rate of three rounds of `work` (returning the amount it did), each repeated for at
// least 10 ms.
template <typename Work>
double best_rate(const Work& work) {
  double best = 0.0;
  for (int round = 0; round < 3; ++round) {
    const auto start = Clock::now();
    double done = 0.0, seconds = 0.0;
    do {
      done += work();
      seconds = std::chrono::duration<double>(Clock::now() - start).count();
    } while (seconds < 0.01);
    best = std::max(best, done / seconds);
  }
  return best;
}

// A chunk of `steps` steps of random senses in [0, 1] and actions in [-1, 1].
HistoryChunk random_chunk(std::size_t steps, std::size_t ns, std::size_t na, std::uint64_t seed) {
  HistoryChunk chunk;
  chunk.steps = steps;
  chunk.sense_count = ns;
  chunk.action_count = na;
  chunk.senses.resize(steps * ns);
  chunk.actions.resize(steps * na);
  Rng rng(seed);
  for (double& v : chunk.senses) v = rng.uniform();
  for (double& v : chunk.actions) v = 2.0 * rng.uniform() - 1.0;
  return chunk;
}

}  // namespace

double pair_kernel_speed(std::size_t ns, std::size_t threads) {
  ns = std::clamp<std::size_t>(ns, 2, 512);
  constexpr std::size_t steps = SenseStatistics::kBlockSteps;
  std::vector<double> block(ns * steps), pairs(ns * ns, 0.0);
  Rng rng(1);
  for (double& v : block) v = rng.uniform();
  // As pass 1 shares a block out: small blocks stay on one thread.
  threads = pair_sum_threads(ns, steps, threads);
  const double pair_steps = static_cast<double>(ns * (ns - 1) / 2 * steps);
  return best_rate([&] {
    add_pair_sums(block.data(), steps, steps, ns, pairs.data(), threads);
    return pair_steps;
  });
}

double statistics_speed(std::size_t ns, const SenseStatisticsOptions& options,
                        std::size_t threads) {
  if (ns == 0) return 0.0;
  const bool side_by_side = segments_side_by_side(ns, threads);
  SenseStatistics statistics(ns, options, side_by_side ? 1 : threads);
  constexpr std::size_t kSteps = SenseStatistics::kBlockSteps;
  const HistoryChunk chunk = random_chunk(kSteps, ns, 0, 3);
  const double one = best_rate([&] {
    statistics.add(chunk);
    return static_cast<double>(kSteps);
  });
  return side_by_side ? one * static_cast<double>(threads) : one;
}

double memory_copy_speed() {
  constexpr std::size_t bytes = std::size_t{64} << 20;
  std::vector<char> from(bytes, 1), to(bytes, 0);
  return best_rate([&] {
    std::memcpy(to.data(), from.data(), bytes);
    from[to[bytes / 2] & 1] ^= 1;  // keeps the copies from being merged or dropped
    return static_cast<double>(bytes);
  });
}

double history_reading_speed(std::span<const std::filesystem::path> paths, std::size_t steps,
                             std::size_t threads) {
  try {
    HistoryChunk chunk;
    const double one = best_rate([&] {
      const auto reader = open_histories(paths);
      std::size_t read = 0;
      while (read < steps && reader->read(chunk, std::min<std::size_t>(4096, steps - read))) {
        read += chunk.steps;
      }
      return static_cast<double>(read);
    });
    return one * static_cast<double>(std::max<std::size_t>(threads, 1));
  } catch (const std::exception&) {
    return 0.0;
  }
}

double motion_field_speed(const Model& model, std::size_t threads) {
  const std::size_t ns = model.header.sense_count(), na = model.header.action_count();
  if (na == 0 || model.sensoria.empty()) return 0.0;
  const std::vector<MotionDetectors> detectors = pass_two_detectors(model);
  AmvfParts accumulators = pass_two_parts(model, detectors);
  constexpr std::size_t kSteps = 512;
  const HistoryChunk chunk = random_chunk(kSteps, ns, na, 2);
  const double one = best_rate([&] {
    for (auto& a : accumulators.parts) a.add(chunk);
    return static_cast<double>(kSteps);
  });
  return one * static_cast<double>(std::max<std::size_t>(threads, 1));
}

}  // namespace critter::detail
