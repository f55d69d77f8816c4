// A model on disk: model.json (the contract of DESIGN.md), its figures and the report, written
// together, and model.json read back.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "critter/learn.hpp"
#include "critter/report.hpp"

namespace critter {

// Writes dir/model.json (the contract of DESIGN.md), the figures (distance.svg, sweep.svg,
// formation_<k>.svg and, with an action space, amvf_<k>.svg, components_<k>.svg,
// spectrum_<k>.svg, coefficients_<k>.svg) and report.html, all or none. The folder is created
// when missing.
void save_model(const Model& model, const std::filesystem::path& dir,
                const ReportInputs& report = {});

// The text of model.json.
std::string model_json(const Model& model);
// Reads a model.json back: the same Model that was saved, but for options.threads and
// options.spill (not in the file: they change nothing in a model) and the timings. Throws
// InputError naming the file when it is not a critter model, of a version this critter does not
// read, or malformed.
Model load_model(const std::filesystem::path& model_json);
Model parse_model(std::string_view json, const std::string& where);

}  // namespace critter
