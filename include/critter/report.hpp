// The report of a learning run: one self-contained HTML file (inline SVG, no network) with
// every figure, the groups, the primitives and their diagnosis, and a table of the measures of
// learning quality of DESIGN.md, each marked as met or not. Measures against the truth need a
// simulator's truth file; without one the report shows the measures that need no truth
// (stress, variance fractions, box counts). Only the report reads the truth, never the learner.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "critter/learn.hpp"

namespace critter {

struct QualityMeasure {
  std::string stage;  // grouping, layout, action space, diagnosis, ...
  std::string name;
  std::string value;   // as shown
  std::string target;  // what counts as met, as shown
  bool met = false;
  bool needs_truth = true;
};

// The measures for a model, given the truth file and the diagnosis when there are.
std::vector<QualityMeasure> quality_measures(const Model& model,
                                             const std::optional<nlohmann::json>& truth,
                                             const std::optional<nlohmann::json>& diagnosis);

// Adjusted Rand index of two partitions of the same n items (1 for identical, about 0 for
// unrelated).
double adjusted_rand_index(const Groups& a, const Groups& b, std::size_t n);

struct ReportInputs {
  std::string history;  // the history's path, as shown
  std::optional<nlohmann::json> truth;
  std::optional<nlohmann::json> diagnosis;
  std::string world_svg;  // Figure 1, when the world is known
};

std::string report_html(const Model& model, const ReportInputs& inputs);

// Writes outdir/report.html for a model learned from `history`, reading the history's truth
// file when there is one (truth_path_for), with the diagnosis and world figure if given.
void write_report(const std::filesystem::path& outdir, const Model& model,
                  const std::filesystem::path& history,
                  const std::optional<nlohmann::json>& diagnosis, const std::string& world_svg);

}  // namespace critter
