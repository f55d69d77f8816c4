#include "critter/action_space.hpp"
#include "util/math.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <map>
#include <numeric>
#include <set>

#include "actions/action_space_steps.hpp"
#include "critter/error.hpp"
#include "util/eigen_blocking.hpp"

namespace critter {
namespace {

double dot(const std::vector<double>& a, const std::vector<double>& b) {
  return std::inner_product(a.begin(), a.end(), b.begin(), 0.0);
}

double action_extent(const std::vector<double>& center) {
  double sum = 0.0;
  for (double v : center) sum += std::abs(v);
  return sum;
}

// Every box's coefficients fitted linearly in its centre, with an intercept: the loadings
// L (m x na, a row per component) and the share of each component's energy about its mean that
// the fit explains (its R^2).
struct LinearFit {
  Eigen::MatrixXd loadings;
  std::vector<double> explained;
};
LinearFit fit_in_centers(const std::vector<std::vector<double>>& centers,
                         const Eigen::MatrixXd& coefficients) {
  const auto rows = static_cast<Eigen::Index>(centers.size());
  const auto na = static_cast<Eigen::Index>(centers.front().size());
  Eigen::MatrixXd x(rows, na + 1);
  for (Eigen::Index r = 0; r < rows; ++r) {
    x(r, 0) = 1.0;
    for (Eigen::Index j = 0; j < na; ++j) {
      x(r, j + 1) = centers[static_cast<std::size_t>(r)][static_cast<std::size_t>(j)];
    }
  }
  const Eigen::MatrixXd fit = x.colPivHouseholderQr().solve(coefficients);
  LinearFit out;
  out.loadings = fit.bottomRows(na).transpose();
  const Eigen::MatrixXd residual = coefficients - x * fit;
  for (Eigen::Index k = 0; k < coefficients.cols(); ++k) {
    const double spread = (coefficients.col(k).array() - coefficients.col(k).mean()).square().sum();
    out.explained.push_back(spread > 0.0 ? 1.0 - residual.col(k).squaredNorm() / spread : 0.0);
  }
  return out;
}

// The rotation R (m x m) that makes the components' action loadings L (m x na) sparsest:
// quartimax over planar (Jacobi) rotations maximizes the sum of L^4. For one pair of rows (x, y)
// the rotated rows are the real and imaginary parts of z e^{-i t}, z = x + iy, and
// x'^4 + y'^4 = |z|^4 (3 + cos 4(arg z - t)) / 4, so the best angle is arg(sum z^4) / 4.
Eigen::MatrixXd sparsest_loadings(Eigen::MatrixXd loadings) {
  const Eigen::Index m = loadings.rows();
  const Eigen::Index na = loadings.cols();
  Eigen::MatrixXd rotation = Eigen::MatrixXd::Identity(m, m);
  for (int sweep = 0; sweep < 100; ++sweep) {
    double largest = 0.0;
    for (Eigen::Index p = 0; p < m; ++p) {
      for (Eigen::Index q = p + 1; q < m; ++q) {
        std::complex<double> sum = 0.0;
        for (Eigen::Index j = 0; j < na; ++j) {
          const std::complex<double> z(loadings(p, j), loadings(q, j));
          sum += z * z * z * z;
        }
        if (std::abs(sum) == 0.0) continue;
        const double t = 0.25 * std::arg(sum);
        largest = std::max(largest, std::abs(t));
        const double c = math::cos(t), s = math::sin(t);
        const Eigen::RowVectorXd lp = loadings.row(p), lq = loadings.row(q);
        loadings.row(p) = c * lp + s * lq;
        loadings.row(q) = -s * lp + c * lq;
        const Eigen::VectorXd rp = rotation.col(p), rq = rotation.col(q);
        rotation.col(p) = c * rp + s * rq;
        rotation.col(q) = -s * rp + c * rq;
      }
    }
    if (largest < 1e-12) break;
  }
  return rotation;
}

// The 99% point of the chi-square distribution with `degrees` degrees of freedom (1 to 6, the
// most significant components a model keeps; beyond, a normal approximation).
double chi_square_99(std::size_t degrees) {
  static constexpr double kTable[] = {6.635, 9.210, 11.345, 13.277, 15.086, 16.812};
  if (degrees >= 1 && degrees <= 6) return kTable[degrees - 1];
  const double k = static_cast<double>(degrees);
  return k + 2.326 * std::sqrt(2.0 * k);
}

// Replaces every used box's projections by a local linear fit over the used boxes within one
// box of it along every action component (itself included), weighted by 1 / standard error^2,
// evaluated at its centre; and its error by the fit's standard error there. inert[b][c] tells
// whether action component c has no effect near box b: the fitted slopes along c are 0 within
// noise (chi-square test at 1%). A box whose neighbourhood cannot support the fit keeps its own
// values and counts no component as inert.
void smooth_over_neighbours(const std::vector<BoxField>& amvf, const std::vector<std::size_t>& used,
                            const ActionBoxes& boxes, std::vector<std::vector<double>>& projection,
                            std::vector<double>& error, std::vector<std::vector<bool>>& inert) {
  const std::size_t na = boxes.action_count();
  const std::size_t per = boxes.per_component();
  std::map<std::size_t, std::size_t> by_box;  // box id -> index into amvf
  for (std::size_t b : used) by_box[amvf[b].box] = b;
  const auto index = [&](std::size_t box) {
    std::vector<std::size_t> k(na);
    for (std::size_t c = na; c-- > 0;) {
      k[c] = box % per;
      box /= per;
    }
    return k;
  };
  const std::vector<std::vector<double>> original = projection;
  const std::vector<double> original_error = error;
  std::size_t offsets = 1;
  for (std::size_t c = 0; c < na; ++c) offsets *= 3;
  const auto p = static_cast<Eigen::Index>(na + 1);
  const std::size_t m = original[used.front()].size();
  for (std::size_t b : used) {
    const auto home = index(amvf[b].box);
    Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(p, p);
    Eigen::MatrixXd right = Eigen::MatrixXd::Zero(p, static_cast<Eigen::Index>(m));
    std::size_t neighbours = 0;
    for (std::size_t o = 0; o < offsets; ++o) {
      std::size_t id = 0, code = o;
      bool inside = true;
      Eigen::VectorXd x(p);
      x(0) = 1.0;
      for (std::size_t c = 0; c < na; ++c) {
        const long step = static_cast<long>(code % 3) - 1;
        code /= 3;
        const long at = static_cast<long>(home[c]) + step;
        inside = inside && at >= 0 && at < static_cast<long>(per);
        id = id * per + static_cast<std::size_t>(std::max(at, 0L));
        x(static_cast<Eigen::Index>(c + 1)) = static_cast<double>(step);
      }
      if (!inside) continue;
      const auto found = by_box.find(id);
      if (found == by_box.end()) continue;
      const std::size_t n = found->second;
      const double e = original_error[n];
      const double weight = e > 0.0 ? 1.0 / (e * e) : static_cast<double>(amvf[n].count);
      normal += weight * x * x.transpose();
      for (std::size_t j = 0; j < m; ++j) {
        right.col(static_cast<Eigen::Index>(j)) += weight * original[n][j] * x;
      }
      ++neighbours;
    }
    inert[b].assign(na, false);
    if (neighbours < na + 2) continue;
    const Eigen::LDLT<Eigen::MatrixXd> solve(normal);
    if (solve.info() != Eigen::Success || solve.rcond() < 1e-9) continue;
    const Eigen::MatrixXd fit = solve.solve(right);
    const Eigen::MatrixXd inverse = solve.solve(Eigen::MatrixXd::Identity(p, p));
    for (std::size_t j = 0; j < m; ++j) projection[b][j] = fit(0, static_cast<Eigen::Index>(j));
    error[b] = std::sqrt(std::max(0.0, inverse(0, 0)));
    for (std::size_t c = 0; c < na; ++c) {
      const auto row = static_cast<Eigen::Index>(c + 1);
      double squares = 0.0;
      for (std::size_t j = 0; j < m; ++j) {
        squares += fit(row, static_cast<Eigen::Index>(j)) * fit(row, static_cast<Eigen::Index>(j));
      }
      inert[b][c] = squares <= chi_square_99(m) * std::max(0.0, inverse(row, row));
    }
  }
}

// A run of components is turned to its sparsest action axes only if the linear fit of every
// one's box coefficients in the box centres explains at least this share of its energy. Measured
// (R^2): the eye's three components 0.98 to 0.99, the tank's 0.97 to 1.0, the critter's and the
// laser's rotation 0.95 to 0.98 and translation 0.53 to 0.68 (no advance below 0); the real
// logs' second and third components, which no single action drives, 0.01 to 0.52 (ACES' 0.06 and
// 0.27 turned its travel into a turn).
constexpr double kMinExplainedByLoadings = 0.5;

// The largest correlation, in magnitude, between the weighted table's energies along two of
// the columns of `along`: |g_pq| / sqrt(g_pp g_qq) with g = along^T along.
double largest_correlation(const Eigen::MatrixXd& along) {
  const Eigen::MatrixXd gram = along.transpose() * along;
  double largest = 0.0;
  for (Eigen::Index p = 0; p < gram.cols(); ++p) {
    for (Eigen::Index q = p + 1; q < gram.cols(); ++q) {
      const double scale = std::sqrt(gram(p, p) * gram(q, q));
      if (scale > 0.0) largest = std::max(largest, std::abs(gram(p, q)) / scale);
    }
  }
  return largest;
}

// Each used box's weight (see BoxWeighting) over the mean weight. A box's spread is its standard
// error times sqrt(count); a box whose steps all had the same field (spread 0) takes the
// smallest positive spread of the table, and a table with none weighs by count.
Eigen::VectorXd row_weights(const detail::BoxTable& table, BoxWeighting weighting) {
  const auto rows = static_cast<Eigen::Index>(table.used.size());
  if (weighting == BoxWeighting::none) return Eigen::VectorXd::Ones(rows);
  Eigen::VectorXd count(rows), spread(rows);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const BoxField& b = table.amvf[table.used[static_cast<std::size_t>(r)]];
    count(r) = static_cast<double>(b.count);
    spread(r) = b.standard_error * std::sqrt(count(r));
  }
  double least = std::numeric_limits<double>::infinity();
  for (const double s : spread) {
    if (s > 0.0) least = std::min(least, s);
  }
  Eigen::VectorXd weight = count;
  if (weighting != BoxWeighting::count && std::isfinite(least)) {
    for (Eigen::Index r = 0; r < rows; ++r) {
      const double relative = std::max(spread(r), least) / least;
      weight(r) /= weighting == BoxWeighting::precision ? relative * relative : relative;
    }
  }
  return weight / weight.mean();
}

}  // namespace

namespace detail {

BoxTable box_table(const AmvfAccumulator& accumulator, std::size_t min_count) {
  BoxTable table;
  const std::size_t width = 2 * accumulator.units();
  for (const auto& [id, sums] : accumulator.sums()) {
    BoxField b;
    b.box = id;
    b.center = accumulator.boxes().center(id);
    b.count = sums.count;
    b.field = accumulator.mean_field(id);
    const double n = static_cast<double>(sums.count);
    const double mean_square = sums.squared_norms / n;
    const double variance = std::max(0.0, mean_square - dot(b.field, b.field)) /
                            static_cast<double>(std::max<std::size_t>(width, 1));
    b.standard_error = std::sqrt(variance / n);
    b.used = sums.count >= min_count;
    if (b.used) table.used.push_back(table.amvf.size());
    table.amvf.push_back(std::move(b));
  }
  require_two_used(table, min_count);
  return table;
}

void require_two_used(const BoxTable& table, std::size_t min_count) {
  if (table.used.size() < 2) {
    throw InputError(
        fmt::format("only {} action boxes have min_count = {} steps; the action space "
                    "needs 2 or more (a longer history, or fewer boxes)",
                    table.used.size(), min_count));
  }
}

PrincipalFields principal_fields(const BoxTable& table, BoxWeighting weighting,
                                 std::size_t max_components) {
  fix_eigen_blocking();
  const auto& amvf = table.amvf;
  const auto& used = table.used;
  PrincipalFields out;
  const auto rows = static_cast<Eigen::Index>(used.size());
  const auto cols = static_cast<Eigen::Index>(amvf[used.front()].field.size());
  Eigen::MatrixXd& a = out.table;
  a.resize(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const auto& f = amvf[used[static_cast<std::size_t>(r)]].field;
    for (Eigen::Index c = 0; c < cols; ++c) a(r, c) = f[static_cast<std::size_t>(c)];
  }
  out.weight = row_weights(table, weighting);
  const Eigen::RowVectorXd mean = (out.weight.transpose() * a) / out.weight.sum();
  out.mean.assign(mean.data(), mean.data() + cols);
  a.rowwise() -= mean;
  const Eigen::MatrixXd weighted = out.weight.cwiseSqrt().asDiagonal() * a;
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(weighted, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& w = svd.singularValues();
  out.total = w.squaredNorm();
  const auto kept = std::min<Eigen::Index>(static_cast<Eigen::Index>(max_components), w.size());
  // The principal fields (columns of V) and every used box's coefficients on them, (f - mean).v:
  // weighted (U W), the table's energy along each field; and unweighted, the box's own.
  out.fields = svd.matrixV().leftCols(kept);
  out.along = svd.matrixU().leftCols(kept) * w.head(kept).asDiagonal();
  out.coefficients = a * out.fields;
  out.singular.assign(w.data(), w.data() + kept);
  return out;
}

double noise_singular_value(const BoxTable& table, const PrincipalFields& principal) {
  double mean_variance = 0.0;
  for (std::size_t r = 0; r < table.used.size(); ++r) {
    const double e = table.amvf[table.used[r]].standard_error;
    mean_variance += e * e * principal.weight(static_cast<Eigen::Index>(r));
  }
  mean_variance /= static_cast<double>(table.used.size());
  return std::sqrt(mean_variance) * (std::sqrt(static_cast<double>(principal.table.rows())) +
                                     std::sqrt(static_cast<double>(principal.table.cols())));
}

std::size_t significant_components(const std::vector<double>& singular, double noise,
                                   const ActionSpaceOptions& options) {
  // Weaker components than min_relative_singular_value of the largest stand for the curvature of
  // the amvf in the action, such as a fast turn's field being more than twice a slow one's, not
  // for motions of their own.
  std::size_t significant = 0;
  while (significant < singular.size() && singular[significant] >= options.noise_factor * noise &&
         singular[significant] >= options.min_relative_singular_value * singular[0]) {
    ++significant;
  }
  return significant;
}

std::vector<std::pair<std::size_t, std::size_t>> rotate_to_action_axes(const BoxTable& table,
                                                                       std::size_t significant,
                                                                       double degenerate_ratio,
                                                                       PrincipalFields& principal) {
  std::vector<std::pair<std::size_t, std::size_t>> rotated;
  if (degenerate_ratio >= 1.0) return rotated;
  // Two components of singular values s and degenerate_ratio s, turned by 45 degrees, have this
  // correlation; no turn leaves axes more correlated.
  const double bound =
      (1.0 - degenerate_ratio * degenerate_ratio) / (1.0 + degenerate_ratio * degenerate_ratio);
  std::vector<std::vector<double>> centers;
  for (std::size_t b : table.used) centers.push_back(table.amvf[b].center);
  Eigen::MatrixXd& fields = principal.fields;
  Eigen::MatrixXd& coefficients = principal.coefficients;
  Eigen::MatrixXd& along = principal.along;
  std::vector<double>& singular = principal.singular;
  const LinearFit linear =
      fit_in_centers(centers, coefficients.leftCols(static_cast<Eigen::Index>(significant)));
  for (std::size_t first = 0; first < significant;) {
    const auto from = static_cast<Eigen::Index>(first);
    std::size_t last = first + 1;
    Eigen::MatrixXd turn;
    // A component the action does not drive linearly has loadings that do not describe it: a
    // run holds none, so it neither starts nor goes on at such a component.
    const bool linear_first = linear.explained[first] >= kMinExplainedByLoadings;
    for (std::size_t end = first + 2; linear_first && end <= significant; ++end) {
      if (linear.explained[end - 1] < kMinExplainedByLoadings) break;
      const auto count = static_cast<Eigen::Index>(end - first);
      Eigen::MatrixXd candidate = sparsest_loadings(linear.loadings.middleRows(from, count));
      if (largest_correlation(along.middleCols(from, count) * candidate) <= bound) {
        last = end;
        turn = std::move(candidate);
      }
    }
    if (last - first >= 2) {
      const auto count = static_cast<Eigen::Index>(last - first);
      fields.middleCols(from, count) = fields.middleCols(from, count) * turn;
      coefficients.middleCols(from, count) = coefficients.middleCols(from, count) * turn;
      along.middleCols(from, count) = along.middleCols(from, count) * turn;
      // Ordered by the table's energy along each new axis.
      std::vector<Eigen::Index> order(static_cast<std::size_t>(count));
      std::iota(order.begin(), order.end(), from);
      std::stable_sort(order.begin(), order.end(), [&](Eigen::Index x, Eigen::Index y) {
        return along.col(x).squaredNorm() > along.col(y).squaredNorm();
      });
      const Eigen::MatrixXd f = fields, c = coefficients, e = along;
      for (Eigen::Index k = 0; k < count; ++k) {
        const Eigen::Index from_k = order[static_cast<std::size_t>(k)];
        fields.col(from + k) = f.col(from_k);
        coefficients.col(from + k) = c.col(from_k);
        along.col(from + k) = e.col(from_k);
        singular[first + static_cast<std::size_t>(k)] = along.col(from + k).norm();
      }
      rotated.push_back({first, last});
    }
    first = last;
  }
  return rotated;
}

SignedComponents signed_components(const PrincipalFields& principal) {
  SignedComponents out;
  const auto width = static_cast<std::size_t>(principal.fields.rows());
  for (Eigen::Index k = 0; k < principal.fields.cols(); ++k) {
    PrincipalComponent pc;
    pc.singular_value = principal.singular[static_cast<std::size_t>(k)];
    pc.variance_fraction =
        principal.total > 0.0 ? pc.singular_value * pc.singular_value / principal.total : 0.0;
    Eigen::VectorXd v = principal.fields.col(k);
    // A fixed sign: the entry largest in magnitude is positive.
    Eigen::Index at = 0;
    v.cwiseAbs().maxCoeff(&at);
    out.flips.push_back(v(at) < 0 ? -1.0 : 1.0);
    v *= out.flips.back();
    pc.field.assign(v.data(), v.data() + width);
    out.components.push_back(std::move(pc));
  }
  return out;
}

BoxProjections box_projections(const BoxTable& table,
                               const std::vector<PrincipalComponent>& components,
                               std::size_t significant, const ActionBoxes& boxes, bool smooth) {
  BoxProjections out;
  const std::size_t n = table.amvf.size();
  out.raw.resize(n);
  for (std::size_t b : table.used) {
    for (std::size_t k = 0; k < significant; ++k) {
      out.raw[b].push_back(dot(table.amvf[b].field, components[k].field));
    }
  }
  out.smoothed = out.raw;
  out.error.assign(n, 0.0);
  for (std::size_t b : table.used) out.error[b] = table.amvf[b].standard_error;
  // Without smoothing every action component counts as inert: boxes are compared by their
  // projections alone.
  out.inert.assign(n, std::vector<bool>(boxes.action_count(), true));
  if (smooth && significant > 0) {
    smooth_over_neighbours(table.amvf, table.used, boxes, out.smoothed, out.error, out.inert);
  }
  return out;
}

std::vector<Primitive> choose_primitives(const BoxTable& table, const BoxProjections& projections,
                                         const ActionBoxes& boxes, std::size_t significant,
                                         const ActionSpaceOptions& options) {
  const auto& amvf = table.amvf;
  const auto& used = table.used;
  const auto& raw = projections.raw;
  const auto& projection = projections.smoothed;
  const auto& error = projections.error;
  const auto& inert = projections.inert;
  std::vector<Primitive> out;
  const auto share_of = [&](std::size_t b, std::size_t k) {
    double energy = 0.0;
    for (double v : projection[b]) energy += v * v;
    return energy > 0.0 ? projection[b][k] * projection[b][k] / energy : 0.0;
  };
  // Boxes used often enough.
  std::vector<std::size_t> counts;
  for (std::size_t b : used) counts.push_back(amvf[b].count);
  std::nth_element(counts.begin(), counts.begin() + static_cast<long>(counts.size() / 2),
                   counts.end());
  const double enough =
      options.min_primitive_fraction * static_cast<double>(counts[counts.size() / 2]);
  std::map<std::size_t, std::size_t> index_of;  // box id -> index into amvf, used boxes
  for (std::size_t b : used) index_of[amvf[b].box] = b;
  // The share box b could have within noise: at best (shift -2) its projections on the other
  // significant components shrunk towards 0 by two standard errors, at worst (shift 2) grown by
  // two.
  const auto share_within_noise = [&](std::size_t b, std::size_t k, double shift = -2.0) {
    const double own = projection[b][k] * projection[b][k];
    double energy = own;
    for (std::size_t j = 0; j < projection[b].size(); ++j) {
      if (j == k) continue;
      const double rest = std::max(0.0, std::abs(projection[b][j]) + shift * error[b]);
      energy += rest * rest;
    }
    return energy > 0.0 ? own / energy : 0.0;
  };
  // The primitive a reference box leads to for component k and sign (see the header): the
  // reference made simpler while no worse, then the most extreme of the boxes that do the same
  // as it: boxes of `pure` with the same field, or boxes of `wide` (pure within noise) whose
  // action is a multiple of the reference's.
  const auto primitive_from = [&](std::size_t best, std::size_t k, int sign,
                                  const std::vector<std::size_t>& pure,
                                  const std::vector<std::size_t>& wide) {
    // Simpler when no worse: a kept box that is the reference with one action component that
    // is not inert near the reference set to 0, at least 90% as strong, and whose other
    // projections are no larger beyond noise, becomes the reference. (The roving eye's shift with
    // a small turn added has a few percent more strength along the shift than the pure shift, and
    // about as much purity.)
    for (bool simpler = true; simpler;) {
      simpler = false;
      for (std::size_t b : pure) {
        const auto& center = amvf[b].center;
        const auto& reference = amvf[best].center;
        std::size_t zeroed = 0, differ = 0;
        for (std::size_t c = 0; c < center.size(); ++c) {
          if (center[c] == reference[c]) continue;
          ++differ;
          zeroed += std::abs(center[c]) < 1e-12 && !inert[best][c] ? 1 : 0;
        }
        if (differ != 1 || zeroed != 1) continue;
        const double noise = 2.0 * math::hypot(error[best], error[b]);
        bool cleaner = sign * projection[b][k] >= 0.9 * sign * projection[best][k];
        for (std::size_t j = 0; j < significant; ++j) {
          if (j == k) continue;
          cleaner = cleaner && std::abs(projection[b][j]) <= std::abs(projection[best][j]) + noise;
        }
        if (cleaner) {
          best = b;
          simpler = true;
          break;
        }
      }
    }
    std::size_t chosen = best;
    const auto& reference = amvf[best].center;
    for (std::size_t b : wide) {
      const bool in_pure = std::find(pure.begin(), pure.end(), b) != pure.end();
      const auto& center = amvf[b].center;
      const double noise = 2.0 * math::hypot(error[best], error[b]);
      // More of the reference's own action: the centre is a multiple of it (the tank's travel at
      // full speed, which meets walls more and so turns a little more, may be less pure by
      // noise).
      bool scaled = dot(center, reference) > 0.0;
      for (std::size_t i = 0; i < center.size(); ++i) {
        for (std::size_t j = i + 1; j < center.size(); ++j) {
          scaled = scaled && std::abs(center[i] * reference[j] - center[j] * reference[i]) < 1e-9;
        }
      }
      // Not weaker along the component than the reference, beyond noise, unless a multiple: the
      // detectors' response falls once a step moves the pattern farther than they reach, so that
      // a faster turn of a dense laser (0.91 moves a 0.35-degree fan by 58 beams) projects less
      // than a slower one, as pure.
      const bool weaker = sign * (projection[best][k] - projection[b][k]) > noise;
      if (weaker && !scaled) continue;
      // Or the same field: equal mean projections on every significant component, within
      // noise. The boxes' own means, not the smoothed ones: a local linear fit is biased where
      // an action component starts to act (the critter's advance at 0), next to the boxes
      // that do the same.
      const double variance = amvf[best].standard_error * amvf[best].standard_error +
                              amvf[b].standard_error * amvf[b].standard_error;
      double squares = 0.0;
      for (std::size_t j = 0; j < significant; ++j) {
        squares += (raw[best][j] - raw[b][j]) * (raw[best][j] - raw[b][j]);
      }
      bool same = squares <= chi_square_99(significant) * variance;
      // And every action component in which they differ is inert near one of them, or near
      // the box one step from b towards the reference (a corner box's own fit is poor).
      for (std::size_t c = 0; c < center.size(); ++c) {
        if (center[c] == reference[c] || inert[best][c] || inert[b][c]) continue;
        std::vector<double> back = center;
        back[c] += (reference[c] > center[c] ? 1.0 : -1.0) * boxes.width(c);
        const auto found = index_of.find(boxes.box_of(back));
        same = same && found != index_of.end() && inert[found->second][c];
      }
      if ((scaled || (same && in_pure)) &&
          action_extent(center) > action_extent(amvf[chosen].center)) {
        chosen = b;
      }
    }
    return chosen;
  };
  for (std::size_t k = 0; k < significant; ++k) {
    double strongest = 0.0;
    for (std::size_t b : used) strongest = std::max(strongest, std::abs(projection[b][k]));
    for (int sign : {1, -1}) {
      std::vector<std::size_t> candidates;
      for (std::size_t b : used) {
        const double strength = sign * projection[b][k];
        if (strength > 0.0 && static_cast<double>(amvf[b].count) >= enough &&
            share_of(b, k) >= options.min_share && strength >= options.min_strength * strongest &&
            strength >= options.significance * error[b]) {
          candidates.push_back(b);
        }
      }
      if (candidates.empty()) continue;
      // The purest boxes (share within 0.05 of the purest), and those that are so within noise
      // (wide); of the purest, the strongest and every one within two standard errors or 5% of
      // it (near); of these, the purest is a reference, and so is every one as pure within
      // noise. Each reference leads to a primitive; the most extreme action of those is taken
      // (then the strongest, then the first).
      double purest = 0.0;
      for (std::size_t b : candidates) purest = std::max(purest, share_of(b, k));
      std::vector<std::size_t> pure, wide;
      for (std::size_t b : candidates) {
        if (share_of(b, k) >= purest - 0.05) pure.push_back(b);
        if (share_within_noise(b, k) >= purest - 0.05) wide.push_back(b);
      }
      std::size_t strong = pure.front();
      for (std::size_t b : pure) {
        if (sign * projection[b][k] > sign * projection[strong][k]) strong = b;
      }
      std::vector<std::size_t> near;
      for (std::size_t b : pure) {
        const double gap = sign * (projection[strong][k] - projection[b][k]);
        const double close = std::max(2.0 * math::hypot(error[strong], error[b]),
                                      0.05 * sign * projection[strong][k]);
        if (gap <= close) near.push_back(b);
      }
      std::size_t best = strong;
      for (std::size_t b : near) {
        if (share_of(b, k) > share_of(best, k)) best = b;
      }
      std::size_t chosen = primitive_from(best, k, sign, pure, wide);
      for (std::size_t b : near) {
        if (b == best || share_within_noise(b, k) < share_within_noise(best, k, 2.0)) continue;
        const std::size_t from_b = primitive_from(b, k, sign, pure, wide);
        const double more = action_extent(amvf[from_b].center) - action_extent(amvf[chosen].center);
        if (more > 1e-9 ||
            (more > -1e-9 && sign * projection[from_b][k] > sign * projection[chosen][k])) {
          chosen = from_b;
        }
      }
      const BoxField& box = amvf[chosen];
      Primitive p;
      p.component = k;
      p.box = box.box;
      p.action = box.center;
      p.sign = sign;
      p.strength = sign * projection[chosen][k];
      p.share = share_of(chosen, k);
      const double norm = std::sqrt(dot(box.field, box.field));
      p.cosine = norm > 0.0 ? sign * raw[chosen][k] / norm : 0.0;
      out.push_back(std::move(p));
    }
  }
  return out;
}

std::size_t degrees_of_freedom(const std::vector<Primitive>& primitives) {
  std::set<std::size_t> components;
  for (const Primitive& p : primitives) components.insert(p.component);
  return components.size();
}

void explain_boxes(const PrincipalFields& principal, const std::vector<double>& flips,
                   std::size_t dof, BoxTable& table) {
  const std::size_t explaining = std::max<std::size_t>(dof, 1);
  const auto kept = static_cast<std::size_t>(principal.coefficients.cols());
  for (std::size_t r = 0; r < table.used.size(); ++r) {
    BoxField& b = table.amvf[table.used[r]];
    const auto row = static_cast<Eigen::Index>(r);
    double energy = principal.table.row(row).squaredNorm();
    double explained = 0.0;
    for (std::size_t k = 0; k < kept; ++k) {
      const double coefficient = principal.coefficients(row, static_cast<Eigen::Index>(k));
      b.coefficients.push_back(flips[k] * coefficient);
      if (k < explaining) explained += coefficient * coefficient;
    }
    b.explained = energy > 0.0 ? explained / energy : 1.0;
  }
}

}  // namespace detail

ActionSpace action_space(const AmvfAccumulator& accumulator, const ActionSpaceOptions& options) {
  using namespace detail;
  fix_eigen_blocking();
  const ActionBoxes& boxes = accumulator.boxes();
  BoxTable table = box_table(accumulator, options.min_count);
  PrincipalFields principal = principal_fields(table, options.weighting, options.max_components);
  ActionSpace out;
  out.boxes_per_component = boxes.per_component();
  out.box_ranges = boxes.ranges();
  out.mean_field = principal.mean;
  out.noise_singular_value = noise_singular_value(table, principal);
  out.significant = significant_components(principal.singular, out.noise_singular_value, options);
  out.rotated = rotate_to_action_axes(table, out.significant, options.degenerate_ratio, principal);
  SignedComponents signed_fields = signed_components(principal);
  out.components = std::move(signed_fields.components);
  const BoxProjections projections =
      box_projections(table, out.components, out.significant, boxes, options.smooth);
  out.primitives = choose_primitives(table, projections, boxes, out.significant, options);
  out.dof = degrees_of_freedom(out.primitives);
  explain_boxes(principal, signed_fields.flips, out.dof, table);
  out.amvf = std::move(table.amvf);
  return out;
}

}  // namespace critter
