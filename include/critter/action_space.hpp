// Characterizing the action space, Pierce (1991), §4.7: principal component analysis of the
// average motion vector fields by singular value decomposition, the primitive actions that best
// produce each principal field and its opposite, and every box's field as a combination of the
// principal fields. action_space() runs eight steps, each a function of its own with its own tests
// (src/actions/action_space_steps.hpp, tests/action_space_test.cpp).
//
// The amvf table A has one row per box with at least min_count steps and 2 columns per unit;
// its mean row is removed, rows are weighted (see weighting) and A = U W V'. The rows of V' are the
// principal fields, W the singular values, w_k^2 / sum w^2 the variance fractions.
//
// Sparsest axes. When two or more significant singular values nearly coincide (a square
// retina translated along either axis), any rotation of their fields is an equally good SVD, and
// the one returned mixes the motions. Their axes are then chosen so that each component's box
// coefficients, fitted linearly in the action, depend on as few action components as possible
// (quartimax on those loadings): the robot's own motor channels break the tie. Components that
// stand apart are left as the SVD gives them.
//
// Primitives. Two traps lie in the way. (a) Rotation dominates every turning field, so the box
// whose field is most parallel to the rotation component is often a turn-and-advance box. Each
// box is therefore judged by its share along one component: c_k^2 / sum_j c_j^2 over the
// significant components j (those standing out of the noise, see noise_factor), where c_j is the
// projection of the box's amvf on principal field j. (b) Many boxes are the same action (the
// critter: every negative advance is no advance), and boxes whose field is nearly zero have
// random angles.
//
// A box's own mean is noisy when the boxes are many (11^3 for a roving eye), so by default
// (smooth) each box's projections are a local linear fit, in the action, over the boxes within
// one box of it along every component, evaluated at its centre; the fit also tells which action
// components are inert near the box (fitted slopes 0 within noise, chi-square test at 1%).
//
// A primitive for component k (sign s) is a box used at least min_primitive_fraction times the
// median count, with share >= min_share, with s c_k at least min_strength times the largest |c_k|
// of any box (which keeps the near-zero boxes out), and at least `significance` standard errors
// from 0. Of these candidates, those whose share is within 0.05 of the purest are kept; of these,
// the purest of the strongest (within two standard errors or 5% of the strongest) is the reference.
// Shares are noisy: the tank's travels at (0.91, 0.73) and (0.91, 0.91) turn slightly, one each
// way, and which of them is the purer changes with the seed and the layout (shares 0.948 and 0.946
// on seed 1, measured). So every other box among the strongest whose share, within noise (its
// projections on the other components shrunk towards 0 by two standard errors), reaches the
// reference's own within noise (the reference's other projections grown by two standard errors:
// both boxes' noise counts, as the tank's full-speed travel, stronger and a little less pure than
// the box one in from the corner on held-out seed 20, needs) is a reference too; each leads to a
// primitive as below, and the most extreme of those is taken (then the strongest). While a kept box
// is a reference with one action component that is not inert near the reference set to 0, at least
// 90% as strong and with no larger projections on the other components (beyond noise), it becomes
// the reference: the roving eye's shift with a small turn added has a few percent more strength
// along the shift than the pure shift. A box then does the same as the reference when its action
// is a multiple of the reference's (more of the same action: the tank's backward travel at full
// speed, no stronger than at 0.73 because it meets walls more, and so turning a little more: such
// a box need only be kept within noise, its share counted as above; it may be weaker along the
// component, as a dense laser's fastest turns are, which move the scan farther than the detectors
// reach) or, not weaker along the component beyond two standard errors, it is kept, its own mean
// projections on the significant components equal the reference's within noise (chi-square test
// at 1%) and every action component in which they differ is inert near one of them (the critter's
// negative advances). Of those the most extreme action (largest sum of |centre|) is taken, as the
// paper's (+-0.91, -0.91). A component with no candidate has no primitive: "no action corresponds
// well". dof counts the components that have at least one primitive.
#pragma once

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "critter/amvf.hpp"
#include "critter/options.hpp"

namespace critter {

// Rows of the SVD, each weight over the mean weight. With n a box's steps and s its spread (the
// root mean square, over the field's values, of a step's deviation from the box's mean field):
// - count_over_spread (the default): n / s. A box's mean has standard error s / sqrt(n), so
//   this is the square root of count times precision: seldom-used actions, whose means are
//   noisy, count for less, and so do boxes whose steps scatter widely.
// - count: n, as if every box scattered alike.
// - precision: n / s^2, one over the squared standard error. Measured, it lets the calmest box
//   dominate a real log (ACES' forward box, 116 steps with a third of the usual spread, weighs
//   25 times the mean), and its travel falls under min_share.
// - none: 1 for every box, as the paper does.
enum class BoxWeighting { count_over_spread, count, precision, none };
template <>
inline constexpr std::array<std::string_view, 4> enum_names<BoxWeighting> = {
    "count_over_spread", "count", "precision", "none"};

struct ActionSpaceOptions {
  // Boxes with fewer steps are listed but left out of the SVD and the primitives.
  std::size_t min_count = 5;
  // Rows of the SVD (see BoxWeighting). The mean removed is weighted the same.
  BoxWeighting weighting = BoxWeighting::count_over_spread;
  // Principal components kept in the model.
  std::size_t max_components = 6;
  // A component is significant when its singular value is at least noise_factor times the
  // largest singular value expected of noise alone, sigma (sqrt(rows) + sqrt(columns)), with
  // sigma the boxes' root mean square standard error. Others get no primitive and no share.
  double noise_factor = 1.5;
  // And at least this fraction of the largest singular value. Measured: the critter's
  // translation component is 0.22 of its rotation, the tank's 0.36, while the next, which no
  // action produces, are 0.08 (critter) and 0.13 (tank).
  double min_relative_singular_value = 0.15;
  // Significant components are turned to the axes whose box coefficients depend on fewest
  // action components (see sparsest axes above) as far as the table's energies along the turned
  // axes stay as uncorrelated as those of two components whose singular values are this ratio
  // apart, turned by 45 degrees: a correlation of at most (1 - r^2) / (1 + r^2), 0.105 at 0.9.
  // So two components nearly equal in singular value, whose SVD axes are arbitrary (a roving
  // eye's two translations, 0.97 apart), may turn by any angle; components further apart turn
  // only a little (the eye's rotation, 0.82 of its translations, mixed with a shift by 10
  // degrees in the SVD); and the tank's turn and travel (0.36 apart, 40 degrees from its wheels)
  // stay as the SVD gives them. 1 turns nothing.
  double degenerate_ratio = 0.9;
  // Judge boxes for primitives by their projections smoothed over the neighbouring boxes (see
  // above) rather than by their own noisy means.
  bool smooth = true;
  // A primitive's share of its field along its component, among the significant components.
  // 0.7: a laser's travelling field is weak beside its turning field, and at 2 000 to 4 000 steps
  // its purest travel box may have a share of 0.70 to 0.80 (0.8 until 2026-12-21).
  double min_share = 0.7;
  // A primitive's strength along its component, relative to the strongest box's.
  double min_strength = 0.25;
  // A primitive's strength in standard errors of its box's mean field.
  double significance = 3.0;
  // A primitive's box has at least this fraction of the median count of the boxes in the SVD:
  // a box the robot took a handful of times (a forward-driving robot's fast turn while
  // advancing: 5 steps, against a median of 30) has a mean, and a standard error, too noisy to
  // stand for an action.
  double min_primitive_fraction = 0.25;
  friend bool operator==(const ActionSpaceOptions&, const ActionSpaceOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, ActionSpaceOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"min_count", "Steps a box needs to enter the SVD", 1, 1e12}, o.min_count);
  visit(OptionField{"weighting",
                    "SVD rows: count_over_spread (each box by its steps over their spread), count, "
                    "precision (steps over squared spread) or none (all alike, the paper's)"},
        o.weighting);
  visit(OptionField{"max_components", "Principal fields kept", 1, 1000}, o.max_components);
  visit(OptionField{"noise_factor",
                    "A component is significant above noise_factor x the noise singular value", 0,
                    1e6},
        o.noise_factor);
  visit(OptionField{"min_relative_singular_value",
                    "And at least this fraction of the largest singular value", 0, 1},
        o.min_relative_singular_value);
  visit(
      OptionField{"degenerate_ratio",
                  "Significant components are turned to their sparsest action axes while they stay "
                  "as uncorrelated as two this close in singular value (1: never)",
                  0, 1},
      o.degenerate_ratio);
  visit(OptionField{"smooth",
                    "Judge boxes on projections smoothed over neighbouring boxes (true/false)"},
        o.smooth);
  visit(OptionField{"min_share", "A primitive's share of its field along its component", 0, 1},
        o.min_share);
  visit(OptionField{"min_strength", "A primitive's strength relative to the strongest box's", 0, 1},
        o.min_strength);
  visit(OptionField{"significance", "A primitive's strength in standard errors", 0, 1e6},
        o.significance);
  visit(OptionField{"min_primitive_fraction",
                    "A primitive's box has at least this fraction of the median box count", 0, 1e6},
        o.min_primitive_fraction);
}

struct BoxField {
  std::size_t box = 0;
  std::vector<double> center;
  std::size_t count = 0;
  std::vector<double> field;  // the amvf, 2 values per unit
  // Standard error of the amvf's projection on any unit direction.
  double standard_error = 0.0;
  bool used = false;  // count >= min_count: in the SVD
  // Coefficients of the mean-removed field on the principal fields (u_ik w_k in the paper), and
  // the fraction of its energy that the first dof components explain.
  std::vector<double> coefficients;
  double explained = 0.0;
  friend bool operator==(const BoxField&, const BoxField&) = default;
};

struct PrincipalComponent {
  double singular_value = 0.0;
  double variance_fraction = 0.0;
  std::vector<double> field;  // unit norm
  friend bool operator==(const PrincipalComponent&, const PrincipalComponent&) = default;
};

struct Primitive {
  std::size_t component = 0;
  std::size_t box = 0;
  std::vector<double> action;  // the box centre
  int sign = 1;                // +1: produces the component; -1: its opposite
  double cosine = 0.0;         // between the box's amvf and sign * the principal field
  double share = 0.0;
  double strength = 0.0;  // sign * projection on the principal field
  friend bool operator==(const Primitive&, const Primitive&) = default;
};

struct ActionSpace {
  std::size_t boxes_per_component = 0;
  // What the boxes of each action component span, [-r, r] (ActionBoxes).
  std::vector<double> box_ranges;
  std::vector<BoxField> amvf;  // every box that any step fell into, by box id
  std::vector<double> mean_field;
  std::vector<PrincipalComponent> components;
  // The singular value that noise alone would reach, and how many components exceed
  // noise_factor times it.
  double noise_singular_value = 0.0;
  std::size_t significant = 0;
  // The runs [first, last) of components turned to their sparsest axes.
  std::vector<std::pair<std::size_t, std::size_t>> rotated;
  std::vector<Primitive> primitives;
  std::size_t dof = 0;
  friend bool operator==(const ActionSpace&, const ActionSpace&) = default;
};

// Throws InputError when fewer than 2 boxes have min_count steps.
ActionSpace action_space(const AmvfAccumulator& accumulator,
                         const ActionSpaceOptions& options = {});

}  // namespace critter
