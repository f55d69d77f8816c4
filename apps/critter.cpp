// The critter command line. Exit codes: 0 success, 1 internal failure, 2 bad usage or input.
// Every error is one line on stderr. The flags of the options are the names of their field
// tables (critter/options.hpp), with '-' accepted for '_'.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <unistd.h>
#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <thread>

#include "critter/critter.hpp"
#include "learn/ceilings.hpp"
#include "learn/team.hpp"
#include "report/figures.hpp"
#include "team.hpp"
#include "util/atomic_file.hpp"
#include "util/cleanup.hpp"
#include "util/huge_pages.hpp"
#include "util/threads.hpp"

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

// Adds every option of an options struct's field table to a command, under the headings of its
// parts. The options refer to `options`, which must outlive the command.
template <class O>
void add_options(CLI::App& sub, O& options, const std::string& heading) {
  for (const TextOption& option : text_options(options)) {
    const std::string group = option.group.empty() ? heading : std::string(option.group);
    sub.add_option_function<std::string>(
           flag(option.field.name),
           [parse = option.parse](const std::string& text) { parse(text); },
           std::string(option.field.help))
        ->group(group)
        ->type_name(option.kind)
        ->default_str(fmt::format("{}", fmt::join(option.defaults, " or ")));
  }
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

// The built-in world to act in, with the options of every world.
struct WorldChoice {
  std::string name = "critter";
  WorldOptions options;

  // Adds the world option (`option`, e.g. "--world") and every world's options to a command.
  CLI::Option* add_to(CLI::App& sub, const std::string& option, const std::string& what) {
    CLI::Option* chosen = sub.add_option(option, name, what)->check(CLI::IsMember(world_names()));
    add_options(sub, options, "Worlds");
    return chosen;
  }
  std::unique_ptr<World> make() const { return make_world(name, options); }
};

void print_diagnosis(const Diagnosis& diagnosis) {
  for (const PrimitiveDiagnosis& p : diagnosis.primitives) {
    fmt::print("  primitive {} of PC{}: {}", format_action(p.result.action), p.component + 1,
               to_string(p.result.verdict));
    if (p.result.verdict == Verdict::turn) {
      fmt::print(", period {:.3f} steps (spread {:.2f}%)", p.result.period,
                 100 * p.result.period_spread);
    }
    fmt::print("\n");
  }
}

void print_dead(const Model& model) {
  if (model.dead.empty()) return;
  fmt::print("  {} dead senses (never changed, in no group): {}\n", model.dead.size(),
             fmt::join(model.dead, " "));
}

// Warns when the world about to diagnose a history's model is not the one its truth file says
// the history was simulated in.
void warn_of_another_body(const fs::path& history, const World& world) {
  std::error_code error;
  if (!fs::is_regular_file(truth_path_for(history), error)) return;
  std::ifstream in(truth_path_for(history), std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  const auto differences = world_differences(text.str(), world);
  if (differences.empty()) return;
  fmt::print(stderr,
             "critter: warning: the diagnosis acts in another body than {}'s truth file "
             "describes ({}); give the world flags of its simulate again\n",
             history.string(), fmt::join(differences, "; "));
}

// The truth file beside a history, when it is critter's; another tool's file is noted and left.
std::optional<Truth> truth_beside(const fs::path& history) {
  std::optional<Truth> truth = read_truth_for(history);
  std::error_code error;
  if (!truth && fs::is_regular_file(truth_path_for(history), error)) {
    fmt::print(stderr, "critter: note: {} is not a critter truth file; the report leaves it out\n",
               truth_path_for(history).string());
  }
  return truth;
}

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
    add_options(*sub, simulate, "Simulation");
    sub->add_option("-o,--output", output,
                    "History to write: FILE.csv, or a folder for the NPY pair")
        ->required();
    sub->add_option("--format", format, "csv, npy, or auto (csv when the output ends in .csv)")
        ->check(CLI::IsMember({"auto", "csv", "npy"}))
        ->capture_default_str();
    sub->add_option("--figure", figure, "Also write the world figure (Figure 1) as SVG here");
    sub->add_flag("-q,--quiet", quiet, "No progress on stderr");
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
    const auto truth = nlohmann::json::parse(result.truth);
    if (truth.contains("statistics")) {
      fmt::print(stderr, "blocked: {:.1f}% of advancing steps moved less than half their command\n",
                 100.0 * truth["statistics"]["blocked_fraction_of_advancing"].get<double>());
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
        writer->write(chunk.sense(row), chunk.action(row), chunk.episode(row));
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
    add_options(*sub, options, "Diagnosis");
    sub->callback([this] { run(); });
  }

  void run() {
    const Model learned = load_model(model);
    const auto w = world.make();
    const Diagnosis result = diagnose(*w, learned, options);
    const fs::path where = output ? *output : model.parent_path() / "diagnosis.json";
    save_diagnosis(result, where);
    print_diagnosis(result);
    fmt::print("  wrote {}\n", where.string());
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
    sub->add_option(
           flag("policy"), policy,
           "Actions: uniform, forward or drive (default: forward for the laser, else uniform)")
        ->check(CLI::IsMember({"uniform", "forward", "drive"}));
    sub->add_option("--steps", steps,
                    "Steps to simulate (default: 20000; 80000 for the eye, whose 1331 action "
                    "boxes need more)");
    sub->add_option("--seed", simulate.seed, "Seed of the simulation")->capture_default_str();
    sub->callback([this] { run(); });
  }

  void run() {
    OutputFolder folder(output);
    // Simulate.
    const std::unique_ptr<World> made = world_choice.make();
    simulate.steps = steps ? *steps : world_choice.name == "eye" ? 80000 : 20000;
    simulate.policy = policy ? parse_enum<Policy>(*policy, "policy")
                             : (world_choice.name == "laser" ? Policy::forward : Policy::uniform);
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
    const Model model = learn(history);
    fmt::print("  groups:  ");
    for (const auto& group : model.groups) fmt::print(" ({})", fmt::join(group, " "));
    fmt::print("\n");
    print_dead(model);
    for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
      const auto& space = model.sensoria[k].action_space;
      fmt::print("  sensorium {}: {} senses, {} degrees of freedom\n", k,
                 model.sensoria[k].formation.sensors.size(), space ? space->dof : 0);
    }
    // Diagnose, then write the model, its figures and the report.
    const Diagnosis diagnosis = diagnose(world, model);
    save_model(
        model, output,
        {history.string(), read_truth_for(history), diagnosis, world.figure_svg(result.path)});
    save_diagnosis(diagnosis, output / "diagnosis.json");
    fmt::print("  model:    {} (and its figures)\n", (output / "model.json").string());
    print_diagnosis(diagnosis);
    fmt::print("  diagnosis: {}\n", (output / "diagnosis.json").string());
    fmt::print("  report:   {}\n", (output / "report.html").string());
    folder.keep();
  }
};

// Each stage's work that has a ceiling, set against what this machine does now
// (learn/ceilings.hpp): how long the work would take at that speed, against the stage's time
// above; then each pass against the sum of its ceilings: its reading (the history files or the
// spill) and its work (pass 1's statistics, whose pair sums are a part of them; pass 2's motion
// fields). `inputs` are the history files (the reading's ceiling is measured on them).
void print_ceilings(const Model& model, std::span<const fs::path> inputs) {
  const std::size_t threads = detail::thread_count(model.options.threads);
  const char* const plural = threads == 1 ? "" : "s";
  // Each stage's ceilings: of its reading, of its statistics or motion fields, of its pair sums.
  struct Sum {
    double reading = 0, work = 0, pairs = 0;
  };
  std::map<std::string, Sum> sums;
  for (const auto& [stage, what, amount] : model.timings.amounts) {
    if (!(amount > 0)) continue;
    Sum& sum = sums[stage];
    if (what == "pair-steps") {
      const double speed = detail::pair_kernel_speed(model.header.sense_count(), threads);
      sum.pairs = amount / speed;
      fmt::print(
          "  ceiling of {}: its {:.3g} pair-steps take {:.3f} s at the pair kernel's speed here "
          "now ({:.1f} G pair-steps/s)\n",
          stage, amount, amount / speed, speed / 1e9);
    } else if (what == "steps of statistics") {
      const double speed =
          detail::statistics_speed(model.header.sense_count(), model.options.statistics, threads);
      if (!(speed > 0)) continue;
      sum.work = amount / speed;
      fmt::print(
          "  ceiling of {}: its {:.0f} steps of statistics take {:.3f} s at their speed here now "
          "({:.3g} M steps/s on {} thread{}, 512 steps over and over)\n",
          stage, amount, amount / speed, speed / 1e6, threads, plural);
    } else if (what == "steps") {
      const double speed = detail::motion_field_speed(model, threads);
      if (!(speed > 0)) continue;
      sum.work = amount / speed;
      fmt::print(
          "  ceiling of {}: its {:.0f} steps of motion fields take {:.3f} s at the detectors' "
          "speed here now ({:.3g} M steps/s on {} thread{}, 512 steps over and over)\n",
          stage, amount, amount / speed, speed / 1e6, threads, plural);
    } else if (what == "steps from the history files") {
      const std::size_t steps = std::min(
          model.steps,
          detail::history_reading_steps(model.header.sense_count() + model.header.action_count()));
      double speed = 0;
      {
        // As in the pass, whose reader keeps its buffers (util/huge_pages.hpp).
        const detail::HeapKeepsBigBlocks kept;
        speed = detail::history_reading_speed(inputs, steps, threads);
      }
      if (!(speed > 0)) continue;
      sum.reading += amount / speed;
      fmt::print(
          "  ceiling of {}: its {:.0f} steps from the history files take {:.3f} s at the "
          "reader's speed here now ({:.3g} M steps/s: one reader on the first {} steps over and "
          "over, times {} thread{})\n",
          stage, amount, amount / speed, speed / 1e6, steps, threads, plural);
    } else if (what == "bytes from the spill") {
      const double speed = detail::memory_copy_speed();
      sum.reading += amount / speed;
      fmt::print(
          "  ceiling of {}: its {:.0f} MB from the spill take {:.3f} s at memory speed here now "
          "({:.1f} GB/s)\n",
          stage, amount / 1e6, amount / speed, speed / 1e9);
    }
  }
  for (const auto& [stage, seconds] : model.timings.stages) {
    const auto found = sums.find(stage);
    if (found == sums.end()) continue;
    const Sum& sum = found->second;
    // The pair sums are a part of the statistics; alone, where those have no ceiling.
    const double ceiling = sum.reading + (sum.work > 0 ? sum.work : sum.pairs);
    if (!(ceiling > 0)) continue;
    fmt::print("  {} against its ceilings: {:.3f} s, {:.2f} times their sum of {:.3f} s\n", stage,
               seconds, seconds / ceiling, ceiling);
  }
}

struct LearnCommand {
  std::vector<fs::path> inputs;
  fs::path output;
  LearnOptions options;
  WorldChoice diagnose_world;
  CLI::Option* diagnose_given = nullptr;
  bool timings = false;
  DiagnosisOptions diagnosis;
  bool quiet = false;

  void add_to(CLI::App& app) {
    auto* sub = app.add_subcommand(
        "learn", "Learn a history: metrics, groups, formation, motion fields, primitive actions");
    sub->add_option("input", inputs,
                    "History to learn from: FILE.csv or an NPY folder; several are one history, "
                    "each file an episode of its own")
        ->required();
    sub->add_option("-o,--output", output, "Folder for model.json and the figures")->required();
    add_options(*sub, options, "Learning");
    sub->add_flag("-q,--quiet", quiet, "No progress on stderr");
    sub->add_flag("--timings", timings, "Print the seconds of every stage");
    diagnose_given = diagnose_world.add_to(
        *sub, "--diagnose", "Then diagnose the primitives in this built-in world (the history's)");
    add_options(*sub, diagnosis, "Diagnosis");
    sub->callback([this] { run(); });
  }

  // The MPI job this process is a rank of, if any (set by main).
  detail::Team* team = nullptr;

  void run() {
    if (team != nullptr && team->size() > 1) {
      run_together(*team);
      return;
    }
    ProgressLine progress(quiet);
    const Model model = learn(std::span<const fs::path>(inputs), options, progress.callback());
    progress.finish();
    report(model);
  }

  // Under mpirun: every rank learns its share; rank 0 prints and writes, and an error there
  // (an unwritable folder) ends every rank as one in the learning does.
  void run_together(detail::Team& ranks) {
    const bool first = ranks.rank() == 0;
    ProgressLine progress(quiet || !first);
    const Model model = detail::learn_together(std::span<const fs::path>(inputs), options,
                                               progress.callback(), ranks);
    progress.finish();
    detail::agree(ranks, [&] {
      if (first) report(model);
    });
  }

  void report(const Model& model) {
    fmt::print("critter learn: {} steps, {} senses, {} actions\n", model.steps,
               model.header.sense_count(), model.header.action_count());
    fmt::print("  threshold {:.4f} ({})\n", model.threshold, model.threshold_reason);
    fmt::print("  {} groups:", model.groups.size());
    for (const auto& group : model.groups) fmt::print(" ({})", fmt::join(group, " "));
    fmt::print("\n");
    print_dead(model);
    for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
      const Formation& f = model.sensoria[k].formation;
      fmt::print("  sensorium {}: {} senses, formation stress {:.4f} ({} neighbours)", k,
                 f.sensors.size(), f.stress, f.neighbours);
      const std::size_t levels = model.sensoria[k].motion_levels;
      fmt::print("{}\n", levels > 1 ? fmt::format(", motion detectors at {} levels", levels) : "");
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
    if (timings) {
      for (const auto& [stage, seconds] : model.timings.stages) {
        std::string parts;
        for (const auto& [of, part, part_seconds] : model.timings.parts) {
          if (of == stage)
            parts += fmt::format("{}{} {:.3f} s", parts.empty() ? "" : ", ", part, part_seconds);
        }
        fmt::print("  time {}: {:.3f} s{}\n", stage, seconds,
                   parts.empty() ? "" : fmt::format(" ({})", parts));
      }
      print_ceilings(model, inputs);
    }
    std::optional<Diagnosis> result;
    if (diagnose_given->count() > 0) {
      const auto w = diagnose_world.make();
      warn_of_another_body(inputs.front(), *w);
      result = diagnose(*w, model, diagnosis);
    }
    // Several files: the report names them all and compares with the first one's truth.
    std::vector<std::string> names;
    for (const auto& input : inputs) names.push_back(input.string());
    save_model(
        model, output,
        {fmt::format("{}", fmt::join(names, " ")), truth_beside(inputs.front()), result, ""});
    fmt::print("  wrote {}\n", (output / "model.json").string());
    if (result) {
      save_diagnosis(*result, output / "diagnosis.json");
      print_diagnosis(*result);
      fmt::print("  wrote {}\n", (output / "diagnosis.json").string());
    }
    fmt::print("  report:   {}\n", (output / "report.html").string());
  }
};

struct ImportCommand {
  fs::path log;
  fs::path output;
  CarmenImportOptions carmen;
  DpslamImportOptions dpslam_options;
  TableImportOptions table_options;

  void add_to(CLI::App& app) {
    auto* sub = app.add_subcommand("import", "Turn a real robot log into a history");
    auto* dpslam = sub->add_subcommand("dpslam", "A DP-SLAM log (Odometry and Laser lines)");
    add_files(*dpslam);
    add_options(*dpslam, dpslam_options, "DP-SLAM");
    dpslam->callback([this] { report(import_dpslam(log, output, dpslam_options)); });
    auto* carmen_log = sub->add_subcommand(
        "carmen", "A CARMEN log (FLASER, RLASER, ROBOTLASER or RAWLASER scans, ODOM lines)");
    add_files(*carmen_log);
    add_options(*carmen_log, carmen, "CARMEN");
    carmen_log->callback([this] { report(import_carmen(log, output, carmen)); });
    auto* table = sub->add_subcommand(
        "table", "A table (CSV) of any robot's readings with its pose (x, y, heading) per row");
    add_files(*table);
    add_options(*table, table_options, "Table");
    table->callback([this] { report(import_table(log, output, table_options)); });
    sub->require_subcommand(1);
  }

  void add_files(CLI::App& sub) {
    sub.add_option("log", log, "The log file (gzip-compressed or not)")->required();
    sub.add_option("-o,--output", output, "History to write: FILE.csv or an NPY folder")
        ->required();
  }

  void report(const ImportResult& result) const {
    const auto metadata = nlohmann::json::parse(result.metadata);
    const bool table = metadata["log_format"] == "table";
    fmt::print("critter import: {} {} of {} {} from {}\n", result.steps, table ? "rows" : "scans",
               result.beams, table ? "senses" : "beams", log.string());
    const auto& actions = metadata["actions"];
    fmt::print(
        "  history:  {}\n  metadata: {} (action scales: turn {:.4g} rad, advance {:.4g} m, the "
        "{:.3g} quantiles of their magnitudes; {} and {} steps clipped)\n",
        output.string(), import_metadata_path_for(output).string(), result.turn_scale,
        result.advance_scale, actions[0]["quantile"].get<double>(),
        actions[0]["clipped_steps"].get<std::size_t>(),
        actions[1]["clipped_steps"].get<std::size_t>());
    if (metadata.contains("time")) {
      const auto& time = metadata["time"];
      fmt::print("  time: median step {:.4g} s, {} of {} steps irregular\n",
                 time["median_step"].get<double>(), time["irregular_steps"].get<std::size_t>(),
                 result.steps - 1);
    }
    if (metadata.contains("skipped_scans")) {
      fmt::print("  left out: {} scans of another beam count than {} (see the metadata)\n",
                 metadata["skipped_scans"]["scans"].get<std::size_t>(), result.beams);
    }
    if (metadata.contains("non_finite_ranges")) {
      fmt::print("  {} inf or nan readings written as the largest finite one, {:.6g}\n",
                 metadata["non_finite_ranges"]["readings"].get<std::size_t>(),
                 metadata["non_finite_ranges"]["written_as"].get<double>());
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
    // A CSV is parsed on every core, ahead of the ranges being taken, as learn reads it; the
    // same values and the same errors as one thread.
    std::unique_ptr<HistoryReader> reader = open_history(input);
    reader->set_threads(0);
    const HistoryHeader& header = reader->header();
    const std::size_t ns = header.sense_count(), na = header.action_count();
    std::vector<double> low(ns + na, std::numeric_limits<double>::infinity());
    std::vector<double> high(ns + na, -std::numeric_limits<double>::infinity());
    HistoryChunk chunk;
    std::size_t episodes = 0;
    std::int64_t label = 0;
    while (reader->read(chunk)) {
      for (std::size_t row = 0; row < chunk.steps; ++row) {
        if (chunk.first + row == 0 || chunk.episode(row) != label) ++episodes;
        label = chunk.episode(row);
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
    fmt::print("{}: {} steps, {} senses, {} actions", input.string(), reader->steps_read(), ns, na);
    fmt::print("{}\n", header.episodes ? fmt::format(", {} episodes", episodes) : "");
    for (std::size_t c = 0; c < ns + na; ++c) {
      const bool sense = c < ns;
      fmt::print("  {:>3} {:<16} {:>12.6g} .. {:<12.6g}\n", sense ? c : c - ns,
                 sense ? header.senses[c] : header.actions[c - ns], low[c], high[c]);
    }
  }
};

}  // namespace

int main(int argc, char** argv) {
  // Big arrays in huge pages where the kernel gives them only on request (util/huge_pages.hpp):
  // this starts the program again at once, before anything else is done.
  detail::restart_with_huge_pages(argv);
  // And heaps that give back none of the last 16 MB they freed (util/huge_pages.hpp).
  detail::pad_the_heaps();
  // Under mpirun, this process is a rank of the job until main returns; only rank 0 speaks.
  std::unique_ptr<detail::Team> team;
  try {
    team = join_team(argc, argv);
  } catch (const std::exception& e) {
    fmt::print(stderr, "critter: {}\n", e.what());
    return 1;
  }
  const bool speaks = team == nullptr || team->rank() == 0;
  // A command ended by Ctrl-C or SIGTERM leaves no partial file and no folder it created.
  detail::install_signal_cleanup();
  // A file size limit (ulimit -f) is a write error, not the end of the process.
  std::signal(SIGXFSZ, SIG_IGN);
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
  learn.team = team.get();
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
    if (speaks) fmt::print(stderr, "critter: {}\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    if (speaks) fmt::print(stderr, "critter: internal error: {}\n", e.what());
    return 1;
  }
  return 0;
}
