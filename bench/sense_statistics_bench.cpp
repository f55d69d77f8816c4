// Pass 1 (SenseStatistics) throughput, and the machine's peak for the kernel it is built on.
//   BM_AbsDifferencePeak  sum |a - b| over two arrays that stay in L1: the ceiling for pair sums
//   BM_Pass1Critter       10^6 critter-world steps (21 senses, 210 pairs)
//   BM_Pass1Wide          1024 senses x 10^5 steps (523 776 pairs), all cores
// items_per_second counts pair-steps: one |h(t,i) - h(t,j)| accumulated.
#include <benchmark/benchmark.h>

#include <cmath>
#include <thread>

#include "critter/critter_world.hpp"
#include "critter/rng.hpp"
#include "critter/sense_statistics.hpp"

namespace {

// The same loop shape and instruction-set clones as the pass 1 kernel.
__attribute__((target_clones("avx512f", "avx2", "default"), noinline)) double abs_difference_sum(
    const double* a, const double* b, std::size_t steps) {
  double lane[8] = {};
  for (std::size_t t = 0; t + 8 <= steps; t += 8) {
    for (std::size_t k = 0; k < 8; ++k) lane[k] += std::abs(a[t + k] - b[t + k]);
  }
  double sum = 0.0;
  for (double v : lane) sum += v;
  return sum;
}

void BM_AbsDifferencePeak(benchmark::State& state) {
  // 512 steps per pair, as in a pass 1 block; 2 x 4 KiB stays in L1.
  std::vector<double> a(512), b(512);
  critter::Rng rng(1);
  for (std::size_t k = 0; k < a.size(); ++k) a[k] = rng.uniform(-1, 1), b[k] = rng.uniform(-1, 1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(abs_difference_sum(a.data(), b.data(), a.size()));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(a.size()));
}
BENCHMARK(BM_AbsDifferencePeak);

// A chunk of steps from the critter world.
critter::HistoryChunk critter_chunk(std::size_t steps) {
  critter::CritterWorld world;
  world.reset(1);
  critter::Rng rng(1, 2);
  critter::HistoryChunk chunk;
  chunk.steps = steps;
  chunk.sense_count = critter::CritterWorld::kSenses;
  chunk.senses.resize(steps * chunk.sense_count);
  double action[2];
  for (std::size_t t = 0; t < steps; ++t) {
    world.sense(std::span(chunk.senses).subspan(t * chunk.sense_count, chunk.sense_count));
    action[0] = rng.uniform(-1, 1);
    action[1] = rng.uniform(-1, 1);
    world.act(action);
  }
  return chunk;
}

void BM_Pass1Critter(benchmark::State& state) {
  constexpr std::size_t kSteps = 1'000'000;
  static const critter::HistoryChunk chunk = critter_chunk(kSteps);
  for (auto _ : state) {
    critter::SenseStatistics statistics(chunk.sense_count);
    statistics.add(chunk);
    benchmark::DoNotOptimize(statistics.pair_sums());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kSteps * 21 * 20 / 2));
  state.counters["steps_per_second"] = benchmark::Counter(
      static_cast<double>(state.iterations() * kSteps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Pass1Critter)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_Pass1Wide(benchmark::State& state) {
  constexpr std::size_t kSenses = 1024, kSteps = 100'000, kChunk = 4000;
  // One chunk of random smooth-ish values, fed 25 times.
  critter::HistoryChunk chunk;
  chunk.steps = kChunk;
  chunk.sense_count = kSenses;
  critter::Rng rng(2);
  for (std::size_t t = 0; t < kChunk; ++t) {
    for (std::size_t c = 0; c < kSenses; ++c) chunk.senses.push_back(rng.uniform(-1, 1));
  }
  critter::SenseStatisticsOptions options;
  options.threads = static_cast<std::size_t>(state.range(0));
  for (auto _ : state) {
    critter::SenseStatistics statistics(kSenses, options);
    for (std::size_t done = 0; done < kSteps; done += kChunk) statistics.add(chunk);
    benchmark::DoNotOptimize(statistics.pair_sums());
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(kSenses * (kSenses - 1) / 2 * kSteps));
}
BENCHMARK(BM_Pass1Wide)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
