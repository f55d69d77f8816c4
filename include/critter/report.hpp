// The report of a learning run: one self-contained HTML file (inline SVG, no network) with
// every figure, the groups, the primitives and their diagnosis, and a table of the measures of
// learning quality of DESIGN.md, each marked as met or not. Measures against the truth need a
// simulator's truth file; without one the report shows the measures that need no truth
// (stress, variance fractions, box counts, the layout against the column order). Only the
// report reads the truth, never the learner.
#pragma once

#include <array>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "critter/diagnosis.hpp"
#include "critter/learn.hpp"

namespace critter {

// What a simulator's truth file says that the measures use.
struct TruthSense {
  std::size_t index = 0;
  std::string name;
  // Senses of one modality (all sonars, all receptors) belong in one group.
  std::string modality;
  // The direction a range sensor looks, degrees counterclockwise from the heading.
  std::optional<double> direction_deg;
  // A receptor's position in the robot's frame.
  std::optional<std::array<double, 2>> position;
  // The sense never changes (a masked laser beam): no learner can group it.
  bool dead = false;
  friend bool operator==(const TruthSense&, const TruthSense&) = default;
};

// The motion of an action as linear functions of its components: turn (degrees) and advance
// (cells) per step, and sideways translation when the motor has it (the roving eye). With
// advance_forward_only the advance is cut at 0 (the critter's motor).
struct TruthMotion {
  std::vector<double> turn_deg, advance, lateral;
  bool advance_forward_only = false;
  friend bool operator==(const TruthMotion&, const TruthMotion&) = default;
};

struct Truth {
  std::string world;
  std::vector<TruthSense> senses;
  std::optional<TruthMotion> motion;
  friend bool operator==(const Truth&, const Truth&) = default;
};

// Parses a truth file (JSON text). Returns nothing when the text is JSON but not critter's
// truth (another tool's file beside the history: no "senses" list); throws InputError naming
// `where` when it is not JSON, or claims to be critter's and is malformed.
std::optional<Truth> parse_truth(std::string_view json, const std::string& where);
// The truth file beside a history (truth_path_for), when there is one and it is critter's.
std::optional<Truth> read_truth_for(const std::filesystem::path& history);

struct QualityMeasure {
  std::string stage;  // grouping, layout, action space, diagnosis, ...
  std::string name;
  std::string value;   // as shown
  std::string target;  // what counts as met, as shown
  bool met = false;
  bool needs_truth = true;
};

// The measures for a model, given the truth and the diagnosis when there are.
std::vector<QualityMeasure> quality_measures(const Model& model, const std::optional<Truth>& truth,
                                             const std::optional<Diagnosis>& diagnosis);

// Adjusted Rand index of two partitions of the same n items (1 for identical, about 0 for
// unrelated).
double adjusted_rand_index(const Groups& a, const Groups& b, std::size_t n);

struct ReportInputs {
  std::string history;  // the history's name, as shown
  std::optional<Truth> truth;
  std::optional<Diagnosis> diagnosis;
  std::string world_svg;  // Figure 1, when the world is known
};

std::string report_html(const Model& model, const ReportInputs& inputs);

}  // namespace critter
