// Importers of real robot logs into histories.
//
// DP-SLAM (Eliazar and Parr): lines alternate "Odometry <x> <y> <theta>" (metres, radians) and
// "Laser <n> <r1> ... <rn>" (metres); each Laser line goes with the Odometry line before it.
// Every scan becomes a step: its beams are the senses s_beam_0 .. s_beam_<n-1>, in the scanner's
// order and in metres (never clipped). The action of step t is the robot's own motion from scan
// t to scan t+1 in its frame at t: the turn (radians, counterclockwise) and the forward advance
// (metres), each divided by the largest magnitude it takes in the log so that it lies in
// [-1, 1]. The last step's action is 0 (it is not used). The scales go to a metadata file beside
// the history ("run.csv" -> "run.import.json").
//
// CARMEN (Montemerlo, Roy and Thrun): one message per line, "NAME fields... ipc_timestamp
// ipc_hostname logger_timestamp". The scans are the FLASER lines ("FLASER n r_1..r_n x y theta
// odom_x odom_y odom_theta ...") or the ROBOTLASER1 lines ("ROBOTLASER1 type start_angle
// field_of_view resolution maximum_range accuracy remission_mode n r_1..r_n m e_1..e_m laser_x
// laser_y laser_theta robot_x robot_y robot_theta tv rv forward_safety side_safety turn_axis
// ..."), whichever comes first in the log (lines of the other kind are skipped and counted).
// The pose of a scan is the robot's own odometry: FLASER's odom fields, ROBOTLASER1's robot
// pose, or with pose "odom" the last "ODOM x y theta tv rv accel ..." line before it. Comments
// (#) and other messages (PARAM, SYNC, TRUEPOS, ...) are skipped and counted by name in the
// metadata. A step is a scan whatever the time between scans; the metadata gives the
// timestamps and how irregular their steps are. Logs may be gzip-compressed (".gz"), for both
// importers.
#pragma once

#include <filesystem>
#include <string>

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

// Reads a DP-SLAM log and writes the history (CSV or NPY by the output path, as
// history_format_of) and its metadata file. Bad or truncated lines raise InputError naming the
// line.
ImportResult import_dpslam(const std::filesystem::path& log, const std::filesystem::path& history);

// Where a scan's pose comes from: its own line, or the last ODOM line before it.
enum class CarmenPose { scan, odom };
template <>
inline constexpr std::array<std::string_view, 2> enum_names<CarmenPose> = {"scan", "odom"};

struct CarmenImportOptions {
  CarmenPose pose = CarmenPose::scan;
  friend bool operator==(const CarmenImportOptions&, const CarmenImportOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, CarmenImportOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"pose",
                    "A scan's pose: scan (its own line's odometry) or odom (the last ODOM line)"},
        o.pose);
}

// Reads a CARMEN log (FLASER or ROBOTLASER1 scans, ODOM lines) the same way.
ImportResult import_carmen(const std::filesystem::path& log, const std::filesystem::path& history,
                           const CarmenImportOptions& options = {});

// The same logs read into memory: the history, and in `result` (when given) the action scales
// and the metadata that the file importers write beside the history.
History read_dpslam(const std::filesystem::path& log, ImportResult* result = nullptr);
History read_carmen(const std::filesystem::path& log, const CarmenImportOptions& options = {},
                    ImportResult* result = nullptr);

// "run.csv" -> "run.import.json"; an NPY folder "run" -> "run/import.json".
std::filesystem::path import_metadata_path_for(const std::filesystem::path& history);

}  // namespace critter
