// Angles in radians.
#pragma once

#include <cmath>
#include <numbers>

namespace critter {

// Wraps an angle into (-pi, pi].
inline double wrap_angle(double angle) {
  angle = std::remainder(angle, 2.0 * std::numbers::pi);
  return angle <= -std::numbers::pi ? angle + 2.0 * std::numbers::pi : angle;
}

}  // namespace critter
