// `critter learn`: the learner's pipeline over a history file, and the model it writes.
// Pass 1 streams the history through SenseStatistics (§4.1-4.2); then come the metrics, mcrt and
// closure with a fixed or automatic threshold (§4.3), and the formation of every group of at
// least min_group sensors (§4.4). The learner never reads the truth file and never assumes what
// a column means: a history with its columns shuffled gives the same model with its indices
// shuffled.
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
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
};

struct LearnOptions {
  // How senses are scaled before pass 1: "none" (as they are), "minmax" (each sensor mapped
  // from its own [min, max] over the history to [-1, 1], a constant sensor to 0), or "auto"
  // (the default: minmax when any value lies outside [-1, 1], as physical units do, none
  // otherwise). minmax costs one more pass over the history, and so does auto when it scales
  // (pass 1 finds out, and is repeated on the scaled values). A sentinel such as a
  // laser's "no return" at its maximum range becomes 1.0, the same saturation a sonar shows
  // beyond its range.
  std::string normalize = "auto";
  // learn() on a CSV history parses it once: pass 1 also writes the values, as doubles, to a
  // file in the temporary directory, which the later passes read and which is removed at the
  // end (8 bytes per value: 184 MB for 10^6 critter steps). false parses the CSV every pass.
  // Nothing in the model depends on it.
  bool spill = true;
  SenseStatisticsOptions statistics;
  MetricOptions metric;
  GroupingOptions grouping;
  FormationOptions formation;
  MotionOptions motion;
  AmvfOptions amvf;
  ActionSpaceOptions action;
};

// One group with a formation: a sensorium, and what the actions do to it (set when the history
// has action components).
struct Sensorium {
  Formation formation;
  std::optional<ActionSpace> action_space;
  std::size_t isolated_units = 0;  // units with no neighbour within the motion radius
  // Why there is no action space although the history has actions (too few filled boxes).
  std::string action_note;
};

struct Model {
  HistoryHeader header;
  std::size_t steps = 0;
  LearnOptions options;
  SensorDistances distances;
  std::vector<SweepInterval> sweep;
  double threshold = 0.0;        // the threshold used
  std::string threshold_reason;  // why (automatic), or "given"
  Groups mcrt;
  Groups groups;
  std::vector<Sensorium> sensoria;
  std::vector<std::uint64_t> out_of_range;  // per sense: values outside the histogram range
  // The scaling applied to the senses before pass 1 (and pass 2): empty when none, else
  // value -> 2 (value - low) / (high - low) - 1 per sense.
  std::vector<double> normalize_low, normalize_high;
  // Wall-clock seconds of each stage as it ran ("pass 1" with reading, "metrics and groups",
  // "formation", "pass 2" with reading, "action space"). Not part of model.json, which must
  // be the same on every run.
  std::vector<std::pair<std::string, double>> timings;
};

// Told how far a pass has come: the stage ("pass 1", "pass 2"), the steps read so far and, when
// known, the steps in all (0 when not known yet). Called after every chunk.
using Progress = std::function<void(std::string_view stage, std::size_t done, std::size_t total)>;

// Learns the sensor structure from the statistics of a history.
Model learn_structure(const HistoryHeader& header, const SenseStatistics& statistics,
                      const LearnOptions& options);
// Streams a history file through pass 1 and learns its structure.
Model learn_structure(const std::filesystem::path& history, const LearnOptions& options,
                      const Progress& progress = {});
// Pass 2 (§4.5-4.7): streams the history again through the motion detectors and amvf
// accumulators of every sensorium, and characterizes the action space of each. Does nothing
// when the history has no action component.
void learn_actions(Model& model, HistoryReader& history, const Progress& progress = {});
// Both passes over a history file.
Model learn(const std::filesystem::path& history, const LearnOptions& options,
            const Progress& progress = {});

// The model as model.json (the contract in DESIGN.md, with additions).
nlohmann::json model_json(const Model& model);
// The options as the model's "parameters" block (the option names of the command line). The
// thread count is left out: it changes nothing in the model.
nlohmann::json parameters_json(const LearnOptions& options);

// Figures of the sensor structure, as SVG documents.
std::string distance_figure(const Model& model);
std::string sweep_figure(const Model& model);
// Figure 3 of the paper for one sensorium: initial and final formation, each sensor labelled
// with its sense index.
std::string formation_figure(const Model& model, std::size_t sensorium);

// An action as figures and reports show it: "(0.91, -0.91)".
std::string format_action(const std::vector<double>& action);

// Figures of a sensorium's action space (it must have one): Figure 4 of the paper (the amvf of
// six boxes, or of the primitives' boxes when the motor does not have two components), Figure 6
// (the first three principal fields), the singular value spectrum, and every box's coefficients
// on b1 and b2 over the action plane.
std::string amvf_figure(const Model& model, std::size_t sensorium);
std::string components_figure(const Model& model, std::size_t sensorium);
std::string spectrum_figure(const Model& model, std::size_t sensorium);
std::string coefficient_figure(const Model& model, std::size_t sensorium);

// Runs learn_structure on a history file and writes outdir/model.json and the figures
// (distance.svg, sweep.svg, formation_<k>.svg, and with actions amvf_<k>.svg,
// components_<k>.svg, spectrum_<k>.svg, coefficients_<k>.svg), all or none. Returns the model.
Model learn_to_folder(const std::filesystem::path& history, const std::filesystem::path& outdir,
                      const LearnOptions& options, const Progress& progress = {});

}  // namespace critter
