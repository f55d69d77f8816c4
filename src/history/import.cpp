#include "critter/import.hpp"
#include "util/math.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <nlohmann/json.hpp>

#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "critter/error.hpp"
#include "critter/history.hpp"
#include "history/history_internal.hpp"
#include "util/angle.hpp"
#include "util/atomic_file.hpp"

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

// The number a field holds exactly as written, or none.
std::optional<double> parsed(std::string_view field) {
  double value = 0.0;
  const auto [end, error] = std::from_chars(field.data(), field.data() + field.size(), value);
  if (error != std::errc() || end != field.data() + field.size()) return std::nullopt;
  return value;
}

double number(std::string_view field, const std::filesystem::path& file, std::size_t line,
              std::size_t column) {
  const auto value = parsed(field);
  if (!value || !std::isfinite(*value)) {
    throw InputError(file, line, column,
                     fmt::format("field {} '{}' is not a finite number", column, field));
  }
  return *value;
}

// A range reading: a finite number, or "inf" or "nan" (as logs converted from other tools write
// a beam with no return), which the import writes as the log's largest finite reading.
double range_number(std::string_view field, const std::filesystem::path& file, std::size_t line,
                    std::size_t column) {
  const auto value = parsed(field);
  if (!value) {
    throw InputError(file, line, column,
                     fmt::format("field {} '{}' is not a number (a range may also be inf or nan)",
                                 column, field));
  }
  return *value;
}

struct Pose {
  double x, y, theta;
};

// The lines of a text file, gzip-compressed or not (zlib reads plain files as they are).
class LineSource {
 public:
  explicit LineSource(const std::filesystem::path& path) : path_(path) {
    file_ = gzopen(path.c_str(), "rb");
    if (file_ == nullptr) throw InputError(fmt::format("cannot open the log {}", path.string()));
    // A buffer of 256 KB, or of the file's size when that is smaller.
    std::error_code unknown;
    const std::uintmax_t size = std::filesystem::file_size(path, unknown);
    gzbuffer(file_, unknown ? 1u << 18
                            : static_cast<unsigned>(std::clamp<std::uintmax_t>(
                                  size, std::uintmax_t{8192}, std::uintmax_t{1} << 18)));
  }
  ~LineSource() { gzclose(file_); }
  LineSource(const LineSource&) = delete;
  LineSource& operator=(const LineSource&) = delete;

  // The next line without its end of line; false at the end of the file. A line holding a NUL
  // byte is an error naming it: a log is text.
  bool next(std::string& line) {
    line.clear();
    for (;;) {
      if (at_ == size_) {
        const int got = gzread(file_, buffer_, sizeof buffer_);
        if (got < 0) {
          int error = Z_OK;
          const char* message = gzerror(file_, &error);
          throw InputError(path_, number_ + 1, 0, fmt::format("cannot read the log: {}", message));
        }
        at_ = 0;
        size_ = static_cast<std::size_t>(got);
        if (size_ == 0) break;
      }
      const char* start = buffer_ + at_;
      const char* end = static_cast<const char*>(std::memchr(start, '\n', size_ - at_));
      const std::size_t length =
          end != nullptr ? static_cast<std::size_t>(end - start) : size_ - at_;
      line.append(start, length);
      at_ += length;
      if (end != nullptr) {
        ++at_;
        return finish(line);
      }
    }
    if (line.empty()) return false;
    return finish(line);  // a last line without an end of line
  }
  std::size_t number() const { return number_; }

 private:
  bool finish(const std::string& line) {
    ++number_;
    const std::size_t nul = line.find('\0');
    if (nul != std::string::npos) {
      throw InputError(path_, number_, nul + 1, "the line holds a NUL byte; a log is text");
    }
    return true;
  }

  std::filesystem::path path_;
  gzFile file_ = nullptr;
  std::size_t number_ = 0;
  char buffer_[1 << 16];
  std::size_t at_ = 0, size_ = 0;
};

// One laser scan of a log: the robot's pose by its own odometry, the ranges, and the time
// (NaN when the log has none).
struct Scan {
  Pose pose;
  const std::vector<double>* ranges;
  double time;
  std::size_t line;
};

// Walks a DP-SLAM log, calling scan(Scan) for every Laser line.
template <typename F>
void walk_dpslam(const std::filesystem::path& log, F&& scan) {
  LineSource in(log);
  std::string text;
  bool have_pose = false;
  Pose pose{0, 0, 0};
  std::vector<double> ranges;
  while (in.next(text)) {
    const std::size_t line = in.number();
    const auto f = fields(text);
    if (f.empty()) continue;
    if (f[0] == "Odometry") {
      if (f.size() != 4) {
        throw InputError(
            log, line, 0,
            fmt::format("an Odometry line needs x, y and theta, got {} fields", f.size() - 1));
      }
      pose = {number(f[1], log, line, 2), number(f[2], log, line, 3), number(f[3], log, line, 4)};
      have_pose = true;
    } else if (f[0] == "Laser") {
      if (!have_pose) {
        throw InputError(log, line, 0, "a Laser line without an Odometry line before it");
      }
      if (f.size() < 2) throw InputError(log, line, 0, "a Laser line without a count");
      const double count = number(f[1], log, line, 2);
      // Compared as doubles: a count beyond the range of size_t must not be converted to it.
      if (count < 1 || count != std::floor(count) || static_cast<double>(f.size() - 2) != count) {
        throw InputError(log, line, 0,
                         fmt::format("the Laser line announces {} ranges but holds {} (truncated?)",
                                     f[1], f.size() - 2));
      }
      ranges.clear();
      for (std::size_t k = 2; k < f.size(); ++k) {
        ranges.push_back(range_number(f[k], log, line, k + 1));
      }
      scan(Scan{pose, &ranges, std::numeric_limits<double>::quiet_NaN(), line});
      have_pose = false;
    } else {
      throw InputError(
          log, line, 1,
          fmt::format("'{}' is neither Odometry nor Laser; is this a DP-SLAM log?", f[0]));
    }
  }
}

// A count field: a whole number from 1 to 100 000.
std::size_t count_of(std::string_view field, const std::filesystem::path& log, std::size_t line,
                     std::size_t column, const char* what) {
  const double v = number(field, log, line, column);
  if (v < 0 || v > 100000 || v != std::floor(v)) {
    throw InputError(log, line, column, fmt::format("{} '{}' is not a count", what, field));
  }
  return static_cast<std::size_t>(v);
}

// The laser messages of CARMEN logs: the front laser with the robot's pose first, then the rear
// laser and the raw lasers, which carry no pose.
constexpr std::array<std::string_view, 2> kPosedFrontLasers = {"FLASER", "ROBOTLASER1"};
constexpr std::array<std::string_view, 6> kOtherLasers = {"RLASER",    "ROBOTLASER2", "RAWLASER1",
                                                          "RAWLASER2", "RAWLASER3",   "RAWLASER4"};

bool one_of(std::string_view name, auto const& names) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

// The laser lines that are a log's scans: the kind asked for, or for "auto" the first FLASER or
// ROBOTLASER1 line's kind, else the first other laser line's; empty when the log holds none.
// Reads only as far as the first FLASER or ROBOTLASER1 line.
std::string scan_kind_of(const std::filesystem::path& log, CarmenScans scans) {
  if (scans != CarmenScans::automatic) return std::string(to_string(scans));
  LineSource in(log);
  std::string text;
  std::string other;
  while (in.next(text)) {
    const auto f = fields(text);
    if (f.empty()) continue;
    if (one_of(f[0], kPosedFrontLasers)) return std::string(f[0]);
    if (other.empty() && one_of(f[0], kOtherLasers)) other = f[0];
  }
  return other;
}

// Walks a CARMEN log, calling scan(Scan) for every laser line of the given kind (see
// scan_kind_of), with the pose from the line itself (pose_from "scan") or from the last ODOM line
// before it ("odom", and always for RAWLASER lines). Comments, PARAM, SYNC and other messages
// are skipped and counted in `skipped`, by name.
template <typename F>
void walk_carmen(const std::filesystem::path& log, const std::string& pose_from,
                 std::map<std::string, std::size_t>& skipped, const std::string& kind, F&& scan) {
  LineSource in(log);
  std::string text;
  std::vector<double> ranges;
  std::optional<Pose> odom;
  skipped.clear();
  const bool raw = kind.starts_with("RAWLASER");
  const bool flaser_layout = kind == "FLASER" || kind == "RLASER";
  const auto need = [&](const std::vector<std::string_view>& f, std::size_t size, std::size_t line,
                        const std::string& what) {
    if (f.size() < size) {
      throw InputError(log, line, 0,
                       fmt::format("the {} line has {} fields, fewer than the {} it needs{} "
                                   "(truncated?)",
                                   f[0], f.size(), size, what));
    }
  };
  while (in.next(text)) {
    const std::size_t line = in.number();
    const auto f = fields(text);
    if (f.empty() || f[0].front() == '#') continue;
    const auto num = [&](std::size_t k) { return number(f[k], log, line, k + 1); };
    const auto range = [&](std::size_t k) { return range_number(f[k], log, line, k + 1); };
    const auto time_at = [&](std::size_t k) {
      return k < f.size() ? num(k) : std::numeric_limits<double>::quiet_NaN();
    };
    if (f[0] == "ODOM") {
      need(f, 7, line, " (x y theta tv rv accel)");
      odom = Pose{num(1), num(2), num(3)};
      continue;
    }
    if (f[0] != kind) {
      ++skipped[detail::printable(f[0])];
      continue;
    }
    Pose pose{0, 0, 0};
    double time = 0;
    ranges.clear();
    if (flaser_layout) {
      // FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta [ipc_timestamp host logger_time]
      need(f, 2, line, "");
      const std::size_t n = count_of(f[1], log, line, 2, "the number of readings");
      need(f, 2 + n + 6, line,
           fmt::format(" ({} ranges, then x y theta odom_x odom_y odom_theta)", n));
      for (std::size_t k = 0; k < n; ++k) ranges.push_back(range(2 + k));
      pose = {num(2 + n + 3), num(2 + n + 4), num(2 + n + 5)};
      time = time_at(2 + n + 6);
    } else {
      // ROBOTLASER1 type start fov resolution max_range accuracy remission_mode n r_1 .. r_n
      // m e_1 .. e_m laser_x laser_y laser_theta robot_x robot_y robot_theta tv rv
      // forward_safety side_safety turn_axis [timestamp host logger_time]; RAWLASER1 the same
      // up to the remissions, then [timestamp host logger_time].
      need(f, 9, line, " (laser parameters and the number of readings)");
      const std::size_t n = count_of(f[8], log, line, 9, "the number of readings");
      need(f, 9 + n + 1, line, fmt::format(" ({} ranges and the number of remissions)", n));
      const std::size_t m = count_of(f[9 + n], log, line, 10 + n, "the number of remissions");
      const std::size_t after = 9 + n + 1 + m;
      if (raw) {
        need(f, after, line, fmt::format(" ({} ranges, {} remissions)", n, m));
      } else {
        need(f, after + 11, line,
             fmt::format(" ({} ranges, {} remissions, then laser pose, robot pose, tv rv and the "
                         "safety fields)",
                         n, m));
      }
      for (std::size_t k = 0; k < n; ++k) ranges.push_back(range(9 + k));
      if (!raw) pose = {num(after + 3), num(after + 4), num(after + 5)};
      time = time_at(raw ? after : after + 11);
    }
    if (pose_from == "odom" || raw) {
      if (!odom)
        throw InputError(log, line, 0, fmt::format("a {} line before any ODOM line", kind));
      pose = *odom;
    }
    scan(Scan{pose, &ranges, time, line});
  }
}

// The fields of a table's line, split at commas, each without the spaces around it.
std::vector<std::string_view> comma_fields(std::string_view line) {
  std::vector<std::string_view> out;
  for (;;) {
    const std::size_t comma = line.find(',');
    std::string_view field = line.substr(0, comma);
    while (!field.empty() && (field.front() == ' ' || field.front() == '\t'))
      field.remove_prefix(1);
    while (!field.empty() &&
           (field.back() == ' ' || field.back() == '\t' || field.back() == '\r')) {
      field.remove_suffix(1);
    }
    out.push_back(field);
    if (comma == std::string_view::npos) return out;
    line.remove_prefix(comma + 1);
  }
}

// Walks a table of readings and poses (TableImportOptions), calling scan(Scan) for every row with
// the senses' values, and sets `senses` to the senses' names (from the header).
template <typename F>
void walk_table(const std::filesystem::path& log, const TableImportOptions& options,
                std::vector<std::string>& senses, F&& scan) {
  LineSource in(log);
  std::string text;
  std::vector<std::string> names;
  enum class Role { sense, x, y, heading, time, left_out };
  std::vector<Role> role;
  std::vector<double> values;
  senses.clear();
  const double to_radians =
      options.heading_unit == HeadingUnit::degrees ? std::numbers::pi / 180.0 : 1.0;
  while (in.next(text)) {
    const std::size_t line = in.number();
    if (text.find_first_not_of(" \t\r") == std::string::npos || text.front() == '#') continue;
    const auto f = comma_fields(text);
    if (names.empty()) {
      std::map<std::string_view, std::size_t> seen;
      for (std::size_t c = 0; c < f.size(); ++c) {
        if (f[c].empty()) {
          throw InputError(log, line, c + 1, fmt::format("header column {} has no name", c + 1));
        }
        if (!seen.emplace(f[c], c + 1).second) {
          throw InputError(log, line, c + 1,
                           fmt::format("header column {} '{}' repeats column {}", c + 1,
                                       detail::printable(f[c]), seen[f[c]]));
        }
        names.emplace_back(f[c]);
      }
      const auto column_of = [&](const std::string& name, const char* what) {
        const auto at = std::find(names.begin(), names.end(), name);
        if (at == names.end()) {
          throw InputError(log, line, 0,
                           fmt::format("the header has no column '{}' ({}); its columns are {}",
                                       name, what, fmt::join(names, ", ")));
        }
        return static_cast<std::size_t>(at - names.begin());
      };
      role.assign(names.size(), Role::sense);
      const auto claim = [&](std::size_t c, Role r) {
        if (role[c] != Role::sense) {
          throw InputError(log, line, c + 1,
                           fmt::format("column '{}' is named by two options", names[c]));
        }
        role[c] = r;
      };
      claim(column_of(options.pose.names[0], "the pose's x"), Role::x);
      claim(column_of(options.pose.names[1], "the pose's y"), Role::y);
      claim(column_of(options.pose.names[2], "the pose's heading"), Role::heading);
      for (const auto& name : options.time.names) claim(column_of(name, "the time"), Role::time);
      for (const auto& name : options.leave_out.names) {
        claim(column_of(name, "left out"), Role::left_out);
      }
      std::map<std::string, std::size_t> sense_column;
      for (std::size_t c = 0; c < names.size(); ++c) {
        if (role[c] != Role::sense) continue;
        senses.push_back(names[c].starts_with("s_") ? names[c] : "s_" + names[c]);
        const auto [at, inserted] = sense_column.emplace(senses.back(), c);
        if (!inserted) {
          throw InputError(log, line, c + 1,
                           fmt::format("columns '{}' and '{}' would both be the sense '{}'",
                                       names[at->second], names[c], senses.back()));
        }
      }
      if (senses.empty()) {
        throw InputError(log, line, 0,
                         "the table has no sense column: every column is the pose, "
                         "the time or left out");
      }
      continue;
    }
    if (f.size() != names.size()) {
      throw InputError(
          log, line, 0,
          fmt::format("the row has {} fields but the header has {}", f.size(), names.size()));
    }
    values.clear();
    Pose pose{0, 0, 0};
    double time = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t c = 0; c < f.size(); ++c) {
      if (role[c] == Role::left_out) continue;  // whatever it holds
      const double v = number(f[c], log, line, c + 1);
      switch (role[c]) {
        case Role::sense:
          values.push_back(v);
          break;
        case Role::x:
          pose.x = v;
          break;
        case Role::y:
          pose.y = v;
          break;
        case Role::heading:
          pose.theta = v * to_radians;
          break;
        case Role::time:
          time = v;
          break;
        case Role::left_out:
          break;
      }
    }
    scan(Scan{pose, &values, time, line});
  }
  if (names.empty()) throw InputError(log, 0, 0, "the table is empty: no header line");
}

}  // namespace

std::filesystem::path import_metadata_path_for(const std::filesystem::path& history) {
  if (history.extension() == ".csv") {
    std::filesystem::path path = history;
    return path.replace_extension(".import.json");
  }
  return history / "import.json";
}

namespace {

// Where an import goes: the writer for the history's header, and the metadata file (none for a
// history in memory).
struct Destination {
  std::function<std::unique_ptr<HistoryWriter>(const HistoryHeader&)> open;
  std::optional<std::filesystem::path> metadata;
};

Destination to_file(const std::filesystem::path& history) {
  return {[history](const HistoryHeader& header) {
            const HistoryFormat format =
                history.extension() == ".csv" ? HistoryFormat::csv : HistoryFormat::npy;
            return create_history_writer(history, header, format);
          },
          import_metadata_path_for(history)};
}

Destination to_memory(History& history) {
  return {[&history](const HistoryHeader& header) {
            history = History{};
            history.header = header;
            return create_memory_writer(history);
          },
          std::nullopt};
}

// The scale of one motion component: the nearest-rank quantile q of its magnitudes (the last
// step, which has no motion, left out), or the largest magnitude when that quantile is 0.
double quantile_scale(const std::vector<double>& motion, double q) {
  std::vector<double> magnitude;
  for (std::size_t t = 0; t + 1 < motion.size(); ++t) magnitude.push_back(std::abs(motion[t]));
  if (magnitude.empty()) return 0.0;
  std::sort(magnitude.begin(), magnitude.end());
  const auto n = magnitude.size();
  const auto rank = std::clamp<std::size_t>(
      static_cast<std::size_t>(std::ceil(q * static_cast<double>(n))), 1, n);
  const double scale = magnitude[rank - 1];
  return scale > 0.0 ? scale : magnitude.back();
}

// Imports the scans a walker hands out: pass 1 takes the poses and times, pass 2 writes the
// history. The metadata is what describe() returns after pass 1, with the scans, beams, action
// scales and times added.
// The senses are named `sense_names`, or s_beam_0.. when it is empty.
template <typename Walk, typename Describe>
ImportResult import_scans(const std::filesystem::path& log, const Destination& destination,
                          double action_quantile, Walk&& walk, Describe&& describe,
                          const std::vector<std::string>& sense_names = {}) {
  check_option(kActionQuantileField, action_quantile);
  // Pass 1: every scan's pose, time and beam count, its largest finite reading and how many are
  // not finite.
  struct Summary {
    Pose pose;
    double time;
    std::size_t beams;
    double largest = -std::numeric_limits<double>::infinity();
    std::size_t non_finite = 0;
  };
  std::vector<Summary> scans;
  walk([&](const Scan& scan) {
    Summary& s = scans.emplace_back(Summary{scan.pose, scan.time, scan.ranges->size()});
    for (double r : *scan.ranges) {
      if (std::isfinite(r)) {
        s.largest = std::max(s.largest, r);
      } else {
        ++s.non_finite;
      }
    }
  });
  // The scans are those of the most common beam count (on a tie, the one met first); a log
  // whose laser changed its resolution for a few scans keeps the others.
  std::map<std::size_t, std::size_t> beam_counts;
  for (const Summary& s : scans) ++beam_counts[s.beams];
  std::size_t beams = scans.empty() ? 0 : scans.front().beams;
  for (const Summary& s : scans) {
    if (beam_counts[s.beams] > beam_counts[beams]) beams = s.beams;
  }
  std::vector<Pose> poses;
  std::vector<double> times;
  double largest_range = -std::numeric_limits<double>::infinity();
  std::size_t non_finite = 0;
  for (const Summary& s : scans) {
    if (s.beams != beams) continue;
    poses.push_back(s.pose);
    times.push_back(s.time);
    largest_range = std::max(largest_range, s.largest);
    non_finite += s.non_finite;
  }
  if (poses.size() < 2) {
    throw InputError(log, 0, 0,
                     fmt::format("the log holds {} scans; a history needs 2", poses.size()));
  }
  if (beams == 0) throw InputError(log, 0, 0, "most of the log's scans hold no range");
  if (non_finite > 0 && !std::isfinite(largest_range)) {
    throw InputError(log, 0, 0, "the log's ranges are all inf or nan; a history needs numbers");
  }
  nlohmann::json metadata = describe();
  // The motion between scans, in the robot's frame at the earlier scan.
  std::vector<double> turn(poses.size(), 0.0), advance(poses.size(), 0.0);
  double turn_largest = 0.0, advance_largest = 0.0;
  for (std::size_t t = 0; t + 1 < poses.size(); ++t) {
    const Pose& a = poses[t];
    const Pose& b = poses[t + 1];
    turn[t] = wrap_angle(b.theta - a.theta);
    advance[t] = (b.x - a.x) * math::cos(a.theta) + (b.y - a.y) * math::sin(a.theta);
    turn_largest = std::max(turn_largest, std::abs(turn[t]));
    advance_largest = std::max(advance_largest, std::abs(advance[t]));
  }
  const double turn_scale = quantile_scale(turn, action_quantile);
  const double advance_scale = quantile_scale(advance, action_quantile);
  // A motion scaled into [-1, 1], and the steps that had to be clipped.
  std::size_t turn_clipped = 0, advance_clipped = 0;
  const auto scaled = [](double motion, double scale, std::size_t& clipped) {
    if (!(scale > 0.0)) return 0.0;
    const double v = motion / scale;
    clipped += std::abs(v) > 1.0 ? 1 : 0;
    return std::clamp(v, -1.0, 1.0);
  };
  HistoryHeader header;
  for (std::size_t k = 0; k < beams; ++k) {
    header.senses.push_back(sense_names.empty() ? fmt::format("s_beam_{}", k) : sense_names[k]);
  }
  header.actions = {"a_turn", "a_advance"};
  auto writer = destination.open(header);
  std::size_t t = 0, scan_index = 0;
  std::vector<double> finite;
  walk([&](const Scan& scan) {
    if (scans[scan_index++].beams != beams) return;
    const double action[2] = {scaled(turn[t], turn_scale, turn_clipped),
                              scaled(advance[t], advance_scale, advance_clipped)};
    if (non_finite == 0) {
      writer->write(*scan.ranges, action);
    } else {
      finite.assign(scan.ranges->begin(), scan.ranges->end());
      for (double& r : finite) r = std::isfinite(r) ? r : largest_range;
      writer->write(finite, action);
    }
    ++t;
  });
  ImportResult result;
  result.steps = poses.size();
  result.beams = beams;
  metadata["format"] = "critter-import";
  metadata["version"] = 1;
  metadata["source"] = log.filename().string();
  metadata["scans"] = poses.size();
  metadata["beams"] = beams;
  if (poses.size() < scans.size()) {
    nlohmann::json others = nlohmann::json::object();
    for (const auto& [b, count] : beam_counts) {
      if (b != beams) others[std::to_string(b)] = count;
    }
    metadata["skipped_scans"] = {
        {"scans", scans.size() - poses.size()},
        {"by_beam_count", others},
        {"note", fmt::format("scans of another beam count than the {} of most scans are left "
                             "out; the motion to the next kept scan spans them",
                             beams)}};
  }
  if (non_finite > 0) {
    metadata["non_finite_ranges"] = {
        {"readings", non_finite},
        {"written_as", largest_range},
        {"note", "inf and nan readings are written as the log's largest finite reading"}};
  }
  metadata["actions"] = {{{"name", "a_turn"},
                          {"unit", "radians counterclockwise"},
                          {"scale", turn_scale},
                          {"quantile", action_quantile},
                          {"largest", turn_largest},
                          {"clipped_steps", turn_clipped}},
                         {{"name", "a_advance"},
                          {"unit", "metres forward"},
                          {"scale", advance_scale},
                          {"quantile", action_quantile},
                          {"largest", advance_largest},
                          {"clipped_steps", advance_clipped}}};
  // Irregular time steps are kept (a step is a scan) and described.
  if (std::none_of(times.begin(), times.end(), [](double v) { return std::isnan(v); })) {
    std::vector<double> steps;
    for (std::size_t k = 0; k + 1 < times.size(); ++k) steps.push_back(times[k + 1] - times[k]);
    std::vector<double> sorted = steps;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    std::size_t irregular = 0;
    for (double v : steps) irregular += std::abs(v - median) > 0.5 * std::abs(median) ? 1 : 0;
    metadata["time"] = {{"first", times.front()},
                        {"last", times.back()},
                        {"median_step", median},
                        {"shortest_step", sorted.front()},
                        {"longest_step", sorted.back()},
                        {"irregular_steps", irregular},
                        {"note",
                         "one step per scan, whatever the time between scans; irregular steps "
                         "differ from the median by more than half of it"}};
    metadata["timestamps"] = times;
  }
  result.turn_scale = turn_scale;
  result.advance_scale = advance_scale;
  result.metadata = metadata.dump(1) + "\n";
  std::optional<AtomicFile> file;
  if (destination.metadata) {
    file.emplace(*destination.metadata);
    file->write(result.metadata);
  }
  writer->close();
  if (file) file->commit();
  return result;
}

}  // namespace

namespace {

ImportResult import_dpslam_to(const std::filesystem::path& log, const Destination& destination,
                              const DpslamImportOptions& options) {
  return import_scans(
      log, destination, options.action_quantile, [&](auto&& scan) { walk_dpslam(log, scan); },
      [] {
        return nlohmann::json{
            {"log_format", "dpslam"},
            {"senses", "laser ranges in metres, in scanner order"},
            {"note",
             "action = motion to the next scan in the robot's frame, divided by scale (the "
             "quantile of its magnitude) and clipped to [-1, 1]; the last step's action is 0. "
             "DP-SLAM logs have no timestamps."}};
      });
}

ImportResult import_carmen_to(const std::filesystem::path& log, const Destination& destination,
                              const CarmenImportOptions& options) {
  // Before the log is read for its scan lines (import_scans checks it too, for the others).
  check_option(kActionQuantileField, options.action_quantile);
  const std::string pose(to_string(options.pose));
  const std::string kind = scan_kind_of(log, options.scans);
  std::map<std::string, std::size_t> skipped;
  if (kind.empty()) {
    // Its lines are read all the same, so that a bad ODOM line is named first.
    walk_carmen(log, pose, skipped, kind, [](const Scan&) {});
    std::string held;
    for (const auto& [name, count] : skipped) {
      held += fmt::format("{}{} {}", held.empty() ? "" : ", ", name, count);
    }
    const bool dpslam = skipped.contains("Laser") && skipped.contains("Odometry");
    throw InputError(log, 0, 0,
                     fmt::format("the log holds no laser scans (FLASER, RLASER, ROBOTLASER1, "
                                 "ROBOTLASER2 or RAWLASER1 to RAWLASER4 lines){}; {}",
                                 held.empty() ? "" : "; its lines: " + held,
                                 dpslam ? "a DP-SLAM log (Odometry and Laser lines) is read by "
                                          "'critter import dpslam'"
                                        : "is this a CARMEN log?"));
  }
  const auto walk = [&](auto&& scan) { walk_carmen(log, pose, skipped, kind, scan); };
  // Described after the first walk, which counts the skipped lines.
  const auto describe = [&] {
    const bool raw = kind.starts_with("RAWLASER");
    std::string from;
    if (raw) {
      from = fmt::format("the last ODOM line before each scan ({} lines have no pose)", kind);
    } else if (options.pose == CarmenPose::odom) {
      from = "the last ODOM line before each scan";
    } else if (kind == "FLASER" || kind == "RLASER") {
      from = fmt::format("the {} line's odom_x odom_y odom_theta", kind);
    } else {
      from = fmt::format("the {} line's robot pose", kind);
    }
    return nlohmann::json{
        {"log_format", "carmen"},
        {"scan_lines", kind},
        {"pose", from},
        {"skipped_lines", skipped},
        {"senses", "laser ranges in metres, in scanner order"},
        {"note",
         "action = motion to the next scan in the robot's frame, divided by scale (the "
         "quantile of its magnitude) and clipped to [-1, 1]; the last step's action is 0."}};
  };
  return import_scans(log, destination, options.action_quantile, walk, describe);
}

ImportResult import_table_to(const std::filesystem::path& log, const Destination& destination,
                             const TableImportOptions& options) {
  if (options.pose.names.size() != 3) {
    throw InputError(fmt::format("option pose takes three column names (x, y, heading), got {}",
                                 options.pose.names.size()));
  }
  if (options.time.names.size() > 1) {
    throw InputError(
        fmt::format("option time takes one column name, got {}", options.time.names.size()));
  }
  std::vector<std::string> senses;
  const auto walk = [&](auto&& scan) { walk_table(log, options, senses, scan); };
  const auto describe = [&] {
    return nlohmann::json{
        {"log_format", "table"},
        {"pose",
         {{"columns", options.pose.names},
          {"heading_unit", std::string(to_string(options.heading_unit))}}},
        {"time_column", options.time.names.empty() ? "" : options.time.names.front()},
        {"left_out_columns", options.leave_out.names},
        {"senses", "every other column, in the table's order and units"},
        {"note",
         "action = motion to the next row in the robot's frame, divided by scale (the "
         "quantile of its magnitude) and clipped to [-1, 1]; the last step's action is 0."}};
  };
  // The names are known once the walk has read the header, which import_scans's first walk does
  // before it needs them.
  return import_scans(log, destination, options.action_quantile, walk, describe, senses);
}

}  // namespace

namespace {

// A log read into memory by one of the import_*_to functions.
template <class Options, class Import>
History read_into_memory(const std::filesystem::path& log, const Options& options,
                         ImportResult* result, Import import) {
  History history;
  const ImportResult r = import(log, to_memory(history), options);
  if (result != nullptr) *result = r;
  return history;
}

}  // namespace

ImportResult import_dpslam(const std::filesystem::path& log, const std::filesystem::path& history,
                           const DpslamImportOptions& options) {
  return import_dpslam_to(log, to_file(history), options);
}

ImportResult import_carmen(const std::filesystem::path& log, const std::filesystem::path& history,
                           const CarmenImportOptions& options) {
  return import_carmen_to(log, to_file(history), options);
}

ImportResult import_table(const std::filesystem::path& log, const std::filesystem::path& history,
                          const TableImportOptions& options) {
  return import_table_to(log, to_file(history), options);
}

History read_dpslam(const std::filesystem::path& log, const DpslamImportOptions& options,
                    ImportResult* result) {
  return read_into_memory(log, options, result, import_dpslam_to);
}

History read_carmen(const std::filesystem::path& log, const CarmenImportOptions& options,
                    ImportResult* result) {
  return read_into_memory(log, options, result, import_carmen_to);
}

History read_table(const std::filesystem::path& log, const TableImportOptions& options,
                   ImportResult* result) {
  return read_into_memory(log, options, result, import_table_to);
}

void parse_option(const OptionField&, std::string_view text, ColumnNames& value) {
  value.names.clear();
  if (text.empty()) return;
  for (std::string_view name : comma_fields(text)) value.names.emplace_back(name);
}

std::string format_option(const ColumnNames& value) {
  return fmt::format("{}", fmt::join(value.names, ","));
}

std::string option_kind(const ColumnNames&) {
  return "names";
}

}  // namespace critter
