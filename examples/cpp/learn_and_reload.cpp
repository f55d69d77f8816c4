// critter as a library: learn a history, save the model with its figures and report, read it
// back, and print what was learned.
//
//   learn_and_reload [HISTORY] OUTDIR
//
// HISTORY is a CSV file or an NPY folder; without one, 20 000 steps of the paper's critter
// world are simulated in memory.
#include <critter/critter.hpp>
#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: learn_and_reload [HISTORY] OUTDIR\n");
    return 2;
  }
  try {
    critter::History history;
    if (argc == 3) {
      history = critter::read_history(argv[1]);
    } else {
      auto world = critter::make_world("critter");
      history = critter::simulate(*world, critter::SimulateOptions{});
    }
    critter::LearnOptions options;
    options.threads = 2;
    const critter::Model model = critter::learn(history, options);
    const std::filesystem::path outdir = argv[argc - 1];
    critter::save_model(model, outdir);
    const critter::Model loaded = critter::load_model(outdir / "model.json");

    std::printf("%zu steps, %zu senses, %zu groups:", loaded.steps, loaded.header.sense_count(),
                loaded.groups.size());
    for (const auto& group : loaded.groups) {
      std::printf(" (");
      for (std::size_t k = 0; k < group.size(); ++k) std::printf(k ? " %zu" : "%zu", group[k]);
      std::printf(")");
    }
    std::printf("\n");
    for (const critter::Sensorium& s : loaded.sensoria) {
      if (!s.action_space) continue;
      for (const critter::Primitive& p : s.action_space->primitives) {
        std::printf("primitive of PC%zu:", p.component + 1);
        for (double a : p.action) std::printf(" %.2f", a);
        std::printf(" (cosine %.3f)\n", p.cosine);
      }
    }
    // The model read back is the one learned.
    if (loaded.groups != model.groups) {
      std::fprintf(stderr, "the groups read back differ from those learned\n");
      return 1;
    }
    return 0;
  } catch (const critter::InputError& error) {
    std::fprintf(stderr, "learn_and_reload: %s\n", error.what());
    return 2;
  } catch (const std::exception& error) {
    std::fprintf(stderr, "learn_and_reload: internal error: %s\n", error.what());
    return 1;
  }
}
