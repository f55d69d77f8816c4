// The steps of action_space() (Pierce 1991, §4.7), each a function of its own so that it can be
// tested on a hand-made table of boxes (tests/action_space_test.cpp). action_space() runs them in
// this order:
//   1. box_table: every box's mean field, count and standard error; which boxes enter the SVD;
//   2. principal_fields: the weighted, mean-removed table and its SVD;
//   3. noise_singular_value and significant_components: which components stand out of noise;
//   4. rotate_to_action_axes: runs of significant components turned to their sparsest action
//      axes where those stay nearly uncorrelated;
//   5. signed_components: the principal fields with a fixed sign;
//   6. box_projections: every used box's projections on the significant components, raw and
//      smoothed over its neighbouring boxes, with which action components are inert near it;
//   7. choose_primitives: the primitive actions of every significant component and sign;
//   8. explain_boxes: every used box as a combination of the principal fields.
// The rules of each step are described in critter/action_space.hpp.
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <utility>
#include <vector>

#include "critter/action_space.hpp"

namespace critter::detail {

// Step 1. The boxes in amvf are in box id order; used lists the indices (into amvf) of those
// with at least min_count steps, in the same order.
struct BoxTable {
  std::vector<BoxField> amvf;
  std::vector<std::size_t> used;
};
// Throws InputError when fewer than 2 boxes have min_count steps.
BoxTable box_table(const AmvfAccumulator& accumulator, std::size_t min_count);
// The same check for a table made otherwise.
void require_two_used(const BoxTable& table, std::size_t min_count);

// Step 2. Row r of the table is the used box used[r].
struct PrincipalFields {
  Eigen::MatrixXd table;         // the used boxes' fields less the (weighted) mean field
  Eigen::VectorXd weight;        // each row's weight (BoxWeighting)
  std::vector<double> mean;      // the mean field removed
  Eigen::MatrixXd fields;        // the kept principal fields, one per column, unit norm
  Eigen::MatrixXd coefficients;  // table * fields: each box's own coefficients
  Eigen::MatrixXd along;         // U W: the weighted table's coefficients
  std::vector<double> singular;  // of the kept fields
  double total = 0.0;            // the sum of every squared singular value
};
PrincipalFields principal_fields(const BoxTable& table, BoxWeighting weighting,
                                 std::size_t max_components);

// Step 3. The singular value that noise alone would reach: the boxes' (weighted) root mean
// square standard error times sqrt(rows) + sqrt(columns).
double noise_singular_value(const BoxTable& table, const PrincipalFields& principal);
// How many leading singular values are at least noise_factor times the noise and at least
// min_relative_singular_value times the largest.
std::size_t significant_components(const std::vector<double>& singular, double noise,
                                   const ActionSpaceOptions& options);

// Step 4. Turns runs of consecutive significant components to the axes whose box coefficients,
// fitted linearly in the box centres, depend on fewest action components (quartimax), where the
// weighted table's energies along the turned axes stay nearly uncorrelated: every two at most
// (1 - r^2) / (1 + r^2) with r = degenerate_ratio, the correlation two components whose singular
// values are r apart get from a turn of 45 degrees (0.105 at 0.9). From the first component on,
// the longest run that passes is turned, then the next from the component after it. The turned
// axes are ordered by the table's energy along them, and their singular values become those
// energies. Returns the runs [first, last) turned; degenerate_ratio 1 turns none.
std::vector<std::pair<std::size_t, std::size_t>> rotate_to_action_axes(const BoxTable& table,
                                                                       std::size_t significant,
                                                                       double degenerate_ratio,
                                                                       PrincipalFields& principal);

// Step 5. The kept components with their variance fractions, each field's largest entry (in
// magnitude) made positive; flips[k] is the sign given to field k (+1 or -1).
struct SignedComponents {
  std::vector<PrincipalComponent> components;
  std::vector<double> flips;
};
SignedComponents signed_components(const PrincipalFields& principal);

// Step 6. Indexed like table.amvf (empty for boxes not used): raw[b][k], box b's own mean
// field's projection on significant component k; smoothed[b][k], the local linear fit's (or
// raw without smoothing); error[b], the standard error of either; inert[b][c], whether action
// component c has no effect near box b (all true without smoothing).
struct BoxProjections {
  std::vector<std::vector<double>> raw, smoothed;
  std::vector<double> error;
  std::vector<std::vector<bool>> inert;
};
BoxProjections box_projections(const BoxTable& table,
                               const std::vector<PrincipalComponent>& components,
                               std::size_t significant, const ActionBoxes& boxes, bool smooth);

// Step 7. The primitives of every significant component, sign +1 then -1, components in order;
// a component or sign with no candidate box has none.
std::vector<Primitive> choose_primitives(const BoxTable& table, const BoxProjections& projections,
                                         const ActionBoxes& boxes, std::size_t significant,
                                         const ActionSpaceOptions& options);
// The components that have at least one primitive.
std::size_t degrees_of_freedom(const std::vector<Primitive>& primitives);

// Step 8. Sets every used box's coefficients (signed as the components) and the fraction of its
// energy that the first max(dof, 1) components explain.
void explain_boxes(const PrincipalFields& principal, const std::vector<double>& flips,
                   std::size_t dof, BoxTable& table);

}  // namespace critter::detail
