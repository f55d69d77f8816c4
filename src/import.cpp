#include "critter/import.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <fstream>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include "critter/atomic_file.hpp"
#include "critter/error.hpp"
#include "critter/history.hpp"

namespace critter {
namespace {

// The whitespace-separated fields of a line.
std::vector<std::string_view> fields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t at = 0;
  while (at < line.size()) {
    while (at < line.size() && (line[at] == ' ' || line[at] == '\t' || line[at] == '\r')) ++at;
    const std::size_t start = at;
    while (at < line.size() && line[at] != ' ' && line[at] != '\t' && line[at] != '\r') ++at;
    if (at > start) out.push_back(line.substr(start, at - start));
  }
  return out;
}

double number(std::string_view field, const std::filesystem::path& file, std::size_t line,
              std::size_t column) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (error != std::errc() || end != field.data() + field.size() || !std::isfinite(value)) {
    throw InputError(file, line, column,
                     fmt::format("field {} '{}' is not a finite number", column, field));
  }
  return value;
}

struct Pose {
  double x, y, theta;
};

// Walks a DP-SLAM log, calling scan(pose, ranges, line) for every Laser line.
template <typename Scan>
void walk(const std::filesystem::path& log, Scan&& scan) {
  std::ifstream in(log);
  if (!in) throw InputError(fmt::format("cannot open the log {}", log.string()));
  std::string text;
  std::size_t number_of_line = 0;
  bool have_pose = false;
  Pose pose{0, 0, 0};
  std::vector<double> ranges;
  while (std::getline(in, text)) {
    ++number_of_line;
    const auto f = fields(text);
    if (f.empty()) continue;
    if (f[0] == "Odometry") {
      if (f.size() != 4) {
        throw InputError(
            log, number_of_line, 0,
            fmt::format("an Odometry line needs x, y and theta, got {} fields", f.size() - 1));
      }
      pose = {number(f[1], log, number_of_line, 2), number(f[2], log, number_of_line, 3),
              number(f[3], log, number_of_line, 4)};
      have_pose = true;
    } else if (f[0] == "Laser") {
      if (!have_pose) {
        throw InputError(log, number_of_line, 0, "a Laser line without an Odometry line before it");
      }
      if (f.size() < 2) throw InputError(log, number_of_line, 0, "a Laser line without a count");
      const double count = number(f[1], log, number_of_line, 2);
      if (count < 1 || count != std::floor(count) ||
          f.size() - 2 != static_cast<std::size_t>(count)) {
        throw InputError(log, number_of_line, 0,
                         fmt::format("the Laser line announces {} ranges but holds {} (truncated?)",
                                     f[1], f.size() - 2));
      }
      ranges.clear();
      for (std::size_t k = 2; k < f.size(); ++k)
        ranges.push_back(number(f[k], log, number_of_line, k + 1));
      scan(pose, ranges, number_of_line);
      have_pose = false;
    } else {
      throw InputError(
          log, number_of_line, 1,
          fmt::format("'{}' is neither Odometry nor Laser; is this a DP-SLAM log?", f[0]));
    }
  }
}

double wrap(double angle) {
  angle = std::remainder(angle, 2.0 * std::numbers::pi);
  return angle <= -std::numbers::pi ? angle + 2.0 * std::numbers::pi : angle;
}

}  // namespace

std::filesystem::path import_metadata_path_for(const std::filesystem::path& history) {
  if (history.extension() == ".csv") {
    std::filesystem::path path = history;
    return path.replace_extension(".import.json");
  }
  return history / "import.json";
}

ImportResult import_dpslam(const std::filesystem::path& log, const std::filesystem::path& history) {
  // First pass: the poses, and one beam count for every scan.
  std::vector<Pose> poses;
  std::size_t beams = 0;
  walk(log, [&](const Pose& pose, const std::vector<double>& ranges, std::size_t line) {
    if (beams == 0) beams = ranges.size();
    if (ranges.size() != beams) {
      throw InputError(
          log, line, 0,
          fmt::format("this scan has {} beams but the first had {}", ranges.size(), beams));
    }
    poses.push_back(pose);
  });
  if (poses.size() < 2) {
    throw InputError(log, 0, 0,
                     fmt::format("the log holds {} scans; a history needs 2", poses.size()));
  }
  // The motion between scans, in the robot's frame at the earlier scan.
  std::vector<double> turn(poses.size(), 0.0), advance(poses.size(), 0.0);
  double turn_scale = 0.0, advance_scale = 0.0;
  for (std::size_t t = 0; t + 1 < poses.size(); ++t) {
    const Pose& a = poses[t];
    const Pose& b = poses[t + 1];
    turn[t] = wrap(b.theta - a.theta);
    advance[t] = (b.x - a.x) * std::cos(a.theta) + (b.y - a.y) * std::sin(a.theta);
    turn_scale = std::max(turn_scale, std::abs(turn[t]));
    advance_scale = std::max(advance_scale, std::abs(advance[t]));
  }
  // Second pass: the history.
  HistoryHeader header;
  for (std::size_t k = 0; k < beams; ++k) header.senses.push_back(fmt::format("s_beam_{}", k));
  header.actions = {"a_turn", "a_advance"};
  const HistoryFormat format =
      history.extension() == ".csv" ? HistoryFormat::csv : HistoryFormat::npy;
  auto writer = create_history_writer(history, header, format);
  std::size_t t = 0;
  walk(log, [&](const Pose&, const std::vector<double>& ranges, std::size_t) {
    const double action[2] = {turn_scale > 0 ? turn[t] / turn_scale : 0.0,
                              advance_scale > 0 ? advance[t] / advance_scale : 0.0};
    writer->write(ranges, action);
    ++t;
  });
  ImportResult result;
  result.steps = poses.size();
  result.beams = beams;
  result.metadata = {
      {"format", "critter-import"},
      {"version", 1},
      {"source", log.filename().string()},
      {"log_format", "dpslam"},
      {"scans", poses.size()},
      {"beams", beams},
      {"senses", "laser ranges in metres, in scanner order"},
      {"actions",
       {{{"name", "a_turn"}, {"unit", "radians counterclockwise"}, {"scale", turn_scale}},
        {{"name", "a_advance"}, {"unit", "metres forward"}, {"scale", advance_scale}}}},
      {"note",
       "action = motion to the next scan in the robot's frame, divided by scale; the "
       "last step's action is 0. DP-SLAM logs have no timestamps."}};
  AtomicFile metadata(import_metadata_path_for(history));
  metadata.write(result.metadata.dump(1) + "\n");
  writer->close();
  metadata.commit();
  return result;
}

}  // namespace critter
