#include "critter/action_space.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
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

}  // namespace

ActionSpace action_space(const AmvfAccumulator& accumulator, const ActionSpaceOptions& options) {
  ActionSpace out;
  out.boxes_per_component = accumulator.boxes().per_component();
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
  const Eigen::RowVectorXd mean = a.colwise().mean();
  out.mean_field.assign(mean.data(), mean.data() + width);
  a.rowwise() -= mean;
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& w = svd.singularValues();
  const double total = w.squaredNorm();
  const auto kept =
      std::min<Eigen::Index>(static_cast<Eigen::Index>(options.max_components), w.size());
  std::vector<double> flips;  // +-1: the sign given to each component's field
  for (Eigen::Index k = 0; k < kept; ++k) {
    PrincipalComponent pc;
    pc.singular_value = w(k);
    pc.variance_fraction = total > 0.0 ? w(k) * w(k) / total : 0.0;
    Eigen::VectorXd v = svd.matrixV().col(k);
    // A fixed sign: the entry largest in magnitude is positive.
    Eigen::Index at = 0;
    v.cwiseAbs().maxCoeff(&at);
    flips.push_back(v(at) < 0 ? -1.0 : 1.0);
    v *= flips.back();
    pc.field.assign(v.data(), v.data() + width);
    out.components.push_back(std::move(pc));
  }

  // The significant components, and every used box's projections on them.
  double mean_variance = 0.0;
  for (std::size_t b : used)
    mean_variance += out.amvf[b].standard_error * out.amvf[b].standard_error;
  mean_variance /= static_cast<double>(used.size());
  out.noise_singular_value = std::sqrt(mean_variance) * (std::sqrt(static_cast<double>(rows)) +
                                                         std::sqrt(static_cast<double>(cols)));
  // Significant: above the noise, and at least min_relative_singular_value of the largest
  // singular value (weaker components stand for the curvature of the amvf in the action, such
  // as a fast turn's field being more than twice a slow one's, not for motions of their own).
  std::size_t significant = 0;
  while (significant < out.components.size() &&
         out.components[significant].singular_value >=
             options.noise_factor * out.noise_singular_value &&
         out.components[significant].singular_value >=
             options.min_relative_singular_value * out.components[0].singular_value) {
    ++significant;
  }
  out.significant = significant;
  std::vector<std::vector<double>> projection(out.amvf.size());
  for (std::size_t b : used) {
    for (std::size_t k = 0; k < significant; ++k) {
      projection[b].push_back(dot(out.amvf[b].field, out.components[k].field));
    }
  }

  // Primitives for each significant component and sign.
  std::vector<bool> has_primitive(out.components.size(), false);
  for (std::size_t k = 0; k < significant; ++k) {
    double strongest = 0.0;
    for (std::size_t b : used) strongest = std::max(strongest, std::abs(projection[b][k]));
    for (int sign : {1, -1}) {
      std::vector<std::size_t> candidates;
      for (std::size_t b : used) {
        const auto& c = projection[b];
        const double strength = sign * c[k];
        double energy = 0.0;
        for (double v : c) energy += v * v;
        const double share = energy > 0.0 ? c[k] * c[k] / energy : 0.0;
        if (strength > 0.0 && share >= options.min_share &&
            strength >= options.min_strength * strongest &&
            strength >= options.significance * out.amvf[b].standard_error) {
          candidates.push_back(b);
        }
      }
      if (candidates.empty()) continue;
      // The purest boxes (share within 0.05 of the purest), then the strongest of those and
      // every one within two standard errors of it: they do the same. Of these the most
      // extreme action is taken (then the lowest box id).
      const auto share_of = [&](std::size_t b) {
        double energy = 0.0;
        for (double v : projection[b]) energy += v * v;
        return projection[b][k] * projection[b][k] / energy;
      };
      double purest = 0.0;
      for (std::size_t b : candidates) purest = std::max(purest, share_of(b));
      std::vector<std::size_t> pure;
      for (std::size_t b : candidates) {
        if (share_of(b) >= purest - 0.05) pure.push_back(b);
      }
      std::size_t best = pure.front();
      for (std::size_t b : pure) {
        if (sign * projection[b][k] > sign * projection[best][k]) best = b;
      }
      std::size_t chosen = best;
      for (std::size_t b : pure) {
        const double gap = sign * (projection[best][k] - projection[b][k]);
        const double noise =
            2.0 * std::hypot(out.amvf[best].standard_error, out.amvf[b].standard_error);
        if (gap <= noise &&
            action_extent(out.amvf[b].center) > action_extent(out.amvf[chosen].center)) {
          chosen = b;
        }
      }
      const BoxField& box = out.amvf[chosen];
      const auto& c = projection[chosen];
      double energy = 0.0;
      for (double v : c) energy += v * v;
      Primitive p;
      p.component = k;
      p.box = box.box;
      p.action = box.center;
      p.sign = sign;
      p.strength = sign * c[k];
      p.share = c[k] * c[k] / energy;
      const double norm = std::sqrt(dot(box.field, box.field));
      p.cosine = norm > 0.0 ? p.strength / norm : 0.0;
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
      const double coefficient =
          svd.matrixU()(row, static_cast<Eigen::Index>(k)) * w(static_cast<Eigen::Index>(k));
      b.coefficients.push_back(flips[k] * coefficient);
      if (k < explaining) explained += coefficient * coefficient;
    }
    b.explained = energy > 0.0 ? explained / energy : 1.0;
  }
  return out;
}

}  // namespace critter
