// The pair-sum kernel of pass 1 (internal): for a block of buffered steps, the sum over time of
// |h(t,i) - h(t,j)| for every pair i < j.
//
// Every pair is summed in 8 lanes, lane k taking the steps t with t % 8 == k in time order, and
// the lanes are then added in order 0..7. Subtraction, absolute value and addition are each
// exactly rounded, so every kernel below gives the same bits: the instruction set only decides
// how many lanes and pairs are in flight at once.
//
// Pairs are worked in tiles of 4 rows i against 4 rows j, so a row loaded once serves four pairs,
// and the rows j of a tile column are visited in bands that stay in the L2 cache.
#pragma once

#include <algorithm>
#include <cstddef>

namespace critter::detail {

enum class PairKernel {
  automatic,  // the best one this processor runs
  avx512,     // 4 x 4 pairs per tile, one 8-lane register per pair
  avx2,       // 2 x 2 pairs per sub-tile, two 4-lane registers per pair
  portable,   // 2 x 2 pairs per sub-tile, in 2-lane vectors (SSE2 on x86-64)
};

// The threads worth giving a block of ns senses by `steps` steps, of the `threads` at hand: one
// per 2^20 pair-steps of work, at least 1 (a small block is not worth waking threads for).
inline std::size_t pair_sum_threads(std::size_t ns, std::size_t steps, std::size_t threads) {
  const std::size_t work = ns * ns * steps / 2;
  return std::max<std::size_t>(1, std::min(threads, work / (std::size_t{1} << 20)));
}

// Whether this processor can run the kernel (automatic and portable always can).
bool pair_kernel_supported(PairKernel kernel);

// The kernel that automatic resolves to here.
PairKernel automatic_pair_kernel();

// Adds to pairs[i * ns + j], for every i < j < ns, the sum over t < steps of
// |block[i * stride + t] - block[j * stride + t]|. Work is dealt to `threads` threads (at least
// 1); each pair is summed by one of them in the fixed order above, so the thread count does not
// change the result. The kernel must be supported.
void add_pair_sums(const double* block, std::size_t stride, std::size_t steps, std::size_t ns,
                   double* pairs, std::size_t threads, PairKernel kernel = PairKernel::automatic);

// The same for a block that holds missing values (NaN): adds to pairs[i * ns + j] the sum of
// |block[i * stride + t] - block[j * stride + t]| over the steps t at which neither is NaN, and
// their number to counts[i * ns + j]. Each pair is summed by one thread in time order.
void add_masked_pair_sums(const double* block, std::size_t stride, std::size_t steps,
                          std::size_t ns, double* pairs, double* counts, std::size_t threads);

// One pair, the same sum in the same order (the reference for the tiles, and the kernel for pairs
// that do not fill a tile).
double abs_difference_sum(const double* a, const double* b, std::size_t steps);

}  // namespace critter::detail
