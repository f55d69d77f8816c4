// Pass 2 (motion detectors + amvf accumulation, accumulate_amvf as learn runs it; the argument
// is the thread count) and the action-space SVD.
//   BM_Pass2Critter    10^6 critter-world steps, 16 sonars on a ring, 121 boxes
//   BM_Pass2Wide       a 32 x 32 sensorium (1024 units) x 10^5 steps, 3 action components
//                      (1331 boxes)
//   BM_ActionSpaceWide the SVD and primitives of that 1331 x 2048 amvf table
#include <benchmark/benchmark.h>

#include <cmath>

#include <algorithm>
#include <functional>

#include "critter/action_space.hpp"
#include "critter/amvf.hpp"
#include "critter/critter_world.hpp"
#include "testing/synthetic.hpp"
#include "util/rng.hpp"

namespace {

critter::Formation layout(const std::vector<critter::Point>& points, std::size_t first_sense) {
  critter::Formation f;
  double largest = 0;
  for (const auto& p : points) {
    for (const auto& q : points) largest = std::max(largest, std::hypot(p[0] - q[0], p[1] - q[1]));
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    f.sensors.push_back(first_sense + i);
    f.positions.push_back({points[i][0] / largest, points[i][1] / largest});
  }
  return f;
}

// A reader over `steps` steps that hands out the rows of one chunk again and again.
std::function<bool(critter::HistoryChunk&, std::size_t)> repeat(const critter::HistoryChunk& source,
                                                                std::size_t steps) {
  return [&source, steps, next = std::size_t{0}](critter::HistoryChunk& chunk,
                                                 std::size_t max_steps) mutable {
    if (next >= steps) return false;
    const std::size_t row = next % source.steps;
    const std::size_t rows = std::min({max_steps, steps - next, source.steps - row});
    chunk.first = next;
    chunk.steps = rows;
    chunk.sense_count = source.sense_count;
    chunk.action_count = source.action_count;
    const auto ns = static_cast<long>(source.sense_count),
               na = static_cast<long>(source.action_count);
    const auto first = static_cast<long>(row), last = static_cast<long>(row + rows);
    chunk.senses.assign(source.senses.begin() + first * ns, source.senses.begin() + last * ns);
    chunk.actions.assign(source.actions.begin() + first * na, source.actions.begin() + last * na);
    next += rows;
    return true;
  };
}

void BM_Pass2Critter(benchmark::State& state) {
  constexpr std::size_t kSteps = 1'000'000;
  // The critter world's history in one chunk; the sonars are senses 1..16.
  static const critter::HistoryChunk chunk = [] {
    critter::CritterWorld world;
    world.reset(1);
    critter::Rng rng(1, 2);
    critter::HistoryChunk c;
    c.steps = kSteps;
    c.sense_count = 21;
    c.action_count = 2;
    c.senses.resize(kSteps * 21);
    c.actions.resize(kSteps * 2);
    for (std::size_t t = 0; t < kSteps; ++t) {
      world.sense(std::span(c.senses).subspan(t * 21, 21));
      c.actions[2 * t] = rng.uniform(-1, 1);
      c.actions[2 * t + 1] = rng.uniform(-1, 1);
      world.act(std::span(c.actions).subspan(2 * t, 2));
    }
    return c;
  }();
  // The sonars' ring, numbered clockwise like the critter's.
  auto ring = critter::ring_positions(16);
  for (auto& p : ring) p[1] = -p[1];
  const std::vector<critter::MotionDetectors> detectors = {
      critter::MotionDetectors(layout(ring, 1))};
  const auto threads = static_cast<std::size_t>(state.range(0));
  for (auto _ : state) {
    const auto amvf =
        critter::accumulate_amvf(detectors, 21, 2, {}, repeat(chunk, kSteps), threads);
    benchmark::DoNotOptimize(amvf.front().transitions());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kSteps));
}
BENCHMARK(BM_Pass2Critter)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3)
    ->UseRealTime();

// A 1024-unit sensorium with 3 action components: random senses, the accumulator filled.
struct Wide {
  critter::MotionDetectors detectors{layout(critter::grid_positions(32, 32), 0)};
  critter::HistoryChunk chunk;
  Wide() {
    constexpr std::size_t kChunk = 4000;
    chunk.steps = kChunk;
    chunk.sense_count = 1024;
    chunk.action_count = 3;
    critter::Rng rng(3);
    for (std::size_t k = 0; k < kChunk * 1024; ++k) chunk.senses.push_back(rng.uniform(-1, 1));
    for (std::size_t k = 0; k < kChunk * 3; ++k) chunk.actions.push_back(rng.uniform(-1, 1));
  }
};

void BM_Pass2Wide(benchmark::State& state) {
  static const Wide wide;
  constexpr std::size_t kSteps = 100'000;
  const auto threads = static_cast<std::size_t>(state.range(0));
  const std::vector<critter::MotionDetectors> detectors = {wide.detectors};
  for (auto _ : state) {
    const auto amvf =
        critter::accumulate_amvf(detectors, 1024, 3, {}, repeat(wide.chunk, kSteps), threads);
    benchmark::DoNotOptimize(amvf.front().transitions());
    state.counters["boxes"] = static_cast<double>(amvf.front().sums().size());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(kSteps));
}
BENCHMARK(BM_Pass2Wide)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void BM_ActionSpaceWide(benchmark::State& state) {
  static const Wide wide;
  critter::AmvfAccumulator amvf(wide.detectors, 3);
  for (std::size_t done = 0; done < 100'000; done += wide.chunk.steps) amvf.add(wide.chunk);
  for (auto _ : state) benchmark::DoNotOptimize(critter::action_space(amvf).dof);
}
BENCHMARK(BM_ActionSpaceWide)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
