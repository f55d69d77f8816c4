// The figures of a model, as SVG documents: those of the sensor structure (the metrics, the
// threshold sweep, Figure 3's formations) and those of the action space (Figures 4 and 6, the
// spectrum, the coefficient map). save_model writes them beside model.json; the report inlines
// them.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "critter/learn.hpp"

namespace critter {

// The four metrics as heat maps (large matrices as means over blocks of senses).
std::string distance_figure(const Model& model);
// Groups and the largest group against the threshold, the chosen interval shaded.
std::string sweep_figure(const Model& model);
// Figure 3 of the paper for one sensorium: initial and final formation, each sensor labelled
// with its sense index.
std::string formation_figure(const Model& model, std::size_t sensorium);

// An action as figures and reports show it: "(0.91, -0.91)".
std::string format_action(const std::vector<double>& action);
// Sense indices as reports show them: "0-24 300 657-681" (runs as ranges), "none" for none.
std::string index_list(const std::vector<std::size_t>& indices);

// Figures of a sensorium's action space (it must have one): Figure 4 of the paper (the amvf of
// six boxes, or of the primitives' boxes when the motor does not have two components), Figure 6
// (the first three principal fields), the singular value spectrum, and every box's coefficients
// on b1 and b2 over the action plane.
std::string amvf_figure(const Model& model, std::size_t sensorium);
std::string components_figure(const Model& model, std::size_t sensorium);
std::string spectrum_figure(const Model& model, std::size_t sensorium);
std::string coefficient_figure(const Model& model, std::size_t sensorium);

}  // namespace critter
