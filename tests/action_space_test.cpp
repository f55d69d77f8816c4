// The steps of action_space() (§4.7) one at a time, on hand-made tables of boxes whose answers
// are known: src/actions/action_space_steps.hpp.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "actions/action_space_steps.hpp"
#include "critter/amvf.hpp"
#include "critter/motion.hpp"
#include "test_util.hpp"

namespace critter {
namespace {

using detail::BoxTable;

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += a[i] * b[i];
  return sum;
}

// A table of boxes of `boxes` (2 action components, 11 boxes each), one per action in
// `actions`, whose field is field_of(action); every box used, with count and standard error.
template <class FieldOf>
BoxTable table_of(const ActionBoxes& boxes, const std::vector<std::vector<double>>& actions,
                  FieldOf field_of, std::size_t count = 20, double error = 0.01) {
  std::map<std::size_t, BoxField> by_id;
  for (const auto& action : actions) {
    BoxField b;
    b.box = boxes.box_of(action);
    b.center = boxes.center(b.box);
    b.count = count;
    b.field = field_of(b.center);
    b.standard_error = error;
    b.used = true;
    by_id[b.box] = b;
  }
  BoxTable table;
  for (auto& [id, b] : by_id) {
    table.used.push_back(table.amvf.size());
    table.amvf.push_back(std::move(b));
  }
  return table;
}

// Every box of the 11 x 11 square.
std::vector<std::vector<double>> every_box(const ActionBoxes& boxes) {
  std::vector<std::vector<double>> out;
  for (std::size_t b = 0; b < boxes.count(); ++b) out.push_back(boxes.center(b));
  return out;
}

// Two orthonormal fields of 4 units (8 values): a "rotation" and a "translation".
const std::vector<double> kRotation = {0.5, 0, 0.5, 0, 0.5, 0, 0.5, 0};
const std::vector<double> kTranslation = {0, 0.5, 0, 0.5, 0, -0.5, 0, -0.5};

// The critter's action space by hand: the turn rotates, the advance translates, and a negative
// advance is no advance (the body does not back up).
std::vector<double> critter_field(const std::vector<double>& a) {
  std::vector<double> f(8);
  for (std::size_t i = 0; i < 8; ++i) {
    f[i] = 3.0 * a[0] * kRotation[i] + 2.0 * std::max(a[1], 0.0) * kTranslation[i];
  }
  return f;
}

TEST(ActionSpaceSteps, BoxTableGivesEachBoxItsMeanFieldAndNoise) {
  // Eleven units on a line over a blurred edge. Action 0.5 moves the edge from 5 to 5.5 and
  // action -0.5 back, so each of their boxes sees one motion throughout; action 0 sees no motion
  // half the time and the edge moving back the other half.
  Formation formation;
  for (std::size_t i = 0; i < 11; ++i) {
    formation.sensors.push_back(i);
    formation.positions.push_back({0.1 * static_cast<double>(i), 0.0});
  }
  const MotionDetectors detectors(formation, {0.15, 8, SpatialGradient::average});
  AmvfAccumulator accumulator(detectors, 1, {11, BoxRange::full});
  const auto senses = [](double edge) {
    std::vector<double> s(11);
    for (std::size_t i = 0; i < 11; ++i) s[i] = std::tanh(static_cast<double>(i) - edge);
    return s;
  };
  const std::vector<double> forth = {0.5}, back = {-0.5}, still = {0.0};
  for (int t = 0; t < 40; ++t) {
    accumulator.add(senses(5.0), forth);
    accumulator.add(senses(5.5), still);
    if (t % 2 == 0) accumulator.add(senses(5.5), back);
  }
  const BoxTable table = detail::box_table(accumulator, 5);
  ASSERT_EQ(table.amvf.size(), 3u);
  ASSERT_EQ(table.used.size(), 3u);
  const BoxField& minus = table.amvf[0];
  const BoxField& zero = table.amvf[1];
  const BoxField& plus = table.amvf[2];
  EXPECT_NEAR(minus.center[0], -6.0 / 11.0, 1e-15);
  EXPECT_NEAR(plus.center[0], 6.0 / 11.0, 1e-15);
  // The last still step is followed by nothing.
  EXPECT_EQ(plus.count, 40u);
  EXPECT_EQ(minus.count, 20u);
  EXPECT_EQ(zero.count, 39u);
  // One motion each way, opposite: no noise.
  EXPECT_LT(plus.standard_error, 1e-12);
  EXPECT_LT(minus.standard_error, 1e-12);
  for (std::size_t i = 0; i < plus.field.size(); ++i) {
    EXPECT_NEAR(minus.field[i], -plus.field[i], 1e-12);
  }
  EXPECT_GT(dot(plus.field, plus.field), 0.1);
  // The still box's mean is 19 of 39 back motions, and its steps differ: it has noise.
  for (std::size_t i = 0; i < plus.field.size(); ++i) {
    EXPECT_NEAR(zero.field[i], 19.0 / 39.0 * minus.field[i], 1e-12);
  }
  EXPECT_GT(zero.standard_error, 1e-3);
  // min_count leaves the rare box out, and fewer than 2 used boxes is an input error.
  const BoxTable fewer = detail::box_table(accumulator, 21);
  EXPECT_EQ(fewer.used, (std::vector<std::size_t>{1, 2}));
  EXPECT_FALSE(fewer.amvf[0].used);
  EXPECT_EQ(test::input_error_of([&] { detail::box_table(accumulator, 41); }),
            "only 0 action boxes have min_count = 41 steps; the action space needs 2 or more (a "
            "longer history, or fewer boxes)");
}

TEST(ActionSpaceSteps, PrincipalFieldsOfATableOfRankTwo) {
  const ActionBoxes boxes(2, 11);
  BoxTable table = table_of(boxes, every_box(boxes), critter_field);
  // The boxes of positive advance count twice: the mean removed is weighted by count.
  for (auto& b : table.amvf) b.count = b.center[1] > 0.0 ? 40 : 20;
  const auto principal = detail::principal_fields(table, BoxWeighting::count, 6);
  ASSERT_EQ(principal.fields.cols(), 6);
  ASSERT_EQ(principal.singular.size(), 6u);
  // Two motions: two singular values, the rest 0.
  EXPECT_GT(principal.singular[1], 1.0);
  EXPECT_LT(principal.singular[2], 1e-9 * principal.singular[0]);
  // The principal fields span the rotation and the translation; the first is the rotation,
  // which the turn spreads over the whole square.
  Eigen::Map<const Eigen::VectorXd> rotation(kRotation.data(), 8);
  Eigen::Map<const Eigen::VectorXd> translation(kTranslation.data(), 8);
  EXPECT_NEAR(std::abs(principal.fields.col(0).dot(rotation)), 1.0, 1e-9);
  EXPECT_NEAR(std::abs(principal.fields.col(1).dot(translation)), 1.0, 1e-9);
  // The weighted mean: the mean turn is 0, the mean advance of the doubly counted half is more.
  double weight = 0.0, advance = 0.0;
  for (const auto& b : table.amvf) {
    weight += static_cast<double>(b.count);
    advance += static_cast<double>(b.count) * 2.0 * std::max(b.center[1], 0.0);
  }
  const std::vector<double> expected_mean = {
      0, 0.5 * advance / weight,  0, 0.5 * advance / weight,
      0, -0.5 * advance / weight, 0, -0.5 * advance / weight};
  for (std::size_t i = 0; i < 8; ++i) EXPECT_NEAR(principal.mean[i], expected_mean[i], 1e-12);
  // Weights are each count over the mean count; squared singular values sum to the weighted
  // table's energy.
  const double mean_count = weight / static_cast<double>(table.amvf.size());
  EXPECT_NEAR(principal.weight(0), static_cast<double>(table.amvf[0].count) / mean_count, 1e-15);
  const Eigen::MatrixXd weighted = principal.weight.cwiseSqrt().asDiagonal() * principal.table;
  EXPECT_NEAR(principal.total, weighted.squaredNorm(), 1e-9 * principal.total);
  // U W is the weighted table on the fields; the coefficients are the unweighted table's.
  EXPECT_LT((principal.along - weighted * principal.fields).norm(), 1e-9);
  EXPECT_LT((principal.coefficients - principal.table * principal.fields).norm(), 1e-12);
  // Unweighted, every row weighs 1.
  const auto plain = detail::principal_fields(table, BoxWeighting::none, 2);
  EXPECT_EQ(plain.weight, Eigen::VectorXd::Ones(121));
  EXPECT_EQ(plain.fields.cols(), 2);
}

TEST(ActionSpaceSteps, RowWeightsByCountAndSpread) {
  const ActionBoxes boxes(2, 11);
  // Four boxes: (count, standard error) = (16, 0.25), (64, 0.25), (16, 0.5) and (16, 0), so
  // spreads (standard error times sqrt(count)) of 1, 2, 2 and 0.
  BoxTable table = table_of(boxes, {{-0.9, 0}, {0, 0}, {0.9, 0}, {0, 0.9}}, critter_field);
  const std::vector<std::pair<std::size_t, double>> rows = {
      {16, 0.25}, {64, 0.25}, {16, 0.5}, {16, 0.0}};
  for (std::size_t r = 0; r < rows.size(); ++r) {
    table.amvf[table.used[r]].count = rows[r].first;
    table.amvf[table.used[r]].standard_error = rows[r].second;
  }
  const auto weights = [&](BoxWeighting w) {
    const Eigen::VectorXd v = detail::principal_fields(table, w, 2).weight;
    return std::vector<double>(v.data(), v.data() + v.size());
  };
  // Each weight over the mean weight. The box of spread 0 takes the smallest spread, 1.
  const auto over_mean = [](std::vector<double> v) {
    double mean = 0.0;
    for (double x : v) mean += x / static_cast<double>(v.size());
    for (double& x : v) x /= mean;
    return v;
  };
  const auto near = [](const std::vector<double>& got, const std::vector<double>& want) {
    ASSERT_EQ(got.size(), want.size());
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-12) << i;
  };
  near(weights(BoxWeighting::count), over_mean({16, 64, 16, 16}));
  near(weights(BoxWeighting::count_over_spread), over_mean({16, 32, 8, 16}));
  near(weights(BoxWeighting::precision), over_mean({16, 16, 4, 16}));
  near(weights(BoxWeighting::none), {1, 1, 1, 1});
  // No box with a positive spread: count alone.
  for (std::size_t r : table.used) table.amvf[r].standard_error = 0.0;
  near(weights(BoxWeighting::count_over_spread), over_mean({16, 64, 16, 16}));
}

TEST(ActionSpaceSteps, SignificanceAgainstNoiseAndTheLargest) {
  const ActionBoxes boxes(2, 11);
  BoxTable table = table_of(boxes, {{-0.9, 0}, {0, 0}, {0.9, 0}, {0, 0.9}}, critter_field);
  table.amvf[0].standard_error = 0.3;
  table.amvf[1].standard_error = 0.0;
  table.amvf[2].standard_error = 0.3;
  table.amvf[3].standard_error = 0.6;
  const auto principal = detail::principal_fields(table, BoxWeighting::none, 6);
  // sqrt(mean of the squared errors) (sqrt(4 rows) + sqrt(8 columns)).
  const double noise = std::sqrt((0.09 + 0.09 + 0.36) / 4.0) * (2.0 + std::sqrt(8.0));
  EXPECT_NEAR(detail::noise_singular_value(table, principal), noise, 1e-12);
  ActionSpaceOptions o;
  EXPECT_EQ(detail::significant_components({10.0, 5.0, 2.9, 2.0}, 2.0, o), 2u);
  EXPECT_EQ(detail::significant_components({10.0, 5.0, 3.0, 2.0}, 2.0, o), 3u);
  // 1.4 stands far above the noise but below 0.15 of the largest.
  EXPECT_EQ(detail::significant_components({10.0, 1.4}, 0.01, o), 1u);
  EXPECT_EQ(detail::significant_components({10.0, 1.6}, 0.01, o), 2u);
  EXPECT_EQ(detail::significant_components({1.0, 0.5}, 1.0, o), 0u);
  EXPECT_EQ(detail::significant_components({}, 1.0, o), 0u);
}

// A roving eye's two shifts, equally strong: their singular values coincide and the SVD's axes
// within their plane are arbitrary.
std::vector<double> two_shifts(const std::vector<double>& a) {
  std::vector<double> f(8);
  for (std::size_t i = 0; i < 8; ++i)
    f[i] = 2.0 * a[0] * kRotation[i] + 2.0 * a[1] * kTranslation[i];
  return f;
}

TEST(ActionSpaceSteps, NearlyEqualComponentsAreTurnedToTheirActionAxes) {
  const ActionBoxes boxes(2, 11);
  // Mix the two shifts by 30 degrees in the table itself, so the plain SVD's axes are mixed.
  const double c = std::cos(0.5236), s = std::sin(0.5236);
  const auto mixed = [&](const std::vector<double>& a) {
    return two_shifts({c * a[0] - s * a[1], s * a[0] + c * a[1]});
  };
  // Boxes along the axes only and a few off them: the axes are those the loadings are sparsest
  // on, which are the motor's own, the mixture rotated back.
  std::vector<std::vector<double>> actions;
  for (std::size_t b = 0; b < boxes.count(); ++b) actions.push_back(boxes.center(b));
  const BoxTable table = table_of(boxes, actions, mixed);
  auto principal = detail::principal_fields(table, BoxWeighting::none, 6);
  EXPECT_NEAR(principal.singular[1] / principal.singular[0], 1.0, 1e-9);
  auto turned = principal;
  const auto runs = detail::rotate_to_action_axes(table, 2, 0.9, turned);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0], (std::pair<std::size_t, std::size_t>(0, 2)));
  // Each turned field is driven by one action component: its box coefficients, against the box
  // centres, have a slope along one component only.
  for (Eigen::Index k = 0; k < 2; ++k) {
    double slope[2] = {0.0, 0.0};
    for (std::size_t r = 0; r < table.used.size(); ++r) {
      const auto& center = table.amvf[table.used[r]].center;
      for (int j = 0; j < 2; ++j) {
        slope[j] += turned.coefficients(static_cast<Eigen::Index>(r), k) * center[j];
      }
    }
    const double small = std::min(std::abs(slope[0]), std::abs(slope[1]));
    const double large = std::max(std::abs(slope[0]), std::abs(slope[1]));
    EXPECT_LT(small, 1e-9 * large) << "component " << k;
  }
  // The turned fields are still orthonormal and span the same plane.
  EXPECT_LT((turned.fields.leftCols(2).transpose() * turned.fields.leftCols(2) -
             Eigen::Matrix2d::Identity())
                .norm(),
            1e-12);
  EXPECT_LT((principal.fields.leftCols(2) * principal.fields.leftCols(2).transpose() -
             turned.fields.leftCols(2) * turned.fields.leftCols(2).transpose())
                .norm(),
            1e-12);
  // The plain SVD's axes were mixed (else this test would test nothing).
  double before[2] = {0.0, 0.0};
  for (std::size_t r = 0; r < table.used.size(); ++r) {
    const auto& center = table.amvf[table.used[r]].center;
    for (int j = 0; j < 2; ++j)
      before[j] += principal.coefficients(static_cast<Eigen::Index>(r), 0) * center[j];
  }
  EXPECT_GT(std::min(std::abs(before[0]), std::abs(before[1])),
            0.1 * std::max(std::abs(before[0]), std::abs(before[1])));
  // degenerate_ratio 1 turns nothing; neither does a single significant component.
  auto unturned = principal;
  EXPECT_TRUE(detail::rotate_to_action_axes(table, 2, 1.0, unturned).empty());
  EXPECT_EQ(unturned.fields, principal.fields);
  EXPECT_TRUE(detail::rotate_to_action_axes(table, 1, 0.9, unturned).empty());
}

// The largest slope of component k's box coefficients along an action component, against the
// other's: 0 when the component is driven by one action component alone.
double mixing(const BoxTable& table, const detail::PrincipalFields& principal, Eigen::Index k) {
  double slope[2] = {0.0, 0.0};
  for (std::size_t r = 0; r < table.used.size(); ++r) {
    const auto& center = table.amvf[table.used[r]].center;
    for (int j = 0; j < 2; ++j) {
      slope[j] += principal.coefficients(static_cast<Eigen::Index>(r), k) * center[j];
    }
  }
  return std::min(std::abs(slope[0]), std::abs(slope[1])) /
         std::max(std::abs(slope[0]), std::abs(slope[1]));
}

TEST(ActionSpaceSteps, ComponentsApartAreTurnedOnlyWhileTheirAxesStayUncorrelated) {
  const ActionBoxes boxes(2, 11);
  const std::vector<std::vector<double>> actions = every_box(boxes);
  Eigen::Map<const Eigen::VectorXd> p(kRotation.data(), 8), q(kTranslation.data(), 8);
  const auto field_of = [](const Eigen::VectorXd& v) {
    return std::vector<double>(v.data(), v.data() + v.size());
  };
  // The eye's shift and rotation: 0.8 apart in strength, their fields 3 degrees from orthogonal,
  // so the SVD mixes them by about 6 degrees. Turned back to the action axes, the table's energies
  // along them correlate by sin 3 degrees = 0.05, under 0.105.
  const double tilt = 3.0 * 3.14159265358979 / 180.0;
  const Eigen::VectorXd second = 0.8 * (std::cos(tilt) * q + std::sin(tilt) * p);
  const BoxTable eye = table_of(boxes, actions, [&](const std::vector<double>& a) {
    return field_of(a[0] * p + a[1] * second);
  });
  const auto eye_svd = detail::principal_fields(eye, BoxWeighting::none, 6);
  EXPECT_NEAR(eye_svd.singular[1] / eye_svd.singular[0], 0.8, 0.03);
  EXPECT_GT(mixing(eye, eye_svd, 1), 0.1);
  auto eye_turned = eye_svd;
  const auto runs = detail::rotate_to_action_axes(eye, 2, 0.9, eye_turned);
  ASSERT_EQ(runs.size(), 1u);
  EXPECT_EQ(runs[0], (std::pair<std::size_t, std::size_t>(0, 2)));
  EXPECT_LT(mixing(eye, eye_turned, 0), 0.03);
  EXPECT_LT(mixing(eye, eye_turned, 1), 0.03);
  // As uncorrelated as two components 0.9 apart turned by 45 degrees, and no more: 0.97 turns.
  auto strict = eye_svd;
  EXPECT_TRUE(detail::rotate_to_action_axes(eye, 2, 0.97, strict).empty());
  EXPECT_EQ(strict.fields, eye_svd.fields);
  // The tank's turn and travel, each both wheels, 0.45 apart (one seed's 0.44): the sparsest
  // axes are the wheels' own, 45 degrees away, along which the energies would correlate by 0.66,
  // so the SVD's axes stay.
  const BoxTable tank = table_of(boxes, actions, [&](const std::vector<double>& a) {
    return field_of((a[0] - a[1]) * p + 0.45 * (a[0] + a[1]) * q);
  });
  const auto tank_svd = detail::principal_fields(tank, BoxWeighting::none, 6);
  auto tank_turned = tank_svd;
  EXPECT_TRUE(detail::rotate_to_action_axes(tank, 2, 0.9, tank_turned).empty());
  EXPECT_EQ(tank_turned.fields, tank_svd.fields);
  // A bound loose enough (0.84, from a ratio of 0.3) lets them turn towards the wheels.
  auto wheels = tank_svd;
  ASSERT_EQ(detail::rotate_to_action_axes(tank, 2, 0.3, wheels).size(), 1u);
  EXPECT_GT(mixing(tank, tank_svd, 0), 0.9);
  EXPECT_LT(mixing(tank, wheels, 0), 0.5);
  // A component no action drives linearly (here the square of the second action component) has
  // loadings that do not describe it: nothing turns, though its axes would stay uncorrelated.
  const BoxTable bent = table_of(boxes, actions, [&](const std::vector<double>& a) {
    return field_of(a[0] * (p + 0.1 * q) + 0.8 * a[1] * a[1] * q);
  });
  const auto bent_svd = detail::principal_fields(bent, BoxWeighting::none, 6);
  auto bent_turned = bent_svd;
  EXPECT_TRUE(detail::rotate_to_action_axes(bent, 2, 0.9, bent_turned).empty());
  EXPECT_EQ(bent_turned.fields, bent_svd.fields);
}

TEST(ActionSpaceSteps, ComponentsHaveTheirLargestEntryPositive) {
  detail::PrincipalFields principal;
  principal.fields.resize(3, 2);
  principal.fields << 0.6, 0.0, -0.8, 0.6, 0.0, -0.8;
  principal.singular = {4.0, 2.0};
  principal.total = 25.0;
  const auto signed_fields = detail::signed_components(principal);
  ASSERT_EQ(signed_fields.components.size(), 2u);
  EXPECT_EQ(signed_fields.flips, (std::vector<double>{-1.0, -1.0}));
  EXPECT_EQ(signed_fields.components[0].field, (std::vector<double>{-0.6, 0.8, -0.0}));
  EXPECT_EQ(signed_fields.components[1].field, (std::vector<double>{-0.0, -0.6, 0.8}));
  EXPECT_DOUBLE_EQ(signed_fields.components[0].variance_fraction, 16.0 / 25.0);
  EXPECT_DOUBLE_EQ(signed_fields.components[1].variance_fraction, 4.0 / 25.0);
  principal.fields(1, 0) = 0.8;
  EXPECT_EQ(detail::signed_components(principal).flips[0], 1.0);
}

std::vector<PrincipalComponent> rotation_and_translation() {
  PrincipalComponent r, t;
  r.field = kRotation;
  t.field = kTranslation;
  return {r, t};
}

TEST(ActionSpaceSteps, ProjectionsSmoothedOverNeighbouringBoxesAndInertComponents) {
  const ActionBoxes boxes(2, 11);
  BoxTable table = table_of(boxes, every_box(boxes), critter_field);
  // Some noise on one box's own mean: its smoothed projection is pulled back to the fit.
  const std::size_t noisy = boxes.box_of(std::vector<double>{0.0, -0.5});
  for (std::size_t i = 0; i < 8; ++i) table.amvf[noisy].field[i] += 0.05 * kRotation[i];
  const auto plain = detail::box_projections(table, rotation_and_translation(), 2, boxes, false);
  const auto smooth = detail::box_projections(table, rotation_and_translation(), 2, boxes, true);
  ASSERT_EQ(plain.raw.size(), 121u);
  for (std::size_t b = 0; b < 121; ++b) {
    const auto& center = table.amvf[b].center;
    const double rotation = 3.0 * center[0] + (b == noisy ? 0.05 : 0.0);
    EXPECT_NEAR(plain.raw[b][0], rotation, 1e-12);
    EXPECT_NEAR(plain.raw[b][1], 2.0 * std::max(center[1], 0.0), 1e-12);
    EXPECT_EQ(plain.smoothed[b], plain.raw[b]);
    EXPECT_EQ(plain.error[b], 0.01);
    EXPECT_EQ(plain.inert[b], (std::vector<bool>{true, true}));
    EXPECT_EQ(smooth.raw[b], plain.raw[b]);
  }
  // Smoothed: the noisy box comes closer to the plane its neighbours lie on, and its error is
  // smaller than its own.
  EXPECT_LT(std::abs(smooth.smoothed[noisy][0]), 0.03);
  EXPECT_LT(smooth.error[noisy], 0.01);
  // Where advance is negative, the advance is inert and the turn is not; where it is positive,
  // neither; and far from the noisy box the fit is exact.
  const std::size_t backing = boxes.box_of(std::vector<double>{0.5, -0.7});
  const std::size_t forward = boxes.box_of(std::vector<double>{0.5, 0.7});
  EXPECT_EQ(smooth.inert[backing], (std::vector<bool>{false, true}));
  EXPECT_EQ(smooth.inert[forward], (std::vector<bool>{false, false}));
  EXPECT_NEAR(smooth.smoothed[forward][0], plain.raw[forward][0], 1e-9);
  EXPECT_NEAR(smooth.smoothed[forward][1], plain.raw[forward][1], 1e-9);
  // No significant component: nothing to project.
  EXPECT_TRUE(detail::box_projections(table, rotation_and_translation(), 0, boxes, true)
                  .raw[forward]
                  .empty());
}

TEST(ActionSpaceSteps, PrimitivesAreThePurestMostExtremeActions) {
  const ActionBoxes boxes(2, 11);
  const BoxTable table = table_of(boxes, every_box(boxes), critter_field);
  const ActionSpaceOptions o;
  const auto projections =
      detail::box_projections(table, rotation_and_translation(), 2, boxes, true);
  const auto primitives = detail::choose_primitives(table, projections, boxes, 2, o);
  // The turns both ways with no advance, the most extreme of the boxes that do the same (every
  // negative advance is no advance), and the fastest advance without turning; nothing makes the
  // translation's opposite.
  ASSERT_EQ(primitives.size(), 3u);
  const double end = 10.0 / 11.0;
  EXPECT_EQ(primitives[0].component, 0u);
  EXPECT_EQ(primitives[0].sign, 1);
  EXPECT_NEAR(primitives[0].action[0], end, 1e-12);
  EXPECT_NEAR(primitives[0].action[1], -end, 1e-12);
  EXPECT_EQ(primitives[1].sign, -1);
  EXPECT_NEAR(primitives[1].action[0], -end, 1e-12);
  EXPECT_NEAR(primitives[1].action[1], -end, 1e-12);
  EXPECT_EQ(primitives[2].component, 1u);
  EXPECT_EQ(primitives[2].sign, 1);
  EXPECT_NEAR(primitives[2].action[0], 0.0, 1e-12);
  EXPECT_NEAR(primitives[2].action[1], end, 1e-12);
  for (const auto& p : primitives) {
    EXPECT_NEAR(p.share, 1.0, 1e-9);
    EXPECT_NEAR(p.cosine, 1.0, 1e-9);
  }
  EXPECT_NEAR(primitives[2].strength, 2.0 * end, 1e-9);
  EXPECT_EQ(detail::degrees_of_freedom(primitives), 2u);
  // With the advance acting also backwards, the backward boxes are no longer the same action:
  // the turn in place is the turn at advance 0, and the translation's opposite is backing up.
  const BoxTable both_ways = table_of(boxes, every_box(boxes), two_shifts);
  const auto turns_in_place = detail::choose_primitives(
      both_ways, detail::box_projections(both_ways, rotation_and_translation(), 2, boxes, true),
      boxes, 2, o);
  ASSERT_EQ(turns_in_place.size(), 4u);
  EXPECT_NEAR(turns_in_place[0].action[1], 0.0, 1e-12);
  EXPECT_NEAR(turns_in_place[3].action[1], -end, 1e-12);
  EXPECT_EQ(turns_in_place[3].sign, -1);
}

// The tank's travel on held-out seed 20 (and one way on seed 11): the full-speed box is the
// strongest along the travel but turns a little (it meets walls more), while the box one in from
// the corner is purer by less than the noise of either. Each is then a reference, and the more
// extreme action is the primitive. Beyond the noise of both, the purer one stays.
TEST(ActionSpaceSteps, AStrongerBoxAsPureWithinBothBoxesNoiseIsAReferenceToo) {
  const ActionBoxes boxes(2, 11);
  const double end = 10.0 / 11.0, inner = 8.0 / 11.0;
  const auto travel_of = [&](double corner_turn) {
    // Projections on (rotation, translation) by hand: the corner (end, end) 0.403 along the
    // travel with the given turn, error 0.016; the box (inner, end) 0.391 with a turn of 0.016,
    // error 0.011 (its share 0.998, the corner's 0.995 within its noise for a turn of -0.06).
    BoxTable table = table_of(boxes, {{end, end}, {inner, end}}, [&](const std::vector<double>& a) {
      const bool corner = a[0] > 0.8;
      std::vector<double> f(8);
      for (std::size_t i = 0; i < 8; ++i) {
        f[i] = (corner ? corner_turn : 0.016) * kRotation[i] +
               (corner ? 0.403 : 0.391) * kTranslation[i];
      }
      return f;
    });
    for (auto& b : table.amvf) b.standard_error = b.center[0] > 0.8 ? 0.016 : 0.011;
    const auto primitives = detail::choose_primitives(
        table, detail::box_projections(table, rotation_and_translation(), 2, boxes, false), boxes,
        2, ActionSpaceOptions{});
    std::vector<double> action;
    for (const auto& p : primitives) {
      if (p.component == 1 && p.sign == 1) action = p.action;
    }
    return action;
  };
  const std::vector<double> corner = travel_of(-0.06);
  ASSERT_EQ(corner.size(), 2u);
  EXPECT_NEAR(corner[0], end, 1e-12);
  EXPECT_NEAR(corner[1], end, 1e-12);
  // A turn of -0.12: the corner's share is 0.955 within its noise, below the inner box's 0.991.
  const std::vector<double> purer = travel_of(-0.12);
  ASSERT_EQ(purer.size(), 2u);
  EXPECT_NEAR(purer[0], inner, 1e-12);
  EXPECT_NEAR(purer[1], end, 1e-12);
}

TEST(ActionSpaceSteps, NoPrimitiveWhereNoActionIsPureEnoughOrUsedEnough) {
  const ActionBoxes boxes(2, 11);
  // Every box turns and advances at once: no box has 0.8 of its energy on either component.
  const auto mixed = [](const std::vector<double>& a) {
    std::vector<double> f(8);
    for (std::size_t i = 0; i < 8; ++i) {
      f[i] = (a[0] + 0.9) * kRotation[i] + (a[0] + 0.9) * kTranslation[i];
    }
    return f;
  };
  const BoxTable table = table_of(boxes, every_box(boxes), mixed);
  const ActionSpaceOptions o;
  const auto projections =
      detail::box_projections(table, rotation_and_translation(), 2, boxes, false);
  EXPECT_TRUE(detail::choose_primitives(table, projections, boxes, 2, o).empty());
  EXPECT_EQ(detail::degrees_of_freedom({}), 0u);
  // The pure turn box used too seldom (below a quarter of the median count) is no primitive;
  // the next purest, less extreme, is.
  BoxTable rare = table_of(boxes, every_box(boxes), critter_field);
  for (auto& b : rare.amvf) {
    if (std::abs(b.center[0]) > 0.9) b.count = 4;
  }
  const auto slower = detail::choose_primitives(
      rare, detail::box_projections(rare, rotation_and_translation(), 2, boxes, false), boxes, 2,
      o);
  ASSERT_FALSE(slower.empty());
  EXPECT_NEAR(std::abs(slower[0].action[0]), 8.0 / 11.0, 1e-12);
  // A strength within 3 standard errors of 0 is not significant.
  BoxTable faint = table_of(boxes, every_box(boxes), critter_field, 20, 1.0);
  EXPECT_TRUE(detail::choose_primitives(
                  faint,
                  detail::box_projections(faint, rotation_and_translation(), 2, boxes, false),
                  boxes, 2, o)
                  .empty());
}

TEST(ActionSpaceSteps, EveryBoxIsExplainedByTheComponentsWithPrimitives) {
  const ActionBoxes boxes(2, 11);
  BoxTable table = table_of(boxes, every_box(boxes), critter_field);
  const auto principal = detail::principal_fields(table, BoxWeighting::none, 3);
  const auto signed_fields = detail::signed_components(principal);
  detail::explain_boxes(principal, signed_fields.flips, 2, table);
  for (std::size_t b : table.used) {
    const BoxField& box = table.amvf[b];
    ASSERT_EQ(box.coefficients.size(), 3u);
    // The coefficients are the mean-removed field on the signed components.
    std::vector<double> removed = box.field;
    for (std::size_t i = 0; i < 8; ++i) removed[i] -= principal.mean[i];
    for (std::size_t k = 0; k < 3; ++k) {
      EXPECT_NEAR(box.coefficients[k], dot(removed, signed_fields.components[k].field), 1e-12);
    }
    // Two components explain every box of a table of rank two.
    if (dot(removed, removed) > 1e-20) {
      EXPECT_NEAR(box.explained, 1.0, 1e-9);
    }
  }
  // With one, the translation is left unexplained in the boxes that advance.
  BoxTable one = table_of(boxes, every_box(boxes), critter_field);
  detail::explain_boxes(principal, signed_fields.flips, 1, one);
  const std::size_t ahead = boxes.box_of(std::vector<double>{0.0, 0.9});
  EXPECT_LT(one.amvf[ahead].explained, 0.5);
}

}  // namespace
}  // namespace critter
