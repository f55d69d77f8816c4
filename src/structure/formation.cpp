#include "critter/formation.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <queue>
#include <thread>

#include "critter/error.hpp"
#include "structure/top_eigen.hpp"
#include "util/rng.hpp"
#include "util/threads.hpp"

namespace critter {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

using Matrix = Eigen::MatrixXd;
using Layout = Eigen::Matrix<double, Eigen::Dynamic, 2>;

// Classical MDS: the two leading eigenvectors of the double-centred squared distances, each
// scaled by the root of its eigenvalue. Signs are fixed so that each column's largest entry (in
// magnitude, first on ties) is positive, which makes the result deterministic.
Layout classical_mds(const Matrix& g) {
  const Eigen::Index m = g.rows();
  // B = -1/2 J S J with J = I - 11'/m, in O(m^2): S's entries less their row and column means,
  // plus the grand mean (S is symmetric, so row and column means agree).
  const Matrix squared = g.array().square().matrix();
  const Eigen::VectorXd mean = squared.rowwise().mean();
  const double grand = mean.mean();
  Matrix b(m, m);
  for (Eigen::Index j = 0; j < m; ++j) {
    for (Eigen::Index i = 0; i < m; ++i) {
      b(i, j) = -0.5 * (squared(i, j) - mean(i) - mean(j) + grand);
    }
  }
  const detail::TopEigenpairs eigen = detail::top_eigenpairs(b, 2);
  Layout x(m, 2);
  for (int axis = 0; axis < 2; ++axis) {
    const double value = std::max(0.0, eigen.values(axis));
    Eigen::VectorXd v = eigen.vectors.col(axis);
    Eigen::Index at = 0;
    v.cwiseAbs().maxCoeff(&at);
    if (v(at) < 0) v = -v;
    x.col(axis) = v * std::sqrt(value);
  }
  return x;
}

// Weighted stress sum w (g - |x_i - x_j|)^2 over i < j.
double raw_stress(const Layout& x, const Matrix& g, const Matrix& w) {
  double stress = 0.0;
  for (Eigen::Index j = 0; j < x.rows(); ++j) {
    for (Eigen::Index i = 0; i < j; ++i) {
      const double dx = x(i, 0) - x(j, 0), dy = x(i, 1) - x(j, 1);
      const double r = g(i, j) - std::sqrt(dx * dx + dy * dy);
      stress += w(i, j) * r * r;
    }
  }
  return stress;
}

// One pass over the pairs of a layout: its weighted stress, and B(X) X of the majorization, where
// B(X) has b_ij = -w_ij g_ij / |x_i - x_j| (0 for coincident points) off the diagonal and rows
// that sum to 0. B is never formed: (B X)_i = sum_j b_ij (x_j - x_i).
double stress_and_bx(const Layout& x, const Matrix& g, const Matrix& w, Layout& bx) {
  const Eigen::Index m = x.rows();
  bx.setZero(m, 2);
  double stress = 0.0;
  for (Eigen::Index j = 0; j < m; ++j) {
    const double xj = x(j, 0), yj = x(j, 1);
    double bxj = 0.0, byj = 0.0;
    for (Eigen::Index i = 0; i < j; ++i) {
      const double dx = x(i, 0) - xj, dy = x(i, 1) - yj;
      const double distance = std::sqrt(dx * dx + dy * dy);
      const double r = g(i, j) - distance;
      stress += w(i, j) * r * r;
      const double coefficient = distance > 0.0 ? -w(i, j) * g(i, j) / distance : 0.0;
      // Row j gains b_ji (x_i - x_j), row i gains b_ij (x_j - x_i).
      bxj += coefficient * dx;
      byj += coefficient * dy;
      bx(i, 0) -= coefficient * dx;
      bx(i, 1) -= coefficient * dy;
    }
    bx(j, 0) += bxj;
    bx(j, 1) += byj;
  }
  return stress;
}

// Stress majorization (SMACOF with weights): X <- V+ B(X) X until the stress stops falling.
Layout smacof(Layout x, const Matrix& g, const Matrix& w, std::size_t iterations, double tolerance,
              std::size_t& iterations_run) {
  const Eigen::Index m = x.rows();
  Matrix v = -w;
  v.diagonal() = w.rowwise().sum() - w.diagonal();
  // V is singular (its rows sum to 0); V + 11'/m is not, and gives V+ B X because 1'B = 0.
  const Eigen::LLT<Matrix> solver(v + Matrix::Constant(m, m, 1.0 / static_cast<double>(m)));
  Layout bx(m, 2);
  double stress = stress_and_bx(x, g, w, bx);
  iterations_run = 0;
  for (std::size_t iteration = 0; iteration < iterations; ++iteration) {
    x = solver.solve(bx);
    ++iterations_run;
    const double next = stress_and_bx(x, g, w, bx);
    const bool settled = stress - next <= tolerance * stress;
    stress = next;
    if (settled) break;
  }
  return x;
}

// Centres a layout and scales it so that its largest pairwise distance is 1.
std::vector<Point> normalized(const Layout& x) {
  const Eigen::RowVector2d centre = x.colwise().mean();
  double largest = 0.0;
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    for (Eigen::Index j = i + 1; j < x.rows(); ++j) {
      largest = std::max(largest, (x.row(i) - x.row(j)).norm());
    }
  }
  const double scale = largest > 0.0 ? 1.0 / largest : 1.0;
  std::vector<Point> out(static_cast<std::size_t>(x.rows()));
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    out[static_cast<std::size_t>(i)] = {(x(i, 0) - centre(0)) * scale,
                                        (x(i, 1) - centre(1)) * scale};
  }
  return out;
}

}  // namespace

std::vector<double> geodesic_distances(const std::vector<double>& distances, std::size_t m,
                                       std::size_t neighbours) {
  // The symmetric k-nearest-neighbour graph, ties broken by index.
  std::vector<std::vector<std::pair<std::size_t, double>>> edges(m);
  std::vector<std::size_t> order(m);
  for (std::size_t i = 0; i < m; ++i) {
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
      return distances[i * m + a] < distances[i * m + b];
    });
    std::size_t taken = 0;
    for (std::size_t j : order) {
      if (taken == neighbours) break;
      if (j == i) continue;
      edges[i].emplace_back(j, distances[i * m + j]);
      edges[j].emplace_back(i, distances[i * m + j]);
      ++taken;
    }
  }
  // Dijkstra from every sensor.
  std::vector<double> out(m * m, kInfinity);
  using Entry = std::pair<double, std::size_t>;
  for (std::size_t source = 0; source < m; ++source) {
    double* row = out.data() + source * m;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
    row[source] = 0.0;
    queue.emplace(0.0, source);
    while (!queue.empty()) {
      const auto [distance, node] = queue.top();
      queue.pop();
      if (distance > row[node]) continue;
      for (const auto& [next, length] : edges[node]) {
        if (distance + length < row[next]) {
          row[next] = distance + length;
          queue.emplace(row[next], next);
        }
      }
    }
  }
  return out;
}

namespace {

// The formation of m sensors with distances `local` (largest 1) over the k-nearest-neighbour
// graph; stress is infinite when that graph is not connected.
Formation layout(const std::vector<double>& local, std::size_t m, std::size_t k,
                 const FormationOptions& options) {
  Formation out;
  out.neighbours = k;
  const std::vector<double> geodesic = geodesic_distances(local, m, k);
  if (!std::all_of(geodesic.begin(), geodesic.end(), [](double v) { return std::isfinite(v); })) {
    out.stress = kInfinity;
    return out;
  }
  Matrix g(m, m), w(m, m);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      const double value = geodesic[i * m + j];
      const auto r = static_cast<Eigen::Index>(i), c = static_cast<Eigen::Index>(j);
      g(r, c) = value;
      w(r, c) = i != j && value > 0.0 ? std::pow(value, -options.weight_power) : 0.0;
    }
  }
  // Pairs of identical sensors (distance 0) get the largest weight of the matrix, so that the
  // layout keeps them together without an infinite weight.
  const double heaviest = w.maxCoeff();
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      if (i != j && geodesic[i * m + j] == 0.0) {
        w(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = heaviest;
      }
    }
  }
  Layout x(m, 2);
  if (options.init == FormationInit::random) {
    Rng rng(options.seed, 3);
    for (Eigen::Index i = 0; i < x.rows(); ++i) x.row(i) << rng.uniform(), rng.uniform();
  } else {
    x = classical_mds(g);
  }
  out.initial = normalized(x);
  x = smacof(x, g, w, options.iterations, options.tolerance, out.iterations);
  double total = 0.0;
  for (Eigen::Index i = 0; i < g.rows(); ++i) {
    for (Eigen::Index j = i + 1; j < g.rows(); ++j) total += w(i, j) * g(i, j) * g(i, j);
  }
  out.stress = total > 0.0 ? raw_stress(x, g, w) / total : 0.0;
  out.positions = normalized(x);
  return out;
}

}  // namespace

Formation formation(const std::vector<double>& d1, std::size_t n,
                    const std::vector<std::size_t>& group, const FormationOptions& options,
                    std::size_t threads) {
  Formation out;
  out.sensors = group;
  const std::size_t m = group.size();
  for (std::size_t s : group) {
    if (s >= n) throw InputError(fmt::format("formation: sensor {} is not below {}", s, n));
  }
  if (m == 0) return out;
  if (m == 1) {
    out.initial = out.positions = {Point{0.0, 0.0}};
    return out;
  }
  // The group's distances, scaled to a largest distance of 1.
  std::vector<double> local(m * m);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < m; ++j)
      local[i * m + j] = i == j ? 0.0 : d1[group[i] * n + group[j]];
  }
  double largest = 0.0;
  for (double v : local) largest = std::max(largest, v);
  if (!(largest > 0.0)) {
    for (std::size_t i = 0; i < m; ++i) {
      const double angle = 2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(m);
      out.positions.push_back({0.5 * std::cos(angle), 0.5 * std::sin(angle)});
    }
    out.initial = out.positions;
    return out;
  }
  for (double& v : local) v /= largest;

  // One layout per candidate neighbourhood size; the one whose geodesic distances a plane
  // layout fits best (least normalized stress) wins, the smaller size on ties.
  std::vector<std::size_t> candidates;
  if (options.neighbours > 0) {
    candidates.push_back(std::min(options.neighbours, m - 1));
  } else {
    for (std::size_t k : {2u, 3u, 4u, 6u, 8u, 12u}) {
      if (k <= m - 1) candidates.push_back(k);
    }
    if (candidates.empty()) candidates.push_back(m - 1);
  }
  // The candidates are independent: they run on up to `threads` threads, and the choice among
  // them is made in candidate order afterwards, so the result is the same for any count.
  std::vector<Formation> trials(candidates.size());
  if (threads == 0) threads = std::thread::hardware_concurrency();
  threads = std::clamp<std::size_t>(threads, 1, candidates.size());
  std::atomic<std::size_t> next{0};
  detail::run_on_threads(threads, [&](std::size_t) {
    for (std::size_t c; (c = next.fetch_add(1)) < candidates.size();) {
      trials[c] = layout(local, m, candidates[c], options);
    }
  });
  bool found = false;
  for (Formation& trial : trials) {
    if (!std::isfinite(trial.stress)) continue;  // the graph was not connected
    if (!found || trial.stress < out.stress) {
      trial.sensors = out.sensors;
      out = std::move(trial);
      found = true;
    }
  }
  if (!found) {
    // No candidate graph was connected: use every pair.
    Formation trial = layout(local, m, m - 1, options);
    trial.sensors = out.sensors;
    out = std::move(trial);
  }
  return out;
}

}  // namespace critter
