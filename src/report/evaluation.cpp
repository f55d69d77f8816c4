// The measures of learning quality (DESIGN.md), against a simulator's truth where there is one.
#include "critter/report.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <optional>

#include "critter/amvf.hpp"
#include "critter/motion.hpp"
#include "report/figures.hpp"
#include "report/scoring.hpp"
#include "util/svg.hpp"

namespace critter {
namespace {

constexpr double kPi = std::numbers::pi;

// What counts as met. A ring's order must be exact (the paper's sonar ring); an arc's, such as a
// laser fan of hundreds of beams, and a grid's to 90%.
constexpr double kMaxStress = 0.05;
constexpr double kRingOrder = 1.0;
constexpr double kArcOrder = 0.9;
constexpr double kGridOrder = 0.9;
constexpr double kMinSpearman = 0.9;
constexpr double kMaxDisparity = 0.1;
constexpr double kMinRotationCosine = 0.9;
constexpr double kMinTranslationCosine = 0.8;
// A diagnosed turn's period against 360 / turn per step.
constexpr double kPeriodTolerance = 0.02;

Groups sorted_groups(Groups groups) {
  for (auto& g : groups) std::sort(g.begin(), g.end());
  std::sort(groups.begin(), groups.end());
  return groups;
}

// The true modalities of a truth file: senses that share a "modality" form one group. Senses
// that are dead by the truth (a masked beam) or that never changed in the history (`dead`, the
// model's: no learner can group them) are left out.
Groups true_modalities(const Truth& truth, const std::vector<std::size_t>& dead) {
  std::map<std::string, std::vector<std::size_t>> by;
  for (const auto& s : truth.senses) {
    if (s.dead || std::find(dead.begin(), dead.end(), s.index) != dead.end()) continue;
    by[s.modality].push_back(s.index);
  }
  Groups out;
  for (auto& [name, members] : by) out.push_back(members);
  return sorted_groups(out);
}

double comb2(double n) {
  return n * (n - 1) / 2;
}

// The motion of an action from a truth file's "motion" block: turn (degrees) and advance
// (cells) per step as linear functions of the action, the advance cut at 0 when the motor only
// moves forward. Turns and advances within 1e-9 of 0 are 0.
struct TrueMotion {
  std::vector<double> turn_coefficients, advance_coefficients;
  // Sideways translation (to the robot's left), when the motor has it (the roving eye).
  std::vector<double> lateral_coefficients;
  bool forward_only = false;
  bool lateral() const { return !lateral_coefficients.empty(); }
  double sideways(const std::vector<double>& a) const {
    double sum = 0.0;
    for (std::size_t k = 0; k < lateral_coefficients.size(); ++k) {
      sum += lateral_coefficients[k] * a[k];
    }
    return clean(sum);
  }
  // Whether the action translates the robot at all.
  bool moves(const std::vector<double>& a) const { return advance(a) != 0.0 || sideways(a) != 0.0; }
  static double clean(double v) { return std::abs(v) < 1e-9 ? 0.0 : v; }
  double turn(const std::vector<double>& a) const {
    double sum = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) sum += turn_coefficients[k] * a[k];
    return clean(sum);
  }
  double advance(const std::vector<double>& a) const {
    double sum = 0.0;
    for (std::size_t k = 0; k < a.size(); ++k) sum += advance_coefficients[k] * a[k];
    return clean(forward_only ? std::max(0.0, sum) : sum);
  }
};

std::optional<TrueMotion> true_motion(const Truth& truth, std::size_t actions) {
  if (!truth.motion) return std::nullopt;
  const TruthMotion& m = *truth.motion;
  TrueMotion out;
  out.turn_coefficients = m.turn_deg;
  out.advance_coefficients = m.advance;
  out.forward_only = m.advance_forward_only;
  out.lateral_coefficients = m.lateral;
  if (out.turn_coefficients.size() != actions || out.advance_coefficients.size() != actions ||
      (out.lateral() && out.lateral_coefficients.size() != actions)) {
    return std::nullopt;
  }
  return out;
}

// The box centres that turn fastest without moving (one per direction), and those that move
// farthest without turning; among equals, the most extreme action, as the learner picks.
std::pair<std::vector<std::vector<double>>, std::vector<std::vector<double>>> pure_actions(
    const TrueMotion& motion, const ActionBoxes& boxes) {
  const auto extent = [](const std::vector<double>& a) {
    double sum = 0.0;
    for (double v : a) sum += std::abs(v);
    return sum;
  };
  std::vector<std::vector<double>> turns, travels;
  for (int sign : {-1, 1}) {
    std::vector<double> best_turn, best_travel;
    double turn_rate = 0.0, travel_rate = 0.0;
    for (std::size_t b = 0; b < boxes.count(); ++b) {
      const auto c = boxes.center(b);
      const double t = sign * motion.turn(c), v = sign * motion.advance(c);
      if (motion.advance(c) == 0.0 && t > 0.0 &&
          (t > turn_rate + 1e-9 || (t > turn_rate - 1e-9 && extent(c) > extent(best_turn)))) {
        turn_rate = std::max(turn_rate, t);
        best_turn = c;
      }
      if (motion.turn(c) == 0.0 && v > 0.0 &&
          (v > travel_rate + 1e-9 || (v > travel_rate - 1e-9 && extent(c) > extent(best_travel)))) {
        travel_rate = std::max(travel_rate, v);
        best_travel = c;
      }
    }
    if (!best_turn.empty()) turns.push_back(best_turn);
    if (!best_travel.empty()) travels.push_back(best_travel);
  }
  std::sort(turns.begin(), turns.end());
  std::sort(travels.begin(), travels.end());
  return {turns, travels};
}

// The layout of sensors with true positions (a retina): whether each inner sensor's four
// nearest are its grid neighbours, distances in rank order, and the Procrustes disparity.
void add_position_measures(std::vector<QualityMeasure>& out, const Formation& f,
                           const Truth& truth) {
  std::vector<Point> true_points;
  std::vector<bool> inner;
  for (std::size_t s : f.sensors) {
    const auto& p = *truth.senses.at(s).position;
    true_points.push_back({p[0], p[1]});
  }
  // Inner: not on the bounding box of the true positions.
  double x0 = true_points[0][0], x1 = x0, y0 = true_points[0][1], y1 = y0;
  for (const Point& p : true_points) {
    x0 = std::min(x0, p[0]);
    x1 = std::max(x1, p[0]);
    y0 = std::min(y0, p[1]);
    y1 = std::max(y1, p[1]);
  }
  const double tiny = 1e-9 * std::max(x1 - x0, y1 - y0);
  for (const Point& p : true_points) {
    inner.push_back(p[0] > x0 + tiny && p[0] < x1 - tiny && p[1] > y0 + tiny && p[1] < y1 - tiny);
  }
  const double nn = neighbour_score(f.positions, true_points, 4, inner);
  out.push_back({"layout", "inner sensors whose four nearest are their grid neighbours",
                 fmt::format("{:.3f}", nn), fmt::format(">= {}", kGridOrder), nn >= kGridOrder,
                 true});
  const double rho = spearman(pairwise_distances(f.positions), pairwise_distances(true_points));
  out.push_back({"layout", "Spearman: learned distance vs true distance",
                 fmt::format("{:.3f}", rho), fmt::format(">= {}", kMinSpearman),
                 rho >= kMinSpearman, true});
  const double disparity = procrustes_disparity(f.positions, true_points);
  out.push_back({"layout", "Procrustes disparity against the true positions",
                 fmt::format("{:.4f}", disparity), fmt::format("<= {}", kMaxDisparity),
                 disparity <= kMaxDisparity, true});
}

// Whether sensor directions (degrees) go all the way round (a ring), not an arc.
bool spans_circle(const std::vector<double>& directions) {
  const auto [low, high] = std::minmax_element(directions.begin(), directions.end());
  return *high - *low >= 359.0 - 360.0 / static_cast<double>(directions.size());
}

// Whether a formation's sensors all have true directions and belong to a ring: the directions
// of every sense of their modalities in the truth span the circle. A ring some of whose sensors
// are dead (left out of every group, or read constant in a history edited after the
// simulation) is still a ring with gaps, whatever sensors are missing: measured as an arc, a
// ring without its sonar 0 had the angles of its two ends counted the long way round.
bool is_ring(const Formation& f, const Truth& truth) {
  std::vector<std::string> modalities;
  for (std::size_t s : f.sensors) {
    const auto& sense = truth.senses.at(s);
    if (!sense.direction_deg) return false;
    modalities.push_back(sense.modality);
  }
  std::vector<double> directions;
  for (const auto& sense : truth.senses) {
    if (sense.direction_deg &&
        std::find(modalities.begin(), modalities.end(), sense.modality) != modalities.end()) {
      directions.push_back(*sense.direction_deg);
    }
  }
  return !directions.empty() && spans_circle(directions);
}

void add_layout_measures(std::vector<QualityMeasure>& out, const Formation& f, const Truth& truth) {
  if (std::all_of(f.sensors.begin(), f.sensors.end(),
                  [&](std::size_t s) { return truth.senses.at(s).position.has_value(); })) {
    add_position_measures(out, f, truth);
    return;
  }
  std::vector<double> directions;
  for (std::size_t s : f.sensors) {
    const auto& sense = truth.senses.at(s);
    if (!sense.direction_deg) return;
    directions.push_back(*sense.direction_deg);
  }
  std::vector<Point> true_points;
  for (double d : directions)
    true_points.push_back({std::cos(d * kPi / 180), std::sin(d * kPi / 180)});
  const auto [low, high] = std::minmax_element(directions.begin(), directions.end());
  const bool ring = is_ring(f, truth);
  std::vector<bool> inner(directions.size(), true);
  if (!ring) {
    inner[static_cast<std::size_t>(low - directions.begin())] = false;
    inner[static_cast<std::size_t>(high - directions.begin())] = false;
  } else {
    // Around a ring with gaps, a sensor beside a gap has two true nearest only by a tie (the one
    // two along on its own side and the one across the gap): only the sensors both of whose
    // ring neighbours sit at the ring's usual spacing are judged.
    std::vector<std::size_t> order(directions.size());
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(),
              [&](std::size_t a, std::size_t b) { return directions[a] < directions[b]; });
    const std::size_t n = order.size();
    std::vector<double> gap(n);  // gap[k]: from order[k] to the next one round the ring
    for (std::size_t k = 0; k < n; ++k) {
      const double next = directions[order[(k + 1) % n]] + (k + 1 == n ? 360.0 : 0.0);
      gap[k] = next - directions[order[k]];
    }
    std::vector<double> sorted = gap;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(n / 2),
                     sorted.end());
    const double usual = sorted[n / 2];
    for (std::size_t k = 0; k < n; ++k) {
      inner[order[k]] = gap[k] <= 1.5 * usual && gap[(k + n - 1) % n] <= 1.5 * usual;
    }
  }
  const double nn = neighbour_score(f.positions, true_points, 2, inner);
  const double needed = ring ? kRingOrder : kArcOrder;
  out.push_back({"layout", "sensors whose two nearest are their true neighbours",
                 fmt::format("{:.3f}", nn),
                 ring ? fmt::format("{:.3f}", kRingOrder) : fmt::format(">= {}", kArcOrder),
                 nn >= needed, true});
  std::vector<double> separation;
  for (std::size_t i = 0; i < directions.size(); ++i) {
    for (std::size_t j = i + 1; j < directions.size(); ++j) {
      double a = std::abs(directions[i] - directions[j]);
      if (ring) a = std::min(a, 360.0 - a);
      separation.push_back(a);
    }
  }
  const double rho = spearman(pairwise_distances(f.positions), separation);
  out.push_back({"layout", "Spearman: learned distance vs true angular separation",
                 fmt::format("{:.3f}", rho), fmt::format(">= {}", kMinSpearman),
                 rho >= kMinSpearman, true});
  // An arc's learned layout may bend less than the true one and still keep its order, so the
  // shape is compared only for rings.
  if (!ring) return;
  const double disparity = procrustes_disparity(f.positions, true_points);
  out.push_back({"layout", "Procrustes disparity against the true directions",
                 fmt::format("{:.4f}", disparity), fmt::format("<= {}", kMaxDisparity),
                 disparity <= kMaxDisparity, true});
}

// When the robot did not take every action (a forward-biased controller, a real log), the
// primitives are judged among the boxes it used: each primitive is a pure turn or a pure travel
// by the truth, at the fastest rate of its kind and direction among the used boxes, and there
// are turns both ways and a forward travel when the used boxes hold them.
void add_visited_primitive_measure(std::vector<QualityMeasure>& out, const ActionSpace& space,
                                   const TrueMotion& motion) {
  double turn_left = 0.0, turn_right = 0.0, forward = 0.0, backward = 0.0;
  for (const auto& b : space.amvf) {
    if (!b.used) continue;
    const double t = motion.turn(b.center), v = motion.advance(b.center);
    if (v == 0.0) {
      turn_left = std::max(turn_left, t);
      turn_right = std::max(turn_right, -t);
    }
    if (t == 0.0) {
      forward = std::max(forward, v);
      backward = std::max(backward, -v);
    }
  }
  bool met = true, left = false, right = false, ahead = false;
  std::vector<std::string> parts;
  for (const auto& p : space.primitives) {
    const double t = motion.turn(p.action), v = motion.advance(p.action);
    std::string kind = "neither";
    if (v == 0.0 && t != 0.0) {
      const bool fastest = std::abs(t - (t > 0 ? turn_left : -turn_right)) < 1e-9;
      kind = fastest ? "fastest turn" : "slower turn";
      met = met && fastest;
      (t > 0 ? left : right) = true;
    } else if (t == 0.0 && v != 0.0) {
      const bool farthest = std::abs(v - (v > 0 ? forward : -backward)) < 1e-9;
      kind = farthest ? "farthest travel" : "shorter travel";
      met = met && farthest;
      ahead = ahead || v > 0;
    } else {
      met = false;
    }
    parts.push_back(fmt::format("PC{} {} {}", p.component + 1, format_action(p.action), kind));
  }
  met = met && (left || turn_left == 0.0) && (right || turn_right == 0.0) &&
        (ahead || forward == 0.0);
  out.push_back({"action space", "primitives: the fastest pure turns and travels of the boxes used",
                 parts.empty() ? "none" : fmt::format("{}", fmt::join(parts, "; ")),
                 fmt::format("turns of {:.3g} and {:.3g} deg/step, travel of {:.3g}", turn_left,
                             turn_right, forward),
                 met, true});
}

// A motor that also translates sideways (the roving eye: two translations and a rotation):
// one of the significant components is the rotation, the others translations, and the
// primitives are the single motor components at their extremes, each a pure turn or a pure
// travel by the truth.
void add_translating_measures(std::vector<QualityMeasure>& out, const Model& model,
                              const Sensorium& s, const TrueMotion& motion) {
  const ActionSpace& space = *s.action_space;
  const MotionDetectors detectors(s.formation, model.options.motion, s.motion_levels);
  const std::size_t count =
      std::max<std::size_t>(std::min(space.significant, space.components.size()), 1);
  std::size_t rotation = 0;
  double best = -1.0;
  for (std::size_t k = 0; k < count; ++k) {
    const double c = rotation_cosine(detectors, s.formation, space.components[k].field);
    if (c > best) {
      best = c;
      rotation = k;
    }
  }
  out.push_back({"action space",
                 fmt::format("PC{}: cosine with the ideal rotation field", rotation + 1),
                 fmt::format("{:.3f}", best), fmt::format(">= {}", kMinRotationCosine),
                 best >= kMinRotationCosine, true});
  std::vector<std::string> cosines;
  double worst = count > 1 ? 1.0 : 0.0;
  for (std::size_t k = 0; k < count; ++k) {
    if (k == rotation) continue;
    const double c = translation_cosine(detectors, space.components[k].field);
    worst = std::min(worst, c);
    cosines.push_back(fmt::format("PC{} {:.3f}", k + 1, c));
  }
  out.push_back(
      {"action space", "the other significant components: cosine with a translation field",
       cosines.empty() ? "none" : fmt::format("{}", fmt::join(cosines, ", ")),
       fmt::format(">= {} each", kMinTranslationCosine), worst >= kMinTranslationCosine, true});
  // The expected primitives: every box that moves one motor component only, at its extreme,
  // and is a pure turn or a pure travel.
  const ActionBoxes boxes(model.header.action_count(), space.boxes_per_component, space.box_ranges);
  std::vector<std::vector<double>> expected, learned;
  const double extreme = boxes.center(boxes.count() - 1)[0];
  for (std::size_t b = 0; b < boxes.count(); ++b) {
    const auto c = boxes.center(b);
    std::size_t active = 0;
    bool at_extreme = true;
    for (double v : c) {
      if (std::abs(v) < 1e-12) continue;
      ++active;
      at_extreme = at_extreme && std::abs(std::abs(v) - extreme) < 1e-12;
    }
    const bool turns = motion.turn(c) != 0.0, moves = motion.moves(c);
    if (active == 1 && at_extreme && turns != moves) expected.push_back(c);
  }
  for (const auto& p : space.primitives) learned.push_back(p.action);
  std::sort(expected.begin(), expected.end());
  std::sort(learned.begin(), learned.end());
  const auto list = [](const std::vector<std::vector<double>>& actions) {
    std::vector<std::string> parts;
    for (const auto& a : actions) parts.push_back(format_action(a));
    return fmt::format("{}", fmt::join(parts, " "));
  };
  out.push_back({"action space", "primitives: each motor component alone, at its extreme",
                 list(learned), list(expected), learned == expected, true});
}

}  // namespace

// Sense indices as "0-24 657-681": runs written as ranges.
std::string index_list(const std::vector<std::size_t>& indices) {
  if (indices.empty()) return "none";
  std::vector<std::string> parts;
  for (std::size_t k = 0; k < indices.size();) {
    std::size_t last = k;
    while (last + 1 < indices.size() && indices[last + 1] == indices[last] + 1) ++last;
    parts.push_back(last == k ? std::to_string(indices[k])
                              : fmt::format("{}-{}", indices[k], indices[last]));
    k = last + 1;
  }
  return fmt::format("{}", fmt::join(parts, " "));
}

double adjusted_rand_index(const Groups& a, const Groups& b, std::size_t n) {
  std::vector<std::size_t> la(n, 0), lb(n, 0);
  for (std::size_t g = 0; g < a.size(); ++g) {
    for (std::size_t i : a[g]) la[i] = g;
  }
  for (std::size_t g = 0; g < b.size(); ++g) {
    for (std::size_t i : b[g]) lb[i] = g;
  }
  std::map<std::pair<std::size_t, std::size_t>, double> table;
  std::vector<double> rows(a.size(), 0), cols(b.size(), 0);
  for (std::size_t i = 0; i < n; ++i) {
    table[{la[i], lb[i]}] += 1;
    rows[la[i]] += 1;
    cols[lb[i]] += 1;
  }
  double index = 0, sum_rows = 0, sum_cols = 0;
  for (const auto& [cell, count] : table) index += comb2(count);
  for (double r : rows) sum_rows += comb2(r);
  for (double c : cols) sum_cols += comb2(c);
  const double expected = sum_rows * sum_cols / comb2(static_cast<double>(n));
  const double maximum = 0.5 * (sum_rows + sum_cols);
  return maximum == expected ? 1.0 : (index - expected) / (maximum - expected);
}

namespace {

// The adjusted Rand index over the senses in either partition (senses below n); a sense missing
// from one of them is a group of its own there.
double adjusted_rand_index_among(const Groups& a, const Groups& b, std::size_t n) {
  std::vector<std::size_t> index(n, n);
  std::size_t m = 0;
  for (const Groups* p : {&a, &b}) {
    for (const auto& g : *p) {
      for (std::size_t k : g) index[k] = index[k] == n ? m++ : index[k];
    }
  }
  const auto renumber = [&](const Groups& p) {
    Groups out;
    std::vector<bool> seen(m, false);
    for (const auto& g : p) {
      out.emplace_back();
      for (std::size_t k : g) {
        out.back().push_back(index[k]);
        seen[index[k]] = true;
      }
    }
    for (std::size_t k = 0; k < m; ++k) {
      if (!seen[k]) out.push_back({k});
    }
    return out;
  };
  return adjusted_rand_index(renumber(a), renumber(b), m);
}

}  // namespace

std::vector<QualityMeasure> quality_measures(const Model& model, const std::optional<Truth>& truth,
                                             const std::optional<Diagnosis>& diagnosis) {
  std::vector<QualityMeasure> out;
  const std::size_t n = model.header.sense_count();
  // Measures that need no truth.
  for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
    const auto& s = model.sensoria[k];
    out.push_back({"layout", fmt::format("sensorium {}: formation stress", k),
                   fmt::format("{:.4f}", s.formation.stress), fmt::format("< {}", kMaxStress),
                   s.formation.stress < kMaxStress, false});
    if (!s.action_space) continue;
    const ActionSpace& a = *s.action_space;
    std::size_t used = 0;
    for (const auto& b : a.amvf) used += b.used ? 1 : 0;
    out.push_back({"action space",
                   fmt::format("sensorium {}: boxes with at least {} steps", k,
                               model.options.action.min_count),
                   fmt::format("{} of {}", used, a.amvf.size()), ">= 2", used >= 2, false});
    // The components in order of the variance they explain, the rotated runs included (a
    // rotation within a run keeps every axis's energy between the run's extremes).
    std::vector<std::string> fractions;
    bool decreasing = true;
    for (std::size_t c = 0; c < a.components.size(); ++c) {
      if (c < 4) fractions.push_back(fmt::format("{:.3f}", a.components[c].variance_fraction));
      decreasing = decreasing && (c == 0 || a.components[c].variance_fraction <=
                                                a.components[c - 1].variance_fraction);
    }
    out.push_back({"action space", fmt::format("sensorium {}: variance fractions", k),
                   fmt::format("{}", fmt::join(fractions, ", ")), "decreasing", decreasing, false});
    out.push_back({"action space", fmt::format("sensorium {}: degrees of freedom", k),
                   std::to_string(a.dof), ">= 1", a.dof >= 1, false});
  }
  if (!truth) {
    // Without a truth file, a laser's (or any fan's) layout can still be checked against the
    // column order, which is the scanner's order.
    for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
      const Formation& f = model.sensoria[k].formation;
      if (f.sensors.size() < 3) continue;
      std::vector<Point> order;
      std::vector<bool> inner;
      for (std::size_t i = 0; i < f.sensors.size(); ++i) {
        order.push_back({static_cast<double>(f.sensors[i]), 0.0});
        inner.push_back(i > 0 && i + 1 < f.sensors.size());
      }
      const double nn = neighbour_score(f.positions, order, 2, inner);
      const double rho = spearman(pairwise_distances(f.positions), pairwise_distances(order));
      out.push_back({"layout",
                     fmt::format("sensorium {}: layout against column order (two nearest are the "
                                 "adjacent columns; Spearman against column distance)",
                                 k),
                     fmt::format("{:.3f}; {:.3f}", nn, rho),
                     fmt::format(">= {}; >= {} when the columns are in scanner order", kArcOrder,
                                 kMinSpearman),
                     nn >= kArcOrder && rho >= kMinSpearman, false});
    }
    return out;
  }

  // A truth file of another history (a different sense count) measures nothing.
  if (truth->senses.size() != n) {
    out.push_back(
        {"grouping", "the truth file describes this history's senses",
         fmt::format("{} senses in the truth, {} in the history", truth->senses.size(), n),
         "the same", false, true});
    return out;
  }
  // Dead senses: every sense the truth calls dead (a masked beam) must be found dead.
  std::vector<std::size_t> truly_dead;
  for (const auto& s : truth->senses) {
    if (s.dead) truly_dead.push_back(s.index);
  }
  if (!truly_dead.empty() || !model.dead.empty()) {
    const bool found = std::all_of(truly_dead.begin(), truly_dead.end(), [&](std::size_t k) {
      return std::find(model.dead.begin(), model.dead.end(), k) != model.dead.end();
    });
    out.push_back(
        {"grouping", "dead senses (never changed; in no group)",
         fmt::format("{} found: {}", model.dead.size(), index_list(model.dead)),
         fmt::format("the truth's {} dead: {}", truly_dead.size(), index_list(truly_dead)), found,
         true});
  }
  // Grouping against the true modalities, among the senses that are not dead.
  const Groups expected = true_modalities(*truth, model.dead);
  const Groups learned = sorted_groups(model.groups);
  out.push_back({"grouping", "closure groups equal the true modalities",
                 learned == expected ? "yes" : "no", "yes", learned == expected, true});
  const double ari = adjusted_rand_index_among(learned, expected, n);
  out.push_back({"grouping", "adjusted Rand index", fmt::format("{:.3f}", ari), "1.000",
                 ari >= 1.0 - 1e-12, true});

  for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
    const auto& s = model.sensoria[k];
    add_layout_measures(out, s.formation, *truth);
    if (!s.action_space || s.action_space->components.size() < 2) continue;
    const auto motion = true_motion(*truth, model.header.action_count());
    if (motion && motion->lateral()) {
      add_translating_measures(out, model, s, *motion);
      continue;
    }
    // The action space against the ideal fields of the learned layout, which are those of a
    // ring (an arc's turn moves the pattern along the arc, not about the layout's centre).
    if (is_ring(s.formation, *truth)) {
      const MotionDetectors detectors(s.formation, model.options.motion, s.motion_levels);
      const auto& c = s.action_space->components;
      const double rotation = rotation_cosine(detectors, s.formation, c[0].field);
      const double translation = translation_cosine(detectors, c[1].field);
      out.push_back({"action space", "PC1 cosine with the ideal rotation field",
                     fmt::format("{:.3f}", rotation), fmt::format(">= {}", kMinRotationCosine),
                     rotation >= kMinRotationCosine, true});
      out.push_back({"action space", "PC2 cosine with the ideal translation field",
                     fmt::format("{:.3f}", translation),
                     fmt::format(">= {}", kMinTranslationCosine),
                     translation >= kMinTranslationCosine, true});
    }
    const bool every_box =
        std::all_of(s.action_space->amvf.begin(), s.action_space->amvf.end(),
                    [](const BoxField& b) { return b.used; }) &&
        s.action_space->amvf.size() == ActionBoxes(model.header.action_count(),
                                                   s.action_space->boxes_per_component,
                                                   s.action_space->box_ranges)
                                           .count();
    if (motion && !every_box) {
      add_visited_primitive_measure(out, *s.action_space, *motion);
    } else if (motion) {
      // The pure turns and pure travels, from the truth's motion coefficients.
      const ActionBoxes boxes(model.header.action_count(), s.action_space->boxes_per_component,
                              s.action_space->box_ranges);
      const auto [turns, travels] = pure_actions(*motion, boxes);
      std::vector<std::vector<double>> pc1, pc2;
      for (const auto& p : s.action_space->primitives) {
        if (p.component == 0) pc1.push_back(p.action);
        if (p.component == 1) pc2.push_back(p.action);
      }
      std::sort(pc1.begin(), pc1.end());
      std::sort(pc2.begin(), pc2.end());
      const auto list = [](const std::vector<std::vector<double>>& actions) {
        std::vector<std::string> parts;
        for (const auto& a : actions) parts.push_back(format_action(a));
        return fmt::format("{}", fmt::join(parts, " and "));
      };
      // Actions are the same primitive when the body does the same with them: the laser and
      // the critter do not move for any advance of at most 0, so (0.91, 0) is the turn
      // (0.91, -0.91) is.
      const auto motions = [&](const std::vector<std::vector<double>>& actions) {
        std::vector<std::array<double, 3>> moved;
        for (const auto& a : actions) {
          moved.push_back({motion->turn(a), motion->advance(a), motion->sideways(a)});
        }
        std::sort(moved.begin(), moved.end());
        return moved;
      };
      out.push_back({"action space", "primitives: PC1 the pure turns, PC2 the pure travels",
                     fmt::format("PC1 {}; PC2 {}", list(pc1), list(pc2)),
                     fmt::format("PC1 {}; PC2 {} (or what moves the body the same)", list(turns),
                                 list(travels)),
                     motions(pc1) == motions(turns) && motions(pc2) == motions(travels), true});
    }
  }

  // The diagnosis against the true turn per step.
  const auto motion = true_motion(*truth, model.header.action_count());
  if (diagnosis && motion) {
    for (const auto& p : diagnosis->primitives) {
      const auto& action = p.result.action;
      const double degrees = motion->turn(action);
      const bool moves = motion->moves(action);
      const std::string verdict(to_string(p.result.verdict));
      if (degrees != 0.0 && !moves) {
        const double period = 360.0 / std::abs(degrees);
        const double measured = p.result.period;
        const bool met = p.result.verdict == Verdict::turn &&
                         std::abs(measured - period) <= kPeriodTolerance * period;
        out.push_back(
            {"diagnosis",
             fmt::format("{}: turn, period vs 360 / turn per step", format_action(action)),
             fmt::format("{}, {:.3f} steps", verdict, measured),
             fmt::format("turn, {:.3f} steps within {}%", period, 100 * kPeriodTolerance), met,
             true});
      } else if (degrees == 0.0 && moves) {
        out.push_back({"diagnosis", fmt::format("{}: travel", format_action(action)), verdict,
                       "travel", p.result.verdict == Verdict::travel, true});
      }
    }
  }
  return out;
}

}  // namespace critter
