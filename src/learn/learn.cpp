// The learner's pipeline: pass 1 with its scaling passes, the sensor structure (§4.2-4.4), pass 2
// and the action spaces (§4.5-4.7), over a history source (memory or a file).
#include "critter/learn.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

#include "critter/error.hpp"
#include "learn/normalization.hpp"
#include "learn/sources.hpp"

namespace critter {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Checks what the field tables cannot: options that must agree with each other.
void check_learn_options(const LearnOptions& options) {
  check_options(options);
  const auto& s = options.statistics;
  if (!(s.value_low < s.value_high)) {
    throw InputError(
        fmt::format("value_low must be below value_high, got [{}, {}]", s.value_low, s.value_high));
  }
  const auto& g = options.grouping;
  if (!(g.sweep_low < g.sweep_high)) {
    throw InputError(
        fmt::format("sweep_low must be below sweep_high, got [{}, {}]", g.sweep_low, g.sweep_high));
  }
}

struct PassOne {
  HistoryHeader header;
  SenseStatistics statistics;
  detail::SenseRanges ranges;
};

// One pass over the history: every sensor's range, and pass 1's statistics of the senses scaled
// by [low, high] (as they are when low is empty).
PassOne pass_one(detail::HistorySource& source, const LearnOptions& options,
                 const std::vector<double>& low, const std::vector<double>& high, const char* stage,
                 const Progress& progress) {
  const auto reader = source.open();
  const std::size_t ns = reader->header().sense_count();
  PassOne out{reader->header(), SenseStatistics(ns, options.statistics, options.threads),
              detail::SenseRanges(ns)};
  HistoryChunk chunk;
  while (reader->read(chunk)) {
    out.ranges.add(chunk);
    detail::scale_senses(low, high, chunk);
    out.statistics.add(chunk);
    if (progress) progress(stage, reader->steps_read(), 0);
  }
  return out;
}

// Pass 1 and the sensor structure. With "auto" pass 1 runs on the values as they are and is
// repeated on scaled values only if some value turned out to lie outside [-1, 1]; with "minmax"
// a first pass finds the ranges.
Model learn_structure_from(detail::HistorySource& source, const LearnOptions& options,
                           const Progress& progress) {
  const auto start = std::chrono::steady_clock::now();
  const bool minmax = options.normalize == Normalize::minmax;
  std::vector<double> low, high;
  PassOne first = pass_one(source, options, low, high, minmax ? "ranges" : "pass 1", progress);
  if (minmax || (options.normalize == Normalize::automatic && first.ranges.outside_unit_range())) {
    low = first.ranges.low();
    high = first.ranges.high();
    first = pass_one(source, options, low, high, "pass 1", progress);
  }
  const double pass_seconds = seconds_since(start);
  Model model = learn_structure(first.header, first.statistics, options);
  model.timings.stages.insert(model.timings.stages.begin(), {"pass 1", pass_seconds});
  model.normalize_low = std::move(low);
  model.normalize_high = std::move(high);
  return model;
}

Model learn_from(detail::HistorySource& source, const LearnOptions& options,
                 const Progress& progress) {
  check_learn_options(options);
  Model model = learn_structure_from(source, options, progress);
  const auto reader = source.open();
  learn_actions(model, *reader, progress);
  return model;
}

}  // namespace

Model learn_structure(const HistoryHeader& header, const SenseStatistics& statistics,
                      const LearnOptions& options) {
  Model model;
  model.header = header;
  model.header.episodes = false;  // a property of the history; the model counts them
  model.steps = statistics.steps();
  model.episodes = statistics.episodes();
  model.options = options;
  const std::size_t n = statistics.sense_count();
  for (std::size_t c = 0; c < n; ++c) model.out_of_range.push_back(statistics.out_of_range(c));

  // §4.2 the metrics, §4.3 the groups.
  auto start = std::chrono::steady_clock::now();
  model.distances = sensor_distances(statistics, options.metric);
  const auto& g = options.grouping;
  model.sweep = threshold_sweep(model.distances.d, n, g.sweep_low, g.sweep_high);
  if (g.threshold) {
    model.threshold = *g.threshold;
    model.threshold_reason = "given";
  } else {
    const double diameter = model.distances.d.empty() ? 0.0
                                                      : *std::max_element(model.distances.d.begin(),
                                                                          model.distances.d.end());
    const ThresholdChoice choice = choose_threshold(model.sweep, n, g.min_group, diameter);
    model.threshold = choice.threshold;
    model.threshold_reason = choice.reason;
  }
  model.mcrt = mcrt(model.distances.d, n, model.threshold);
  model.groups = closure(model.mcrt);
  model.timings.stages.emplace_back("metrics and groups", seconds_since(start));

  // §4.4 a formation for every group big enough.
  start = std::chrono::steady_clock::now();
  for (const auto& group : model.groups) {
    if (group.size() < g.min_group) continue;
    Sensorium sensorium;
    sensorium.formation =
        formation(model.distances.d1, n, group, options.formation, options.threads);
    model.sensoria.push_back(std::move(sensorium));
  }
  model.timings.stages.emplace_back("formation", seconds_since(start));
  return model;
}

void learn_actions(Model& model, HistoryReader& history, const Progress& progress) {
  if (model.header.action_count() == 0 || model.sensoria.empty()) return;
  std::vector<MotionDetectors> detectors;
  for (const auto& s : model.sensoria) detectors.emplace_back(s.formation, model.options.motion);
  auto start = std::chrono::steady_clock::now();
  auto read = [&](HistoryChunk& chunk, std::size_t max_steps) {
    if (!history.read(chunk, max_steps)) return false;
    detail::scale_senses(model.normalize_low, model.normalize_high, chunk);
    if (progress) progress("pass 2", history.steps_read(), model.steps);
    return true;
  };
  const auto accumulators =
      accumulate_amvf(detectors, model.header.sense_count(), model.header.action_count(),
                      model.options.amvf, read, model.options.threads);
  model.timings.stages.emplace_back("pass 2", seconds_since(start));
  start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
    Sensorium& s = model.sensoria[k];
    s.isolated_units = detectors[k].isolated();
    std::size_t filled = 0;
    for (const auto& [id, box] : accumulators[k].sums()) {
      filled += box.count >= model.options.action.min_count ? 1 : 0;
    }
    if (filled < 2) {
      // Not an error: the senses are learned, only the actions are too uniform to compare.
      s.action_note = fmt::format(
          "no action space: only {} action boxes have min_count = {} steps (the actions vary "
          "too little for {} boxes per component)",
          filled, model.options.action.min_count, model.options.amvf.boxes_per_component);
      continue;
    }
    s.action_space = action_space(accumulators[k], model.options.action);
  }
  model.timings.stages.emplace_back("action space", seconds_since(start));
}

Model learn(const HistoryView& history, const LearnOptions& options, const Progress& progress) {
  const auto source = detail::memory_source(history);
  return learn_from(*source, options, progress);
}

Model learn(const History& history, const LearnOptions& options, const Progress& progress) {
  return learn(HistoryView(history), options, progress);
}

Model learn(const std::filesystem::path& history, const LearnOptions& options,
            const Progress& progress) {
  const auto source = detail::file_source({history}, options.spill, options.threads);
  return learn_from(*source, options, progress);
}

Model learn(std::span<const std::filesystem::path> histories, const LearnOptions& options,
            const Progress& progress) {
  const auto source =
      detail::file_source({histories.begin(), histories.end()}, options.spill, options.threads);
  return learn_from(*source, options, progress);
}

}  // namespace critter
