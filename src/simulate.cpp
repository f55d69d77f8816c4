#include "critter/simulate.hpp"

#include <fmt/format.h>

#include "critter/atomic_file.hpp"
#include "critter/error.hpp"
#include "critter/rng.hpp"

namespace critter {

SimulateResult simulate(World& world, const SimulateOptions& options, HistoryWriter* writer,
                        const SimulateProgress& progress) {
  if (options.steps < 2) {
    throw InputError(fmt::format("steps must be at least 2, got {}", options.steps));
  }
  world.reset(options.seed);
  Rng rng(options.seed, 2);
  std::vector<double> senses(world.sense_count());
  std::vector<double> action(world.action_count());
  SimulateResult result;
  for (std::size_t t = 0; t < options.steps; ++t) {
    if (t < options.figure_steps) result.path.push_back(world.state());
    world.sense(senses);
    for (double& a : action) a = rng.uniform(-1.0, 1.0);
    if (writer != nullptr) writer->write(senses, action);
    world.act(action);
    if (progress && (t + 1) % 4096 == 0) progress(t + 1, options.steps);
  }
  result.steps = options.steps;
  result.truth = world.truth();
  result.truth["seed"] = options.seed;
  result.truth["steps"] = options.steps;
  result.truth["policy"] = "uniform random actions in [-1, 1] per component";
  return result;
}

SimulateResult simulate_to_files(World& world, const SimulateOptions& options,
                                 const std::filesystem::path& history, HistoryFormat format,
                                 const std::optional<std::filesystem::path>& figure,
                                 const SimulateProgress& progress) {
  auto writer = create_history_writer(history, world.header(), format);
  SimulateResult result = simulate(world, options, writer.get(), progress);
  // Build every file before moving any into place, so a failure leaves none half-written.
  AtomicFile truth(truth_path_for(history));
  truth.write(result.truth.dump(2) + "\n");
  std::optional<AtomicFile> picture;
  if (figure) {
    picture.emplace(*figure);
    picture->write(world.figure_svg(result.path));
  }
  writer->close();
  truth.commit();
  if (picture) picture->commit();
  return result;
}

}  // namespace critter
