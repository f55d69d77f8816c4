#include "critter/action_space.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <complex>
#include <map>
#include <numeric>

#include "critter/error.hpp"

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

// The rotation R (m x m) that makes the components' action loadings sparsest. The loadings
// come from fitting every box's coefficients linearly in its centre (with an intercept),
// L = m x na; quartimax over planar (Jacobi) rotations maximizes the sum of L^4. For one pair
// of rows (x, y) the rotated rows are the real and imaginary parts of z e^{-i t}, z = x + iy,
// and x'^4 + y'^4 = |z|^4 (3 + cos 4(arg z - t)) / 4, so the best angle is arg(sum z^4) / 4.
Eigen::MatrixXd sparsest_loadings(const std::vector<std::vector<double>>& centers,
                                  const Eigen::MatrixXd& coefficients) {
  const auto rows = static_cast<Eigen::Index>(centers.size());
  const auto na = static_cast<Eigen::Index>(centers.front().size());
  const Eigen::Index m = coefficients.cols();
  Eigen::MatrixXd x(rows, na + 1);
  for (Eigen::Index r = 0; r < rows; ++r) {
    x(r, 0) = 1.0;
    for (Eigen::Index j = 0; j < na; ++j) {
      x(r, j + 1) = centers[static_cast<std::size_t>(r)][static_cast<std::size_t>(j)];
    }
  }
  const Eigen::MatrixXd fit = x.colPivHouseholderQr().solve(coefficients);
  Eigen::MatrixXd loadings = fit.bottomRows(na).transpose();  // m x na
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
        const double c = std::cos(t), s = std::sin(t);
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

}  // namespace

ActionSpace action_space(const AmvfAccumulator& accumulator, const ActionSpaceOptions& options) {
  ActionSpace out;
  out.boxes_per_component = accumulator.boxes().per_component();
  out.box_ranges = accumulator.boxes().ranges();
  const std::size_t width = 2 * accumulator.units();

  // The amvf of every box.
  std::vector<std::size_t> used;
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
    b.used = sums.count >= options.min_count;
    if (b.used) used.push_back(out.amvf.size());
    out.amvf.push_back(std::move(b));
  }
  if (used.size() < 2) {
    throw InputError(
        fmt::format("only {} action boxes have min_count = {} steps; the action space "
                    "needs 2 or more (a longer history, or fewer boxes)",
                    used.size(), options.min_count));
  }

  // The mean-removed table and its SVD.
  const auto rows = static_cast<Eigen::Index>(used.size());
  const auto cols = static_cast<Eigen::Index>(width);
  Eigen::MatrixXd a(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) {
    const auto& f = out.amvf[used[static_cast<std::size_t>(r)]].field;
    for (Eigen::Index c = 0; c < cols; ++c) a(r, c) = f[static_cast<std::size_t>(c)];
  }
  // Row weights: 1, or each box's count over the mean count (its precision), so that boxes
  // the robot seldom used, whose means are noisy, count for less.
  Eigen::VectorXd weight = Eigen::VectorXd::Ones(rows);
  if (options.weighting == BoxWeighting::count) {
    double mean_count = 0.0;
    for (std::size_t b : used) mean_count += static_cast<double>(out.amvf[b].count);
    mean_count /= static_cast<double>(used.size());
    for (Eigen::Index r = 0; r < rows; ++r) {
      weight(r) =
          static_cast<double>(out.amvf[used[static_cast<std::size_t>(r)]].count) / mean_count;
    }
  }
  const Eigen::RowVectorXd mean = (weight.transpose() * a) / weight.sum();
  out.mean_field.assign(mean.data(), mean.data() + width);
  a.rowwise() -= mean;
  const Eigen::MatrixXd weighted = weight.cwiseSqrt().asDiagonal() * a;
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(weighted, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& w = svd.singularValues();
  const double total = w.squaredNorm();
  const auto kept =
      std::min<Eigen::Index>(static_cast<Eigen::Index>(options.max_components), w.size());
  // The principal fields (columns of V) and every used box's coefficients on them (U W).
  Eigen::MatrixXd fields = svd.matrixV().leftCols(kept);
  // Every used box's coefficients on them, (f - mean) . v: weighted, the table's energy along
  // each field; and unweighted, the box's own.
  Eigen::MatrixXd along = svd.matrixU().leftCols(kept) * w.head(kept).asDiagonal();
  Eigen::MatrixXd coefficients = a * fields;
  std::vector<double> singular(w.data(), w.data() + kept);

  // The significant components.
  double mean_variance = 0.0;
  for (std::size_t r = 0; r < used.size(); ++r) {
    const double e = out.amvf[used[r]].standard_error;
    mean_variance += e * e * weight(static_cast<Eigen::Index>(r));
  }
  mean_variance /= static_cast<double>(used.size());
  out.noise_singular_value = std::sqrt(mean_variance) * (std::sqrt(static_cast<double>(rows)) +
                                                         std::sqrt(static_cast<double>(cols)));
  // Significant: above the noise, and at least min_relative_singular_value of the largest
  // singular value (weaker components stand for the curvature of the amvf in the action, such
  // as a fast turn's field being more than twice a slow one's, not for motions of their own).
  std::size_t significant = 0;
  while (significant < singular.size() &&
         singular[significant] >= options.noise_factor * out.noise_singular_value &&
         singular[significant] >= options.min_relative_singular_value * singular[0]) {
    ++significant;
  }
  out.significant = significant;

  // Runs of significant components with nearly equal singular values span a subspace in which
  // the SVD's axes are arbitrary; each run is turned to the axes driven by fewest action
  // components.
  std::vector<std::vector<double>> centers;
  for (std::size_t b : used) centers.push_back(out.amvf[b].center);
  for (std::size_t first = 0; first < significant;) {
    std::size_t last = first + 1;
    while (last < significant && singular[last] >= options.degenerate_ratio * singular[last - 1]) {
      ++last;
    }
    if (last - first >= 2) {
      const auto count = static_cast<Eigen::Index>(last - first);
      const auto from = static_cast<Eigen::Index>(first);
      Eigen::MatrixXd turn = sparsest_loadings(centers, coefficients.middleCols(from, count));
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
      out.rotated.push_back({first, last});
    }
    first = last;
  }

  std::vector<double> flips;  // +-1: the sign given to each component's field
  for (Eigen::Index k = 0; k < kept; ++k) {
    PrincipalComponent pc;
    pc.singular_value = singular[static_cast<std::size_t>(k)];
    pc.variance_fraction = total > 0.0 ? pc.singular_value * pc.singular_value / total : 0.0;
    Eigen::VectorXd v = fields.col(k);
    // A fixed sign: the entry largest in magnitude is positive.
    Eigen::Index at = 0;
    v.cwiseAbs().maxCoeff(&at);
    flips.push_back(v(at) < 0 ? -1.0 : 1.0);
    v *= flips.back();
    pc.field.assign(v.data(), v.data() + width);
    out.components.push_back(std::move(pc));
  }

  // Every used box's projections on the significant components, raw and smoothed over its
  // neighbouring boxes, with the standard error of each.
  std::vector<std::vector<double>> raw(out.amvf.size());
  for (std::size_t b : used) {
    for (std::size_t k = 0; k < significant; ++k) {
      raw[b].push_back(dot(out.amvf[b].field, out.components[k].field));
    }
  }
  std::vector<std::vector<double>> projection = raw;
  std::vector<double> error(out.amvf.size(), 0.0);
  for (std::size_t b : used) error[b] = out.amvf[b].standard_error;
  // Without smoothing every action component counts as inert: boxes are compared by their
  // projections alone.
  std::vector<std::vector<bool>> inert(out.amvf.size(),
                                       std::vector<bool>(accumulator.boxes().action_count(), true));
  if (options.smooth && significant > 0) {
    smooth_over_neighbours(out.amvf, used, accumulator.boxes(), projection, error, inert);
  }
  const auto share_of = [&](std::size_t b, std::size_t k) {
    double energy = 0.0;
    for (double v : projection[b]) energy += v * v;
    return energy > 0.0 ? projection[b][k] * projection[b][k] / energy : 0.0;
  };

  // Primitives for each significant component and sign, from boxes used often enough.
  std::vector<std::size_t> counts;
  for (std::size_t b : used) counts.push_back(out.amvf[b].count);
  std::nth_element(counts.begin(), counts.begin() + static_cast<long>(counts.size() / 2),
                   counts.end());
  const double enough =
      options.min_primitive_fraction * static_cast<double>(counts[counts.size() / 2]);
  std::map<std::size_t, std::size_t> index_of;  // box id -> index into amvf, used boxes
  for (std::size_t b : used) index_of[out.amvf[b].box] = b;
  std::vector<bool> has_primitive(out.components.size(), false);
  // The share box b could have within noise: its projections on the other significant
  // components shrunk towards 0 by two standard errors.
  const auto share_within_noise = [&](std::size_t b, std::size_t k) {
    const double own = projection[b][k] * projection[b][k];
    double energy = own;
    for (std::size_t j = 0; j < projection[b].size(); ++j) {
      if (j == k) continue;
      const double rest = std::max(0.0, std::abs(projection[b][j]) - 2.0 * error[b]);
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
        const auto& center = out.amvf[b].center;
        const auto& reference = out.amvf[best].center;
        std::size_t zeroed = 0, differ = 0;
        for (std::size_t c = 0; c < center.size(); ++c) {
          if (center[c] == reference[c]) continue;
          ++differ;
          zeroed += std::abs(center[c]) < 1e-12 && !inert[best][c] ? 1 : 0;
        }
        if (differ != 1 || zeroed != 1) continue;
        const double noise = 2.0 * std::hypot(error[best], error[b]);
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
    const auto& reference = out.amvf[best].center;
    for (std::size_t b : wide) {
      const bool in_pure = std::find(pure.begin(), pure.end(), b) != pure.end();
      const auto& center = out.amvf[b].center;
      const double noise = 2.0 * std::hypot(error[best], error[b]);
      // Not weaker along the component than the reference, beyond noise.
      if (sign * (projection[best][k] - projection[b][k]) > noise) continue;
      // More of the reference's own action: the centre is a multiple of it (the tank's travel at
      // full speed, which meets walls more and so turns a little more, may be less pure by
      // noise).
      bool scaled = dot(center, reference) > 0.0;
      for (std::size_t i = 0; i < center.size(); ++i) {
        for (std::size_t j = i + 1; j < center.size(); ++j) {
          scaled = scaled && std::abs(center[i] * reference[j] - center[j] * reference[i]) < 1e-9;
        }
      }
      // Or the same field: equal mean projections on every significant component, within
      // noise. The boxes' own means, not the smoothed ones: a local linear fit is biased where
      // an action component starts to act (the critter's advance at 0), next to the boxes
      // that do the same.
      const double variance = out.amvf[best].standard_error * out.amvf[best].standard_error +
                              out.amvf[b].standard_error * out.amvf[b].standard_error;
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
        back[c] += (reference[c] > center[c] ? 1.0 : -1.0) * accumulator.boxes().width(c);
        const auto found = index_of.find(accumulator.boxes().box_of(back));
        same = same && found != index_of.end() && inert[found->second][c];
      }
      if ((scaled || (same && in_pure)) &&
          action_extent(center) > action_extent(out.amvf[chosen].center)) {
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
        if (strength > 0.0 && static_cast<double>(out.amvf[b].count) >= enough &&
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
        const double close = std::max(2.0 * std::hypot(error[strong], error[b]),
                                      0.05 * sign * projection[strong][k]);
        if (gap <= close) near.push_back(b);
      }
      std::size_t best = strong;
      for (std::size_t b : near) {
        if (share_of(b, k) > share_of(best, k)) best = b;
      }
      std::size_t chosen = primitive_from(best, k, sign, pure, wide);
      for (std::size_t b : near) {
        if (b == best || share_within_noise(b, k) < share_of(best, k)) continue;
        const std::size_t from_b = primitive_from(b, k, sign, pure, wide);
        const double more =
            action_extent(out.amvf[from_b].center) - action_extent(out.amvf[chosen].center);
        if (more > 1e-9 ||
            (more > -1e-9 && sign * projection[from_b][k] > sign * projection[chosen][k])) {
          chosen = from_b;
        }
      }
      const BoxField& box = out.amvf[chosen];
      Primitive p;
      p.component = k;
      p.box = box.box;
      p.action = box.center;
      p.sign = sign;
      p.strength = sign * projection[chosen][k];
      p.share = share_of(chosen, k);
      const double norm = std::sqrt(dot(box.field, box.field));
      p.cosine = norm > 0.0 ? sign * raw[chosen][k] / norm : 0.0;
      out.primitives.push_back(std::move(p));
      has_primitive[k] = true;
    }
  }
  out.dof = static_cast<std::size_t>(std::count(has_primitive.begin(), has_primitive.end(), true));

  // Every used box as a combination of the principal fields (§4.7, last paragraph).
  const std::size_t explaining = std::max<std::size_t>(out.dof, 1);
  for (std::size_t r = 0; r < used.size(); ++r) {
    BoxField& b = out.amvf[used[r]];
    const auto row = static_cast<Eigen::Index>(r);
    double energy = a.row(row).squaredNorm();
    double explained = 0.0;
    for (std::size_t k = 0; k < out.components.size(); ++k) {
      const double coefficient = coefficients(row, static_cast<Eigen::Index>(k));
      b.coefficients.push_back(flips[k] * coefficient);
      if (k < explaining) explained += coefficient * coefficient;
    }
    b.explained = energy > 0.0 ? explained / energy : 1.0;
  }
  return out;
}

}  // namespace critter
