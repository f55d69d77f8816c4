#include "testing/synthetic.hpp"

#include <cmath>
#include <numbers>

#include "util/rng.hpp"

namespace critter {
namespace {

constexpr double kPi = std::numbers::pi;

// A standard normal draw (Box-Muller), from the portable generator.
double normal(Rng& rng) {
  const double u = 1.0 - rng.uniform();  // in (0, 1]
  return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * kPi * rng.uniform());
}

}  // namespace

std::vector<Point> ring_positions(std::size_t n) {
  std::vector<Point> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 2.0 * kPi * static_cast<double>(i) / static_cast<double>(n);
    out.push_back({0.5 * std::cos(a), 0.5 * std::sin(a)});
  }
  return out;
}

std::vector<Point> arc_positions(std::size_t n, double degrees) {
  std::vector<Point> out;
  const double span = degrees * kPi / 180.0;
  for (std::size_t i = 0; i < n; ++i) {
    const double a =
        n > 1 ? -0.5 * span + span * static_cast<double>(i) / static_cast<double>(n - 1) : 0.0;
    out.push_back({0.5 * std::cos(a), 0.5 * std::sin(a)});
  }
  return out;
}

std::vector<Point> grid_positions(std::size_t width, std::size_t height) {
  std::vector<Point> out;
  for (std::size_t y = 0; y < height; ++y) {
    for (std::size_t x = 0; x < width; ++x) {
      out.push_back({static_cast<double>(x), static_cast<double>(y)});
    }
  }
  return out;
}

History random_field_history(const std::vector<Point>& positions, std::size_t steps,
                             double correlation_length, std::uint64_t seed) {
  constexpr std::size_t kWaves = 48;
  Rng rng(seed, 7);
  std::vector<Point> waves(kWaves);
  for (auto& k : waves) k = {normal(rng) / correlation_length, normal(rng) / correlation_length};
  History h;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    h.header.senses.push_back("s_" + std::to_string(i));
  }
  h.steps = steps;
  h.senses.reserve(steps * positions.size());
  std::vector<double> amplitude(kWaves), phase(kWaves);
  const double scale = std::sqrt(2.0 / static_cast<double>(kWaves));
  for (std::size_t t = 0; t < steps; ++t) {
    for (std::size_t w = 0; w < kWaves; ++w) {
      amplitude[w] = scale * normal(rng);
      phase[w] = 2.0 * kPi * rng.uniform();
    }
    for (const Point& p : positions) {
      double field = 0.0;
      for (std::size_t w = 0; w < kWaves; ++w) {
        field += amplitude[w] * std::cos(waves[w][0] * p[0] + waves[w][1] * p[1] + phase[w]);
      }
      h.senses.push_back(std::tanh(field));
    }
  }
  return h;
}

}  // namespace critter
