#include "critter/simulate.hpp"
#include "util/math.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <utility>

#include "critter/error.hpp"
#include "util/atomic_file.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

// A normal deviate by Box-Muller (one of the pair), the same on every machine.
double normal(Rng& rng) {
  const double u = 1.0 - rng.uniform();  // in (0, 1]
  return std::sqrt(-2.0 * math::log(u)) * math::cos(2.0 * std::numbers::pi * rng.uniform());
}

// A policy's command: a turn and an advance, as fractions of the body's largest.
struct Command {
  double turn = 0.0, advance = 0.0;
};

// The forward policy's turn and advance (see SimulateOptions::policy).
Command draw_forward(Rng& rng) {
  if (rng.uniform() < 0.1) {
    const double size = rng.uniform(0.5, 1.0);
    const double turn = rng.uniform() < 0.5 ? -size : size;
    return {turn, rng.uniform(-1.0, 0.0)};
  }
  const double turn = std::clamp(0.25 * normal(rng), -1.0, 1.0);
  return {turn, std::clamp(0.6 + 0.25 * normal(rng), -1.0, 1.0)};
}

// How a command becomes the motor's components, from the world's truth ("motion": "turn_deg"
// and "advance" of each component at +1). A turn-and-advance motor (component 0 turns alone,
// component 1 advances alone) takes the command as it is. Any other motor takes the action of
// least norm that makes the commanded fractions of its largest turn and advance (the sums of
// the magnitudes), clipped to [-1, 1]: the tank's tracks (advance - turn, advance + turn), the
// eye's shift along x and its turn; a component that neither turns nor advances keeps its
// uniform draw.
class MotorMap {
 public:
  MotorMap(const World& world, Policy policy) {
    // A world whose truth does not give its motion (one of a library user's) takes the command
    // as it is, component 0 the turn and 1 the advance.
    const auto truth = nlohmann::json::parse(world.truth(), nullptr, false);
    if (truth.is_discarded() || !truth.is_object() || !truth.contains("motion")) return;
    const auto& motion = truth["motion"];
    const std::size_t n = world.action_count();
    std::vector<double> turn, advance;
    for (const auto& [key, into] : {std::pair{"turn_deg", &turn}, std::pair{"advance", &advance}}) {
      if (!motion.contains(key) || !motion[key].is_array()) return;
      for (const auto& v : motion[key]) {
        if (!v.is_number()) return;
        into->push_back(v.get<double>());
      }
    }
    if (turn.size() != n || advance.size() != n) return;
    direct_ = n >= 2 && turn[0] != 0.0 && advance[0] == 0.0 && turn[1] == 0.0 && advance[1] != 0.0;
    for (std::size_t k = 2; k < n; ++k) direct_ = direct_ && turn[k] == 0.0 && advance[k] == 0.0;
    if (direct_) return;
    double tt = 0.0, ta = 0.0, aa = 0.0, largest_turn = 0.0, largest_advance = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      tt += turn[k] * turn[k];
      ta += turn[k] * advance[k];
      aa += advance[k] * advance[k];
      largest_turn += std::abs(turn[k]);
      largest_advance += std::abs(advance[k]);
    }
    const double det = tt * aa - ta * ta;
    if (!(det > 1e-12 * tt * aa)) {
      throw InputError(fmt::format(
          "policy {} needs actions that turn and advance independently; world '{}' has none",
          to_string(policy), world.name()));
    }
    // a = y0 turn + y1 advance with [tt ta; ta aa] y = (t T, v A): the least-norm solution.
    for (std::size_t k = 0; k < n; ++k) {
      per_turn_.push_back(largest_turn * (aa * turn[k] - ta * advance[k]) / det);
      per_advance_.push_back(largest_advance * (tt * advance[k] - ta * turn[k]) / det);
    }
  }

  // Writes the command into the action; its other components stay as drawn.
  void apply(const Command& command, std::vector<double>& action) const {
    if (direct_) {
      action[0] = command.turn;
      action[1] = command.advance;
      return;
    }
    for (std::size_t k = 0; k < action.size(); ++k) {
      if (per_turn_[k] == 0.0 && per_advance_[k] == 0.0) continue;
      action[k] =
          std::clamp(command.turn * per_turn_[k] + command.advance * per_advance_[k], -1.0, 1.0);
    }
  }

 private:
  bool direct_ = true;
  std::vector<double> per_turn_, per_advance_;  // of each component
};

// The drive policy's segment (see SimulateOptions::policy): its kind, base command and whether
// the robot met a wall since the last draw.
struct Drive {
  enum class Kind { forward, turn, stand } kind = Kind::stand;
  double turn = 0.0, advance = 0.0;
  bool started = false;
  bool touched = false;
};

Command draw_drive(Rng& rng, Drive& drive) {
  const bool bumped = drive.touched && drive.kind == Drive::Kind::forward;
  drive.touched = false;
  // Segments last 8 draws on average, turns 4.
  const double renew = drive.kind == Drive::Kind::turn ? 1.0 / 4.0 : 1.0 / 8.0;
  if (!drive.started || bumped || rng.uniform() < renew) {
    drive.started = true;
    const double kind = bumped ? 0.0 : rng.uniform();
    if (kind < 0.2) {
      const double size = rng.uniform(0.4, 1.0);
      drive = {Drive::Kind::turn, rng.uniform() < 0.5 ? -size : size, 0.0, true, false};
    } else if (kind < 0.3) {
      drive = {Drive::Kind::stand, 0.0, 0.0, true, false};
    } else {
      const double turn = 0.1 * normal(rng);
      drive = {Drive::Kind::forward, turn, rng.uniform(0.3, 1.0), true, false};
    }
  }
  if (drive.kind == Drive::Kind::stand) return {};
  const double turn = drive.turn + 0.05 * normal(rng);
  const double advance = drive.advance + 0.05 * normal(rng);
  return {std::clamp(turn, -1.0, 1.0), std::clamp(advance, -1.0, 1.0)};
}

// The header of the histories a run writes.
HistoryHeader header_of(const World& world, const SimulateOptions& options) {
  HistoryHeader header = world.header();
  header.episodes = options.episodes > 1;
  return header;
}

}  // namespace

SimulateResult simulate_stream(World& world, const SimulateOptions& options, HistoryWriter* writer,
                               const SimulateProgress& progress) {
  if (options.steps < 2) {
    throw InputError(fmt::format("steps must be at least 2, got {}", options.steps));
  }
  check_options(options);
  if (options.episodes > options.steps / 2) {
    throw InputError(
        fmt::format("{} episodes of {} steps in all leave some with fewer than 2 steps",
                    options.episodes, options.steps));
  }
  const bool forward = options.policy == Policy::forward;
  const bool driven = options.policy == Policy::drive;
  if ((forward || driven) && world.action_count() < 2) {
    throw InputError(
        fmt::format("policy {} needs a turn and an advance component; world "
                    "'{}' has {} action components",
                    to_string(options.policy), world.name(), world.action_count()));
  }
  std::optional<MotorMap> motor;
  if (forward || driven) motor.emplace(world, options.policy);
  world.reset(options.seed);
  Rng rng(options.seed, 2);
  std::vector<double> senses(world.sense_count());
  std::vector<double> action(world.action_count());
  SimulateResult result;
  Drive drive;
  std::size_t episode = 0;
  for (std::size_t t = 0; t < options.steps; ++t) {
    // Episode k holds steps [k T / K, (k + 1) T / K) and starts where a seed of its own puts it.
    if (t == (episode + 1) * options.steps / options.episodes) {
      ++episode;
      world.reset(Rng(options.seed, 3 + episode).next());
    }
    if (t < options.figure_steps) result.path.push_back(world.state());
    world.sense(senses);
    if (t % options.hold == 0) {
      for (double& a : action) a = rng.uniform(-1.0, 1.0);
      if (forward) motor->apply(draw_forward(rng), action);
      if (driven) motor->apply(draw_drive(rng, drive), action);
    }
    if (writer != nullptr) writer->write(senses, action, static_cast<std::int64_t>(episode));
    world.act(action);
    drive.touched = drive.touched || world.touched();
    if (progress && (t + 1) % 4096 == 0) progress(t + 1, options.steps);
  }
  result.steps = options.steps;
  nlohmann::json truth = nlohmann::json::parse(world.truth());
  truth["seed"] = options.seed;
  truth["steps"] = options.steps;
  if (options.episodes > 1) truth["episodes"] = options.episodes;
  if (options.hold > 1) truth["hold"] = options.hold;
  truth["policy"] =
      forward ? "forward: mostly forward with small turns, a turn in place on 1 step in 10"
      : driven
          ? "drive: segments of driving forward (70 %), turning in place (20 %) and standing (10 "
            "%), 8 draws long on average (turns 4), with jitter; a turn in place after meeting a "
            "wall"
          : "uniform random actions in [-1, 1] per component";
  result.truth = truth.dump(2) + "\n";
  return result;
}

History simulate(World& world, const SimulateOptions& options, const SimulateProgress& progress) {
  History history;
  history.header = header_of(world, options);
  const auto writer = create_memory_writer(history);
  SimulateOptions run = options;
  run.figure_steps = 0;
  history.truth = simulate_stream(world, run, writer.get(), progress).truth;
  return history;
}

SimulateResult simulate_to_files(World& world, const SimulateOptions& options,
                                 const std::filesystem::path& history, HistoryFormat format,
                                 const std::optional<std::filesystem::path>& figure,
                                 const SimulateProgress& progress) {
  // Every file is opened before the run, so that a path that cannot be written fails at once,
  // and built before any is moved into place, so that a failure leaves none.
  auto writer = create_history_writer(history, header_of(world, options), format);
  AtomicFile truth(truth_path_for(history));
  std::optional<AtomicFile> picture;
  if (figure) picture.emplace(*figure);
  SimulateResult result = simulate_stream(world, options, writer.get(), progress);
  truth.write(result.truth);
  if (picture) picture->write(world.figure_svg(result.path));
  writer->close();
  truth.commit();
  if (picture) picture->commit();
  return result;
}

}  // namespace critter
