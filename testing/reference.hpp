// Naive whole-history references that the tests hold the streaming and vectorized passes
// against.
#pragma once

#include <vector>

#include "critter/history.hpp"

namespace critter {

// The sum over t of |h(t,i) - h(t,j)| for every pair, computed directly from a whole history
// (n x n, row-major).
std::vector<double> naive_pair_sums(const History& history);

}  // namespace critter
