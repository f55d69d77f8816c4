// Which vector lanes MotionDetectors::fields runs on (and AmvfAccumulator adds its fields up on),
// for tests and benchmarks.
#pragma once

#include <cstddef>

namespace critter::detail {

// The lane counts this processor can run (2 always, 4 with AVX2, 8 with AVX-512 F).
bool motion_lanes_available(std::size_t lanes);
// The lane count in use (AmvfAccumulator adds fields up on as many).
std::size_t motion_lanes();
// Makes every later fields() call run on `lanes` lanes (0: the widest available); returns the
// count that was in use. Throws std::logic_error for a count not available.
std::size_t use_motion_lanes(std::size_t lanes);

}  // namespace critter::detail
