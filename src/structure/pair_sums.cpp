#include "structure/pair_sums.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <vector>
#include "util/cpu.hpp"

#include "util/threads.hpp"

namespace critter::detail {
namespace {

constexpr std::size_t kLanes = 8;
constexpr std::size_t kTile = 4;
// Bytes of rows j in one band: half of a 1 MiB L2 cache, leaving room for the rows i.
constexpr std::size_t kBandBytes = 512 * 1024;

template <std::size_t W>
struct Vector {
  // typedef, not using: GCC drops the attribute from a dependent alias declaration.
  typedef double Double __attribute__((vector_size(8 * W)));
  typedef std::uint64_t Bits __attribute__((vector_size(8 * W)));
};

// The P x Q pair sums of rows a[p * stride] against rows b[q * stride], into out[p * Q + q], with
// the lanes held in 8 / W vectors of W doubles per pair. Inlined into each instruction set's
// function, so the vectors never cross a call.
template <std::size_t W, std::size_t P, std::size_t Q>
__attribute__((always_inline)) inline void tile_sums(const double* a, const double* b,
                                                     std::size_t stride, std::size_t steps,
                                                     double* out, std::size_t out_stride) {
  using Double = typename Vector<W>::Double;
  using Bits = typename Vector<W>::Bits;
  constexpr std::size_t kParts = kLanes / W;
  Double sum[P][Q][kParts] = {};
  Bits magnitude = {};
  magnitude += ~(std::uint64_t{1} << 63);
  std::size_t t = 0;
  for (; t + kLanes <= steps; t += kLanes) {
    for (std::size_t h = 0; h < kParts; ++h) {
      Double x[P], y[Q];
      for (std::size_t p = 0; p < P; ++p)
        __builtin_memcpy(&x[p], a + p * stride + t + h * W, sizeof(Double));
      for (std::size_t q = 0; q < Q; ++q)
        __builtin_memcpy(&y[q], b + q * stride + t + h * W, sizeof(Double));
      for (std::size_t p = 0; p < P; ++p) {
        for (std::size_t q = 0; q < Q; ++q) {
          sum[p][q][h] +=
              __builtin_bit_cast(Double, __builtin_bit_cast(Bits, x[p] - y[q]) & magnitude);
        }
      }
    }
  }
  for (std::size_t p = 0; p < P; ++p) {
    for (std::size_t q = 0; q < Q; ++q) {
      double lane[kLanes];
      for (std::size_t h = 0; h < kParts; ++h) {
        for (std::size_t k = 0; k < W; ++k) lane[h * W + k] = sum[p][q][h][k];
      }
      for (std::size_t u = t, k = 0; u < steps; ++u, ++k) {
        lane[k] += std::abs(a[p * stride + u] - b[q * stride + u]);
      }
      double total = 0.0;
      for (double v : lane) total += v;
      out[p * out_stride + q] = total;
    }
  }
}

// A 4 x 4 tile, out[p * 4 + q], and one pair, in each instruction set. Chosen at run time (not
// by target_clones, whose resolvers run before a sanitizer's runtime is ready).
using TileFunction = void (*)(const double*, const double*, std::size_t, std::size_t, double*);
using PairFunction = double (*)(const double*, const double*, std::size_t);

__attribute__((target("avx512f"))) void tile_avx512(const double* a, const double* b,
                                                    std::size_t stride, std::size_t steps,
                                                    double* out) {
  tile_sums<8, 4, 4>(a, b, stride, steps, out, kTile);
}

__attribute__((target("avx512f"))) double pair_avx512(const double* a, const double* b,
                                                      std::size_t steps) {
  double out = 0.0;
  tile_sums<8, 1, 1>(a, b, 0, steps, &out, 1);
  return out;
}

// Sixteen 4-lane accumulators would not fit AVX2's sixteen registers, so four 2 x 2 sub-tiles.
template <std::size_t W>
__attribute__((always_inline)) inline void tile_by_quarters(const double* a, const double* b,
                                                            std::size_t stride, std::size_t steps,
                                                            double* out) {
  for (std::size_t p = 0; p < kTile; p += 2) {
    for (std::size_t q = 0; q < kTile; q += 2) {
      tile_sums<W, 2, 2>(a + p * stride, b + q * stride, stride, steps, out + p * kTile + q, kTile);
    }
  }
}

__attribute__((target("avx2"))) void tile_avx2(const double* a, const double* b, std::size_t stride,
                                               std::size_t steps, double* out) {
  tile_by_quarters<4>(a, b, stride, steps, out);
}

__attribute__((target("avx2"))) double pair_avx2(const double* a, const double* b,
                                                 std::size_t steps) {
  double out = 0.0;
  tile_sums<4, 1, 1>(a, b, 0, steps, &out, 1);
  return out;
}

void tile_portable(const double* a, const double* b, std::size_t stride, std::size_t steps,
                   double* out) {
  tile_by_quarters<2>(a, b, stride, steps, out);
}

double pair_portable(const double* a, const double* b, std::size_t steps) {
  double out = 0.0;
  tile_sums<2, 1, 1>(a, b, 0, steps, &out, 1);
  return out;
}

struct Kernel {
  TileFunction tile;
  PairFunction pair;
};

Kernel kernel_functions(PairKernel kernel) {
  if (kernel == PairKernel::automatic) kernel = automatic_pair_kernel();
  if (!pair_kernel_supported(kernel)) {
    throw std::logic_error("add_pair_sums: this processor lacks the kernel's instruction set");
  }
  switch (kernel) {
    case PairKernel::avx512:
      return {tile_avx512, pair_avx512};
    case PairKernel::avx2:
      return {tile_avx2, pair_avx2};
    default:
      return {tile_portable, pair_portable};
  }
}

}  // namespace

double abs_difference_sum(const double* a, const double* b, std::size_t steps) {
  static const PairFunction pair = kernel_functions(PairKernel::automatic).pair;
  return pair(a, b, steps);
}

bool pair_kernel_supported(PairKernel kernel) {
  switch (kernel) {
    case PairKernel::avx512:
      return cpu_features().avx512f;
    case PairKernel::avx2:
      return cpu_features().avx2;
    default:
      return true;
  }
}

PairKernel automatic_pair_kernel() {
  static const PairKernel best = pair_kernel_supported(PairKernel::avx512) ? PairKernel::avx512
                                 : pair_kernel_supported(PairKernel::avx2) ? PairKernel::avx2
                                                                           : PairKernel::portable;
  return best;
}

void add_pair_sums(const double* block, std::size_t stride, std::size_t steps, std::size_t ns,
                   double* pairs, std::size_t threads, PairKernel kernel) {
  const Kernel functions = kernel_functions(kernel);
  const std::size_t quads = ns / kTile;
  const std::size_t band =
      std::max<std::size_t>(1, kBandBytes / (kTile * std::max<std::size_t>(steps, 1) * 8));
  // Worker w takes every threads-th (band, row quad) unit, and every threads-th row of the pairs
  // that fill no tile (both in one quad, or j beyond the last whole quad).
  auto work = [&](std::size_t w) {
    double out[kTile * kTile];
    std::size_t unit = 0;
    for (std::size_t first = 0; first < quads; first += band) {
      const std::size_t last = std::min(quads, first + band);
      for (std::size_t qi = 0; qi + 1 < last; ++qi) {
        if (unit++ % threads != w) continue;
        const double* a = block + qi * kTile * stride;
        for (std::size_t qj = std::max(first, qi + 1); qj < last; ++qj) {
          functions.tile(a, block + qj * kTile * stride, stride, steps, out);
          for (std::size_t p = 0; p < kTile; ++p) {
            double* row = pairs + (qi * kTile + p) * ns + qj * kTile;
            for (std::size_t q = 0; q < kTile; ++q) row[q] += out[p * kTile + q];
          }
        }
      }
    }
    for (std::size_t i = w; i < ns; i += threads) {
      const std::size_t tiled_to = i < quads * kTile ? (i / kTile + 1) * kTile : ns;
      for (std::size_t j = i + 1; j < ns; ++j) {
        if (j >= tiled_to && j < quads * kTile) continue;
        pairs[i * ns + j] += functions.pair(block + i * stride, block + j * stride, steps);
      }
    }
  };
  threads = std::max<std::size_t>(threads, 1);
  run_on_threads(threads, work);
}

void add_masked_pair_sums(const double* block, std::size_t stride, std::size_t steps,
                          std::size_t ns, double* pairs, double* counts, std::size_t threads) {
  threads = std::max<std::size_t>(1, std::min(threads, ns));
  // Rows dealt round-robin, so that the long first rows and the short last ones mix.
  run_on_threads(threads, [&](std::size_t k) {
    for (std::size_t i = k; i < ns; i += threads) {
      const double* a = block + i * stride;
      for (std::size_t j = i + 1; j < ns; ++j) {
        const double* b = block + j * stride;
        double sum = 0.0, present = 0.0;
        for (std::size_t t = 0; t < steps; ++t) {
          const double d = a[t] - b[t];
          const bool both = d == d;  // false when either is NaN
          sum += both ? std::abs(d) : 0.0;
          present += both ? 1.0 : 0.0;
        }
        pairs[i * ns + j] += sum;
        counts[i * ns + j] += present;
      }
    }
  });
}

}  // namespace critter::detail
