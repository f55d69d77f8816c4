#include "critter/learn.hpp"

#include <fmt/format.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <thread>
#include <tuple>

#include "critter/error.hpp"
#include "util/atomic_file.hpp"
#include "util/svg.hpp"

namespace critter {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

Model learn_structure(const HistoryHeader& header, const SenseStatistics& statistics,
                      const LearnOptions& options) {
  Model model;
  model.header = header;
  model.steps = statistics.steps();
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

  model.timings.emplace_back("metrics and groups", seconds_since(start));
  start = std::chrono::steady_clock::now();
  // §4.4 a formation for every group big enough.
  for (const auto& group : model.groups) {
    if (group.size() < g.min_group) continue;
    Sensorium sensorium;
    sensorium.formation = formation(model.distances.d1, n, group, options.formation);
    model.sensoria.push_back(std::move(sensorium));
  }
  model.timings.emplace_back("formation", seconds_since(start));
  return model;
}

namespace {

// Maps every sense of a chunk to [-1, 1] with the model's scaling, if it has one.
void normalize_chunk(const Model& model, HistoryChunk& chunk) {
  if (model.normalize_low.empty()) return;
  const std::size_t ns = chunk.sense_count;
  for (std::size_t r = 0; r < chunk.steps; ++r) {
    for (std::size_t c = 0; c < ns; ++c) {
      double& v = chunk.senses[r * ns + c];
      const double span = model.normalize_high[c] - model.normalize_low[c];
      v = span > 0.0 ? 2.0 * (v - model.normalize_low[c]) / span - 1.0 : 0.0;
    }
  }
}

// A history parsed once and kept in a binary file, each step's senses then its actions as
// doubles, so that later passes need not parse text again. The file lives in the temporary
// directory and is removed with the object.
class Spill {
 public:
  // An unusable spill (no writable temporary directory) leaves ok() false.
  Spill() {
    std::error_code error;
    const auto folder = std::filesystem::temp_directory_path(error);
    if (error) return;
    std::string name = (folder / "critter-spill-XXXXXX").string();
    const int fd = ::mkstemp(name.data());
    if (fd < 0) return;
    file_ = ::fdopen(fd, "w+b");
    if (file_ == nullptr) {
      ::close(fd);
      std::filesystem::remove(name, error);
      return;
    }
    path_ = name;
    std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  }
  ~Spill() {
    if (file_ != nullptr) std::fclose(file_);
    std::error_code error;
    if (!path_.empty()) std::filesystem::remove(path_, error);
  }
  Spill(const Spill&) = delete;
  Spill& operator=(const Spill&) = delete;

  bool ok() const { return file_ != nullptr && !failed_; }
  void write(const HistoryChunk& chunk) {
    if (!ok()) return;
    row_.resize(chunk.sense_count + chunk.action_count);
    for (std::size_t r = 0; r < chunk.steps; ++r) {
      const auto s = chunk.sense(r);
      const auto a = chunk.action(r);
      std::copy(s.begin(), s.end(), row_.begin());
      std::copy(a.begin(), a.end(), row_.begin() + static_cast<long>(s.size()));
      failed_ =
          failed_ || std::fwrite(row_.data(), sizeof(double), row_.size(), file_) != row_.size();
    }
    steps_ += chunk.steps;
  }
  // Whether the whole history went in.
  bool finish() {
    failed_ = failed_ || !ok() || std::fflush(file_) != 0;
    return ok();
  }
  std::size_t steps() const { return steps_; }
  std::FILE* file() const { return file_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::FILE* file_ = nullptr;
  std::filesystem::path path_;
  std::vector<double> row_;
  std::size_t steps_ = 0;
  bool failed_ = false;
};

class SpillReader final : public HistoryReader {
 public:
  SpillReader(const Spill& spill, const HistoryHeader& header, const std::filesystem::path& source)
      : HistoryReader(source), spill_(spill) {
    header_ = header;
    std::fseek(spill_.file(), 0, SEEK_SET);
  }
  bool read(HistoryChunk& chunk, std::size_t max_steps) override {
    const std::size_t ns = header_.sense_count(), na = header_.action_count();
    const std::size_t steps = std::min(max_steps, spill_.steps() - steps_read_);
    chunk.first = steps_read_;
    chunk.steps = steps;
    chunk.sense_count = ns;
    chunk.action_count = na;
    chunk.senses.resize(steps * ns);
    chunk.actions.resize(steps * na);
    if (steps == 0) return false;
    buffer_.resize(steps * (ns + na));
    if (std::fread(buffer_.data(), sizeof(double), buffer_.size(), spill_.file()) !=
        buffer_.size()) {
      throw std::runtime_error("the spill file of " + path_.string() + " could not be read back");
    }
    for (std::size_t r = 0; r < steps; ++r) {
      const double* row = buffer_.data() + r * (ns + na);
      std::copy(row, row + ns, chunk.senses.begin() + static_cast<long>(r * ns));
      std::copy(row + ns, row + ns + na, chunk.actions.begin() + static_cast<long>(r * na));
    }
    steps_read_ += steps;
    return true;
  }

 private:
  const Spill& spill_;
  std::vector<double> buffer_;
};

// Opens a history to read with `threads` threads (0: all cores). A CSV is parsed by that many,
// and with more than one it is also read ahead on a thread of its own while the pass works on
// the chunk before, in chunks of about 4 MB (2^19 values). Binary files need neither.
std::unique_ptr<HistoryReader> read_ahead(const std::filesystem::path& history,
                                          std::size_t threads) {
  std::unique_ptr<HistoryReader> reader = open_history(history);
  if (threads == 0) threads = std::thread::hardware_concurrency();
  if (history_format_of(history) != HistoryFormat::csv || threads <= 1) return reader;
  reader->set_threads(threads);
  const std::size_t width = reader->header().sense_count() + reader->header().action_count();
  return prefetch_history(std::move(reader),
                          std::clamp<std::size_t>((1u << 19) / width, 16, kDefaultChunkSteps));
}

// Pass 1 over a history file (see learn_structure); with a spill, the file is parsed once and
// every later pass reads the spill.
Model learn_structure_from(const std::filesystem::path& history, const LearnOptions& options,
                           const Progress& progress, Spill* spill);

}  // namespace

Model learn_structure(const std::filesystem::path& history, const LearnOptions& options,
                      const Progress& progress) {
  return learn_structure_from(history, options, progress, nullptr);
}

namespace {

Model learn_structure_from(const std::filesystem::path& history, const LearnOptions& options,
                           const Progress& progress, Spill* spill) {
  if (options.normalize != "auto" && options.normalize != "none" && options.normalize != "minmax") {
    throw InputError(
        fmt::format("normalize '{}' is not one of: auto, none, minmax", options.normalize));
  }
  // Pass 1, keeping every sensor's range. With "auto" it runs on the values as they are and is
  // repeated on scaled values only if some value turned out to lie outside [-1, 1]; with
  // "minmax" a first pass finds the ranges.
  std::vector<double> low, high;
  HistoryChunk chunk;
  HistoryHeader read_header;
  const auto pass = [&](const Model& scaling, const char* stage) {
    const bool again = spill != nullptr && spill->steps() > 0;
    std::unique_ptr<HistoryReader> reader;
    if (again) {
      reader = std::make_unique<SpillReader>(*spill, read_header, history);
    } else {
      reader = read_ahead(history, options.statistics.threads);
    }
    read_header = reader->header();
    const std::size_t ns = reader->header().sense_count();
    low.assign(ns, std::numeric_limits<double>::infinity());
    high.assign(ns, -std::numeric_limits<double>::infinity());
    SenseStatistics statistics(ns, options.statistics);
    while (reader->read(chunk)) {
      for (std::size_t r = 0; r < chunk.steps; ++r) {
        for (std::size_t c = 0; c < ns; ++c) {
          low[c] = std::min(low[c], chunk.senses[r * ns + c]);
          high[c] = std::max(high[c], chunk.senses[r * ns + c]);
        }
      }
      if (spill != nullptr && !again) spill->write(chunk);
      normalize_chunk(scaling, chunk);
      statistics.add(chunk);
      if (progress) progress(stage, reader->steps_read(), 0);
    }
    // A spill that failed (a full disk) is dropped: later passes parse the file again.
    if (spill != nullptr && !again && !spill->finish()) spill = nullptr;
    return std::make_pair(reader->header(), std::move(statistics));
  };
  Model scaling;
  const auto pass_start = std::chrono::steady_clock::now();
  auto [header, statistics] = pass(scaling, options.normalize == "minmax" ? "ranges" : "pass 1");
  const bool outside = std::any_of(low.begin(), low.end(), [](double v) { return v < -1.0; }) ||
                       std::any_of(high.begin(), high.end(), [](double v) { return v > 1.0; });
  if (options.normalize == "minmax" || (options.normalize == "auto" && outside)) {
    scaling.normalize_low = low;
    scaling.normalize_high = high;
    std::tie(header, statistics) = pass(scaling, "pass 1");
  }
  const double pass_seconds = seconds_since(pass_start);
  Model model = learn_structure(header, statistics, options);
  model.timings.insert(model.timings.begin(), {"pass 1", pass_seconds});
  model.normalize_low = std::move(scaling.normalize_low);
  model.normalize_high = std::move(scaling.normalize_high);
  return model;
}

}  // namespace

void learn_actions(Model& model, HistoryReader& history, const Progress& progress) {
  if (model.header.action_count() == 0 || model.sensoria.empty()) return;
  std::vector<MotionDetectors> detectors;
  for (const auto& s : model.sensoria) detectors.emplace_back(s.formation, model.options.motion);
  auto start = std::chrono::steady_clock::now();
  auto read = [&](HistoryChunk& chunk, std::size_t max_steps) {
    if (!history.read(chunk, max_steps)) return false;
    normalize_chunk(model, chunk);
    if (progress) progress("pass 2", history.steps_read(), model.steps);
    return true;
  };
  const auto accumulators = accumulate_amvf(detectors, model.header.sense_count(),
                                            model.header.action_count(), model.options.amvf, read);
  model.timings.emplace_back("pass 2", seconds_since(start));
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
  model.timings.emplace_back("action space", seconds_since(start));
}

Model learn(const std::filesystem::path& history, const LearnOptions& options,
            const Progress& progress) {
  // A CSV history is parsed once: pass 1 keeps the values in a binary spill for pass 2.
  std::optional<Spill> spill;
  if (options.spill && history_format_of(history) == HistoryFormat::csv) spill.emplace();
  Spill* kept = spill && spill->ok() ? &*spill : nullptr;
  Model model = learn_structure_from(history, options, progress, kept);
  std::unique_ptr<HistoryReader> second;
  if (kept != nullptr && kept->ok() && kept->steps() == model.steps) {
    second = std::make_unique<SpillReader>(*kept, model.header, history);
  } else {
    second = read_ahead(history, options.amvf.threads);
  }
  learn_actions(model, *second, progress);
  return model;
}

nlohmann::json parameters_json(const LearnOptions& options) {
  const auto& s = options.statistics;
  const auto& g = options.grouping;
  const auto& f = options.formation;
  nlohmann::json threshold = "auto";
  if (g.threshold) threshold = *g.threshold;
  return {{"normalize", options.normalize},
          {"bins", s.bins},
          {"value_low", s.value_low},
          {"value_high", s.value_high},
          {"histogram_scale", options.metric.histogram_scale},
          {"threshold", threshold},
          {"min_group", g.min_group},
          {"sweep_low", g.sweep_low},
          {"sweep_high", g.sweep_high},
          {"neighbours", f.neighbours},
          {"init", f.init},
          {"iterations", f.iterations},
          {"tolerance", f.tolerance},
          {"weight_power", f.weight_power},
          {"seed", f.seed},
          {"radius", options.motion.radius},
          {"max_neighbours", options.motion.max_neighbours},
          {"spatial_gradient", options.motion.spatial_gradient},
          {"boxes_per_component", options.amvf.boxes_per_component},
          {"min_count", options.action.min_count},
          {"max_components", options.action.max_components},
          {"noise_factor", options.action.noise_factor},
          {"min_relative_singular_value", options.action.min_relative_singular_value},
          {"min_share", options.action.min_share},
          {"min_strength", options.action.min_strength},
          {"significance", options.action.significance},
          {"degenerate_ratio", options.action.degenerate_ratio},
          {"weighting", options.action.weighting},
          {"min_primitive_fraction", options.action.min_primitive_fraction},
          {"smooth", options.action.smooth}};
}

namespace {

nlohmann::json matrix_json(const std::vector<double>& m, std::size_t n) {
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t i = 0; i < n; ++i) {
    rows.push_back(std::vector<double>(m.begin() + static_cast<long>(i * n),
                                       m.begin() + static_cast<long>((i + 1) * n)));
  }
  return rows;
}

nlohmann::json points_json(const std::vector<Point>& points) {
  nlohmann::json out = nlohmann::json::array();
  for (const Point& p : points) out.push_back({p[0], p[1]});
  return out;
}

}  // namespace

namespace {

nlohmann::json action_space_json(const ActionSpace& space) {
  nlohmann::json amvf = nlohmann::json::array();
  for (const auto& b : space.amvf) {
    amvf.push_back({{"center", b.center},
                    {"count", b.count},
                    {"field", b.field},
                    {"used", b.used},
                    {"standard_error", b.standard_error},
                    {"coefficients", b.coefficients},
                    {"explained", b.explained}});
  }
  nlohmann::json components = nlohmann::json::array();
  for (const auto& c : space.components) {
    components.push_back({{"singular_value", c.singular_value},
                          {"variance_fraction", c.variance_fraction},
                          {"field", c.field}});
  }
  nlohmann::json primitives = nlohmann::json::array();
  for (const auto& p : space.primitives) {
    primitives.push_back({{"component", p.component},
                          {"action", p.action},
                          {"sign", p.sign},
                          {"cosine", p.cosine},
                          {"share", p.share},
                          {"strength", p.strength}});
  }
  return {{"boxes_per_component", space.boxes_per_component},
          {"amvf", amvf},
          {"mean_field", space.mean_field},
          {"components", components},
          {"primitives", primitives},
          {"noise_singular_value", space.noise_singular_value},
          {"significant_components", space.significant},
          {"rotated_components", space.rotated},
          {"dof", space.dof}};
}

}  // namespace

nlohmann::json model_json(const Model& model) {
  const std::size_t n = model.distances.n;
  nlohmann::json sweep = nlohmann::json::array();
  for (const auto& s : model.sweep) {
    sweep.push_back({{"from", s.from}, {"to", s.to}, {"groups", s.groups}, {"largest", s.largest}});
  }
  nlohmann::json sensoria = nlohmann::json::array();
  for (const auto& s : model.sensoria) {
    const Formation& f = s.formation;
    sensoria.push_back({{"sensors", f.sensors},
                        {"positions", points_json(f.positions)},
                        {"stress", f.stress},
                        {"initial_positions", points_json(f.initial)},
                        {"neighbours", f.neighbours},
                        {"iterations", f.iterations},
                        {"isolated_units", s.isolated_units}});
    if (s.action_space) sensoria.back()["action_space"] = action_space_json(*s.action_space);
    if (!s.action_note.empty()) sensoria.back()["action_space_note"] = s.action_note;
  }
  return {{"format", "critter-model"},
          {"version", 1},
          {"senses", model.header.senses},
          {"actions", model.header.actions},
          {"steps", model.steps},
          {"parameters", parameters_json(model.options)},
          {"distance",
           {{"d1", matrix_json(model.distances.d1, n)},
            {"d2", matrix_json(model.distances.d2, n)},
            {"d3", matrix_json(model.distances.d3, n)},
            {"d", matrix_json(model.distances.d, n)}}},
          {"threshold", {{"used", model.threshold}, {"reason", model.threshold_reason}}},
          {"threshold_sweep", sweep},
          {"mcrt", model.mcrt},
          {"groups", model.groups},
          {"sensoria", sensoria},
          {"out_of_range", model.out_of_range},
          {"normalization", model.normalize_low.empty()
                                ? nlohmann::json{{"method", "none"}}
                                : nlohmann::json{{"method", "minmax"},
                                                 {"low", model.normalize_low},
                                                 {"high", model.normalize_high}}}};
}

namespace {

constexpr const char* kFont = "font-family:sans-serif;font-size:11px";

// A colour from white (0) to dark blue (1).
std::string shade(double value) {
  const double v = std::clamp(value, 0.0, 1.0);
  const auto channel = [&](double low, double high) {
    return static_cast<int>(std::lround(high + (low - high) * v));
  };
  return fmt::format("#{:02x}{:02x}{:02x}", channel(20, 255), channel(50, 255), channel(120, 255));
}

}  // namespace

std::string distance_figure(const Model& model) {
  const std::size_t n = model.distances.n;
  // At most 120 cells a side: larger matrices are shown as means over blocks of senses, so
  // that the figure of a 32 x 32 retina stays small (4 x 1024^2 cells would be 380 MB of SVG).
  constexpr std::size_t kMostCells = 120;
  const std::size_t block = (n + kMostCells - 1) / std::max<std::size_t>(kMostCells, 1);
  const std::size_t cells = block > 0 ? (n + block - 1) / block : 0;
  const double cell =
      std::max(2.0, std::min(14.0, 240.0 / static_cast<double>(std::max<std::size_t>(cells, 1))));
  const double side = cell * static_cast<double>(cells);
  const double gap = 40.0;
  Svg svg(4 * (side + gap) + gap, side + 90);
  svg.text(gap, 18, "Intersensor distances (white 0, dark 1; d scaled by 1/sqrt 3)", kFont);
  const std::pair<const char*, const std::vector<double>*> panels[] = {{"d1", &model.distances.d1},
                                                                       {"d2", &model.distances.d2},
                                                                       {"d3", &model.distances.d3},
                                                                       {"d", &model.distances.d}};
  double left = gap;
  for (const auto& [name, matrix] : panels) {
    const double scale = std::string(name) == "d" ? 1.0 / std::sqrt(3.0) : 1.0;
    svg.text(left, 40, name, "font-family:sans-serif;font-size:13px;font-weight:bold");
    for (std::size_t a = 0; a < cells; ++a) {
      for (std::size_t b = 0; b < cells; ++b) {
        double sum = 0.0;
        std::size_t count = 0;
        for (std::size_t i = a * block; i < std::min(n, (a + 1) * block); ++i) {
          for (std::size_t j = b * block; j < std::min(n, (b + 1) * block); ++j) {
            sum += (*matrix)[i * n + j];
            ++count;
          }
        }
        svg.rect(left + cell * static_cast<double>(b), 50 + cell * static_cast<double>(a), cell,
                 cell, "stroke:none;fill:" + shade(sum / static_cast<double>(count) * scale));
      }
    }
    if (cell >= 8 && block == 1) {
      for (std::size_t i = 0; i < n; ++i) {
        svg.text(left - 14, 50 + cell * (static_cast<double>(i) + 0.8), std::to_string(i),
                 "font-family:sans-serif;font-size:7px");
      }
    }
    left += side + gap;
  }
  svg.text(gap, side + 75,
           block == 1 ? fmt::format("{} senses; row and column k are sense k", n)
                      : fmt::format("{} senses; each cell is the mean over {} x {} senses (cell k: "
                                    "senses {} k to {} k + {})",
                                    n, block, block, block, block, block - 1),
           kFont);
  return svg.str();
}

std::string sweep_figure(const Model& model) {
  const double width = 560, height = 260, left = 50, top = 30, bottom = 40;
  const auto& sweep = model.sweep;
  const double low = model.options.grouping.sweep_low;
  const double high = model.options.grouping.sweep_high;
  const double n = static_cast<double>(std::max<std::size_t>(model.distances.n, 1));
  const double plot_w = width - left - 20, plot_h = height - top - bottom;
  auto x = [&](double th) { return left + (th - low) / (high - low) * plot_w; };
  auto y = [&](double count) { return top + plot_h * (1.0 - count / n); };
  Svg svg(width, height);
  svg.text(left, 18,
           fmt::format("Threshold sweep: groups (blue) and largest group (orange); chosen {:.3f}",
                       model.threshold),
           kFont);
  svg.rect(left, top, plot_w, plot_h, "fill:none;stroke:#888");
  // The interval that holds the chosen threshold, shaded.
  for (const auto& s : sweep) {
    if (model.threshold >= s.from && model.threshold < s.to) {
      svg.rect(x(s.from), top, x(s.to) - x(s.from), plot_h, "fill:#fde8c8;stroke:none");
    }
  }
  std::vector<std::pair<double, double>> groups, largest;
  for (const auto& s : sweep) {
    const double g = static_cast<double>(s.groups.size());
    const double l = static_cast<double>(s.largest);
    groups.emplace_back(x(s.from), y(g));
    groups.emplace_back(x(s.to), y(g));
    largest.emplace_back(x(s.from), y(l));
    largest.emplace_back(x(s.to), y(l));
  }
  svg.polyline(groups, "fill:none;stroke:#2a5db0;stroke-width:2");
  svg.polyline(largest, "fill:none;stroke:#e07b00;stroke-width:2");
  svg.line(x(model.threshold), top, x(model.threshold), top + plot_h,
           "stroke:#c0392b;stroke-width:1.5;stroke-dasharray:4 3");
  for (double th = low; th <= high + 1e-9; th += 0.25) {
    svg.text(x(th) - 8, top + plot_h + 16, fmt::format("{:.2f}", th), kFont);
  }
  svg.text(left + plot_w / 2 - 30, height - 6, "threshold on d", kFont);
  svg.text(4, top + 8, fmt::format("{:.0f}", n), kFont);
  svg.text(4, top + plot_h, "0", kFont);
  return svg.str();
}

std::string formation_figure(const Model& model, std::size_t sensorium) {
  const Formation& f = model.sensoria.at(sensorium).formation;
  const double panel = 300, gap = 30;
  Svg svg(2 * panel + 3 * gap, panel + 70);
  svg.text(gap, 18,
           fmt::format("Formation of sensorium {} ({} senses): initial and final layout, stress "
                       "{:.4f}",
                       sensorium, f.sensors.size(), f.stress),
           kFont);
  const auto draw = [&](const std::vector<Point>& points, double left, const char* title) {
    svg.text(left, 40, title, "font-family:sans-serif;font-size:12px;font-weight:bold");
    svg.rect(left, 48, panel, panel, "fill:#fbfbf8;stroke:#bbb");
    // Positions are centred with largest distance 1: they fit in [-1, 1]^2 scaled to the panel.
    const auto px = [&](const Point& p) { return left + panel / 2 + p[0] * panel * 0.45; };
    const auto py = [&](const Point& p) { return 48 + panel / 2 - p[1] * panel * 0.45; };
    const bool labels = points.size() <= 64;
    for (std::size_t k = 0; k < points.size(); ++k) {
      svg.circle(px(points[k]), py(points[k]), labels ? 3 : 1.5, "fill:#2a5db0");
      if (labels) {
        svg.text(px(points[k]) + 4, py(points[k]) - 3, std::to_string(f.sensors[k]),
                 "font-family:sans-serif;font-size:9px");
      }
    }
  };
  draw(f.initial, gap, "initial");
  draw(f.positions, 2 * gap + panel, "final");
  return svg.str();
}

Model learn_to_folder(const std::filesystem::path& history, const std::filesystem::path& outdir,
                      const LearnOptions& options, const Progress& progress) {
  Model model = learn(history, options, progress);
  std::error_code error;
  std::filesystem::create_directories(outdir, error);
  if (error) {
    throw InputError(
        fmt::format("cannot create the folder {}: {}", outdir.string(), error.message()));
  }
  // Every file is written under a temporary name first; all are moved into place at the end.
  std::vector<std::unique_ptr<AtomicFile>> files;
  const auto add = [&](const std::string& name, const std::string& text) {
    files.push_back(std::make_unique<AtomicFile>(outdir / name));
    files.back()->write(text);
  };
  add("model.json", model_json(model).dump(1) + "\n");
  add("distance.svg", distance_figure(model));
  add("sweep.svg", sweep_figure(model));
  for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
    add(fmt::format("formation_{}.svg", k), formation_figure(model, k));
    if (!model.sensoria[k].action_space) continue;
    add(fmt::format("amvf_{}.svg", k), amvf_figure(model, k));
    add(fmt::format("components_{}.svg", k), components_figure(model, k));
    add(fmt::format("spectrum_{}.svg", k), spectrum_figure(model, k));
    add(fmt::format("coefficients_{}.svg", k), coefficient_figure(model, k));
  }
  for (auto& file : files) file->commit();
  return model;
}

}  // namespace critter
