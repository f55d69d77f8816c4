// Importers of real robot logs into histories.
//
// DP-SLAM (Eliazar and Parr): lines alternate "Odometry <x> <y> <theta>" (metres, radians) and
// "Laser <n> <r1> ... <rn>" (metres); each Laser line goes with the Odometry line before it.
// Every scan becomes a step: its beams are the senses s_beam_0 .. s_beam_<n-1>, in the scanner's
// order and in metres (never clipped). The action of step t is the robot's own motion from scan
// t to scan t+1 in its frame at t: the turn (radians, counterclockwise) and the forward advance
// (metres), each divided by its scale and clipped to [-1, 1]. The scale of a component is a high
// quantile of its magnitude over the steps (action_quantile, nearest rank: 0.98 by default), not
// its largest: a robot that mostly drives forward with small turns turns fast on a few steps,
// and scaled by its fastest turn (the Duke log: |turn| >= 0.6 on 1.1% of steps) its turns would
// leave the boxes of the learner's action space at fast turns nearly empty. With the 0.98
// quantile, 2% of the steps reach the end of the range. A log whose quantile is 0 is scaled by
// its largest magnitude. The last step's action is 0 (it is not used). Scans of another beam
// count than most scans are left out (the motion to the next kept scan spans them), and a range
// written "inf" or "nan" is written as the largest finite reading of the kept scans; the
// metadata counts both ("skipped_scans", "non_finite_ranges"). The scales, the quantile,
// the largest magnitudes and the steps clipped go to a metadata file beside the history
// ("run.csv" -> "run.import.json").
//
// CARMEN (Montemerlo, Roy and Thrun): one message per line, "NAME fields... ipc_timestamp
// ipc_hostname logger_timestamp". The scans are the lines of one laser message:
//   FLASER, RLASER   "n r_1..r_n x y theta odom_x odom_y odom_theta ..." (front, rear laser)
//   ROBOTLASER1, ROBOTLASER2   "type start_angle field_of_view resolution maximum_range accuracy
//                    remission_mode n r_1..r_n m e_1..e_m laser_x laser_y laser_theta robot_x
//                    robot_y robot_theta tv rv forward_safety side_safety turn_axis ..."
//   RAWLASER1 .. RAWLASER4   "type start_angle field_of_view resolution maximum_range accuracy
//                    remission_mode n r_1..r_n m e_1..e_m ..." (no pose)
// By default (scans "auto") they are the FLASER or the ROBOTLASER1 lines, whichever comes first
// in the log, the front laser with the robot's pose; a log with neither takes the first of the
// other kinds that it holds. Lines of the other kinds are skipped and counted. The pose of a scan
// is the robot's own odometry: FLASER's and RLASER's odom fields, ROBOTLASER's robot pose, or
// with pose "odom" the last "ODOM x y theta tv rv accel ..." line before it, which is also where
// the pose of a RAWLASER line (which has none) comes from. Comments (#) and other messages
// (PARAM, SYNC, TRUEPOS, ...) are skipped and counted by name in the metadata. A step is a scan
// whatever the time between scans; the metadata gives the timestamps and how irregular their
// steps are. Logs may be gzip-compressed (".gz"), for every importer.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "critter/history.hpp"
#include "critter/options.hpp"

namespace critter {

struct ImportResult {
  std::size_t steps = 0;
  std::size_t beams = 0;
  // What an action of +-1 stands for: radians counterclockwise, metres forward.
  double turn_scale = 0.0;
  double advance_scale = 0.0;
  // The metadata file's text (JSON): the log, the scales, the timestamps, the skipped lines.
  std::string metadata;
};

// The quantile of each motion component's magnitude that is scaled to 1.
inline constexpr OptionField kActionQuantileField{
    "action_quantile", "The quantile of each motion's magnitude scaled to 1 (then clipped)", 0, 1,
    true};

struct DpslamImportOptions {
  double action_quantile = 0.98;
  friend bool operator==(const DpslamImportOptions&, const DpslamImportOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, DpslamImportOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(kActionQuantileField, o.action_quantile);
}

// Reads a DP-SLAM log and writes the history (CSV or NPY by the output path, as
// history_format_of) and its metadata file. Bad or truncated lines raise InputError naming the
// line; options out of range raise InputError too.
ImportResult import_dpslam(const std::filesystem::path& log, const std::filesystem::path& history,
                           const DpslamImportOptions& options = {});

// Where a scan's pose comes from: its own line, or the last ODOM line before it.
enum class CarmenPose { scan, odom };
template <>
inline constexpr std::array<std::string_view, 2> enum_names<CarmenPose> = {"scan", "odom"};

// Which laser lines are the scans: auto (FLASER or ROBOTLASER1, whichever comes first; in a log
// with neither, the first of the others) or one kind by name.
enum class CarmenScans {
  automatic,
  flaser,
  rlaser,
  robotlaser1,
  robotlaser2,
  rawlaser1,
  rawlaser2,
  rawlaser3,
  rawlaser4
};
template <>
inline constexpr std::array<std::string_view, 9> enum_names<CarmenScans> = {
    "auto",      "FLASER",    "RLASER",    "ROBOTLASER1", "ROBOTLASER2",
    "RAWLASER1", "RAWLASER2", "RAWLASER3", "RAWLASER4"};

struct CarmenImportOptions {
  CarmenScans scans = CarmenScans::automatic;
  CarmenPose pose = CarmenPose::scan;
  double action_quantile = 0.98;
  friend bool operator==(const CarmenImportOptions&, const CarmenImportOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, CarmenImportOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"scans",
                    "The laser lines that are the scans: auto (FLASER or ROBOTLASER1, else the "
                    "first other kind) or a kind by name"},
        o.scans);
  visit(OptionField{"pose",
                    "A scan's pose: scan (its own line's odometry; RAWLASER lines have none and "
                    "take odom's) or odom (the last ODOM line)"},
        o.pose);
  visit(kActionQuantileField, o.action_quantile);
}

// Reads a CARMEN log (FLASER, RLASER, ROBOTLASER1-2 or RAWLASER1-4 scans, ODOM lines) the same
// way.
ImportResult import_carmen(const std::filesystem::path& log, const std::filesystem::path& history,
                           const CarmenImportOptions& options = {});

// A table of readings and poses (CSV, gzip or not): a header of column names, then one row per
// step, every field a finite number. Three columns are the robot's pose (x and y in metres, the
// heading in radians or degrees), an optional one its time; every other column, unless left out
// (then it may hold anything), is a sense, named after its column ("range_3" -> "s_range_3"; a name
// that has the prefix keeps it). The actions are the motion to the next row in the robot's frame,
// as from the laser logs. For a robot whose log is not CARMEN or DP-SLAM: sonars, a laser, a
// camera's pixels, anything, beside its odometry.
struct ColumnNames {
  std::vector<std::string> names;
  friend bool operator==(const ColumnNames&, const ColumnNames&) = default;
};
void parse_option(const OptionField& field, std::string_view text, ColumnNames& value);
std::string format_option(const ColumnNames& value);
std::string option_kind(const ColumnNames&);
inline void check_option(const OptionField&, const ColumnNames&) {}

enum class HeadingUnit { radians, degrees };
template <>
inline constexpr std::array<std::string_view, 2> enum_names<HeadingUnit> = {"rad", "deg"};

struct TableImportOptions {
  ColumnNames pose{{"x", "y", "theta"}};
  HeadingUnit heading_unit = HeadingUnit::radians;
  ColumnNames time;
  ColumnNames leave_out;
  double action_quantile = 0.98;
  friend bool operator==(const TableImportOptions&, const TableImportOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, TableImportOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"pose", "The pose's three columns: x, y (metres) and heading, e.g. x,y,theta"},
        o.pose);
  visit(OptionField{"heading_unit", "The heading column's unit: rad or deg"}, o.heading_unit);
  visit(
      OptionField{"time", "A column of times (seconds), described in the metadata; none if empty"},
      o.time);
  visit(OptionField{"leave_out", "Columns that are neither senses nor pose, e.g. index,status"},
        o.leave_out);
  visit(kActionQuantileField, o.action_quantile);
}

// Reads a table of readings and poses (above) and writes the history and its metadata file.
ImportResult import_table(const std::filesystem::path& log, const std::filesystem::path& history,
                          const TableImportOptions& options = {});

// The same logs read into memory: the history, and in `result` (when given) the action scales
// and the metadata that the file importers write beside the history.
History read_dpslam(const std::filesystem::path& log, const DpslamImportOptions& options = {},
                    ImportResult* result = nullptr);
History read_carmen(const std::filesystem::path& log, const CarmenImportOptions& options = {},
                    ImportResult* result = nullptr);
History read_table(const std::filesystem::path& log, const TableImportOptions& options = {},
                   ImportResult* result = nullptr);

// "run.csv" -> "run.import.json"; an NPY folder "run" -> "run/import.json".
std::filesystem::path import_metadata_path_for(const std::filesystem::path& history);

}  // namespace critter
