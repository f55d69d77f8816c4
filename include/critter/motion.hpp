// Local motion detectors, Pierce (1991), §4.5: one per unit of a sensorium, built on its
// formation. The motion seen at unit i is a weighted sum, over the units j closer than `radius`
// in the layout, of the one-dimensional optical flow from i towards j (Horn 1986):
//
//   v_ij = -E_t * E_x,   E_t = s_i(t) - s_i(t-1),   E_x = (s_j - s_i) / |x_j - x_i|
//
// (the flow -E_t / E_x weighted by E_x^2, so that it is large where the pattern has an edge),
// times the unit vector from i to j, with weights proportional to 1 / |x_j - x_i| and summing to
// 1. Only the max_neighbours nearest units within the radius count. The paper takes E_x from the
// current frame only. Then -E_t * E_x is not odd in the direction of motion: on a ring a turn also
// shows an inward or outward field, which can swamp the weaker translation field. spatial_gradient
// = "average" (the default) takes E_x as the mean of the frames t-1 and t, which is odd; "current"
// is the paper's.
//
// Degenerate input: a unit with no neighbour within the radius sees no motion (a zero vector);
// such units are counted in isolated(). Missing readings (NaN): a link with a missing reading at
// either of its units in either frame adds nothing, and a unit whose own reading is missing in
// either frame, or whose every link is, sees a missing motion: both its values are NaN.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "critter/formation.hpp"
#include "critter/options.hpp"

namespace critter {

// E_x of the detectors: the mean of frames t-1 and t (odd in the direction of motion), or frame
// t alone, as printed in the paper.
enum class SpatialGradient { average, current };
template <>
inline constexpr std::array<std::string_view, 2> enum_names<SpatialGradient> = {"average",
                                                                                "current"};

struct MotionOptions {
  // Neighbour radius in the layout, whose largest distance is 1 (the paper: 0.3).
  double radius = 0.3;
  // At most this many of the nearest units within the radius are neighbours (0: no limit). On
  // the critter's ring of 16 only the two adjacent sonars lie within 0.3, but on a 32 x 32
  // retina 0.3 of the layout is a disc of some 500 receptors; 8 keeps the detectors local
  // (a 3 x 3 neighbourhood on a grid) and pass 2 linear in the number of units.
  std::size_t max_neighbours = 8;
  SpatialGradient spatial_gradient = SpatialGradient::average;
  // Levels of detectors: 1, the paper's detectors alone; 0, as many as the data need
  // (motion_levels). Level k >= 1 sees the sensorium blurred over a disc of diameter 2^k
  // spacings (a spacing: the median distance from a unit to its nearest neighbour) and links
  // each unit to its max_neighbours nearest units from 2^k to 2^(k+1) spacings away, so that it
  // still measures a motion of up to about 2^k spacings per step, where the finer levels no
  // longer can. The field is the sum over the levels, level k weighted by 2^k.
  std::size_t levels = 0;
  friend bool operator==(const MotionOptions&, const MotionOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, MotionOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"radius", "Motion detector neighbour radius (layout size 1)", 0, 10, true},
        o.radius);
  visit(OptionField{"max_neighbours",
                    "At most this many nearest neighbours per detector (0: no limit)", 0, 1e6},
        o.max_neighbours);
  visit(OptionField{"spatial_gradient",
                    "E_x of the detectors: average (frames t-1 and t) or current (the paper's)"},
        o.spatial_gradient);
  visit(OptionField{"levels",
                    "Levels of motion detectors, each at twice the scale of the last (0: choose)",
                    0, 8},
        o.levels);
}

class SenseStatistics;

// The levels of detectors (MotionOptions::levels) a sensorium needs, from the pass 1 statistics
// alone. How far the pattern moves in a typical step is read off the statistics: for each unit,
// the distance (in spacings) to the nearest unit whose readings differ from its own, on average,
// by as much as its own readings change from one step to the next (the mean size of a change,
// from its change histogram); the median over the units is the typical shift. A shift of at most
// one spacing needs 1 level (the critter's sonars, the retina); a larger one, the fewest levels
// whose coarsest links (2^levels spacings long) reach the shift, as far as the layout holds
// links that long (2^levels spacings at most 1), and at most kMaxLevels.
std::size_t motion_levels(const Formation& formation, const SenseStatistics& statistics);

class MotionDetectors {
 public:
  static constexpr std::size_t kMaxLevels = 8;
  // levels: as chosen for the sensorium (Sensorium::motion_levels); 0 takes options.levels (1
  // when that is 0 too). Throws InputError for a radius that is not positive or more than
  // kMaxLevels levels.
  MotionDetectors(const Formation& formation, const MotionOptions& options = {},
                  std::size_t levels = 0);

  // Units of the sensorium, in the order of formation.sensors.
  std::size_t size() const { return sensors_.size(); }
  const std::vector<std::size_t>& sensors() const { return sensors_; }
  // Units with no neighbour within the radius.
  std::size_t isolated() const { return isolated_; }

  // The instantaneous motion field between two full sense vectors (all sense components, in
  // history order): 2 values (x, y) per unit, written to field (2 * size() values).
  void field(std::span<const double> previous, std::span<const double> current,
             std::span<double> field) const;

  // The motion fields of many transitions at once (see fields()), and the room they are made in.
  struct Fields {
    std::size_t steps = 0;   // transitions held
    std::size_t stride = 0;  // values of one row of `values`
    // Row k < 2 * size() holds value k of field() (x, y of unit k / 2) at each transition; row
    // 2 * size() the sum of their squares, in that order.
    std::vector<double> values;
    std::vector<double> columns, blurred;  // each unit's readings, one row per unit
    double at(std::size_t k, std::size_t transition) const {
      return values[k * stride + transition];
    }
  };
  // The fields of `steps` transitions: from `previous` to the first of `rows`, then from each of
  // `rows` to the next (full sense vectors of sense_count values, one after another; rows holds
  // at least steps * sense_count values). Each value is field()'s for the same transition, to
  // the bit, and true is returned, unless some reading, change or value is not finite (missing,
  // NaN, or infinite): then false, the values unspecified, and field() tells them step by step.
  // Runs on the widest vector lanes this processor has.
  bool fields(std::span<const double> previous, std::span<const double> rows,
              std::size_t sense_count, std::size_t steps, Fields& out) const;

  // The response of the detectors to a uniform flow of the pattern with velocity `flow[i]` at
  // each unit i (2 values per unit): sum_j w_ij (flow_i . u_ij) u_ij. Used to build the ideal
  // translation and rotation fields of a layout, for scoring.
  std::vector<double> response(std::span<const double> flow) const;

 private:
  struct Link {
    std::size_t to;           // index of the neighbour within the sensorium
    double weight;            // proportional to 1 / distance, summing to 1 over the links
    double inverse_distance;  // 1 / distance, for E_x
    double ux, uy;            // unit vector from the unit to the neighbour
  };
  // A coarser level: each unit's blur (the units averaged into its value) and links.
  struct Level {
    std::vector<std::vector<std::size_t>> blur;
    std::vector<std::vector<Link>> links;
    double gain = 1.0;
  };
  // At most this many units are blurred into one value of a coarser level.
  static constexpr std::size_t kMaxBlur = 64;
  void build_coarse(const std::vector<Point>& p, std::size_t max_neighbours, std::size_t levels);
  static void add_field(const std::vector<std::vector<Link>>& links, bool average,
                        std::span<const double> previous, std::span<const double> current,
                        std::span<double> field, double gain = 1.0);
  std::vector<std::size_t> sensors_;
  std::vector<std::vector<Link>> links_;
  std::vector<Level> coarse_;
  bool average_ = true;
  std::size_t isolated_ = 0;
};

}  // namespace critter
