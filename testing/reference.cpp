#include "testing/reference.hpp"

#include <cmath>

namespace critter {

std::vector<double> naive_pair_sums(const History& history) {
  const std::size_t ns = history.header.sense_count();
  std::vector<double> sums(ns * ns, 0.0);
  for (std::size_t t = 0; t < history.steps; ++t) {
    const double* s = history.senses.data() + t * ns;
    for (std::size_t i = 0; i < ns; ++i) {
      for (std::size_t j = 0; j < ns; ++j) sums[i * ns + j] += std::abs(s[i] - s[j]);
    }
  }
  return sums;
}

}  // namespace critter
