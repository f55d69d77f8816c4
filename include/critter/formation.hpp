// Formation, Pierce (1991), §4.4: a two-dimensional position for every sensor of a group, such
// that distances between positions follow the distances d1 between the sensors.
//
// The paper relaxes a spring system from random positions. That recovers the critter's ring of
// 16 sonars, but folds long arcs and grids: d1 saturates for sensors far apart (their values
// are unrelated, whatever the distance), so far pairs all ask for the same length. critter
// therefore trusts only near pairs:
//   0. with local_scale (the default), each pair's d1 is divided by the geometric mean of its two
//      sensors' local scales, a sensor's scale being its d1 to its second nearest in the group
//      (local scaling, as in self-tuning spectral clustering). d1 grows with how much sensors
//      vary as well as with how far apart they are: on the tank, driving back and forth, the
//      front and back sonars change most, so their ring neighbours sit at d1 0.27 while side
//      sonars two apart sit at 0.24. Measured in each sensor's own spacing, every sonar's two
//      nearest are its ring neighbours again; and a sensor beside a gap (a dead sensor of a
//      ring) has a far second nearest, so the sensor across the gap comes nearer than the one
//      two along on its own side;
//   1. a neighbourhood graph joins each sensor to its `neighbours` nearest, and geodesic
//      distances along it (edge lengths the distances of step 0) replace d1, as in Isomap. With
//      local_scale there are two graphs per size: neighbours chosen by d1, and chosen by the
//      scaled distances (the second closes a ring across its gaps; the first keeps a sensor that
//      is far from all others, such as a glitching beam, from joining two far parts of an arc);
//   2. classical MDS of the geodesic distances gives the initial layout (or, with
//      init = "random", seeded random positions as in the paper);
//   3. stress majorization (weighted SMACOF) refines it, each pair weighted by
//      geodesic^-weight_power, so near pairs count most;
//   4. with local_scale, the graphs are laid out again with d1's own edge lengths, and such a
//      layout replaces the chosen one when it keeps about as many sensors' two nearest (at most
//      4% of the sensors fewer, rounded down): the motion detectors divide by layout distances,
//      which then follow d1, how far apart the sensors' readings are (the critter's ring comes out
//      as the formation of d1 itself; the Duke log's advance is a primitive only so);
//   5. with ring (the default), a group of at most 64 sensors whose d1 is a ring's is laid out as
//      that ring (see below);
//   6. the layout is centred and scaled so that its largest distance is 1.
// With neighbours = 0 (the default) steps 1-3 run for several neighbourhood sizes. With
// local_scale, layouts that keep every sensor's two nearest (by the distances of step 0) come
// first, graphs chosen by d1 before those chosen by the scaled distances, and among those the
// fewest neighbours (a chain's own graph: each neighbour more is a shortcut across the chain);
// then the least stress wins. Least stress alone cannot choose for a chain: a graph that breaks
// a gapped ring into a line embeds with no stress at all, and a ring with more neighbours fits
// its geodesics well but bends. Keeping the two nearest cannot choose for a 2-D array, whose two
// nearest are a pair of several about equally near, which a chain through them keeps best. Without
// local_scale (the formation before 2026-12-15) d1 is used as it is, with the graphs d1
// chooses, and the layout with the least stress is kept.
// A ring with gaps (dead sensors) defeats the choice above: beside a gap a sensor's two nearest
// are both on its own side, so a chain opened at one gap keeps every sensor's two nearest, and
// layouts over more neighbours close the ring but pull the gaps shut. Step 5 therefore asks d1
// itself which it is. It takes the shortest closed tour through the sensors by d1 that 2-opt
// reaches (from nearest-neighbour tours begun at four sensors), and measures every pair's
// distance along it both ways: around the closed tour (the shorter way round, d1's edge lengths)
// and along the chain that opening its longest edge leaves. When d1 follows the closed tour
// better (Spearman rank correlation over the pairs) and at least 0.8, and when the tour has a
// gap (an edge at least 1.35 times as long as both edges beside it), the group is a ring with
// gaps; and unless the chosen layout's distances already follow those around the ring
// (Spearman at least 0.97), it is laid out over the graph of its
// tour, each sensor joined to its two tour neighbours with d1's lengths (steps 2 and 3, the
// refinement weighing every pair alike), so a gap keeps its length. A
// 2-D array orders d1 along no tour (at most 0.6 on the 4 x 4 to 8 x 8 eyes), and an arc follows
// its chain better than the ring that joins its ends (a 270-degree fan of 10 to 24 beams: 0.95
// against 0.87-0.91). A group of more than screen_above sensors makes the choice among quick
// layouts of its candidates (from 64 landmarks, without refinement) and lays out only the chosen
// graph in full. The result is deterministic: no random draw unless init = "random", and then from
// `seed`.
//
// Degenerate input: a group of 1 sensor sits at the origin; a group whose d1 distances are all
// 0 (identical sensors) is placed evenly on a circle of diameter 1, with stress 0, since no
// layout is better than another.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "critter/options.hpp"

namespace critter {

// The initial layout: classical MDS of the geodesic distances, or seeded random positions (the
// paper's relaxation from random positions).
enum class FormationInit { geodesic, random };
template <>
inline constexpr std::array<std::string_view, 2> enum_names<FormationInit> = {"geodesic", "random"};

struct FormationOptions {
  // Nearest neighbours per sensor in the neighbourhood graph. 0 chooses: layouts are made for
  // 2, 3, 4, 6, 8 and 12 neighbours and one is kept as above (a ring wants few, whose geodesics
  // run along it; a grid more, whose geodesics cut across).
  std::size_t neighbours = 0;
  // Local scaling of d1 before the layout, the choice by kept nearest neighbours and the
  // layout again with d1's lengths (steps 0, 1 and 4 above); false: the formation before
  // 2026-12-15.
  bool local_scale = true;
  // Initial layout.
  FormationInit init = FormationInit::geodesic;
  // Each pair's weight in the refinement is geodesic^-weight_power: larger trusts near pairs
  // more.
  double weight_power = 2.0;
  // Stress majorization iterations at most, and the relative stress change that stops them.
  std::size_t iterations = 300;
  double tolerance = 1e-7;
  // Seed of the random initial layout.
  std::uint64_t seed = 1;
  // Groups of more sensors than this choose their graph on quick layouts (geodesics from 64
  // landmarks, landmark MDS, no refinement), and only the graph chosen is laid out in full: a
  // full layout costs O(m^2 log m) for its geodesics and O(m^3) for its Cholesky factor, about
  // 2 s at 2 304 sensors, for each of 13 candidates.
  std::size_t screen_above = 1024;
  // Step 5, with local_scale: a group of at most 64 sensors that d1 orders as a ring is laid
  // out over its tour; false: the formation before 2026-12-23.
  bool ring = true;
  friend bool operator==(const FormationOptions&, const FormationOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, FormationOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(
      OptionField{"neighbours", "Neighbours per sensor in the formation graph (0: choose)", 0, 1e6},
      o.neighbours);
  visit(
      OptionField{"local_scale",
                  "Formation: scale d1 by each sensor's local spacing and prefer layouts that keep "
                  "every sensor's two nearest"},
      o.local_scale);
  visit(OptionField{"init", "Initial formation: geodesic (MDS) or random"}, o.init);
  visit(OptionField{"iterations", "Formation refinement iterations, at most", 1, 1e7},
        o.iterations);
  visit(OptionField{"tolerance", "Relative stress change that stops them", 0, 1}, o.tolerance);
  visit(
      OptionField{"weight_power", "Pair weights in the refinement: geodesic^-weight_power", 0, 16},
      o.weight_power);
  visit(OptionField{"seed", "Seed of the random initial formation"}, o.seed);
  visit(OptionField{"screen_above",
                    "Formation: groups of more sensors choose their graph on quick landmark "
                    "layouts and lay out only that one in full",
                    0, 1e9},
        o.screen_above);
  visit(OptionField{"ring",
                    "Formation: lay out a group of at most 64 sensors that d1 orders as a ring "
                    "over its shortest closed tour"},
        o.ring);
}

using Point = std::array<double, 2>;

struct Formation {
  std::vector<std::size_t> sensors;  // sense indices, in the order of the positions
  std::vector<Point> initial;        // the layout before refinement, scaled like positions
  std::vector<Point> positions;      // largest distance 1
  // Weighted normalized stress of the final layout against the geodesic distances:
  // sum w (g - |x_i - x_j|)^2 / sum w g^2 at the best scale, in [0, 1].
  double stress = 0.0;
  std::size_t iterations = 0;  // majorization iterations run
  std::size_t neighbours = 0;  // neighbours per sensor of the graph used
  // Which distances chose the graph's neighbours: "d1" or "scaled", or "tour" for a ring laid
  // over its tour (step 5; empty for degenerate groups).
  std::string graph;
  // Sensors whose two nearest in the layout are their two nearest by the distances laid out
  // (scaled or not; ties by index).
  std::size_t kept_nearest = 0;
  friend bool operator==(const Formation&, const Formation&) = default;
};

// The formation of the sensors `group` from the full n x n matrix d1 (row-major); the candidate
// neighbourhood sizes are tried on `threads` threads (0: all cores), with the same layout for
// any count. Throws InputError for a sensor index out of range.
Formation formation(const std::vector<double>& d1, std::size_t n,
                    const std::vector<std::size_t>& group, const FormationOptions& options = {},
                    std::size_t threads = 0);

namespace detail {

// How a formation's candidate layouts are made: make(count, one) returns one(c) for every
// candidate c < count, in candidate order. one(c) depends on nothing but c and formation()'s
// arguments, so any process given those arguments may compute it: formation() runs them on
// threads, and learning under mpirun shares them out among the processes.
using CandidateLayouts = std::function<std::vector<Formation>(
    std::size_t count, const std::function<Formation(std::size_t)>& one)>;

// The candidates laid out on `threads` threads (0: all cores); the same layouts for any count.
CandidateLayouts layouts_on_threads(std::size_t threads);

// formation() with its candidates laid out by make; a single layout (of a screened group's
// chosen graph, or when one graph is laid out again) runs its geodesics on `threads` threads
// (0: all cores), the same bits for any count.
Formation formation(const std::vector<double>& d1, std::size_t n,
                    const std::vector<std::size_t>& group, const FormationOptions& options,
                    const CandidateLayouts& make, std::size_t threads = 1);

}  // namespace detail

// Geodesic distances along the symmetric k-nearest-neighbour graph of a distance matrix (m x m).
// Infinite between unconnected sensors.
std::vector<double> geodesic_distances(const std::vector<double>& distances, std::size_t m,
                                       std::size_t neighbours);

// A distance matrix (m x m) locally scaled: each pair divided by the geometric mean of its two
// sensors' scales, a sensor's scale being its distance to its second nearest (if that is 0, its
// smallest positive distance; if none, 1), then the whole scaled to a largest entry of 1.
// Fewer than 3 sensors: unchanged.
std::vector<double> locally_scaled(const std::vector<double>& distances, std::size_t m);

// How many of the points have as their two nearest points (ties by index) their two nearest by
// `distances` (m x m, ties by index). All of them when there are fewer than 3.
std::size_t kept_nearest(const std::vector<Point>& positions, const std::vector<double>& distances);

}  // namespace critter
