// The pass 1 kernel (src/pair_sums.hpp): every instruction set's tiles and single pairs against
// the documented summation order, bit for bit, on shapes that leave partial tiles, partial lanes
// and several bands.
#include "structure/pair_sums.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "util/rng.hpp"

namespace critter::detail {
namespace {

const PairKernel kKernels[] = {PairKernel::avx512, PairKernel::avx2, PairKernel::portable};

// rows x stride values in [-1, 1], rows 0 and 1 constant and two-valued.
std::vector<double> random_block(std::size_t rows, std::size_t stride, std::uint64_t seed) {
  std::vector<double> block(rows * stride);
  Rng rng(seed);
  for (std::size_t c = 0; c < rows; ++c) {
    for (std::size_t t = 0; t < stride; ++t) {
      double v = rng.uniform(-1.0, 1.0);
      if (c == 0) v = 0.25;
      if (c == 1) v = v < 0 ? -1.0 : 1.0;
      block[c * stride + t] = v;
    }
  }
  return block;
}

// The documented order, written out: lane k sums the steps t with t % 8 == k in time order, and
// the lanes are added in order 0..7.
double reference_sum(const double* a, const double* b, std::size_t steps) {
  double lane[8] = {};
  for (std::size_t t = 0; t < steps; ++t) lane[t % 8] += std::abs(a[t] - b[t]);
  double sum = 0.0;
  for (double v : lane) sum += v;
  return sum;
}

// The upper triangle, one pair at a time.
std::vector<double> one_pair_at_a_time(const std::vector<double>& block, std::size_t stride,
                                       std::size_t steps, std::size_t ns) {
  std::vector<double> pairs(ns * ns, 0.0);
  for (std::size_t i = 0; i < ns; ++i) {
    for (std::size_t j = i + 1; j < ns; ++j) {
      pairs[i * ns + j] = reference_sum(&block[i * stride], &block[j * stride], steps);
      EXPECT_EQ(abs_difference_sum(&block[i * stride], &block[j * stride], steps),
                pairs[i * ns + j]);
    }
  }
  return pairs;
}

TEST(PairSums, OnePairIsTheSumOfAbsoluteDifferences) {
  const std::vector<double> a = {0.5, -1.0, 0.25, 1.0, 0.0, -0.5, 0.75, 1.0, -1.0, 0.125};
  const std::vector<double> b = {-0.5, 1.0, 0.25, 0.0, 0.5, 0.5, -0.25, -1.0, 1.0, 0.0};
  double expected = 0.0;
  for (std::size_t t = 0; t < a.size(); ++t) expected += std::abs(a[t] - b[t]);
  EXPECT_EQ(abs_difference_sum(a.data(), b.data(), a.size()),
            expected);  // sums of binary fractions
  EXPECT_EQ(abs_difference_sum(a.data(), b.data(), 0), 0.0);
}

TEST(PairSums, EveryKernelGivesTheBitsOfTheDocumentedOrder) {
  // ns 1..23 crosses whole and partial quads; steps cross whole and partial lanes.
  for (std::size_t ns : {1, 2, 3, 4, 5, 8, 9, 21, 23}) {
    for (std::size_t steps : {0, 1, 7, 8, 13, 64, 509, 512}) {
      const std::size_t stride = 512;
      const auto block = random_block(ns, stride, 100 + ns + steps);
      const auto expected = one_pair_at_a_time(block, stride, steps, ns);
      for (PairKernel kernel : kKernels) {
        if (!pair_kernel_supported(kernel)) continue;
        std::vector<double> pairs(ns * ns, 0.0);
        add_pair_sums(block.data(), stride, steps, ns, pairs.data(), 1, kernel);
        EXPECT_EQ(pairs, expected)
            << "ns " << ns << " steps " << steps << " kernel " << static_cast<int>(kernel);
      }
    }
  }
}

TEST(PairSums, ManyBandsAndThreadsGiveTheSameBits) {
  // 300 rows of 512 steps span three bands of 32 quads; the lower triangle stays untouched.
  const std::size_t ns = 300, stride = 512;
  const auto block = random_block(ns, stride, 7);
  const auto expected = one_pair_at_a_time(block, stride, stride, ns);
  for (PairKernel kernel : kKernels) {
    if (!pair_kernel_supported(kernel)) continue;
    for (std::size_t threads : {1, 2, 3}) {
      std::vector<double> pairs(ns * ns, 0.0);
      add_pair_sums(block.data(), stride, stride, ns, pairs.data(), threads, kernel);
      EXPECT_EQ(pairs, expected) << "threads " << threads << " kernel " << static_cast<int>(kernel);
    }
  }
}

TEST(PairSums, SumsAddToWhatIsThere) {
  const std::size_t ns = 6, stride = 16;
  const auto block = random_block(ns, stride, 3);
  std::vector<double> pairs(ns * ns, 1.0);
  add_pair_sums(block.data(), stride, stride, ns, pairs.data(), 1);
  const auto sums = one_pair_at_a_time(block, stride, stride, ns);
  for (std::size_t i = 0; i < ns; ++i) {
    for (std::size_t j = 0; j < ns; ++j) {
      EXPECT_EQ(pairs[i * ns + j], j > i ? 1.0 + sums[i * ns + j] : 1.0) << i << "," << j;
    }
  }
}

TEST(PairSums, TheAutomaticKernelIsSupported) {
  EXPECT_TRUE(pair_kernel_supported(automatic_pair_kernel()));
  EXPECT_NE(automatic_pair_kernel(), PairKernel::automatic);
}

}  // namespace
}  // namespace critter::detail
