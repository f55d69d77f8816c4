// Times every stage of the learner on a simulated history held in memory, so that file reading
// does not blur the figures, and prints one table row per stage (markdown).
//   critter_stages WORLD STEPS [retina] [threads]
// WORLD is critter, tank or eye; retina is the eye's side (default 8); threads drives pass 1
// and the formation (default 0: all cores).
#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <string>

#include "critter/action_space.hpp"
#include "critter/amvf.hpp"
#include "critter/critter_world.hpp"
#include "critter/eye_world.hpp"
#include "critter/formation.hpp"
#include "critter/grouping.hpp"
#include "critter/learn.hpp"
#include "critter/metric.hpp"
#include "critter/motion.hpp"
#include "critter/sense_statistics.hpp"
#include "critter/worlds.hpp"
#include "util/rng.hpp"

namespace {

using namespace critter;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void row(const std::string& stage, double seconds, const std::string& detail) {
  fmt::print("| {} | {:.3f} | {} |\n", stage, seconds, detail);
}

// The next chunk of an in-memory history from step next on, as a reader would hand it out;
// false at the end.
bool read_chunk(const History& h, std::size_t& next, HistoryChunk& chunk,
                std::size_t max_steps = kDefaultChunkSteps) {
  if (next >= h.steps) return false;
  chunk.sense_count = h.header.sense_count();
  chunk.action_count = h.header.action_count();
  chunk.first = next;
  chunk.steps = std::min(max_steps, h.steps - next);
  const auto ns = static_cast<long>(chunk.sense_count), na = static_cast<long>(chunk.action_count);
  const auto first = static_cast<long>(next), last = static_cast<long>(next + chunk.steps);
  chunk.senses.assign(h.senses.begin() + first * ns, h.senses.begin() + last * ns);
  chunk.actions.assign(h.actions.begin() + first * na, h.actions.begin() + last * na);
  next += chunk.steps;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    fmt::print(stderr, "usage: critter_stages WORLD STEPS [retina] [threads]\n");
    return 2;
  }
  const std::string name = argv[1];
  const std::size_t steps = std::strtoull(argv[2], nullptr, 10);
  LearnOptions options;
  options.threads = argc > 4 ? std::strtoull(argv[4], nullptr, 10) : 0;
  std::unique_ptr<World> world;
  if (name == "eye") {
    EyeWorldOptions o;
    o.retina = argc > 3 ? std::strtoull(argv[3], nullptr, 10) : 8;
    world = std::make_unique<EyeWorld>(o);
  } else {
    world = make_world(name);
  }
  fmt::print("{} world, {} senses, {} action components, {} steps\n\n", name, world->sense_count(),
             world->action_count(), steps);
  fmt::print("| stage | seconds | detail |\n|---|---|---|\n");

  // Simulate: the random wander of simulate(), into memory.
  History h;
  h.header = world->header();
  h.steps = steps;
  const std::size_t ns = world->sense_count(), na = world->action_count();
  h.senses.resize(steps * ns);
  h.actions.resize(steps * na);
  auto start = Clock::now();
  world->reset(1);
  Rng actions(1, 2);
  for (std::size_t t = 0; t < steps; ++t) {
    world->sense(std::span(h.senses.data() + t * ns, ns));
    double* a = h.actions.data() + t * na;
    for (std::size_t k = 0; k < na; ++k) a[k] = actions.uniform(-1.0, 1.0);
    world->act(std::span<const double>(a, na));
  }
  double s = seconds_since(start);
  row("simulate", s, fmt::format("{:.2f} M steps/s", static_cast<double>(steps) / s / 1e6));

  // Pass 1: pair sums and histograms.
  start = Clock::now();
  SenseStatistics statistics(ns, options.statistics, options.threads);
  HistoryChunk chunk;
  for (std::size_t next = 0; read_chunk(h, next, chunk);) statistics.add(chunk);
  s = seconds_since(start);
  const double pairs = static_cast<double>(ns) * static_cast<double>(ns - 1) / 2.0;
  row("pass 1 (pair sums, histograms)", s,
      fmt::format("{:.2f} G pair-steps/s, threads {}", pairs * static_cast<double>(steps) / s / 1e9,
                  options.threads));

  // Metrics and groups.
  start = Clock::now();
  const SensorDistances distances = sensor_distances(statistics, options.metric);
  const auto sweep =
      threshold_sweep(distances.d, ns, options.grouping.sweep_low, options.grouping.sweep_high);
  const double diameter = *std::max_element(distances.d.begin(), distances.d.end());
  const ThresholdChoice choice = choose_threshold(sweep, ns, options.grouping.min_group, diameter);
  const Groups groups = closure(mcrt(distances.d, ns, choice.threshold));
  s = seconds_since(start);
  row("metrics d1 d2 d3, sweep, groups", s, fmt::format("{} groups", groups.size()));

  // Formation of every big group.
  start = Clock::now();
  std::vector<Formation> formations;
  for (const auto& g : groups) {
    if (g.size() >= options.grouping.min_group) {
      formations.push_back(formation(distances.d1, ns, g, options.formation, options.threads));
    }
  }
  s = seconds_since(start);
  std::string sizes;
  for (const auto& f : formations)
    sizes += fmt::format(" {} (stress {:.4f})", f.sensors.size(), f.stress);
  row("formation", s, fmt::format("sensoria of{}", sizes));
  if (formations.empty() || na == 0) return 0;

  // Pass 2: motion detectors and amvf of the largest sensorium.
  start = Clock::now();
  const MotionDetectors detectors(formations.front(), options.motion);
  std::size_t next = 0;
  const auto amvfs = accumulate_amvf(
      std::span(&detectors, 1), ns, na, options.amvf,
      [&](HistoryChunk& c, std::size_t max_steps) { return read_chunk(h, next, c, max_steps); },
      options.threads);
  const AmvfAccumulator& amvf = amvfs.front();
  s = seconds_since(start);
  row("pass 2 (motion detectors, amvf)", s,
      fmt::format("{:.2f} M steps/s, {} boxes hit", static_cast<double>(steps) / s / 1e6,
                  amvf.sums().size()));

  // The SVD and the primitives.
  start = Clock::now();
  const ActionSpace space = action_space(amvf, options.action);
  s = seconds_since(start);
  row("SVD and primitives", s,
      fmt::format("{} x {} table, {} components, dof {}", space.amvf.size(), 2 * detectors.size(),
                  space.significant, space.dof));
  return 0;
}
