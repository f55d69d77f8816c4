// Synthetic sensor arrays of known geometry, for testing and benchmarking the learner where the
// answer is known exactly: each sensor reads a random smooth field at its position, drawn anew
// at every step, so that sensors close together read alike and far ones are unrelated (the d1
// they give saturates with distance, as a laser's or a retina's does).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "critter/formation.hpp"
#include "critter/history.hpp"

namespace critter {

// n sensors evenly on a full circle of radius 0.5.
std::vector<Point> ring_positions(std::size_t n);
// n sensors evenly on an arc of radius 0.5 spanning `degrees`, in order.
std::vector<Point> arc_positions(std::size_t n, double degrees);
// A width x height grid with unit spacing, row-major.
std::vector<Point> grid_positions(std::size_t width, std::size_t height);

// A history of the given length with one sense per position ("s_0", ...) and no action. Each
// step every sensor reads tanh of a random field: a sum of 48 plane waves whose wave vectors
// are drawn once from a Gaussian of standard deviation 1 / correlation_length (the field's
// covariance falls like a Gaussian over that length), with fresh random amplitudes and phases
// every step.
History random_field_history(const std::vector<Point>& positions, std::size_t steps,
                             double correlation_length, std::uint64_t seed);

}  // namespace critter
