#include "critter/motion.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "critter/error.hpp"

namespace critter {

MotionDetectors::MotionDetectors(const Formation& formation, const MotionOptions& options)
    : sensors_(formation.sensors) {
  if (!(options.radius > 0.0)) {
    throw InputError(fmt::format("motion radius must be positive, got {}", options.radius));
  }
  average_ = options.spatial_gradient == SpatialGradient::average;
  const auto& p = formation.positions;
  links_.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    // The units within the radius, nearest first (ties by index), at most max_neighbours.
    std::vector<std::pair<double, std::size_t>> near;
    for (std::size_t j = 0; j < p.size(); ++j) {
      const double distance = std::hypot(p[j][0] - p[i][0], p[j][1] - p[i][1]);
      if (j != i && distance < options.radius && distance > 0.0) near.emplace_back(distance, j);
    }
    std::sort(near.begin(), near.end());
    if (options.max_neighbours > 0 && near.size() > options.max_neighbours) {
      near.resize(options.max_neighbours);
    }
    double total = 0.0;
    for (const auto& [distance, j] : near) {
      const double dx = p[j][0] - p[i][0], dy = p[j][1] - p[i][1];
      links_[i].push_back({j, 1.0 / distance, 1.0 / distance, dx / distance, dy / distance});
      total += 1.0 / distance;
    }
    for (Link& link : links_[i]) link.weight /= total;
    isolated_ += links_[i].empty() ? 1 : 0;
  }
}

void MotionDetectors::field(std::span<const double> previous, std::span<const double> current,
                            std::span<double> field) const {
  constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const std::size_t si = sensors_[i];
    const double et = current[si] - previous[si];
    double vx = 0.0, vy = 0.0;
    bool seen = links_[i].empty();
    for (const Link& link : links_[i]) {
      const std::size_t sj = sensors_[link.to];
      double difference = current[sj] - current[si];
      if (average_) difference = 0.5 * (difference + previous[sj] - previous[si]);
      const double v = -et * difference * link.inverse_distance * link.weight;
      // A link with a missing reading at either end, at either frame, sees nothing.
      if (std::isnan(v)) continue;
      seen = true;
      vx += v * link.ux;
      vy += v * link.uy;
    }
    field[2 * i] = seen && !std::isnan(et) ? vx : kMissing;
    field[2 * i + 1] = seen && !std::isnan(et) ? vy : kMissing;
  }
}

std::vector<double> MotionDetectors::response(std::span<const double> flow) const {
  std::vector<double> out(2 * links_.size(), 0.0);
  for (std::size_t i = 0; i < links_.size(); ++i) {
    for (const Link& link : links_[i]) {
      const double along = flow[2 * i] * link.ux + flow[2 * i + 1] * link.uy;
      out[2 * i] += link.weight * along * link.ux;
      out[2 * i + 1] += link.weight * along * link.uy;
    }
  }
  return out;
}

}  // namespace critter
