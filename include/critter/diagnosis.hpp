// Recognizing turns and travels, Pierce (1991), §4.8: the step the paper described but did not
// implement. From several start states, the robot remembers its sense vector s_0, repeats one
// action many times and tracks |s_t - s_0|. A turn brings the senses back near s_0 again and
// again, at clustered intervals whose mean is its period, the same wherever it starts; a travel
// does not.
//
// Only the World interface (reset, sense, act) and the action are used: nothing about what the
// senses are, so it works on every world. Thresholds are relative to each run's own data:
//   - a near-return is a dip of |s_t - s_0| below return_fraction times the run's median
//     distance (a run of steps below it, however many local minima the senses' own steps give
//     it; not the dip the run starts in, nor one still open at its end), timed at its lowest
//     step and refined between steps (by at most half a step) by fitting the V shape there,
//     since a turn seldom returns exactly on a step;
//   - a run is periodic when it has at least min_returns returns and every interval between
//     them (the first from t = 0) lies within cluster_tolerance of their median; its period is
//     the time of the last return over the number of returns;
//   - a run with fewer than min_returns returns is continued by `repeats` steps at a time, up
//     to max_repeats, and judged again on all of it, then needing min_returns + 1: a slow turn
//     (a robot that turns 2 degrees a step returns every 180 steps) needs more than the 200
//     steps that judge a fast one, and a run with min_returns returns within the first
//     `repeats` steps is judged on those alone;
//   - a run whose senses never change (a travel pinned from the start) has median 0 and no
//     return: flat is not a return at every step.
// Verdict: "turn" when at least turn_fraction of the starts are periodic and their periods
// agree (relative spread at most period_tolerance); "travel" when fewer than travel_fraction
// are periodic; "neither" otherwise.
//
// A turn with a small advance traces a small circle, which also returns with the turn's period
// wherever it has room: the test above calls it a turn. A genuine turn does not move, so it
// keeps its period wherever it is done, also right against a wall or an obstacle, where a
// circle is blocked. diagnose_model therefore repeats the test for every action found periodic
// from starts reached by a primitive diagnosed as a travel (travel_steps steps after each
// reset); an action that is not a turn there too, with the same period within
// period_tolerance, is "neither" (a circle, not a turn).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "critter/learn.hpp"
#include "critter/options.hpp"
#include "critter/world.hpp"

namespace critter {

struct DiagnosisOptions {
  // Start states, each World::reset from a seed drawn from `seed`.
  std::size_t starts = 12;
  std::uint64_t seed = 1;
  // Repetitions of the action from each start. A run with fewer than min_returns near-returns
  // goes on by as many again, up to max_repeats in all (at least repeats), so that a slow turn,
  // whose period is longer than repeats / min_returns, still returns often enough to be judged.
  std::size_t repeats = 200;
  std::size_t max_repeats = 2000;
  double return_fraction = 0.5;
  std::size_t min_returns = 2;
  double cluster_tolerance = 0.1;
  double period_tolerance = 0.02;
  double turn_fraction = 0.75;
  double travel_fraction = 0.25;
  // Steps of a travel primitive taken from each reset before the second test of a turn, so that
  // it is repeated elsewhere, typically against a wall or an obstacle.
  std::size_t travel_steps = 60;
  friend bool operator==(const DiagnosisOptions&, const DiagnosisOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, DiagnosisOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"starts", "Start states", 1, 1e6}, o.starts);
  visit(OptionField{"diagnosis_seed", "Seed of the start states"}, o.seed);
  visit(OptionField{"repeats", "Repetitions from each start", 2, 1e8}, o.repeats);
  visit(OptionField{"max_repeats",
                    "A run with fewer than min_returns returns goes on by repeats more, up to "
                    "this many in all",
                    2, 1e8},
        o.max_repeats);
  visit(OptionField{"return_fraction",
                    "A near-return: below this fraction of the run's median distance", 0, 1, true},
        o.return_fraction);
  visit(OptionField{"min_returns", "Returns a periodic run needs", 1, 1e6}, o.min_returns);
  visit(OptionField{"cluster_tolerance",
                    "Intervals within this fraction of their median are clustered", 0, 1},
        o.cluster_tolerance);
  visit(OptionField{"period_tolerance",
                    "Largest relative spread of a turn's period over the starts", 0, 1},
        o.period_tolerance);
  visit(OptionField{"turn_fraction", "A turn: at least this fraction of the starts periodic", 0, 1},
        o.turn_fraction);
  visit(OptionField{"travel_fraction", "A travel: fewer than this fraction of the starts periodic",
                    0, 1},
        o.travel_fraction);
  visit(OptionField{"travel_steps",
                    "Steps of a travel primitive before a turn is tested again elsewhere", 0, 1e6},
        o.travel_steps);
}

enum class Verdict { turn, travel, neither };
template <>
inline constexpr std::array<std::string_view, 3> enum_names<Verdict> = {"turn", "travel",
                                                                        "neither"};

struct StartDiagnosis {
  std::vector<double> returns;  // times of the near-returns, refined between steps
  double median_distance = 0.0;
  bool periodic = false;
  double period = 0.0;  // when periodic
  friend bool operator==(const StartDiagnosis&, const StartDiagnosis&) = default;
};

struct ActionDiagnosis {
  std::vector<double> action;
  Verdict verdict = Verdict::neither;
  // Mean over the periodic starts, 0 when none; a start whose period is the median's divided by
  // a whole number k >= 2 (within period_tolerance: its view repeats within the turn) counts as
  // k times its period.
  double period = 0.0;
  double period_spread = 0.0;  // their standard deviation over their mean
  std::size_t periodic_starts = 0;
  std::vector<StartDiagnosis> starts;
  friend bool operator==(const ActionDiagnosis&, const ActionDiagnosis&) = default;
};

// Diagnoses one action (world.action_count() values in [-1, 1]). With `travel`, each start
// first repeats that action options.travel_steps times after its reset.
ActionDiagnosis diagnose_action(World& world, std::span<const double> action,
                                const DiagnosisOptions& options = {},
                                std::span<const double> travel = {});

// One primitive of a model, diagnosed.
struct PrimitiveDiagnosis {
  std::size_t sensorium = 0;
  std::size_t component = 0;
  int sign = 1;
  // From the reset starts. Its verdict is the final one: a turn that is not a turn again after
  // travelling (see below) is "neither" here.
  ActionDiagnosis result;
  // The second test of an action found periodic, from the starts a travel primitive reached.
  std::optional<ActionDiagnosis> elsewhere;
  friend bool operator==(const PrimitiveDiagnosis&, const PrimitiveDiagnosis&) = default;
};

struct Diagnosis {
  std::string world;
  DiagnosisOptions options;
  // The travel primitive whose starts the turns were tested again from (empty when none).
  std::vector<double> travel;
  std::vector<PrimitiveDiagnosis> primitives;
  friend bool operator==(const Diagnosis&, const Diagnosis&) = default;
};

// Diagnoses every primitive of a model in a world, which must have the model's action count
// (InputError otherwise).
Diagnosis diagnose(World& world, const Model& model, const DiagnosisOptions& options = {});

// diagnosis.json: {"format": "critter-diagnosis", "version": 1, "world", "parameters",
// "primitives": [{"sensorium", "component", "sign", "action", "verdict", "period",
// "period_spread", "periodic_starts", "starts": [...], "elsewhere": {...}}]}.
std::string diagnosis_json(const Diagnosis& diagnosis);
// Writes diagnosis.json (all or nothing).
void save_diagnosis(const Diagnosis& diagnosis, const std::filesystem::path& file);

// How the world that would diagnose a model differs from the simulated world a history's truth
// file describes (its "world" and "parameters"): one line per difference, e.g.
// "max_turn_deg: 4.5 in the history, 22.5 here"; none when they agree or the truth file is not
// a simulator's. A diagnosis in another body than the one the history came from times its turns
// wrongly: the world flags of `simulate` must be given again.
std::vector<std::string> world_differences(const std::string& truth_json, const World& world);

}  // namespace critter
