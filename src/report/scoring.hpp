// Measures of learning quality against the truth a simulator knows (DESIGN.md, "Measures of
// learning quality"). Only tests, scoring and reports use these; the learner never does.
#pragma once

#include <cstddef>
#include <vector>

#include "critter/formation.hpp"
#include "critter/motion.hpp"

namespace critter {

// The fraction of sensors whose `count` nearest neighbours in `learned` (ties by index) are all
// among their `count` nearest in `truth`. With count 2 on a ring: the two ring neighbours.
double neighbour_score(const std::vector<Point>& learned, const std::vector<Point>& truth,
                       std::size_t count, const std::vector<bool>& only = {});

// Spearman rank correlation of two equally long samples (average ranks for ties).
double spearman(const std::vector<double>& a, const std::vector<double>& b);

// Pairwise distances over i < j, in a fixed order.
std::vector<double> pairwise_distances(const std::vector<Point>& points);

// Procrustes disparity: the residual sum of squares after the best translation, rotation or
// reflection and scale of `learned` onto `truth`, both first centred and scaled to unit norm.
// 0 for the same shape, at most 1.
double procrustes_disparity(const std::vector<Point>& learned, const std::vector<Point>& truth);

// The cosine (sign ignored) between a motion field (2 values per unit of the detectors) and the
// ideal rotation field of the learned layout: the detectors' response to a rotation of the
// pattern about the layout's centroid.
double rotation_cosine(const MotionDetectors& detectors, const Formation& formation,
                       const std::vector<double>& field);
// The largest cosine between a field and the detectors' response to a uniform translation of
// the pattern (over all directions of translation).
double translation_cosine(const MotionDetectors& detectors, const std::vector<double>& field);

}  // namespace critter
