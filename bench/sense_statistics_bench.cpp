// Pass 1 (SenseStatistics) throughput, and the machine's peak for the kernel it is built on.
//   BM_AbsDifferencePeak  sum |a - b| over two arrays that stay in L1, latency hidden: the
//                         machine's peak for a vectorized |a - b| accumulate
//   BM_AbsDifferenceOneChain  the same in one chain of 8 lanes (bound by addition latency)
//   BM_PairKernel         the pass 1 kernel alone on one block of 1024 senses x 512 steps
//   BM_Pass1Critter       10^6 critter-world steps (21 senses, 210 pairs)
//   BM_Pass1Wide          1024 senses x 10^5 steps (523 776 pairs), all cores
// items_per_second counts pair-steps: one |h(t,i) - h(t,j)| accumulated.
#include <benchmark/benchmark.h>

#include <cmath>
#include <thread>

#include "critter/critter_world.hpp"
#include "critter/sense_statistics.hpp"
#include "structure/pair_sums.hpp"
#include "util/rng.hpp"

namespace {

// sum |a - b| in `Lanes` independent lanes, with the pass 1 kernel's instruction-set clones.
// With 8 lanes one vector register carries the sum, so each addition waits for the one before;
// with 32 lanes four registers do, which hides that latency: the loop is then bound by its two
// loads and three arithmetic operations per element.
template <std::size_t Lanes>
__attribute__((always_inline)) inline double lanes_sum(const double* a, const double* b,
                                                       std::size_t steps) {
  double lane[Lanes] = {};
  for (std::size_t t = 0; t + Lanes <= steps; t += Lanes) {
    for (std::size_t k = 0; k < Lanes; ++k) lane[k] += std::abs(a[t + k] - b[t + k]);
  }
  double sum = 0.0;
  for (double v : lane) sum += v;
  return sum;
}
// A function with clones is called through its resolver, so it is not inlined into the loop of
// the benchmark (clang refuses noinline beside target_clones).
__attribute__((target_clones("avx512f", "avx2", "default"))) double one_chain_sum(
    const double* a, const double* b, std::size_t steps) {
  return lanes_sum<8>(a, b, steps);
}
__attribute__((target_clones("avx512f", "avx2", "default"))) double four_chain_sum(
    const double* a, const double* b, std::size_t steps) {
  return lanes_sum<32>(a, b, steps);
}

template <double (*Sum)(const double*, const double*, std::size_t)>
void BM_AbsDifference(benchmark::State& state) {
  // 2 x 16 KiB stays in L1, and is long enough that the final sum of the lanes costs little.
  // Aligned to cache lines, so no load straddles two.
  constexpr std::size_t kSteps = 2048;
  alignas(64) static double a[kSteps], b[kSteps];
  critter::Rng rng(1);
  for (std::size_t k = 0; k < kSteps; ++k) a[k] = rng.uniform(-1, 1), b[k] = rng.uniform(-1, 1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(Sum(a, b, kSteps));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kSteps));
}
// The machine's peak for a vectorized |a - b| accumulate.
void BM_AbsDifferencePeak(benchmark::State& state) {
  BM_AbsDifference<four_chain_sum>(state);
}
BENCHMARK(BM_AbsDifferencePeak);
// The same with one 8-lane chain: the kernel of session 2, and its peak as then measured.
void BM_AbsDifferenceOneChain(benchmark::State& state) {
  BM_AbsDifference<one_chain_sum>(state);
}
BENCHMARK(BM_AbsDifferenceOneChain);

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
  const auto threads = static_cast<std::size_t>(state.range(0));
  for (auto _ : state) {
    critter::SenseStatistics statistics(kSenses, {}, threads);
    for (std::size_t done = 0; done < kSteps; done += kChunk) statistics.add(chunk);
    benchmark::DoNotOptimize(statistics.pair_sums());
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(kSenses * (kSenses - 1) / 2 * kSteps));
}
BENCHMARK(BM_Pass1Wide)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

// The pair-sum kernel alone on one full block of senses x 512 steps (4 MiB at 1 024 senses), as
// pass 1 calls it; the arguments are the thread count and the senses (1 024: a 32 x 32 eye;
// 2 304: a 48 x 48 eye, whose 42 MB of sums no cache holds).
void BM_PairKernel(benchmark::State& state) {
  const auto kSenses = static_cast<std::size_t>(state.range(1));
  constexpr std::size_t kSteps = critter::SenseStatistics::kBlockSteps;
  std::vector<double> block(kSenses * kSteps);
  critter::Rng rng(3);
  for (double& v : block) v = rng.uniform(-1, 1);
  std::vector<double> pairs(kSenses * kSenses, 0.0);
  const auto threads = static_cast<std::size_t>(state.range(0));
  for (auto _ : state) {
    critter::detail::add_pair_sums(block.data(), kSteps, kSteps, kSenses, pairs.data(), threads);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(kSenses * (kSenses - 1) / 2 * kSteps));
}
BENCHMARK(BM_PairKernel)
    ->Args({1, 1024})
    ->Args({2, 1024})
    ->Args({1, 2304})
    ->Args({2, 2304})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
