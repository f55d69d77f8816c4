// Steps of the critter world per second (sense + act with a random action), one core.
#include <benchmark/benchmark.h>

#include "critter/critter_world.hpp"
#include "util/rng.hpp"

namespace {

void BM_CritterWorldStep(benchmark::State& state) {
  critter::CritterWorld world;
  world.reset(1);
  critter::Rng rng(1, 2);
  double senses[critter::CritterWorld::kSenses];
  double action[2];
  for (auto _ : state) {
    world.sense(senses);
    benchmark::DoNotOptimize(senses);
    action[0] = rng.uniform(-1.0, 1.0);
    action[1] = rng.uniform(-1.0, 1.0);
    world.act(action);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CritterWorldStep);

void BM_CritterWorldSense(benchmark::State& state) {
  critter::CritterWorld world;
  world.reset(1);
  double senses[critter::CritterWorld::kSenses];
  for (auto _ : state) {
    world.sense(senses);
    benchmark::DoNotOptimize(senses);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CritterWorldSense);

}  // namespace
