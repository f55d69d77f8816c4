// Characterizing the action space, Pierce (1991), §4.7: principal component analysis of the
// average motion vector fields by singular value decomposition, the primitive actions that best
// produce each principal field and its opposite, and every box's field as a combination of the
// principal fields.
//
// The amvf table A has one row per box with at least min_count steps and 2 columns per unit;
// its mean row is removed and A = U W V'. The rows of V' are the principal fields, W the
// singular values, w_k^2 / sum w^2 the variance fractions.
//
// Primitives. Two traps lie in the way. (a) Rotation dominates every turning field, so the box
// whose field is most parallel to the rotation component is often a turn-and-advance box. Each
// box is therefore judged by its share along one component: c_k^2 / sum_j c_j^2 over the
// significant components j (those standing out of the noise, see noise_factor), where c_j is the
// projection of the box's raw amvf on principal field j. A primitive for component k (sign s)
// is a box with share >= min_share, with s c_k at least min_strength times the largest |c_k| of
// any box, and at least `significance` standard errors from 0. (b) Many boxes are the same
// action (the critter: every negative advance is no advance), and boxes whose field is nearly
// zero have random angles. The strength rule keeps the near-zero boxes out. Of the candidates,
// those whose share is within 0.05 of the purest are kept; of these, the strongest and every one
// within two standard errors of it do the same, and the most extreme action (largest sum of
// |centre|) among them is taken, as the paper's (+-0.91, -0.91). A component with no
// such box has no primitive: "no action corresponds well". dof counts the components that have
// at least one primitive.
#pragma once

#include <cstddef>
#include <vector>

#include "critter/amvf.hpp"

namespace critter {

struct ActionSpaceOptions {
  // Boxes with fewer steps are listed but left out of the SVD and the primitives.
  std::size_t min_count = 5;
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
  // A primitive's share of its field along its component, among the significant components.
  double min_share = 0.8;
  // A primitive's strength along its component, relative to the strongest box's.
  double min_strength = 0.25;
  // A primitive's strength in standard errors of its box's mean field.
  double significance = 3.0;
};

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
};

struct PrincipalComponent {
  double singular_value = 0.0;
  double variance_fraction = 0.0;
  std::vector<double> field;  // unit norm
};

struct Primitive {
  std::size_t component = 0;
  std::size_t box = 0;
  std::vector<double> action;  // the box centre
  int sign = 1;                // +1: produces the component; -1: its opposite
  double cosine = 0.0;         // between the box's amvf and sign * the principal field
  double share = 0.0;
  double strength = 0.0;  // sign * projection on the principal field
};

struct ActionSpace {
  std::size_t boxes_per_component = 0;
  std::vector<BoxField> amvf;  // every box that any step fell into, by box id
  std::vector<double> mean_field;
  std::vector<PrincipalComponent> components;
  // The singular value that noise alone would reach, and how many components exceed
  // noise_factor times it.
  double noise_singular_value = 0.0;
  std::size_t significant = 0;
  std::vector<Primitive> primitives;
  std::size_t dof = 0;
};

// Throws InputError when fewer than 2 boxes have min_count steps.
ActionSpace action_space(const AmvfAccumulator& accumulator,
                         const ActionSpaceOptions& options = {});

}  // namespace critter
