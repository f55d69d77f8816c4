// Prints, for each wall contact mode, how much of a random wander is blocked and how evenly it
// covers the world: the figures behind the choice of CritterWorldOptions::wall_contact.
//   critter_wander [steps] [seeds]     (defaults 20000 and 5)
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "critter/critter_world.hpp"
#include "critter/simulate.hpp"

int main(int argc, char** argv) {
  using namespace critter;
  const std::size_t steps = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 20000;
  const int seeds = argc > 2 ? std::atoi(argv[2]) : 5;
  std::printf("%zu steps x %d seeds of uniformly random actions, means over seeds\n", steps, seeds);
  std::printf("%-8s %-12s %-10s %-14s %s\n", "contact", "obstacles", "blocked", "touching",
              "effective cells");
  for (bool obstacles : {true, false}) {
    for (WallContact contact : {WallContact::stop, WallContact::slide, WallContact::align}) {
      double blocked = 0, touching = 0, cells = 0;
      for (int seed = 1; seed <= seeds; ++seed) {
        CritterWorldOptions options;
        options.wall_contact = contact;
        if (!obstacles) options.obstacles.clear();
        CritterWorld world(options);
        SimulateOptions run;
        run.steps = steps;
        run.seed = static_cast<std::uint64_t>(seed);
        run.figure_steps = 0;
        const auto stats =
            nlohmann::json::parse(simulate_stream(world, run, nullptr).truth)["statistics"];
        blocked += stats["blocked_fraction_of_advancing"].get<double>() / seeds;
        touching += stats["contact_fraction_of_advancing"].get<double>() / seeds;
        cells += stats["effective_cells_of_100"].get<double>() / seeds;
      }
      std::printf("%-8s %-12s %6.1f %%   %6.1f %%       %5.1f\n",
                  std::string(to_string(contact)).c_str(), obstacles ? "default" : "none",
                  100 * blocked, 100 * touching, cells);
    }
  }
}
