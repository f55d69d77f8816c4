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
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

namespace critter {

struct ImportResult {
  std::size_t steps = 0;
  std::size_t beams = 0;
  nlohmann::json metadata;
};

// Reads a DP-SLAM log and writes the history (CSV or NPY by the output path, as
// history_format_of) and its metadata file. Bad or truncated lines raise InputError naming the
// line.
ImportResult import_dpslam(const std::filesystem::path& log, const std::filesystem::path& history);

// "run.csv" -> "run.import.json"; an NPY folder "run" -> "run/import.json".
std::filesystem::path import_metadata_path_for(const std::filesystem::path& history);

}  // namespace critter
