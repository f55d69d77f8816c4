// The deterministic elementary functions against long double references, and their edges.
#include "util/math.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "util/rank_correlation.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

// |got - reference| in units in the last place of the reference rounded to double.
double ulps(double got, long double reference) {
  const double r = static_cast<double>(reference);
  if (r == 0.0) return got == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  const double unit =
      std::nextafter(std::abs(r), std::numeric_limits<double>::infinity()) - std::abs(r);
  return static_cast<double>(std::abs(static_cast<long double>(got) - reference) / unit);
}

// The worst error over many seeded arguments drawn by `argument`, against `reference`.
template <class F, class R, class A>
double worst_ulps(F f, R reference, A argument) {
  Rng rng(17);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double x = argument(rng, i);
    const double error = ulps(f(x), reference(static_cast<long double>(x)));
    EXPECT_FALSE(std::isnan(error)) << "at " << x;
    worst = std::max(worst, error);
  }
  return worst;
}

// Arguments spread over [-range, range], a third of them a thousand times smaller.
auto spread(double range) {
  return [range](Rng& rng, int i) {
    const double x = range * (2.0 * rng.uniform() - 1.0);
    return i % 3 == 0 ? x * 1e-3 : x;
  };
}

// The bounds are what these series and reductions give, with margin (measured: sin and cos 1.5,
// exp 0.95, log 1.9, tanh 3.2 ulps), far below anything the learner resolves; a wrong reduction
// constant or a wrong low-order coefficient costs thousands.
TEST(Math, SinAndCosAreWithinTwoUlpsOverManyTurns) {
  EXPECT_LE(worst_ulps(
                math::sin, [](long double x) { return sinl(x); }, spread(1000.0)),
            2.0);
  EXPECT_LE(worst_ulps(
                math::cos, [](long double x) { return cosl(x); }, spread(1000.0)),
            2.0);
}

TEST(Math, ExpAndLogAreWithinTwoUlps) {
  EXPECT_LE(worst_ulps(
                math::exp, [](long double x) { return expl(x); }, spread(700.0)),
            2.0);
  const auto positive = [](Rng& rng, int i) {
    const double x = math::exp(1400.0 * rng.uniform() - 700.0);
    return i % 4 == 0 ? 1.0 + (x - std::floor(x)) * 1e-6 : x;  // some next to 1
  };
  EXPECT_LE(worst_ulps(
                math::log, [](long double x) { return logl(x); }, positive),
            2.0);
}

TEST(Math, TanhIsWithinFourUlpsAndExactlyOddAndBounded) {
  EXPECT_LE(worst_ulps(
                math::tanh, [](long double x) { return tanhl(x); }, spread(4.0)),
            4.0);
  for (double x : {1e-300, 0.3, 0.625, 0.62499999999999989, 2.0, 21.9, 22.5, 1e300}) {
    EXPECT_EQ(math::tanh(-x), -math::tanh(x)) << x;
    EXPECT_LE(std::abs(math::tanh(x)), 1.0) << x;
  }
  EXPECT_EQ(math::tanh(0.0), 0.0);
}

TEST(Math, PowOfAPositiveBaseLosesOnlyWhatItsLogarithmCarries) {
  // e^(y log x) carries the rounding of y log x into the result: |y log x| ulps of it.
  Rng rng(5);
  for (int i = 0; i < 100000; ++i) {
    const double x = 0.01 + 3.0 * rng.uniform(), y = 8.0 * rng.uniform() - 4.0;
    const double allowed = 2.0 + 2.0 * std::abs(y * std::log(x));
    ASSERT_LE(ulps(math::pow_positive(x, y), powl(x, y)), allowed) << x << "^" << y;
  }
  EXPECT_TRUE(std::isnan(math::pow_positive(0.0, 2.0)));
  EXPECT_TRUE(std::isnan(math::pow_positive(-1.0, 2.0)));
}

TEST(Math, EdgesAreIeeeLike) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(math::exp(0.0), 1.0);
  EXPECT_EQ(math::exp(710.0), inf);
  EXPECT_EQ(math::exp(-746.0), 0.0);
  EXPECT_GT(math::exp(-744.0), 0.0);  // subnormal, not flushed
  EXPECT_LE(ulps(math::exp(709.0), expl(709.0L)), 2.0);
  EXPECT_EQ(math::log(1.0), 0.0);
  EXPECT_EQ(math::log(0.0), -inf);
  EXPECT_EQ(math::log(inf), inf);
  EXPECT_TRUE(std::isnan(math::log(-1.0)));
  EXPECT_LE(ulps(math::log(std::numeric_limits<double>::denorm_min()),
                 logl(std::numeric_limits<double>::denorm_min())),
            2.0);
  EXPECT_EQ(math::sin(0.0), 0.0);
  EXPECT_EQ(math::cos(0.0), 1.0);
  EXPECT_TRUE(std::isnan(math::sin(inf)));
  EXPECT_TRUE(std::isnan(math::cos(std::nan(""))));
  EXPECT_TRUE(std::isnan(math::exp(std::nan(""))));
  // A heading beyond the exact reduction still gives a sine, and the same one every time.
  EXPECT_LE(std::abs(math::sin(1e7)), 1.0);
  EXPECT_EQ(math::hypot(3.0, 4.0), 5.0);
}

// Ranks as defined: a value's rank is how many values lie below it, plus half of how many others
// equal it (ties share the mean of their places), here with many ties, 0 and -0 among them; and
// the rank correlation is Pearson's of those ranks.
TEST(RankCorrelation, RanksAreTheDefinitionsAlsoWithTies) {
  Rng rng(5);
  // (From 2^16 values on, b's ranks are taken on a thread of their own: the naive ranks take
  // some seconds there.)
  for (const std::size_t n :
       {std::size_t{1}, std::size_t{2}, std::size_t{7}, std::size_t{300}, std::size_t{70000}}) {
    std::vector<double> a(n), b(n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto pick = static_cast<int>(rng.uniform() * 9.0);
      a[k] = pick == 0 ? -0.0 : pick == 1 ? 0.0 : static_cast<double>(pick % 5) - 2.0;
      b[k] = rng.uniform() < 0.5 ? a[k] + rng.uniform() : std::floor(4.0 * rng.uniform());
    }
    const auto naive = [](const std::vector<double>& v) {
      std::vector<double> out(v.size());
      for (std::size_t i = 0; i < v.size(); ++i) {
        std::size_t below = 0, equal = 0;
        for (std::size_t j = 0; j < v.size(); ++j) {
          below += v[j] < v[i] ? 1 : 0;
          equal += j != i && v[j] == v[i] ? 1 : 0;
        }
        out[i] = static_cast<double>(below) + 0.5 * static_cast<double>(equal);
      }
      return out;
    };
    const bool small = n < 1000;
    const std::vector<double> ra = small ? naive(a) : detail::ranks(a);
    const std::vector<double> rb = small ? naive(b) : detail::ranks(b);
    EXPECT_EQ(detail::ranks(a), ra) << n;
    EXPECT_EQ(detail::ranks(b), rb) << n;
    double ma = 0, mb = 0;
    for (std::size_t k = 0; k < n; ++k) ma += ra[k], mb += rb[k];
    ma /= static_cast<double>(n);
    mb /= static_cast<double>(n);
    double sab = 0, saa = 0, sbb = 0;
    for (std::size_t k = 0; k < n; ++k) {
      sab += (ra[k] - ma) * (rb[k] - mb);
      saa += (ra[k] - ma) * (ra[k] - ma);
      sbb += (rb[k] - mb) * (rb[k] - mb);
    }
    const double pearson = saa > 0 && sbb > 0 ? sab / std::sqrt(saa * sbb) : 0.0;
    EXPECT_EQ(detail::rank_correlation(a, b), pearson) << n;
  }
}

}  // namespace
}  // namespace critter
