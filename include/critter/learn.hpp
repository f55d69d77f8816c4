// The learner: its options and the model it finds, from a history in memory or in a file.
// Pass 1 streams the history through SenseStatistics (§4.1-4.2); then come the metrics, mcrt and
// closure with a fixed or automatic threshold (§4.3), and the formation of every group of at
// least min_group sensors (§4.4). The learner never reads the truth file and never assumes what
// a column means: a history with its columns shuffled gives the same model with its indices
// shuffled.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <tuple>
#include <utility>
#include <vector>

#include "critter/action_space.hpp"
#include "critter/amvf.hpp"
#include "critter/formation.hpp"
#include "critter/grouping.hpp"
#include "critter/history.hpp"
#include "critter/metric.hpp"
#include "critter/motion.hpp"
#include "critter/sense_statistics.hpp"

namespace critter {

struct GroupingOptions {
  // The mcrt threshold on d; unset means automatic (choose_threshold over the sweep). The
  // paper's value is 0.3; in critter's world the sonar ring holds together only above about
  // 0.35 (adjacent sonars sit at d of 0.30 to 0.35), so the default is automatic.
  std::optional<double> threshold;
  // The smallest group that gets a formation (the paper: 10).
  std::size_t min_group = 10;
  // The range of the threshold sweep.
  double sweep_low = 0.0;
  double sweep_high = 1.5;
  friend bool operator==(const GroupingOptions&, const GroupingOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, GroupingOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"threshold",
                    "mcrt threshold on d, or auto (middle of the widest stable interval)", 0, 1e6},
        o.threshold);
  visit(OptionField{"min_group", "Smallest group that gets a formation", 1, 1e9}, o.min_group);
  visit(OptionField{"sweep_low", "Lowest threshold of the sweep", 0, 1e6}, o.sweep_low);
  visit(OptionField{"sweep_high", "Highest threshold of the sweep", 0, 1e6}, o.sweep_high);
}

// How senses are scaled before pass 1 and pass 2 (docs/method.md, "Scaling senses"): none (as
// they are), minmax (each sensor mapped from its own [min, max] over the history to [-1, 1], a
// constant sensor to 0), or auto (when any value lies outside [-1, 1], as physical units do,
// each sensor's Tukey fences of what it ordinarily reads map to -1 and 1, values beyond
// saturate and a sentinel such as a laser's "no return" is left out of the fences; none
// otherwise).
enum class Normalize { automatic, none, minmax };
template <>
inline constexpr std::array<std::string_view, 3> enum_names<Normalize> = {"auto", "none", "minmax"};

// What a sentinel (a reading a sense repeats at an end of its range) becomes: the end of the
// range, -1 or 1, as a sonar beyond its range saturates; or a missing reading that no statistic
// counts.
enum class SentinelMode { saturate, missing };
template <>
inline constexpr std::array<std::string_view, 2> enum_names<SentinelMode> = {"saturate", "missing"};

struct LearnOptions {
  // How senses are scaled before pass 1. Pass 1 reads the values as they are and finds every
  // sensor's range, keeping its statistics only while every value lies in [-1, 1]; scaling then
  // costs two more passes over the history (or its spill): one for the fine histograms that give
  // the sentinels and quartiles (auto), one for pass 1 on the scaled values. minmax needs no
  // histograms.
  Normalize normalize = Normalize::automatic;
  // Tukey's k of auto scaling: the fences are Q1 - k IQR and Q3 + k IQR (within the range of the
  // ordinary readings).
  double fence = 1.5;
  // What a sentinel becomes. missing also finds sentinels when the senses are not scaled, at the
  // cost of the histogram pass.
  SentinelMode sentinel_mode = SentinelMode::saturate;
  // learn() on a CSV history parses it once: pass 1 also writes the values, as doubles, to a
  // file in the temporary directory, which the later passes read and which is removed at the
  // end (8 bytes per value: 184 MB for 10^6 critter steps). false parses the CSV every pass.
  // Nothing in the model depends on it.
  bool spill = true;
  // Threads for CSV parsing, passes 1 and 2 and the formation; 0 means all cores. The model is
  // the same for any count.
  std::size_t threads = 0;
  SenseStatisticsOptions statistics;
  MetricOptions metric;
  GroupingOptions grouping;
  FormationOptions formation;
  MotionOptions motion;
  AmvfOptions amvf;
  ActionSpaceOptions action;
  friend bool operator==(const LearnOptions&, const LearnOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, LearnOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"normalize",
                    "Scale senses to [-1, 1] first: auto (if any lies outside: each by the Tukey "
                    "fences of what it ordinarily reads, sentinels left out), minmax or none"},
        o.normalize);
  visit(OptionField{"fence",
                    "auto scaling maps Q1 - fence IQR and Q3 + fence IQR of each sense to -1 and 1",
                    0, 1e6},
        o.fence);
  visit(OptionField{"sentinel_mode",
                    "A reading a sense repeats at an end of its range: saturate (the end of the "
                    "range) or missing (no statistic counts it)"},
        o.sentinel_mode);
  visit(OptionField{"spill",
                    "Parse a CSV history once, keeping it in a temporary binary file for pass 2",
                    -1, 1, false, false},
        o.spill);
  visit(OptionField{"threads",
                    "Threads for passes 1 and 2 and the formation (0: all cores); the model is "
                    "the same for any count",
                    0, 4096, false, false},
        o.threads);
  visit(OptionField{"statistics", "Pass 1 statistics (§4.1)"}, o.statistics);
  visit(OptionField{"metric", "Metrics (§4.2)"}, o.metric);
  visit(OptionField{"grouping", "Groups (§4.3)"}, o.grouping);
  visit(OptionField{"formation", "Formation (§4.4)"}, o.formation);
  visit(OptionField{"motion", "Motion detectors (§4.5)"}, o.motion);
  visit(OptionField{"amvf", "Average motion vector fields (§4.6)"}, o.amvf);
  visit(OptionField{"action", "Action space (§4.7)"}, o.action);
}

// How a sense was scaled: its kind (Normalize), the raw values mapped to -1 and 1, and its
// sentinel.
enum class ScalingKind { none, minmax, robust };
template <>
inline constexpr std::array<std::string_view, 3> enum_names<ScalingKind> = {"none", "minmax",
                                                                            "robust"};

// One record of model.json's "normalization": how a sense's raw values were scaled before pass 1
// and pass 2. none: as they are; minmax: low -> -1, high -> 1 (a constant sense -> 0); robust:
// the same, and values beyond clipped to -1 and 1.
struct SenseScaling {
  ScalingKind kind = ScalingKind::none;
  double low = -1.0;  // the raw value mapped to -1
  double high = 1.0;  // the raw value mapped to +1
  // The sentinel: the end value (the sense's minimum or maximum) of a zone of readings that the
  // sense repeats, and the zone's inner edge: raw readings from the edge to the sentinel
  // (inclusive) are the sentinel. Unset when the sense has none.
  std::optional<double> sentinel;
  double sentinel_edge = 0.0;
  double sentinel_share = 0.0;  // the share of all readings that are the sentinel
  friend bool operator==(const SenseScaling&, const SenseScaling&) = default;

  // Whether a raw reading is the sentinel.
  bool is_sentinel(double value) const {
    if (!sentinel) return false;
    return *sentinel >= sentinel_edge ? value >= sentinel_edge : value <= sentinel_edge;
  }
};

// One group with a formation: a sensorium, and what the actions do to it (set when the history
// has action components).
struct Sensorium {
  Formation formation;
  std::optional<ActionSpace> action_space;
  std::size_t isolated_units = 0;  // units with no neighbour within the motion radius
  // Why there is no action space although the history has actions (too few filled boxes).
  std::string action_note;
  // The levels of its motion detectors (MotionOptions::levels, as chosen when that is 0).
  std::size_t motion_levels = 1;
  friend bool operator==(const Sensorium&, const Sensorium&) = default;
};

// Wall-clock seconds of each stage as it ran ("pass 1" with reading, "metrics and groups",
// "formation", "pass 2" with reading, "action space"). Not part of a model's value: two models
// compare equal whatever their timings, and model.json does not hold them.
struct StageTimings {
  std::vector<std::pair<std::string, double>> stages;
  // Seconds of a stage spent in one part of it: (stage, part, seconds). "waiting for the
  // history" of "pass 1" and of "pass 2" is the time the pass waited for the reader to hand over
  // steps (a pass whose wait is most of it is as fast as the history can be read).
  std::vector<std::tuple<std::string, std::string, double>> parts;
  // The work of a stage that has a ceiling on this machine: (stage, what, how much). "pass 1"
  // has "pair-steps", the |a - b| terms that its d1 sums added (ns (ns - 1) / 2 per step, over
  // every pass that kept statistics), and "steps of statistics", the steps those passes added
  // (binned, summed in pairs, their extremes kept); "pass 2" has "steps", those whose motion fields
  // it added. Each pass that read history files has "steps from the history files" (over all its
  // passes: a CSV parsed, an NPY folder copied), and "bytes from the spill" when it read the
  // history back from the spill. Under mpirun, rank 0's own share. `learn --timings` sets them
  // against what this machine does.
  std::vector<std::tuple<std::string, std::string, double>> amounts;
  friend bool operator==(const StageTimings&, const StageTimings&) { return true; }
};

// What the learner found: the contract of model.json (DESIGN.md) as a struct.
struct Model {
  HistoryHeader header;
  std::size_t steps = 0;
  // Episodes of the history (1 + the boundaries where the episode label changes).
  std::size_t episodes = 1;
  LearnOptions options;
  SensorDistances distances;
  std::vector<SweepInterval> sweep;
  double threshold = 0.0;        // the threshold used
  std::string threshold_reason;  // why (automatic), or "given"
  Groups mcrt;
  Groups groups;
  std::vector<Sensorium> sensoria;
  std::vector<std::uint64_t> out_of_range;  // per sense: values outside the histogram range
  // The scaling of every sense before pass 1 and pass 2, one record per sense.
  std::vector<SenseScaling> normalization;
  // Senses that never changed (in pass 1's values): in no mcrt, group or formation.
  std::vector<std::size_t> dead;
  // What the action boxes of each action component span, [-r, r] (AmvfOptions::box_range), from
  // the actions of pass 1; empty: every component spans [-1, 1].
  std::vector<double> box_ranges;
  // The action boxes per component of pass 2: AmvfOptions::boxes_per_component, or the count
  // chosen from pass 1 when that is 0.
  std::size_t boxes_per_component = kPaperBoxesPerComponent;
  StageTimings timings;
  friend bool operator==(const Model&, const Model&) = default;
};

// Told how far a pass has come: the stage ("pass 1", "pass 2"), the steps read so far and, when
// known, the steps in all (0 when not known yet). Called after every chunk, on the calling
// thread; an exception it throws (a Python KeyboardInterrupt) ends the learning.
using Progress = std::function<void(std::string_view stage, std::size_t done, std::size_t total)>;

// Learns a history: pass 1 (with its scaling passes), the metrics, groups and formations, then
// pass 2 and the action space of every sensorium. The same history gives the same model bit for
// bit, from memory or from a file, whatever options.threads. Throws InputError for options out
// of range and for malformed histories (naming the row and column).
Model learn(const HistoryView& history, const LearnOptions& options = {},
            const Progress& progress = {});
Model learn(const History& history, const LearnOptions& options = {},
            const Progress& progress = {});
// Streams a history file (CSV or an NPY folder): memory does not grow with its length. A CSV is
// parsed once (see LearnOptions::spill).
Model learn(const std::filesystem::path& history, const LearnOptions& options = {},
            const Progress& progress = {});
// Several history files as one (open_histories): each file is an episode of its own, or its own
// episodes. The model is the one of a single file holding the same rows with episode labels.
Model learn(std::span<const std::filesystem::path> histories, const LearnOptions& options = {},
            const Progress& progress = {});

// The stages on their own, for tests and benchmarks: the sensor structure from pass 1
// statistics (its normalization records are kind none: the statistics are of the values as
// they were scaled, if at all; a sense whose minimum equals its maximum is dead, in no mcrt and
// no group, and the metrics are scaled among the live senses), and pass 2 with the action spaces
// over a reader of the same history (does nothing when the history has no action component; the
// reader is read on any of the threads of options.threads, one call at a time).
Model learn_structure(const HistoryHeader& header, const SenseStatistics& statistics,
                      const LearnOptions& options);
void learn_actions(Model& model, HistoryReader& history, const Progress& progress = {});

}  // namespace critter
