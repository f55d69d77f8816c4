// Elementary functions that give the same bits on every x86-64 (and every IEEE 754) machine.
//
// glibc picks its exp, log, pow, sin, cos and tanh at run time by the processor's features (an
// FMA variant where the processor has FMA), and the variants differ in the last bit. A history
// simulated, or a model learned, on two machines then differed, and the golden models with it.
// These are built from +, -, *, / and sqrt alone, which IEEE 754 rounds exactly, so the same
// inputs give the same outputs everywhere (the build turns off contraction into FMA,
// -ffp-contract=off). They are within a few units in the last place of the true values; they
// are for the worlds and the learner, where the bits matter, not for speed records.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace critter::math {
namespace detail {

// 2^k for an integer k from -1022 to 1023, exactly.
inline double power_of_two(int k) {
  return std::bit_cast<double>(static_cast<std::uint64_t>(k + 1023) << 52);
}

// ln 2 in two parts: kLn2High has its low 32 bits zero, so k * kLn2High is exact for |k| < 2^20.
constexpr double kLn2High = 6.93147180369123816490e-01;
constexpr double kLn2Low = 1.90821492927058770002e-10;

// pi / 2 in three parts of 33 bits each (fdlibm's pio2_1, pio2_2, pio2_3) and what is left
// after the third: k * each part is exact for |k| < 2^20.
constexpr double kHalfPi1 = 1.57079632673412561417e+00;
constexpr double kHalfPi2 = 6.07710050630396597660e-11;
constexpr double kHalfPi3 = 2.02226624871116645580e-21;
constexpr double kHalfPi3Tail = 8.47842766036889956997e-32;

// sin r and cos r for |r| <= pi / 4 (Taylor series to r^17 and r^18: the first term left out is
// below 1e-19 of the result).
inline double sin_kernel(double r) {
  const double s = r * r;
  double p = -1.0 / 355687428096000.0;  // -1 / 17!
  p = p * s + 1.0 / 1307674368000.0;
  p = p * s - 1.0 / 6227020800.0;
  p = p * s + 1.0 / 39916800.0;
  p = p * s - 1.0 / 362880.0;
  p = p * s + 1.0 / 5040.0;
  p = p * s - 1.0 / 120.0;
  p = p * s + 1.0 / 6.0;
  return r - r * s * p;
}

inline double cos_kernel(double r) {
  const double s = r * r;
  double p = -1.0 / 6402373705728000.0;  // -1 / 18!
  p = p * s + 1.0 / 20922789888000.0;
  p = p * s - 1.0 / 87178291200.0;
  p = p * s + 1.0 / 479001600.0;
  p = p * s - 1.0 / 3628800.0;
  p = p * s + 1.0 / 40320.0;
  p = p * s - 1.0 / 720.0;
  p = p * s + 1.0 / 24.0;
  // 1 - s/2 + s^2 p, with 1 - s/2 summed so that its rounding error is kept.
  const double half = 0.5 * s;
  const double w = 1.0 - half;
  return w + (((1.0 - w) - half) + s * s * p);
}

// x = k * pi/2 + r with |r| <= about pi/4; returns k mod 4 and sets r. Exact reduction for
// |x| < 2^19 * pi/2 (a heading of 800 000 radians); beyond, x is first taken modulo the double
// nearest 2 pi (exact, but that double is not 2 pi: the same bits everywhere, less accurate).
inline int reduce_half_pi(double x, double& r) {
  if (!(std::abs(x) < 823549.0)) x = std::remainder(x, 6.283185307179586);
  const double k = std::nearbyint(x * 0.63661977236758134308);
  r = ((x - k * kHalfPi1) - k * kHalfPi2) - k * kHalfPi3;
  r -= k * kHalfPi3Tail;
  return static_cast<int>(static_cast<std::int64_t>(k) & 3);
}

}  // namespace detail

// e^x.
inline double exp(double x) {
  if (std::isnan(x)) return x;
  if (x > 709.782712893384) return std::numeric_limits<double>::infinity();
  if (x < -745.1332191019412) return 0.0;
  const double k = std::nearbyint(x * 1.44269504088896340736);
  const double r = (x - k * detail::kLn2High) - k * detail::kLn2Low;
  // e^r for |r| <= 0.35 by its Taylor series to r^13 (the first term left out is below 1e-17).
  double p = 1.0 / 6227020800.0;
  p = p * r + 1.0 / 479001600.0;
  p = p * r + 1.0 / 39916800.0;
  p = p * r + 1.0 / 3628800.0;
  p = p * r + 1.0 / 362880.0;
  p = p * r + 1.0 / 40320.0;
  p = p * r + 1.0 / 5040.0;
  p = p * r + 1.0 / 720.0;
  p = p * r + 1.0 / 120.0;
  p = p * r + 1.0 / 24.0;
  p = p * r + 1.0 / 6.0;
  p = p * r + 0.5;
  const double e = 1.0 + (r + r * r * p);
  const int n = static_cast<int>(k);
  // Scaled in two steps where 2^n alone is not a normal double.
  if (n > 1023) return e * detail::power_of_two(1023) * detail::power_of_two(n - 1023);
  if (n < -1022) return e * detail::power_of_two(n + 1022) * detail::power_of_two(-1022);
  return e * detail::power_of_two(n);
}

// The natural logarithm: NaN below 0, -infinity at 0.
inline double log(double x) {
  if (std::isnan(x) || x < 0.0) return std::numeric_limits<double>::quiet_NaN();
  if (x == 0.0) return -std::numeric_limits<double>::infinity();
  if (std::isinf(x)) return x;
  int e = 0;
  double m = std::frexp(x, &e);  // x = m 2^e, m in [0.5, 1)
  if (m < 0.70710678118654752440) {
    m *= 2.0;
    --e;
  }
  // log m = 2 atanh f, f = (m - 1) / (m + 1), |f| <= 0.172: the odd series to f^21.
  const double f = (m - 1.0) / (m + 1.0);
  const double s = f * f;
  double p = 1.0 / 21.0;
  p = p * s + 1.0 / 19.0;
  p = p * s + 1.0 / 17.0;
  p = p * s + 1.0 / 15.0;
  p = p * s + 1.0 / 13.0;
  p = p * s + 1.0 / 11.0;
  p = p * s + 1.0 / 9.0;
  p = p * s + 1.0 / 7.0;
  p = p * s + 1.0 / 5.0;
  p = p * s + 1.0 / 3.0;
  const double log_m = 2.0 * f + 2.0 * f * s * p;
  const double k = e;
  return k * detail::kLn2High + (log_m + k * detail::kLn2Low);
}

// x^y for x > 0 (as e^(y log x)); NaN for x <= 0.
inline double pow_positive(double x, double y) {
  if (!(x > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return math::exp(y * math::log(x));
}

inline double sin(double x) {
  if (!std::isfinite(x)) return std::numeric_limits<double>::quiet_NaN();
  double r = 0.0;
  switch (detail::reduce_half_pi(x, r)) {
    case 0:
      return detail::sin_kernel(r);
    case 1:
      return detail::cos_kernel(r);
    case 2:
      return -detail::sin_kernel(r);
    default:
      return -detail::cos_kernel(r);
  }
}

inline double cos(double x) {
  if (!std::isfinite(x)) return std::numeric_limits<double>::quiet_NaN();
  double r = 0.0;
  switch (detail::reduce_half_pi(x, r)) {
    case 0:
      return detail::cos_kernel(r);
    case 1:
      return -detail::sin_kernel(r);
    case 2:
      return -detail::cos_kernel(r);
    default:
      return detail::sin_kernel(r);
  }
}

// tanh x = u / (u + 2) with u = e^(2x) - 1, which for small x comes from its series (no
// cancellation), otherwise (1 - e^-2|x|) / (1 + e^-2|x|).
inline double tanh(double x) {
  if (std::isnan(x)) return x;
  const double a = std::abs(x);
  if (a > 22.0) return std::copysign(1.0, x);
  double t = 0.0;
  if (a < 0.625) {
    // e^z - 1 for z = 2a < 1.25: z (1 + z/2 (1 + z/3 (1 + ... z/21))), its Taylor series to
    // z^21 (the first term left out is below 3e-18 of the result).
    const double z = 2.0 * a;
    double p = 1.0;
    for (int n = 21; n >= 2; --n) p = 1.0 + p * z / n;
    const double u = z * p;
    t = u / (u + 2.0);
  } else {
    const double e = math::exp(-2.0 * a);
    t = (1.0 - e) / (1.0 + e);
  }
  return std::copysign(t, x);
}

// sqrt(x^2 + y^2), for values far from overflow (layouts, positions and errors).
inline double hypot(double x, double y) {
  return std::sqrt(x * x + y * y);
}

}  // namespace critter::math
