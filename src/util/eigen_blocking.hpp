// Eigen splits a matrix product into blocks sized from the cache sizes that it reads from the
// processor at run time, and the blocks set the order of the sums: the same product rounds
// differently on a processor with a 48 KB first-level cache than on one with 32 KB (the golden
// eye and laser models differ in their last digits). critter fixes the sizes that Eigen assumes,
// so that a history learns to the same model on every machine.
#pragma once

#include <Eigen/Core>

#include <cstddef>

namespace critter::detail {

// Sets Eigen's assumed cache sizes to 32 KB, 1 MB and 32 MB where they differ. Every function of
// critter that multiplies matrices with Eigen calls it first, on the calling thread (so a program
// that sets other sizes between two calls does not change the second one's results). Eigen keeps
// the sizes in plain static variables: a program that sets them on another thread while critter
// runs races with it.
inline void fix_eigen_blocking() {
  constexpr std::ptrdiff_t l1 = std::ptrdiff_t{32} << 10, l2 = std::ptrdiff_t{1} << 20,
                           l3 = std::ptrdiff_t{32} << 20;
  if (Eigen::l1CacheSize() != l1 || Eigen::l2CacheSize() != l2 || Eigen::l3CacheSize() != l3) {
    Eigen::setCpuCacheSizes(l1, l2, l3);
  }
}

}  // namespace critter::detail
