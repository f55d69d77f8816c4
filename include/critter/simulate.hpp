// Histories from a simulated world: the random wander of Pierce (1991), §4 ("a sensorimotor
// history produced as the critter wanders randomly in its world"). Every step the robot senses,
// then takes an action drawn uniformly from [-1, 1]^na. Row t of the history holds s_t and the
// action a_t taken right after it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <vector>

#include "critter/history.hpp"
#include "critter/options.hpp"
#include "critter/world.hpp"

namespace critter {

// How actions are drawn: uniform (the paper's random wander: every component uniform in
// [-1, 1]) or forward, a robot that mostly drives forward with small turns, as real robots do:
// component 0 (the turn) N(0, 0.25) and component 1 (the advance) 0.6 + N(0, 0.25), both
// clipped to [-1, 1], except on 1 step in 10, a turn in place (component 0 uniform in
// +-[0.5, 1], component 1 uniform in [-1, 0]); further components uniform. Or drive, a robot
// driven as real robots are, in segments of draws, a new segment on each draw with chance 1/8
// (1/4 while turning): forward (70 % of the segments: advance uniform in [0.3, 1], turn
// N(0, 0.1)), a turn in place (20 %: turn +-[0.4, 1], advance 0) or standing still (10 %: both
// 0). Each draw adds N(0, 0.05) to the segment's turn and advance (but standing), clipped to
// [-1, 1]. After an advance that met a wall or an obstacle (World::touched, a bumper) the next
// draw starts a turn in place. forward and drive command a turn and an advance, as fractions of
// the body's largest: a turn-and-advance motor takes them as they are, any other motor (the
// tank's tracks, the eye) the least-norm action that makes them (see simulate.cpp, MotorMap). No
// policy knows anything about the senses.
enum class Policy { uniform, forward, drive };
template <>
inline constexpr std::array<std::string_view, 3> enum_names<Policy> = {"uniform", "forward",
                                                                       "drive"};

struct SimulateOptions {
  // Length of the history, steps (at least 2).
  std::size_t steps = 20000;
  // Seeds the start state (World::reset) and the actions; the same seed, the same history.
  std::uint64_t seed = 1;
  // Steps of the path drawn in the world figure.
  std::size_t figure_steps = 2000;
  Policy policy = Policy::uniform;
  // Episodes the steps are split into, each from a start state of its own (a seed derived from
  // seed); with more than one the history carries episode labels 0, 1, ...
  std::size_t episodes = 1;
  // Steps each drawn action is held for (1: a new action every step). A robot whose controller
  // runs slower than its sensors, or that drives smoothly, holds its command over many frames;
  // with the motion per step scaled down by as much, it drives the same paths as with 1.
  std::size_t hold = 1;
  friend bool operator==(const SimulateOptions&, const SimulateOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, SimulateOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"steps", "Steps to simulate", 2, 1e12}, o.steps);
  visit(OptionField{"seed", "Seed of the start state and the actions"}, o.seed);
  visit(OptionField{"figure_steps", "Steps of path in the world figure", 0, 1e7}, o.figure_steps);
  visit(OptionField{"policy",
                    "Actions: uniform (random wander), forward (mostly forward, small turns) or "
                    "drive (segments of driving, turning in place and standing, a turn at a wall)"},
        o.policy);
  visit(
      OptionField{"episodes", "Episodes, each from a new start state (steps split evenly)", 1, 1e9},
      o.episodes);
  visit(
      OptionField{"hold", "Steps each drawn action is held for (1: a new one every step)", 1, 1e6},
      o.hold);
}

struct SimulateResult {
  std::size_t steps = 0;
  // The truth file (JSON text): the world's truth after the run (its statistics cover the
  // whole run), with the seed, the steps and the policy.
  std::string truth;
  // The world's state at each of the first figure_steps steps.
  std::vector<std::vector<double>> path;
};

// Told the steps simulated so far and in all, every 4096 steps.
using SimulateProgress = std::function<void(std::size_t done, std::size_t total)>;

// Runs the wander in memory: the history with its truth.
History simulate(World& world, const SimulateOptions& options,
                 const SimulateProgress& progress = {});

// Runs the wander, handing every step to writer (which may be null) without closing it.
SimulateResult simulate_stream(World& world, const SimulateOptions& options, HistoryWriter* writer,
                               const SimulateProgress& progress = {});

// Runs the wander and writes the history (format as given), its truth file
// (truth_path_for(history)) and, when figure is set, the world figure. All files appear whole or
// not at all.
SimulateResult simulate_to_files(World& world, const SimulateOptions& options,
                                 const std::filesystem::path& history, HistoryFormat format,
                                 const std::optional<std::filesystem::path>& figure,
                                 const SimulateProgress& progress = {});

}  // namespace critter
