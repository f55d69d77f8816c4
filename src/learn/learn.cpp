// The learner's pipeline: pass 1 with its scaling passes, the sensor structure (§4.2-4.4), pass 2
// and the action spaces (§4.5-4.7), over a history source (memory or a file).
#include "critter/learn.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <optional>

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

// Reads the whole history once, handing every chunk to work and telling progress the stage.
template <class Work>
HistoryHeader read_pass(detail::HistorySource& source, const char* stage, const Progress& progress,
                        Work&& work) {
  const auto reader = source.open();
  HistoryChunk chunk;
  while (reader->read(chunk)) {
    work(chunk);
    if (progress) progress(stage, reader->steps_read(), 0);
  }
  return reader->header();
}

// The scaling of every sense (docs/method.md, "Scaling senses"): its kind, then its sentinel and
// fences from the fine histograms (one more pass) when it is scaled robustly or its sentinels
// are to be missing.
std::vector<SenseScaling> choose_scaling(detail::HistorySource& source, const LearnOptions& options,
                                         const detail::SenseRanges& ranges,
                                         const Progress& progress) {
  const std::size_t ns = ranges.sense_count();
  ScalingKind kind = ScalingKind::none;
  if (options.normalize == Normalize::minmax) kind = ScalingKind::minmax;
  if (options.normalize == Normalize::automatic && ranges.outside_unit_range()) {
    kind = ScalingKind::robust;
  }
  std::vector<SenseScaling> scaling(ns);
  if (kind == ScalingKind::minmax) {
    for (std::size_t c = 0; c < ns; ++c) {
      scaling[c].kind = kind;
      scaling[c].low = ranges.low()[c];
      scaling[c].high = ranges.high()[c];
    }
  }
  if (kind != ScalingKind::robust && options.sentinel_mode != SentinelMode::missing) {
    return scaling;
  }
  detail::SenseHistograms histograms(ranges);
  read_pass(source, "sentinels", progress, [&](const HistoryChunk& c) { histograms.add(c); });
  std::vector<SenseScaling> found = detail::find_sentinels(histograms);
  if (kind == ScalingKind::robust) return detail::robust_scaling(histograms, found, options.fence);
  for (std::size_t c = 0; c < ns; ++c) {
    scaling[c].sentinel = found[c].sentinel;
    scaling[c].sentinel_edge = found[c].sentinel_edge;
    scaling[c].sentinel_share = found[c].sentinel_share;
  }
  return scaling;
}

// Pass 1 and the sensor structure. Pass 1 runs on the values as they are and finds every
// sensor's range; its statistics are kept while they may be the final ones (with auto, until a
// value lies outside [-1, 1]; never with minmax). When the senses are scaled, pass 1 is repeated
// on the scaled values, after the histogram pass that finds the sentinels and fences.
Model learn_structure_from(detail::HistorySource& source, const LearnOptions& options,
                           const Progress& progress) {
  const auto start = std::chrono::steady_clock::now();
  std::optional<detail::SenseRanges> ranges;
  std::optional<SenseStatistics> statistics;
  std::optional<ActionMagnitudes> magnitudes;
  bool raw_usable = options.normalize != Normalize::minmax;
  const HistoryHeader header =
      read_pass(source, raw_usable ? "pass 1" : "ranges", progress, [&](const HistoryChunk& c) {
        if (!ranges) {
          ranges.emplace(c.sense_count);
          statistics.emplace(c.sense_count, options.statistics, options.threads);
          magnitudes.emplace(c.action_count);
        }
        ranges->add(c);
        magnitudes->add(c);
        if (raw_usable && options.normalize == Normalize::automatic &&
            ranges->outside_unit_range()) {
          raw_usable = false;
        }
        if (raw_usable) statistics->add(c);
      });
  const std::size_t ns = header.sense_count();
  if (!ranges) {
    ranges.emplace(ns);
    statistics.emplace(ns, options.statistics, options.threads);
  }
  std::vector<SenseScaling> scaling = choose_scaling(source, options, *ranges, progress);
  if (!raw_usable || detail::scaling_changes_values(scaling, options.sentinel_mode)) {
    statistics.emplace(ns, options.statistics, options.threads);
    read_pass(source, "pass 1", progress, [&](HistoryChunk& c) {
      detail::apply_scaling(scaling, options.sentinel_mode, c);
      statistics->add(c);
    });
  }
  const double pass_seconds = seconds_since(start);
  Model model = learn_structure(header, *statistics, options);
  model.timings.stages.insert(model.timings.stages.begin(), {"pass 1", pass_seconds});
  model.normalization = std::move(scaling);
  if (magnitudes && options.amvf.box_range == BoxRange::automatic) {
    const auto box_ranges = magnitudes->box_ranges(options.amvf.boxes_per_component);
    if (std::any_of(box_ranges.begin(), box_ranges.end(), [](double r) { return r != 1.0; })) {
      model.box_ranges = box_ranges;
    }
  }
  return model;
}

// Groups of the live senses (indices into `senses`) in the indices of all senses.
Groups in_senses(const Groups& groups, const std::vector<std::size_t>& senses) {
  Groups out;
  for (const auto& group : groups) {
    std::vector<std::size_t> members;
    for (std::size_t k : group) members.push_back(senses[k]);
    out.push_back(std::move(members));
  }
  return out;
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

  model.normalization.assign(n, SenseScaling{});
  // Senses that never changed carry no information: they take no part in the grouping.
  std::vector<bool> live(n, true);
  std::vector<std::size_t> alive;  // the live senses, in order
  for (std::size_t c = 0; c < n; ++c) {
    live[c] = statistics.minimum(c) < statistics.maximum(c);
    (live[c] ? alive : model.dead).push_back(c);
  }

  // §4.2 the metrics, §4.3 the groups, among the live senses.
  auto start = std::chrono::steady_clock::now();
  model.distances =
      sensor_distances(statistics, options.metric, model.dead.empty() ? std::vector<bool>{} : live);
  const std::size_t m = alive.size();
  std::vector<double> d(m * m);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < m; ++j) d[i * m + j] = model.distances.d[alive[i] * n + alive[j]];
  }
  const auto& g = options.grouping;
  model.sweep = threshold_sweep(d, m, g.sweep_low, g.sweep_high);
  if (g.threshold) {
    model.threshold = *g.threshold;
    model.threshold_reason = "given";
  } else {
    const double diameter = d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
    const ThresholdChoice choice = choose_threshold(model.sweep, m, g.min_group, diameter);
    model.threshold = choice.threshold;
    model.threshold_reason = choice.reason;
  }
  for (auto& interval : model.sweep) interval.groups = in_senses(interval.groups, alive);
  const Groups related = mcrt(d, m, model.threshold);
  model.mcrt.assign(n, {});
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j : related[i]) model.mcrt[alive[i]].push_back(alive[j]);
  }
  model.groups = in_senses(closure(related), alive);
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
  const bool scaled =
      detail::scaling_changes_values(model.normalization, model.options.sentinel_mode);
  auto read = [&](HistoryChunk& chunk, std::size_t max_steps) {
    if (!history.read(chunk, max_steps)) return false;
    if (scaled) detail::apply_scaling(model.normalization, model.options.sentinel_mode, chunk);
    if (progress) progress("pass 2", history.steps_read(), model.steps);
    return true;
  };
  const auto accumulators =
      accumulate_amvf(detectors, model.header.sense_count(), model.header.action_count(),
                      model.options.amvf, read, model.options.threads, model.box_ranges);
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
