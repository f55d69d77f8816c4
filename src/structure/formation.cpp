#include "critter/formation.hpp"
#include "util/math.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <numeric>
#include <optional>
#include <thread>
#include <tuple>
#include <vector>

#include "critter/error.hpp"
#include "structure/top_eigen.hpp"
#include "util/eigen_blocking.hpp"
#include "util/rank_correlation.hpp"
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
  // The squares are centred in place: a big group's layouts keep no more m x m matrices than
  // they must.
  Matrix b = g.array().square().matrix();
  const Eigen::VectorXd mean = b.rowwise().mean();
  const double grand = mean.mean();
  for (Eigen::Index j = 0; j < m; ++j) {
    for (Eigen::Index i = 0; i < m; ++i) b(i, j) = -0.5 * (b(i, j) - mean(i) - mean(j) + grand);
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

// The pair terms of one column, kept from one pass to the next (m values each).
struct PairScratch {
  std::vector<double> dxs, dys, terms, coefficients;
};

// The terms of the pairs (i, j), i < j, of one column j: each pair's weighted stress term, its
// coefficient b_ij = -w_ij g_ij / |x_i - x_j| (0 for coincident points) and its offsets. No sum
// runs across pairs and no pointer aliases another, so the loop runs on vector lanes (its
// select needs -fno-trapping-math, set in CMakeLists.txt).
void pair_terms(std::size_t j, const double* __restrict px, const double* __restrict py,
                const double* __restrict gj, const double* __restrict wj, double* __restrict dxs,
                double* __restrict dys, double* __restrict terms, double* __restrict coefficients) {
  const double xj = px[j], yj = py[j];
  for (std::size_t i = 0; i < j; ++i) {
    const double dx = px[i] - xj, dy = py[i] - yj;
    const double distance = std::sqrt(dx * dx + dy * dy);
    const double r = gj[i] - distance;
    terms[i] = wj[i] * r * r;
    // Divided always and the quotient dropped for coincident points, so that no branch keeps
    // the loop off vector lanes.
    const double coefficient = -wj[i] * gj[i] / distance;
    coefficients[i] = distance > 0.0 ? coefficient : 0.0;
    dxs[i] = dx;
    dys[i] = dy;
  }
}

// One pass over the pairs of a layout: its weighted stress, and B(X) X of the majorization, where
// B(X) has b_ij = -w_ij g_ij / |x_i - x_j| (0 for coincident points) off the diagonal and rows
// that sum to 0. B is never formed: (B X)_i = sum_j b_ij (x_j - x_i).
double stress_and_bx(const Layout& x, const Matrix& g, const Matrix& w, Layout& bx,
                     PairScratch& scratch) {
  const auto m = static_cast<std::size_t>(x.rows());
  bx.setZero(x.rows(), 2);
  double stress = 0.0;
  // Per column j, the pairs i < j in two loops: the first computes each pair's terms, the second
  // sums them in the order of i, so the result has the bits of a single loop.
  for (auto* v : {&scratch.dxs, &scratch.dys, &scratch.terms, &scratch.coefficients}) {
    v->resize(m);
  }
  const double* dxs = scratch.dxs.data();
  const double* dys = scratch.dys.data();
  const double* terms = scratch.terms.data();
  const double* coefficients = scratch.coefficients.data();
  double* bxi = bx.col(0).data();
  double* byi = bx.col(1).data();
  for (std::size_t j = 0; j < m; ++j) {
    const auto column = static_cast<Eigen::Index>(j);
    pair_terms(j, x.col(0).data(), x.col(1).data(), g.col(column).data(), w.col(column).data(),
               scratch.dxs.data(), scratch.dys.data(), scratch.terms.data(),
               scratch.coefficients.data());
    double bxj = 0.0, byj = 0.0;
    for (std::size_t i = 0; i < j; ++i) {
      stress += terms[i];
      // Row j gains b_ji (x_i - x_j), row i gains b_ij (x_j - x_i).
      bxj += coefficients[i] * dxs[i];
      byj += coefficients[i] * dys[i];
      bxi[i] -= coefficients[i] * dxs[i];
      byi[i] -= coefficients[i] * dys[i];
    }
    bxi[j] += bxj;
    byi[j] += byj;
  }
  return stress;
}

// Stress majorization (SMACOF with weights): X <- V+ B(X) X until the stress stops falling.
Layout smacof(Layout x, const Matrix& g, const Matrix& w, std::size_t iterations, double tolerance,
              std::size_t& iterations_run) {
  const Eigen::Index m = x.rows();
  Matrix v = -w;
  v.diagonal() = w.rowwise().sum() - w.diagonal();
  // V is singular (its rows sum to 0); V + 11'/m is not, and gives V+ B X because 1'B = 0. Its
  // factor takes V's own storage.
  v.array() += 1.0 / static_cast<double>(m);
  const Eigen::LLT<Eigen::Ref<Matrix>> solver(v);
  Layout bx(m, 2);
  PairScratch scratch;
  double stress = stress_and_bx(x, g, w, bx, scratch);
  iterations_run = 0;
  for (std::size_t iteration = 0; iteration < iterations; ++iteration) {
    x = solver.solve(bx);
    ++iterations_run;
    const double next = stress_and_bx(x, g, w, bx, scratch);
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

namespace {

// The edges of the symmetric k-nearest-neighbour graph whose neighbours are chosen by `choose`
// (ties broken by index) and whose edges have the lengths of `lengths` (both m x m): for every
// sensor, its neighbours with the length of each edge, in a fixed order.
using Graph = std::vector<std::vector<std::pair<std::size_t, double>>>;
Graph neighbour_graph(const std::vector<double>& choose, const std::vector<double>& lengths,
                      std::size_t m, std::size_t neighbours) {
  Graph edges(m);
  std::vector<std::size_t> order(m);
  // Only the nearest neighbours + 1 (i itself may be among them) need their order: by distance,
  // then by index, as a stable sort by distance gives.
  const std::size_t wanted = std::min(m, neighbours + 1);
  for (std::size_t i = 0; i < m; ++i) {
    order.resize(m);
    std::iota(order.begin(), order.end(), std::size_t{0});
    const double* row = choose.data() + i * m;
    std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(wanted),
                      order.end(), [row](std::size_t a, std::size_t b) {
                        return row[a] < row[b] || (!(row[b] < row[a]) && a < b);
                      });
    order.resize(wanted);
    std::size_t taken = 0;
    for (std::size_t j : order) {
      if (taken == neighbours) break;
      if (j == i) continue;
      edges[i].emplace_back(j, lengths[i * m + j]);
      edges[j].emplace_back(i, lengths[i * m + j]);
      ++taken;
    }
  }
  return edges;
}

// Whether two graphs join the same pairs.
bool same_pairs(const Graph& a, const Graph& b) {
  for (std::size_t i = 0; i < a.size(); ++i) {
    std::vector<std::size_t> x, y;
    for (const auto& e : a[i]) x.push_back(e.first);
    for (const auto& e : b[i]) y.push_back(e.first);
    std::sort(x.begin(), x.end());
    std::sort(y.begin(), y.end());
    x.erase(std::unique(x.begin(), x.end()), x.end());
    y.erase(std::unique(y.begin(), y.end()), y.end());
    if (x != y) return false;
  }
  return true;
}

// A graph's edges in flat arrays, each pair once: sensor i's edges are first[i] to first[i + 1]
// of target and length. A pair that both sensors chose is listed twice in a Graph: kept once,
// with the lesser length (the relaxation takes the least of both anyway).
struct FlatGraph {
  std::vector<std::uint32_t> first, target;
  std::vector<double> length;
};

FlatGraph flat(const Graph& edges) {
  const std::size_t m = edges.size();
  FlatGraph out;
  out.first.assign(m + 1, 0);
  std::vector<std::pair<std::size_t, double>> sorted;
  for (std::size_t i = 0; i < m; ++i) {
    sorted = edges[i];
    std::sort(sorted.begin(), sorted.end());
    for (std::size_t e = 0; e < sorted.size(); ++e) {
      if (e > 0 && sorted[e].first == sorted[e - 1].first) continue;  // its least came first
      out.target.push_back(static_cast<std::uint32_t>(sorted[e].first));
      out.length.push_back(sorted[e].second);
    }
    out.first[i + 1] = static_cast<std::uint32_t>(out.target.size());
  }
  return out;
}

// Dijkstra from one source over a flat graph: row (m values, all infinite on entry) receives the
// shortest path lengths from source, infinite to sensors it does not reach. Each length is the
// least of d(u) + length(u, v) over v's neighbours u, which no order of visiting changes, so any
// Dijkstra gives the same bits; this one keeps its queue as an indexed 4-ary heap, each sensor in
// it at most once (1.4 to 1.9 times faster than a binary heap of (distance, sensor) entries on a
// 48 x 48 grid's graphs of 4 to 12 neighbours). heap and place are scratch space: place holds m
// entries of kOut on entry and on return.
constexpr std::uint32_t kOut = std::numeric_limits<std::uint32_t>::max();
void paths_from(const FlatGraph& graph, std::size_t source, double* row,
                std::vector<std::uint32_t>& heap, std::vector<std::uint32_t>& place) {
  const auto up = [&](std::size_t at) {
    const std::uint32_t node = heap[at];
    while (at > 0) {
      const std::size_t parent = (at - 1) / 4;
      if (!(row[node] < row[heap[parent]])) break;
      heap[at] = heap[parent];
      place[heap[at]] = static_cast<std::uint32_t>(at);
      at = parent;
    }
    heap[at] = node;
    place[node] = static_cast<std::uint32_t>(at);
  };
  row[source] = 0.0;
  heap.assign(1, static_cast<std::uint32_t>(source));
  place[source] = 0;
  while (!heap.empty()) {
    const std::uint32_t node = heap.front();
    place[node] = kOut;
    const std::uint32_t last = heap.back();
    heap.pop_back();
    if (!heap.empty()) {
      // The last entry sifts down from the root.
      std::size_t at = 0;
      for (;;) {
        const std::size_t child = 4 * at + 1;
        if (child >= heap.size()) break;
        std::size_t least = child;
        const std::size_t end = std::min(child + 4, heap.size());
        for (std::size_t c = child + 1; c < end; ++c) {
          if (row[heap[c]] < row[heap[least]]) least = c;
        }
        if (!(row[heap[least]] < row[last])) break;
        heap[at] = heap[least];
        place[heap[at]] = static_cast<std::uint32_t>(at);
        at = least;
      }
      heap[at] = last;
      place[last] = static_cast<std::uint32_t>(at);
    }
    const double distance = row[node];
    for (std::uint32_t e = graph.first[node]; e < graph.first[node + 1]; ++e) {
      const std::uint32_t next = graph.target[e];
      const double through = distance + graph.length[e];
      // A settled sensor is never nearer through a later one (lengths are not negative), so a
      // sensor that is not queued here is one not reached before.
      if (!(through < row[next])) continue;
      row[next] = through;
      if (place[next] == kOut) {
        place[next] = static_cast<std::uint32_t>(heap.size());
        heap.push_back(next);
      }
      up(place[next]);
    }
  }
}

// Shortest path lengths over a graph (Dijkstra from every sensor, on `threads` threads, the
// same bits for any count); infinite between sensors it does not connect.
std::vector<double> shortest_paths(const Graph& edges, std::size_t threads = 1) {
  const std::size_t m = edges.size();
  const FlatGraph graph = flat(edges);
  std::vector<double> out(m * m, kInfinity);
  const std::size_t parts = detail::parts_for(threads, m);
  detail::run_on_threads(parts, [&](std::size_t part) {
    std::vector<std::uint32_t> heap, place(m, kOut);
    for (std::size_t source = part; source < m; source += parts) {
      paths_from(graph, source, out.data() + source * m, heap, place);
    }
  });
  return out;
}

// The two sensors nearest to i by dist(j), ties broken by index, as an ordered pair.
template <typename Distance>
std::pair<std::size_t, std::size_t> two_nearest(std::size_t i, std::size_t m, Distance dist) {
  std::size_t a = m, b = m;
  for (std::size_t j = 0; j < m; ++j) {
    if (j == i) continue;
    const double d = dist(j);
    if (a == m || d < dist(a)) {
      b = a;
      a = j;
    } else if (b == m || d < dist(b)) {
      b = j;
    }
  }
  return {std::min(a, b), std::max(a, b)};
}

}  // namespace

std::vector<double> geodesic_distances(const std::vector<double>& distances, std::size_t m,
                                       std::size_t neighbours) {
  return shortest_paths(neighbour_graph(distances, distances, m, neighbours));
}

std::vector<double> locally_scaled(const std::vector<double>& distances, std::size_t m) {
  if (m < 3) return distances;
  // Each sensor's scale: its distance to its second nearest; when that is 0 (three or more
  // identical sensors), its smallest positive distance; with none, 1.
  std::vector<double> scale(m, 1.0);
  std::vector<double> row;
  for (std::size_t i = 0; i < m; ++i) {
    row.clear();
    for (std::size_t j = 0; j < m; ++j) {
      if (j != i) row.push_back(distances[i * m + j]);
    }
    std::nth_element(row.begin(), row.begin() + 1, row.end());
    double sigma = row[1];
    if (!(sigma > 0.0)) {
      sigma = kInfinity;
      for (double v : row) {
        if (v > 0.0) sigma = std::min(sigma, v);
      }
      if (!std::isfinite(sigma)) sigma = 1.0;
    }
    scale[i] = sigma;
  }
  std::vector<double> out(m * m);
  double largest = 0.0;
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      out[i * m + j] = distances[i * m + j] / std::sqrt(scale[i] * scale[j]);
      largest = std::max(largest, out[i * m + j]);
    }
  }
  if (largest > 0.0) {
    for (double& v : out) v /= largest;
  }
  return out;
}

namespace {

// Each sensor's two nearest by a distance matrix (m x m), as two_nearest gives them.
using NearestPairs = std::vector<std::pair<std::size_t, std::size_t>>;
NearestPairs two_nearest_of(const std::vector<double>& distances, std::size_t m) {
  NearestPairs out(m);
  for (std::size_t i = 0; i < m; ++i) {
    out[i] = two_nearest(i, m, [&](std::size_t j) { return distances[i * m + j]; });
  }
  return out;
}

// kept_nearest against each sensor's two nearest measured.
std::size_t kept_nearest(const std::vector<Point>& positions, const NearestPairs& measured) {
  const std::size_t m = positions.size();
  if (m < 3) return m;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < m; ++i) {
    const Point& p = positions[i];
    const auto laid = two_nearest(i, m, [&](std::size_t j) {
      return math::hypot(p[0] - positions[j][0], p[1] - positions[j][1]);
    });
    kept += laid == measured[i] ? 1 : 0;
  }
  return kept;
}

}  // namespace

std::size_t kept_nearest(const std::vector<Point>& positions,
                         const std::vector<double>& distances) {
  const std::size_t m = positions.size();
  if (m < 3) return m;
  return kept_nearest(positions, two_nearest_of(distances, m));
}

namespace {

// The formation of m sensors over a neighbourhood graph (with k neighbours per sensor); stress
// is infinite when the graph is not connected.
Formation layout(const Graph& graph, std::size_t m, std::size_t k, const FormationOptions& options,
                 std::size_t threads = 1) {
  Formation out;
  out.neighbours = k;
  std::vector<double> geodesic = shortest_paths(graph, threads);
  if (!std::all_of(geodesic.begin(), geodesic.end(), [](double v) { return std::isfinite(v); })) {
    out.stress = kInfinity;
    return out;
  }
  Matrix g(m, m), w(m, m);
  // Each column on its own, so the columns are shared out among the threads.
  const std::size_t parts = detail::parts_for(threads, m);
  detail::run_on_threads(parts, [&](std::size_t part) {
    for (std::size_t j = part; j < m; j += parts) {
      const auto c = static_cast<Eigen::Index>(j);
      for (std::size_t i = 0; i < m; ++i) {
        const double value = geodesic[i * m + j];
        const auto r = static_cast<Eigen::Index>(i);
        g(r, c) = value;
        w(r, c) = i != j && value > 0.0 ? math::pow_positive(value, -options.weight_power) : 0.0;
      }
    }
  });
  geodesic = {};  // g holds them now; a big group's layouts keep no third m x m matrix
  // Pairs of identical sensors (distance 0) get the largest weight of the matrix, so that the
  // layout keeps them together without an infinite weight.
  const double heaviest = w.maxCoeff();
  for (Eigen::Index j = 0; j < g.cols(); ++j) {
    for (Eigen::Index i = 0; i < g.rows(); ++i) {
      if (i != j && g(i, j) == 0.0) w(i, j) = heaviest;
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

// Landmarks of a screened layout (see screened below).
constexpr std::size_t kLandmarks = 64;

// A quick layout of a candidate graph for choosing among candidates, in O(L m log m) for L
// landmarks instead of a layout's O(m^2 log m + m^3): geodesics from L landmarks only, chosen
// far apart (each the sensor farthest along the graph from those before, the first the sensor
// whose distances to all others sum largest, ties by index, so a permutation of the sensors
// permutes the choice), then landmark MDS (de Silva and Tenenbaum 2004: classical MDS of the
// landmarks, every sensor placed by its geodesics to them) and no refinement. Its stress is the
// normalized stress, at the best scale, over the pairs of a landmark and a sensor, weighted as
// the refinement weighs them. Infinite when the graph is not connected, as layout() says.
Formation screened(const Graph& graph, std::size_t m, std::size_t k,
                   const std::vector<double>& distances, const FormationOptions& options) {
  Formation out;
  out.neighbours = k;
  const FlatGraph edges = flat(graph);
  const std::size_t count = std::min(m, kLandmarks);
  std::vector<std::size_t> landmarks;
  std::vector<double> rows(count * m, kInfinity);  // geodesics from each landmark
  std::vector<double> nearest(m, kInfinity);       // to the nearest landmark so far
  std::vector<std::uint32_t> heap, place(m, kOut);
  std::size_t next = 0;
  double widest = -1.0;
  for (std::size_t i = 0; i < m; ++i) {
    double sum = 0.0;
    for (std::size_t j = 0; j < m; ++j) sum += distances[i * m + j];
    if (sum > widest) {
      widest = sum;
      next = i;
    }
  }
  for (std::size_t l = 0; l < count; ++l) {
    landmarks.push_back(next);
    double* row = rows.data() + l * m;
    paths_from(edges, next, row, heap, place);
    double farthest = -1.0;
    for (std::size_t a = 0; a < m; ++a) {
      if (!std::isfinite(row[a])) {
        out.stress = kInfinity;
        return out;
      }
      nearest[a] = std::min(nearest[a], row[a]);
      if (nearest[a] > farthest) {
        farthest = nearest[a];
        next = a;
      }
    }
  }
  const auto size = static_cast<Eigen::Index>(count);
  Matrix between(size, size);
  for (Eigen::Index p = 0; p < size; ++p) {
    for (Eigen::Index q = 0; q < size; ++q) {
      between(p, q) =
          rows[static_cast<std::size_t>(p) * m + landmarks[static_cast<std::size_t>(q)]];
    }
  }
  // Landmark MDS: with the landmarks' MDS axes x_k = v_k sqrt(lambda_k), a sensor with squared
  // geodesics delta to the landmarks sits at -1/2 (x_k / lambda_k) . (delta - mean delta).
  const Layout axes = classical_mds(between);
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(size);
  for (Eigen::Index p = 0; p < size; ++p) mean(p) = between.row(p).array().square().mean();
  Layout x = Layout::Zero(static_cast<Eigen::Index>(m), 2);
  for (int axis = 0; axis < 2; ++axis) {
    const double value = axes.col(axis).squaredNorm();
    if (!(value > 0.0)) continue;
    for (std::size_t a = 0; a < m; ++a) {
      double dot = 0.0;
      for (std::size_t l = 0; l < count; ++l) {
        const double g = rows[l * m + a];
        dot +=
            axes(static_cast<Eigen::Index>(l), axis) * (g * g - mean(static_cast<Eigen::Index>(l)));
      }
      x(static_cast<Eigen::Index>(a), axis) = -0.5 * dot / value;
    }
  }
  // Normalized stress at the best scale s: sum w (g - s r)^2 / sum w g^2 is least at
  // s = sum w g r / sum w r^2, where it is 1 - (sum w g r)^2 / (sum w g^2 sum w r^2).
  double wgr = 0.0, wgg = 0.0, wrr = 0.0;
  for (std::size_t l = 0; l < count; ++l) {
    const auto p = static_cast<Eigen::Index>(landmarks[l]);
    for (std::size_t a = 0; a < m; ++a) {
      const double g = rows[l * m + a];
      if (!(g > 0.0)) continue;
      const auto q = static_cast<Eigen::Index>(a);
      const double r = math::hypot(x(p, 0) - x(q, 0), x(p, 1) - x(q, 1));
      const double w = math::pow_positive(g, -options.weight_power);
      wgr += w * g * r;
      wgg += w * g * g;
      wrr += w * r * r;
    }
  }
  out.stress = wgg > 0.0 && wrr > 0.0 ? std::max(0.0, 1.0 - wgr * wgr / (wgg * wrr)) : 1.0;
  out.positions = normalized(x);
  out.initial = out.positions;
  return out;
}

}  // namespace

namespace {

// A candidate neighbourhood graph: k neighbours per sensor, chosen by "d1" or "scaled".
struct Candidate {
  Graph graph;
  std::size_t k;
  std::string chosen_by;
};

// The layout of every candidate, with its kept_nearest against `nearest` (the two nearest by
// `scaled`), made by `make`. The
// candidates are independent, and any choice among them is made in candidate order afterwards.
std::vector<Formation> lay_out(const std::vector<Candidate>& candidates, std::size_t m,
                               const std::vector<double>& scaled, const NearestPairs& nearest,
                               const FormationOptions& options,
                               const detail::CandidateLayouts& make, bool screen = false,
                               std::size_t threads = 1) {
  if (candidates.empty()) return {};
  return make(candidates.size(), [&](std::size_t c) {
    Formation trial = screen ? screened(candidates[c].graph, m, candidates[c].k, scaled, options)
                             : layout(candidates[c].graph, m, candidates[c].k, options, threads);
    trial.graph = candidates[c].chosen_by;
    if (std::isfinite(trial.stress)) trial.kept_nearest = kept_nearest(trial.positions, nearest);
    return trial;
  });
}

// The choice among the candidates' layouts, in candidate order; none when no graph was
// connected. With local_scale, layouts that keep every sensor's two nearest (by the scaled
// distances) come first: the sensors form a chain (a ring or an arc) that those layouts follow.
// Among them, graphs chosen by d1 come before those chosen by the scaled distances (which are
// there to close a ring across its gaps, and whose longer edges bend a ring when the sensors'
// scales differ, as on the tank), and graphs of fewer neighbours before those of more: on a
// chain each neighbour beyond two is a shortcut that bends it. Measured, 3 neighbours against
// 2: the tank's seed 1 at 20 000 steps, angular gaps of 3.6 to 41 degrees against 16 to 29
// and Spearman 0.931 against 0.981; the critter's ring at 3 500 steps (seeds 1-5), Spearman
// 0.947-0.952 against 0.981-0.988 and Procrustes 0.019-0.021 against 0.004-0.007. Then, as
// without local_scale, the layout whose geodesic distances a plane fits best (least
// normalized stress) wins, the earlier candidate on ties.
// Least stress alone cannot choose for a chain: a graph that breaks a gapped ring into a line
// embeds with no stress at all, and the tank's ring with 3 neighbours fits its geodesics better
// than with 2 but bends (Spearman 0.83 against 0.99). Keeping the two nearest cannot choose for
// a 2-D array, whose two nearest are a pair of several about equally near: on the 8 x 8 eye a
// chain through them keeps 58 of 64 receptors' two nearest, the grid of 8 neighbours 30.
std::optional<std::size_t> choose(const std::vector<Candidate>& candidates,
                                  const std::vector<Formation>& trials, std::size_t m,
                                  bool local_scale) {
  const auto rank = [&](std::size_t c) {
    const bool exact = local_scale && trials[c].kept_nearest == m;
    const bool scaled_graph = exact && candidates[c].chosen_by != "d1";
    const std::size_t shortcuts = exact ? candidates[c].k : 0;
    return std::tuple(!exact, scaled_graph, shortcuts, trials[c].stress);
  };
  std::optional<std::size_t> best;
  for (std::size_t c = 0; c < trials.size(); ++c) {
    if (!std::isfinite(trials[c].stress)) continue;  // the graph was not connected
    if (!best || rank(c) < rank(*best)) best = c;
  }
  return best;
}

// Step 5 (see the header): groups of at most this many sensors are tested for a ring, which is
// taken when d1 follows its closed tour at least this well.
constexpr std::size_t kRingAtMost = 64;
constexpr double kRingOrder = 0.8;
// The chosen layout stays when its distances follow those around the ring this well (Spearman):
// the whole rings of the critter (0.993-0.997, seeds 1-5 and 9 at 2 000 steps) and the tank
// (0.977-0.992 at 20 000) stay as they were; the dead-sonar rings laid out wrongly had
// 0.744-0.949.
constexpr double kRingKept = 0.97;
// And only a ring with a gap: an edge of its tour at least this many times as long as both edges
// beside it (2.08-2.24 beside a single dead sonar, 1.40-1.81 where gaps lie closer; whole rings
// whose d1 merely varies around them, 1.08-1.30: the tank and the critter, also with
// --sonar_range 25 and --max_turn_deg 10, on which the ring's own d1 lengths bent the layout).
constexpr double kRingGap = 1.35;

// A short closed tour through the m sensors by d (m x m): from nearest-neighbour tours begun at
// sensors 0, m/4, m/2 and 3m/4 (the nearest unvisited next, ties by index), each shortened by
// 2-opt (reversing a stretch whenever that shortens the tour, first such move first) until no
// move does, the shortest (the first on ties).
std::vector<std::size_t> short_tour(const std::vector<double>& d, std::size_t m) {
  std::vector<std::size_t> best;
  double best_length = kInfinity;
  const auto at = [&](std::size_t a, std::size_t b) { return d[a * m + b]; };
  for (std::size_t start = 0; start < m; start += std::max<std::size_t>(1, m / 4)) {
    std::vector<std::size_t> tour = {start};
    std::vector<bool> used(m, false);
    used[start] = true;
    while (tour.size() < m) {
      std::size_t next = m;
      for (std::size_t j = 0; j < m; ++j) {
        if (!used[j] && (next == m || at(tour.back(), j) < at(tour.back(), next))) next = j;
      }
      used[next] = true;
      tour.push_back(next);
    }
    // Each move shortens the tour by more than 1e-12 (d is at most 1), so this ends.
    for (bool shorter = true; shorter;) {
      shorter = false;
      for (std::size_t i = 0; i + 2 < m; ++i) {
        for (std::size_t k = i + 2; k < (i == 0 ? m - 1 : m); ++k) {
          const std::size_t a = tour[i], b = tour[i + 1], c = tour[k], e = tour[(k + 1) % m];
          if (at(a, c) + at(b, e) < at(a, b) + at(c, e) - 1e-12) {
            std::reverse(tour.begin() + static_cast<std::ptrdiff_t>(i + 1),
                         tour.begin() + static_cast<std::ptrdiff_t>(k + 1));
            shorter = true;
          }
        }
      }
    }
    double length = 0.0;
    for (std::size_t k = 0; k < m; ++k) length += at(tour[k], tour[(k + 1) % m]);
    if (length < best_length) {
      best_length = length;
      best = std::move(tour);
    }
  }
  return best;
}

// How well d follows a closed tour and the chain its longest edge opens it into: the Spearman
// rank correlation, over all pairs, of d with the distance along each (d's edge lengths; around
// the closed tour, the shorter way round). Pairs (tour[a], tour[b]) for a < b, in that order.
struct TourOrder {
  double closed = 0.0;
  double open = 0.0;
  std::vector<double> around;  // each pair's distance around the closed tour
};
TourOrder tour_order(const std::vector<double>& d, std::size_t m,
                     const std::vector<std::size_t>& tour) {
  // along[k]: the length of the tour from tour[0] to tour[k]; edge k joins tour[k] and tour[k + 1].
  std::vector<double> along(m + 1, 0.0);
  std::size_t longest = 0;
  for (std::size_t k = 0; k < m; ++k) {
    const double edge = d[tour[k] * m + tour[(k + 1) % m]];
    along[k + 1] = along[k] + edge;
    if (edge > d[tour[longest] * m + tour[(longest + 1) % m]]) longest = k;
  }
  const double whole = along[m];
  // The chain begins after the longest edge.
  const auto on_chain = [&](std::size_t k) {
    return k > longest ? along[k] - along[longest + 1] : along[k] + whole - along[longest + 1];
  };
  TourOrder out;
  std::vector<double> pairs, open;
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = a + 1; b < m; ++b) {
      const double way = along[b] - along[a];
      pairs.push_back(d[tour[a] * m + tour[b]]);
      out.around.push_back(std::min(way, whole - way));
      open.push_back(std::abs(on_chain(b) - on_chain(a)));
    }
  }
  out.closed = detail::rank_correlation(pairs, out.around);
  out.open = detail::rank_correlation(pairs, open);
  return out;
}

// Step 5: the group laid out as the ring of its tour, when d1 (`local`) orders it as a ring and
// the chosen layout does not already follow the ring (see the header).
std::optional<Formation> ring_layout(const std::vector<double>& local, std::size_t m,
                                     const Formation& chosen, const NearestPairs& nearest,
                                     const FormationOptions& options, std::size_t threads) {
  if (m < 5 || m > kRingAtMost) return std::nullopt;
  const std::vector<std::size_t> tour = short_tour(local, m);
  const TourOrder order = tour_order(local, m, tour);
  if (!(order.closed > order.open && order.closed >= kRingOrder)) return std::nullopt;
  // Edge e of the tour joins tour[e] and tour[e + 1] (round the ring).
  const auto edge = [&](std::size_t e) { return local[tour[e % m] * m + tour[(e + 1) % m]]; };
  // A gap: an edge of the tour much longer than both edges beside it.
  double gap = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    const double beside = std::max(edge(k + m - 1), edge(k + 1));
    if (beside > 0.0) gap = std::max(gap, edge(k) / beside);
  }
  if (gap < kRingGap) return std::nullopt;
  std::vector<double> laid;
  for (std::size_t a = 0; a < m; ++a) {
    for (std::size_t b = a + 1; b < m; ++b) {
      const Point& p = chosen.positions[tour[a]];
      const Point& q = chosen.positions[tour[b]];
      laid.push_back(math::hypot(p[0] - q[0], p[1] - q[1]));
    }
  }
  if (detail::rank_correlation(laid, order.around) >= kRingKept) return std::nullopt;
  Graph ring(m);
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t a = tour[k], b = tour[(k + 1) % m];
    ring[a].emplace_back(b, edge(k));
    ring[b].emplace_back(a, edge(k));
  }
  // Refined with every pair weighted alike: weighted towards near pairs, the refinement pulls
  // every edge to its own d1 and bends the ring where edges differ (the tank's front and back
  // sonars: on seed 1 at 20 000 steps one sonar of 16 lost a ring neighbour from its two
  // nearest).
  FormationOptions even = options;
  even.weight_power = 0.0;
  Formation out = layout(ring, m, 2, even, threads);
  out.graph = "tour";
  out.kept_nearest = kept_nearest(out.positions, nearest);
  return out;
}

}  // namespace

namespace detail {

CandidateLayouts layouts_on_threads(std::size_t threads) {
  if (threads == 0) threads = std::thread::hardware_concurrency();
  return [threads](std::size_t count, const std::function<Formation(std::size_t)>& one) {
    std::vector<Formation> trials(count);
    std::atomic<std::size_t> next{0};
    run_on_threads(std::clamp<std::size_t>(threads, 1, count), [&](std::size_t) {
      for (std::size_t c; (c = next.fetch_add(1)) < count;) trials[c] = one(c);
    });
    return trials;
  };
}

}  // namespace detail

Formation formation(const std::vector<double>& d1, std::size_t n,
                    const std::vector<std::size_t>& group, const FormationOptions& options,
                    std::size_t threads) {
  return detail::formation(d1, n, group, options, detail::layouts_on_threads(threads), threads);
}

Formation detail::formation(const std::vector<double>& d1, std::size_t n,
                            const std::vector<std::size_t>& group, const FormationOptions& options,
                            const CandidateLayouts& make, std::size_t threads) {
  fix_eigen_blocking();
  threads = detail::thread_count(threads);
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
      out.positions.push_back({0.5 * math::cos(angle), 0.5 * math::sin(angle)});
    }
    out.initial = out.positions;
    return out;
  }
  for (double& v : local) v /= largest;

  // The distances laid out: d1 itself, or d1 scaled locally (see the header).
  const std::vector<double> scaled = options.local_scale ? locally_scaled(local, m) : local;
  const NearestPairs nearest = two_nearest_of(scaled, m);

  // Candidate neighbourhood sizes.
  std::vector<std::size_t> sizes;
  if (options.neighbours > 0) {
    sizes.push_back(std::min(options.neighbours, m - 1));
  } else {
    for (std::size_t k : {2u, 3u, 4u, 6u, 8u, 12u}) {
      if (k <= m - 1) sizes.push_back(k);
    }
    if (sizes.empty()) sizes.push_back(m - 1);
  }
  // One candidate graph per size whose neighbours d1 chooses and, with local_scale, one whose
  // neighbours the scaled distances choose (left out where it joins the same pairs); both with
  // the edge lengths of the scaled distances.
  std::vector<Candidate> candidates;
  for (std::size_t k : sizes) {
    candidates.push_back({neighbour_graph(local, scaled, m, k), k, "d1"});
    if (options.local_scale) {
      Graph by_scaled = neighbour_graph(scaled, scaled, m, k);
      if (!same_pairs(by_scaled, candidates.back().graph)) {
        candidates.push_back({std::move(by_scaled), k, "scaled"});
      }
    }
  }
  // A large group's candidates are judged on quick layouts of landmarks, and only the one
  // chosen is laid out in full (see screen_above in the header).
  const bool screen = m > options.screen_above;
  std::vector<Formation> trials = lay_out(candidates, m, scaled, nearest, options, make, screen);
  const std::optional<std::size_t> best = choose(candidates, trials, m, options.local_scale);
  // Candidate c's graph with d1's own edge lengths (step 4 below).
  const auto with_d1_lengths = [&](std::size_t c) {
    const auto& chooser = candidates[c].chosen_by == "d1" ? local : scaled;
    return Candidate{neighbour_graph(chooser, local, m, candidates[c].k), candidates[c].k,
                     candidates[c].chosen_by};
  };
  // A screened group's chosen graph is laid out in full, and, beside it, with d1's lengths, which
  // step 4 lays out whatever the full layout keeps.
  std::optional<Formation> best_with_d1;
  if (best && screen) {
    std::vector<Candidate> both = {candidates[*best]};
    if (options.local_scale) both.push_back(with_d1_lengths(*best));
    std::vector<Formation> made = lay_out(both, m, scaled, nearest, options, make, false,
                                          std::max<std::size_t>(1, threads / both.size()));
    trials[*best] = std::move(made.front());
    if (made.size() > 1) best_with_d1 = std::move(made.back());
  }
  if (!best) {
    // No candidate graph was connected: use every pair.
    Formation trial = layout(neighbour_graph(local, scaled, m, m - 1), m, m - 1, options);
    trial.graph = "d1";
    trial.kept_nearest = kept_nearest(trial.positions, nearest);
    trial.sensors = out.sensors;
    return trial;
  }
  Formation chosen = std::move(trials[*best]);
  if (options.local_scale) {
    // The motion detectors divide by layout distances, and distances that follow d1 calibrate
    // them (d1 is how far apart two sensors' readings are). So the graphs are laid out again
    // with d1's own edge lengths, and the one with the least stress (graphs d1 chose first)
    // among those that keep about as many sensors' two nearest (at most 4% of the sensors
    // fewer, rounded down) replaces the chosen layout: the graphs of up to the chosen size when
    // the chosen layout keeps every sensor's two nearest (a chain, whose shorter edges carry d1
    // best), otherwise the chosen graph alone. Measured: on the critter's ring this gives the
    // formation of d1 itself, and PC2's cosine with the ideal translation field stays 0.94-0.98
    // (seeds 1-5, 15 000 steps) where the scaled lengths give 0.89-0.97 and the true positions
    // 0.89-0.96; on the Duke log the advance (0, 0.91) is a primitive with d1's lengths
    // (176 of 181 beams keep their two nearest since the robust scaling; 179 with minmax) and
    // is not with the scaled ones (181 of 181): PC2's singular value falls from 23.5 to 13.9
    // against a noise level of 8.4, and the advance's share of it from 0.99 to 0.68. With 2%
    // (3 beams) Duke lost it; 4% changes nothing else measured (the worlds, the other logs);
    // the tank's ring, 16 sonars, may lose none and keeps the scaled lengths on seed 1.
    const std::size_t slack = m / 25;
    std::vector<Candidate> again;
    std::vector<std::size_t> of;  // the candidate each of again is
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      const bool take =
          chosen.kept_nearest == m ? candidates[c].k <= candidates[*best].k : c == *best;
      if (!take || (c == *best && best_with_d1)) continue;
      again.push_back(with_d1_lengths(c));
      of.push_back(c);
    }
    std::vector<Formation> plain =
        lay_out(again, m, scaled, nearest, options, make, false, again.size() == 1 ? threads : 1);
    if (best_with_d1) {
      // In candidate order, as if laid out with the others.
      const auto at =
          static_cast<std::ptrdiff_t>(std::lower_bound(of.begin(), of.end(), *best) - of.begin());
      plain.insert(plain.begin() + at, std::move(*best_with_d1));
      again.insert(again.begin() + at,
                   Candidate{{}, candidates[*best].k, candidates[*best].chosen_by});
    }
    std::optional<std::size_t> pick;
    for (std::size_t c = 0; c < plain.size(); ++c) {
      if (!std::isfinite(plain[c].stress) || plain[c].kept_nearest + slack < chosen.kept_nearest) {
        continue;
      }
      const auto key = [&](std::size_t q) {
        return std::pair(again[q].chosen_by != "d1", plain[q].stress);
      };
      if (!pick || key(c) < key(*pick)) pick = c;
    }
    if (pick) chosen = std::move(plain[*pick]);
  }
  if (options.ring && options.local_scale) {
    if (auto ring = ring_layout(local, m, chosen, nearest, options, threads)) {
      chosen = std::move(*ring);
    }
  }
  chosen.sensors = out.sensors;
  return chosen;
}

}  // namespace critter
