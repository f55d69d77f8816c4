// The critter command line. Exit codes: 0 success, 1 internal failure, 2 bad usage or input.
// Every error is one line on stderr. Option names are the names of the options structs' fields
// (with '-' accepted for '_').
#include <fmt/format.h>

#include <fmt/ranges.h>

#include <unistd.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <string>

#include "critter/critter.hpp"
#include "util/atomic_file.hpp"

namespace fs = std::filesystem;
using namespace critter;

namespace {

// "--name_with_underscores,--name-with-underscores", so that both spellings work.
std::string flag(std::string_view name) {
  std::string dashed(name);
  std::replace(dashed.begin(), dashed.end(), '_', '-');
  if (dashed == name) return fmt::format("--{}", name);
  return fmt::format("--{},--{}", name, dashed);
}

HistoryFormat parse_format(const std::string& format, const fs::path& output) {
  if (format == "csv") return HistoryFormat::csv;
  if (format == "npy") return HistoryFormat::npy;
  return output.extension() == ".csv" ? HistoryFormat::csv : HistoryFormat::npy;
}

// Progress on stderr, at most a few times a second, only when stderr is a terminal and not
// --quiet: stage, steps done, rate and, when the total is known, time left.
class ProgressLine {
 public:
  explicit ProgressLine(bool quiet) : active_(!quiet && ::isatty(2) != 0) {}
  ~ProgressLine() { finish(); }
  Progress callback() {
    if (!active_) return {};
    return [this](std::string_view stage, std::size_t done, std::size_t total) {
      const auto now = std::chrono::steady_clock::now();
      if (stage != stage_) {
        finish();
        stage_ = stage;
        start_ = now;
      }
      if (now - last_ < std::chrono::milliseconds(250)) return;
      last_ = now;
      const double seconds = std::chrono::duration<double>(now - start_).count();
      const double rate = seconds > 0 ? static_cast<double>(done) / seconds : 0.0;
      std::string line = fmt::format("\r{}: {} steps, {:.0f} steps/s", stage_, done, rate);
      if (total > 0 && rate > 0) {
        line += fmt::format(", {:.1f} s left",
                            static_cast<double>(total - std::min(total, done)) / rate);
      }
      fmt::print(stderr, "{}\x1b[K", line);
      shown_ = true;
    };
  }
  void finish() {
    if (shown_) fmt::print(stderr, "\r\x1b[K");
    shown_ = false;
  }

 private:
  bool active_;
  bool shown_ = false;
  std::string stage_;
  std::chrono::steady_clock::time_point start_, last_;
};

// Says where the report is and how many of its measures are met.
void print_report_summary(const fs::path& output) {
  fmt::print("  report:   {}\n", (output / "report.html").string());
}

// The built-in world to run, with the options of each kind of world.
struct WorldChoice {
  std::string name = "critter";
  CritterWorldOptions critter;
  std::string wall_contact = wall_contact_name(CritterWorldOptions{}.wall_contact);
  EyeWorldOptions eye;
  LaserWorldOptions laser;
  std::optional<double> max_turn_deg;

  // Adds the world option (`option`, e.g. "--world") and every world's options to a command.
  CLI::Option* add_to(CLI::App& sub, const std::string& option, const std::string& what) {
    CLI::Option* chosen = sub.add_option(option, name, what)->check(CLI::IsMember(world_names()));
    const char* group = "Critter and tank worlds";
    auto& o = critter;
    sub.add_option(flag("sonar_range"), o.sonar_range, "Sonar range, cells")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("smell_falloff"), o.smell_falloff, "Smell falloff distance, cells")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("body_radius"), o.body_radius, "Critter body radius, cells")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("max_turn_deg"), max_turn_deg,
                   fmt::format("Largest turn per step, degrees (critter and tank: {}; eye: {})",
                               o.max_turn_deg, eye.max_turn_deg))
        ->group(group);
    sub.add_option(flag("max_advance"), o.max_advance, "Largest advance per step, cells")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("wall_contact"), wall_contact,
                   "At a wall or obstacle: stop, slide (keep heading) or align (slide and turn "
                   "along it)")
        ->group(group)
        ->check(CLI::IsMember({"slide", "stop", "align"}))
        ->capture_default_str();
    group = "Eye world";
    auto& e = eye;
    sub.add_option(flag("retina"), e.retina, "Receptors per side of the square retina (2 to 64)")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("field_of_view"), e.field_of_view, "Side of the retina, surface units")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("texture_scale"), e.texture_scale,
                   "Lattice spacing of the coarsest texture layer, surface units")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("octaves"), e.octaves, "Texture layers (1 to 8)")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("contrast"), e.contrast, "Brightness gain before the tanh")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("texture_seed"), e.texture_seed, "Seed of the texture")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("max_shift"), e.max_shift,
                   "Largest translation per step along each eye axis, surface units")
        ->group(group)
        ->capture_default_str();
    group = "Laser world (the critter and tank flags set its body)";
    sub.add_option(flag("beams"), laser.beams, "Beams in the laser fan")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("fov_deg"), laser.fov_deg, "Angle the fan spans, degrees")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("max_range"), laser.max_range,
                   "Range beyond which a beam reads this sentinel, cells")
        ->group(group)
        ->capture_default_str();
    return chosen;
  }

  std::unique_ptr<World> make() const {
    if (name == "eye") {
      EyeWorldOptions options = eye;
      if (max_turn_deg) options.max_turn_deg = *max_turn_deg;
      return std::make_unique<EyeWorld>(options);
    }
    CritterWorldOptions options = critter;
    if (max_turn_deg) options.max_turn_deg = *max_turn_deg;
    if (name == "laser") {
      options.wall_contact = parse_wall_contact(wall_contact);
      LaserWorldOptions l = laser;
      l.body = options;
      return std::make_unique<LaserWorld>(l);
    }
    options.wall_contact = parse_wall_contact(wall_contact);
    if (name == "tank") options.motor = Motor::tank;
    if (name != "critter" && name != "tank") return make_world(name);
    return std::make_unique<CritterWorld>(options);
  }
};

struct SimulateCommand {
  WorldChoice world;
  SimulateOptions simulate;
  fs::path output;
  std::string format = "auto";
  std::optional<fs::path> figure;
  bool quiet = false;

  void add_to(CLI::App& app) {
    auto* sub = app.add_subcommand("simulate",
                                   "Run a built-in world with random actions and "
                                   "write its history and truth file");
    world.add_to(*sub, "--world", "World to simulate")->capture_default_str();
    sub->add_option("--steps", simulate.steps, "Steps to simulate (at least 2)")
        ->capture_default_str();
    sub->add_option("--seed", simulate.seed, "Seed of the start state and the actions")
        ->capture_default_str();
    sub->add_option("-o,--output", output,
                    "History to write: FILE.csv, or a folder for the NPY pair")
        ->required();
    sub->add_option("--format", format, "csv, npy, or auto (csv when the output ends in .csv)")
        ->check(CLI::IsMember({"auto", "csv", "npy"}))
        ->capture_default_str();
    sub->add_option("--figure", figure, "Also write the world figure (Figure 1) as SVG here");
    sub->add_flag("-q,--quiet", quiet, "No progress on stderr");
    sub->add_option(flag("figure_steps"), simulate.figure_steps, "Steps of path in the figure")
        ->capture_default_str();
    sub->add_option(flag("policy"), simulate.policy,
                    "Actions: uniform (random wander) or forward (mostly forward, small turns)")
        ->check(CLI::IsMember({"uniform", "forward"}))
        ->capture_default_str();
    sub->callback([this] { run(); });
  }

  void run() {
    const std::unique_ptr<World> made = world.make();
    const HistoryFormat history_format = parse_format(format, output);
    ProgressLine line(quiet);
    const Progress report = line.callback();
    SimulateProgress progress;
    if (report)
      progress = [&](std::size_t done, std::size_t total) { report("simulate", done, total); };
    const SimulateResult result =
        simulate_to_files(*made, simulate, output, history_format, figure, progress);
    line.finish();
    fmt::print(stderr, "wrote {} steps to {} and the truth to {}{}\n", result.steps,
               output.string(), truth_path_for(output).string(),
               figure ? fmt::format(" and the figure to {}", figure->string()) : "");
    if (result.truth.contains("statistics")) {
      const auto& stats = result.truth["statistics"];
      fmt::print(stderr, "blocked: {:.1f}% of advancing steps moved less than half their command\n",
                 100.0 * stats["blocked_fraction_of_advancing"].get<double>());
    }
  }
};

struct ConvertCommand {
  fs::path input;
  fs::path output;
  std::string format = "auto";

  void add_to(CLI::App& app) {
    auto* sub = app.add_subcommand("convert", "Check a history and write it in another format");
    sub->add_option("input", input, "History to read: FILE.csv or an NPY folder")->required();
    sub->add_option("-o,--output", output, "History to write: FILE.csv or an NPY folder")
        ->required();
    sub->add_option("--format", format, "csv, npy, or auto (csv when the output ends in .csv)")
        ->check(CLI::IsMember({"auto", "csv", "npy"}))
        ->capture_default_str();
    sub->callback([this] { run(); });
  }

  void run() {
    auto reader = open_history(input);
    auto writer = create_history_writer(output, reader->header(), parse_format(format, output));
    HistoryChunk chunk;
    while (reader->read(chunk)) {
      for (std::size_t row = 0; row < chunk.steps; ++row) {
        writer->write(chunk.sense(row), chunk.action(row));
      }
    }
    writer->close();
    fmt::print(stderr, "wrote {} steps to {}\n", writer->steps_written(), output.string());
  }
};

struct DiagnoseCommand {
  WorldChoice world;
  fs::path model;
  std::optional<fs::path> output;
  DiagnosisOptions options;

  void add_to(CLI::App& app) {
    auto* sub = app.add_subcommand(
        "diagnose",
        "Repeat every primitive of a model in a world: turn (with its period) or travel");
    world.add_to(*sub, "--world", "World to act in (with the options of the history's)")
        ->capture_default_str();
    sub->add_option("--model", model, "model.json written by critter learn")->required();
    sub->add_option("-o,--output", output,
                    "Where to write diagnosis.json (default: beside the model)");
    add_options(*sub, options);
    sub->callback([this] { run(); });
  }

  static void add_options(CLI::App& sub, DiagnosisOptions& o) {
    const char* group = "Diagnosis";
    sub.add_option(flag("starts"), o.starts, "Start states")->group(group)->capture_default_str();
    sub.add_option(flag("repeats"), o.repeats, "Repetitions from each start")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("diagnosis_seed"), o.seed, "Seed of the start states")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("return_fraction"), o.return_fraction,
                   "A near-return: below this fraction of the run's median distance")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("min_returns"), o.min_returns, "Returns a periodic run needs")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("cluster_tolerance"), o.cluster_tolerance,
                   "Intervals within this fraction of their median are clustered")
        ->group(group)
        ->capture_default_str();
    sub.add_option(flag("period_tolerance"), o.period_tolerance,
                   "Largest relative spread of a turn's period over the starts")
        ->group(group)
        ->capture_default_str();
  }

  void run() {
    std::ifstream in(model);
    if (!in) throw InputError(fmt::format("cannot open the model {}", model.string()));
    nlohmann::json json;
    try {
      json = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& error) {
      throw InputError(fmt::format("{}: not valid JSON: {}", model.string(), error.what()));
    }
    const auto w = world.make();
    const nlohmann::json result = diagnose_model(*w, json, options);
    const fs::path where = output ? *output : model.parent_path() / "diagnosis.json";
    write_file_atomically(where, result.dump(1) + "\n");
    print_diagnosis(result);
    fmt::print("  wrote {}\n", where.string());
  }

  static void print_diagnosis(const nlohmann::json& result) {
    for (const auto& p : result["primitives"]) {
      fmt::print("  primitive {} of PC{}: {}",
                 format_action(p["action"].get<std::vector<double>>()),
                 p["component"].get<int>() + 1, p["verdict"].get<std::string>());
      if (p["verdict"] == "turn") {
        fmt::print(", period {:.3f} steps (spread {:.2f}%)", p["period"].get<double>(),
                   100 * p["period_spread"].get<double>());
      }
      fmt::print("\n");
    }
  }
};

struct DemoCommand {
  fs::path output = "critter-demo";
  WorldChoice world_choice;
  SimulateOptions simulate;
  std::optional<std::size_t> steps;
  std::optional<std::string> policy;

  void add_to(CLI::App& app) {
    auto* sub = app.add_subcommand(
        "demo", "Run the whole method on a built-in world and write the results and report");
    sub->add_option("-o,--output", output, "Folder for the results")->capture_default_str();
    world_choice.add_to(*sub, "--world", "Built-in world")->capture_default_str();
    sub->add_option(flag("policy"), policy,
                    "Actions: uniform or forward (default: forward for the laser, else uniform)")
        ->check(CLI::IsMember({"uniform", "forward"}));
    sub->add_option("--steps", steps,
                    "Steps to simulate (default: 20000; 80000 for the eye, whose 1331 action "
                    "boxes need more)");
    sub->add_option("--seed", simulate.seed, "Seed of the simulation")->capture_default_str();
    sub->callback([this] { run(); });
  }

  void run() {
    std::error_code error;
    fs::create_directories(output, error);
    if (error) {
      throw InputError(
          fmt::format("cannot create the folder {}: {}", output.string(), error.message()));
    }
    // Simulate.
    const std::unique_ptr<World> made = world_choice.make();
    simulate.steps = steps ? *steps : world_choice.name == "eye" ? 80000 : 20000;
    simulate.policy = policy ? *policy : world_choice.name == "laser" ? "forward" : "uniform";
    World& world = *made;
    const fs::path history = output / "history.csv";
    const fs::path figure = output / "world.svg";
    const SimulateResult result =
        simulate_to_files(world, simulate, history, HistoryFormat::csv, figure);
    fmt::print("critter demo: simulated {} steps of the {} world (seed {})\n", result.steps,
               world_choice.name, simulate.seed);
    fmt::print("  history:  {}\n", history.string());
    fmt::print("  truth:    {}\n", truth_path_for(history).string());
    fmt::print("  figure 1: {}\n", figure.string());
    // Learn.
    const Model model = learn_to_folder(history, output, LearnOptions{});
    fmt::print("  groups:  ");
    for (const auto& group : model.groups) fmt::print(" ({})", fmt::join(group, " "));
    fmt::print("\n");
    for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
      const auto& space = model.sensoria[k].action_space;
      fmt::print("  sensorium {}: {} senses, {} degrees of freedom\n", k,
                 model.sensoria[k].formation.sensors.size(), space ? space->dof : 0);
    }
    fmt::print("  model:    {} (and its figures)\n", (output / "model.json").string());
    // Diagnose.
    const nlohmann::json diagnosis = diagnose_model(world, model_json(model), DiagnosisOptions{});
    write_file_atomically(output / "diagnosis.json", diagnosis.dump(1) + "\n");
    DiagnoseCommand::print_diagnosis(diagnosis);
    fmt::print("  diagnosis: {}\n", (output / "diagnosis.json").string());
    // Report.
    write_report(output, model, history, diagnosis, world.figure_svg(result.path));
    print_report_summary(output);
  }
};

struct LearnCommand {
  fs::path input;
  fs::path output;
  LearnOptions options;
  std::string threshold = "auto";
  WorldChoice diagnose_world;
  CLI::Option* diagnose_given = nullptr;
  std::size_t threads = 0;
  bool timings = false;
  DiagnosisOptions diagnosis;
  bool quiet = false;

  void add_to(CLI::App& app) {
    auto* sub = app.add_subcommand(
        "learn", "Learn a history: metrics, groups, formation, motion fields, primitive actions");
    sub->add_option("input", input, "History to learn from: FILE.csv or an NPY folder")->required();
    sub->add_option("-o,--output", output, "Folder for model.json and the figures")->required();
    auto& s = options.statistics;
    auto& g = options.grouping;
    auto& f = options.formation;
    sub->add_option(flag("normalize"), options.normalize,
                    "Scale senses to [-1, 1] first: auto (if any lies outside), minmax or none")
        ->check(CLI::IsMember({"auto", "minmax", "none"}))
        ->capture_default_str();
    sub->add_option(flag("spill"), options.spill,
                    "Parse a CSV history once, keeping it in a temporary binary file for pass 2")
        ->capture_default_str();
    sub->add_option(flag("bins"), s.bins, "Bins of each distribution (nb)")->capture_default_str();
    sub->add_option(flag("value_low"), s.value_low, "Low edge of the value histograms")
        ->capture_default_str();
    sub->add_option(flag("value_high"), s.value_high, "High edge of the value histograms")
        ->capture_default_str();
    sub->add_option(flag("threads"), threads,
                    "Threads for passes 1 and 2 and the formation (0: all cores); the model is "
                    "the same for any count")
        ->capture_default_str();
    sub->add_option(
           flag("histogram_scale"), options.metric.histogram_scale,
           "d2 and d3: relative (the paper's: largest pair 1) or absolute (total variation)")
        ->check(CLI::IsMember({"absolute", "relative"}))
        ->capture_default_str();
    sub->add_option(flag("threshold"), threshold,
                    "mcrt threshold on d, or auto (middle of the widest stable interval)")
        ->capture_default_str();
    sub->add_option(flag("min_group"), g.min_group, "Smallest group that gets a formation")
        ->capture_default_str();
    sub->add_option(flag("sweep_low"), g.sweep_low, "Lowest threshold of the sweep")
        ->capture_default_str();
    sub->add_option(flag("sweep_high"), g.sweep_high, "Highest threshold of the sweep")
        ->capture_default_str();
    sub->add_option(flag("neighbours"), f.neighbours,
                    "Neighbours per sensor in the formation graph (0: choose)")
        ->capture_default_str();
    sub->add_option(flag("init"), f.init, "Initial formation: geodesic or random")
        ->check(CLI::IsMember({"geodesic", "random"}))
        ->capture_default_str();
    sub->add_option(flag("iterations"), f.iterations, "Formation refinement iterations, at most")
        ->capture_default_str();
    sub->add_option(flag("tolerance"), f.tolerance, "Relative stress change that stops them")
        ->capture_default_str();
    sub->add_option(flag("weight_power"), f.weight_power,
                    "Pair weights in the refinement: geodesic^-weight_power")
        ->capture_default_str();
    sub->add_option(flag("seed"), f.seed, "Seed of the random initial formation")
        ->capture_default_str();
    sub->add_flag("-q,--quiet", quiet, "No progress on stderr");
    sub->add_flag("--timings", timings, "Print the seconds of every stage");
    diagnose_given = diagnose_world.add_to(
        *sub, "--diagnose", "Then diagnose the primitives in this built-in world (the history's)");
    DiagnoseCommand::add_options(*sub, diagnosis);
    auto& m = options.motion;
    auto& a = options.action;
    sub->add_option(flag("radius"), m.radius, "Motion detector neighbour radius (layout size 1)")
        ->capture_default_str();
    sub->add_option(flag("max_neighbours"), m.max_neighbours,
                    "At most this many nearest neighbours per detector (0: no limit)")
        ->capture_default_str();
    sub->add_option(flag("spatial_gradient"), m.spatial_gradient,
                    "E_x of the detectors: average (frames t-1 and t) or current (the paper's)")
        ->check(CLI::IsMember({"average", "current"}))
        ->capture_default_str();
    sub->add_option(flag("boxes_per_component"), options.amvf.boxes_per_component,
                    "Action boxes per action component")
        ->capture_default_str();
    sub->add_option(flag("min_count"), a.min_count, "Steps a box needs to enter the SVD")
        ->capture_default_str();
    sub->add_option(flag("max_components"), a.max_components, "Principal fields kept")
        ->capture_default_str();
    sub->add_option(flag("noise_factor"), a.noise_factor,
                    "A component is significant above noise_factor x the noise singular value")
        ->capture_default_str();
    sub->add_option(flag("min_relative_singular_value"), a.min_relative_singular_value,
                    "And at least this fraction of the largest singular value")
        ->capture_default_str();
    sub->add_option(flag("degenerate_ratio"), a.degenerate_ratio,
                    "Significant components this close in singular value are turned to their "
                    "sparsest action axes (1: never)")
        ->capture_default_str();
    sub->add_option(flag("min_primitive_fraction"), a.min_primitive_fraction,
                    "A primitive's box has at least this fraction of the median box count")
        ->capture_default_str();
    sub->add_option(flag("weighting"), a.weighting,
                    "SVD rows: count (each box by its count) or none (all alike, the paper's)")
        ->check(CLI::IsMember({"count", "none"}))
        ->capture_default_str();
    sub->add_option(flag("smooth"), a.smooth,
                    "Judge boxes on projections smoothed over neighbouring boxes (true/false)")
        ->capture_default_str();
    sub->add_option(flag("min_share"), a.min_share,
                    "A primitive's share of its field along its component")
        ->capture_default_str();
    sub->add_option(flag("min_strength"), a.min_strength,
                    "A primitive's strength relative to the strongest box's")
        ->capture_default_str();
    sub->add_option(flag("significance"), a.significance,
                    "A primitive's strength in standard errors")
        ->capture_default_str();
    sub->callback([this] { run(); });
  }

  void run() {
    options.statistics.threads = threads;
    options.formation.threads = threads;
    options.amvf.threads = threads;
    if (threshold != "auto") {
      double value = 0.0;
      const auto [end, error] =
          std::from_chars(threshold.data(), threshold.data() + threshold.size(), value);
      if (error != std::errc() || end != threshold.data() + threshold.size() || !(value >= 0)) {
        throw InputError(
            fmt::format("--threshold must be auto or a number >= 0, got '{}'", threshold));
      }
      options.grouping.threshold = value;
    }
    ProgressLine progress(quiet);
    const Model model = learn_to_folder(input, output, options, progress.callback());
    progress.finish();
    fmt::print("critter learn: {} steps, {} senses, {} actions\n", model.steps,
               model.header.sense_count(), model.header.action_count());
    fmt::print("  threshold {:.4f} ({})\n", model.threshold, model.threshold_reason);
    fmt::print("  {} groups:", model.groups.size());
    for (const auto& group : model.groups) fmt::print(" ({})", fmt::join(group, " "));
    fmt::print("\n");
    for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
      const Formation& f = model.sensoria[k].formation;
      fmt::print("  sensorium {}: {} senses, formation stress {:.4f} ({} neighbours)\n", k,
                 f.sensors.size(), f.stress, f.neighbours);
      if (!model.sensoria[k].action_note.empty()) {
        fmt::print("    {}\n", model.sensoria[k].action_note);
      }
      if (!model.sensoria[k].action_space) continue;
      const ActionSpace& space = *model.sensoria[k].action_space;
      fmt::print("    action space: {} degrees of freedom; variance fractions", space.dof);
      for (std::size_t c = 0; c < std::min<std::size_t>(4, space.components.size()); ++c) {
        fmt::print(" {:.3f}", space.components[c].variance_fraction);
      }
      fmt::print("\n");
      for (const Primitive& p : space.primitives) {
        fmt::print("    primitive of PC{} ({}): ({:.2f}), cosine {:.3f}\n", p.component + 1,
                   p.sign > 0 ? "+" : "-", fmt::join(p.action, ", "), p.cosine);
      }
    }
    if (model.sensoria.empty()) {
      fmt::print("  no group has min_group = {} senses: no formation\n",
                 options.grouping.min_group);
    }
    fmt::print("  wrote {}\n", (output / "model.json").string());
    if (timings) {
      for (const auto& [stage, seconds] : model.timings) {
        fmt::print("  time {}: {:.3f} s\n", stage, seconds);
      }
    }
    std::optional<nlohmann::json> result;
    if (diagnose_given->count() > 0) {
      const auto w = diagnose_world.make();
      result = diagnose_model(*w, model_json(model), diagnosis);
      write_file_atomically(output / "diagnosis.json", result->dump(1) + "\n");
      DiagnoseCommand::print_diagnosis(*result);
      fmt::print("  wrote {}\n", (output / "diagnosis.json").string());
    }
    write_report(output, model, input, result, "");
    print_report_summary(output);
  }
};

struct ImportCommand {
  fs::path log;
  fs::path output;
  CarmenImportOptions carmen;

  void add_to(CLI::App& app) {
    auto* sub = app.add_subcommand("import", "Turn a real robot log into a history");
    auto* dpslam = sub->add_subcommand("dpslam", "A DP-SLAM log (Odometry and Laser lines)");
    add_files(*dpslam);
    dpslam->callback([this] { report(import_dpslam(log, output)); });
    auto* carmen_log =
        sub->add_subcommand("carmen", "A CARMEN log (FLASER or ROBOTLASER1 scans, ODOM lines)");
    add_files(*carmen_log);
    carmen_log
        ->add_option(flag("pose"), carmen.pose,
                     "A scan's pose: scan (its own line's odometry) or odom (the last ODOM line)")
        ->check(CLI::IsMember({"scan", "odom"}))
        ->capture_default_str();
    carmen_log->callback([this] { report(import_carmen(log, output, carmen)); });
    sub->require_subcommand(1);
  }

  void add_files(CLI::App& sub) {
    sub.add_option("log", log, "The log file (gzip-compressed or not)")->required();
    sub.add_option("-o,--output", output, "History to write: FILE.csv or an NPY folder")
        ->required();
  }

  void report(const ImportResult& result) const {
    fmt::print("critter import: {} scans of {} beams from {}\n", result.steps, result.beams,
               log.string());
    fmt::print(
        "  history:  {}\n  metadata: {} (action scales: turn {:.4g} rad, advance {:.4g} m)\n",
        output.string(), import_metadata_path_for(output).string(),
        result.metadata["actions"][0]["scale"].get<double>(),
        result.metadata["actions"][1]["scale"].get<double>());
    if (result.metadata.contains("time")) {
      const auto& time = result.metadata["time"];
      fmt::print("  time: median step {:.4g} s, {} of {} steps irregular\n",
                 time["median_step"].get<double>(), time["irregular_steps"].get<std::size_t>(),
                 result.steps - 1);
    }
  }
};

struct InfoCommand {
  fs::path input;

  void add_to(CLI::App& app) {
    auto* sub = app.add_subcommand("info", "Check a history and print its size and value ranges");
    sub->add_option("input", input, "History to read: FILE.csv or an NPY folder")->required();
    sub->callback([this] { run(); });
  }

  void run() {
    auto reader = open_history(input);
    const HistoryHeader& header = reader->header();
    const std::size_t ns = header.sense_count(), na = header.action_count();
    std::vector<double> low(ns + na, std::numeric_limits<double>::infinity());
    std::vector<double> high(ns + na, -std::numeric_limits<double>::infinity());
    HistoryChunk chunk;
    while (reader->read(chunk)) {
      for (std::size_t row = 0; row < chunk.steps; ++row) {
        for (std::size_t c = 0; c < ns; ++c) {
          low[c] = std::min(low[c], chunk.sense(row)[c]);
          high[c] = std::max(high[c], chunk.sense(row)[c]);
        }
        for (std::size_t c = 0; c < na; ++c) {
          low[ns + c] = std::min(low[ns + c], chunk.action(row)[c]);
          high[ns + c] = std::max(high[ns + c], chunk.action(row)[c]);
        }
      }
    }
    fmt::print("{}: {} steps, {} senses, {} actions\n", input.string(), reader->steps_read(), ns,
               na);
    for (std::size_t c = 0; c < ns + na; ++c) {
      const bool sense = c < ns;
      fmt::print("  {:>3} {:<16} {:>12.6g} .. {:<12.6g}\n", sense ? c : c - ns,
                 sense ? header.senses[c] : header.actions[c - ns], low[c], high[c]);
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app("critter: learn an uninterpreted sensorimotor apparatus (Pierce 1991)", "critter");
  app.require_subcommand(1);
  SimulateCommand simulate;
  DemoCommand demo;
  ConvertCommand convert;
  InfoCommand info;
  LearnCommand learn;
  DiagnoseCommand diagnose;
  ImportCommand import;
  simulate.add_to(app);
  import.add_to(app);
  learn.add_to(app);
  diagnose.add_to(app);
  demo.add_to(app);
  convert.add_to(app);
  info.add_to(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::string message = e.what();
    std::replace(message.begin(), message.end(), '\n', ' ');
    fmt::print(stderr, "critter: {}; see 'critter --help'\n", message);
    return 2;
  } catch (const InputError& e) {
    fmt::print(stderr, "critter: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    fmt::print(stderr, "critter: internal error: {}\n", e.what());
    return 1;
  }
  return 0;
}
