#include "report/scoring.hpp"

#include <Eigen/Dense>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "util/eigen_blocking.hpp"
#include "util/rank_correlation.hpp"

namespace critter {
namespace {

double distance(const Point& a, const Point& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1]);
}

// The indices of the `count` points nearest to point i, ties broken by index. Each distance is
// taken once and only the nearest are ordered: a 48 x 48 eye's report sorted all 2 303 others of
// every receptor, with two distances a comparison, for 4 s.
std::vector<std::size_t> nearest(const std::vector<Point>& points, std::size_t i,
                                 std::size_t count) {
  std::vector<std::pair<double, std::size_t>> order;
  order.reserve(points.size());
  for (std::size_t j = 0; j < points.size(); ++j) {
    if (j != i) order.emplace_back(distance(points[i], points[j]), j);
  }
  const auto kept = static_cast<std::ptrdiff_t>(std::min(count, order.size()));
  std::partial_sort(order.begin(), order.begin() + kept, order.end());
  std::vector<std::size_t> out;
  for (auto it = order.begin(); it != order.begin() + kept; ++it) out.push_back(it->second);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

double neighbour_score(const std::vector<Point>& learned, const std::vector<Point>& truth,
                       std::size_t count, const std::vector<bool>& only) {
  std::size_t good = 0, judged = 0;
  for (std::size_t i = 0; i < learned.size(); ++i) {
    if (!only.empty() && !only[i]) continue;
    ++judged;
    good += nearest(learned, i, count) == nearest(truth, i, count) ? 1 : 0;
  }
  return judged > 0 ? static_cast<double>(good) / static_cast<double>(judged) : 0.0;
}

double spearman(const std::vector<double>& a, const std::vector<double>& b) {
  return detail::rank_correlation(a, b);
}

std::vector<double> pairwise_distances(const std::vector<Point>& points) {
  std::vector<double> out;
  const std::size_t n = points.size();
  out.reserve(n > 1 ? n * (n - 1) / 2 : 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j)
      out.push_back(distance(points[i], points[j]));
  }
  return out;
}

double procrustes_disparity(const std::vector<Point>& learned, const std::vector<Point>& truth) {
  detail::fix_eigen_blocking();
  const auto m = static_cast<Eigen::Index>(learned.size());
  Eigen::MatrixX2d a(m, 2), b(m, 2);
  for (Eigen::Index i = 0; i < m; ++i) {
    a.row(i) << learned[static_cast<std::size_t>(i)][0], learned[static_cast<std::size_t>(i)][1];
    b.row(i) << truth[static_cast<std::size_t>(i)][0], truth[static_cast<std::size_t>(i)][1];
  }
  a.rowwise() -= a.colwise().mean();
  b.rowwise() -= b.colwise().mean();
  if (a.norm() == 0.0 || b.norm() == 0.0) return 1.0;
  a /= a.norm();
  b /= b.norm();
  // The best orthogonal map's residual is 1 - (sum of singular values of b'a)^2. For a 2 x 2
  // matrix [p q; r s] that sum is the larger of |(p + s, r - q)| and |(p - s, q + r)|.
  const Eigen::Matrix2d c = b.transpose() * a;
  const double trace = std::max(std::hypot(c(0, 0) + c(1, 1), c(1, 0) - c(0, 1)),
                                std::hypot(c(0, 0) - c(1, 1), c(0, 1) + c(1, 0)));
  return std::max(0.0, 1.0 - trace * trace);
}

double rotation_cosine(const MotionDetectors& detectors, const Formation& formation,
                       const std::vector<double>& field) {
  const auto& p = formation.positions;
  double cx = 0, cy = 0;
  for (const Point& q : p) cx += q[0], cy += q[1];
  cx /= static_cast<double>(p.size());
  cy /= static_cast<double>(p.size());
  std::vector<double> flow;
  for (const Point& q : p) flow.insert(flow.end(), {-(q[1] - cy), q[0] - cx});
  const std::vector<double> ideal = detectors.response(flow);
  const double norms =
      std::sqrt(std::inner_product(ideal.begin(), ideal.end(), ideal.begin(), 0.0) *
                std::inner_product(field.begin(), field.end(), field.begin(), 0.0));
  return norms > 0
             ? std::abs(std::inner_product(ideal.begin(), ideal.end(), field.begin(), 0.0)) / norms
             : 0.0;
}

double translation_cosine(const MotionDetectors& detectors, const std::vector<double>& field) {
  detail::fix_eigen_blocking();
  // The responses to translations along x and along y span the ideal translation fields; the
  // best cosine is the norm of the field's projection on that plane over the field's norm.
  const std::size_t n = detectors.size();
  std::vector<double> along_x, along_y;
  for (std::size_t i = 0; i < n; ++i) {
    along_x.insert(along_x.end(), {1.0, 0.0});
    along_y.insert(along_y.end(), {0.0, 1.0});
  }
  const std::vector<double> rx = detectors.response(along_x), ry = detectors.response(along_y);
  Eigen::MatrixX2d basis(static_cast<Eigen::Index>(2 * n), 2);
  for (std::size_t k = 0; k < 2 * n; ++k) {
    basis(static_cast<Eigen::Index>(k), 0) = rx[k];
    basis(static_cast<Eigen::Index>(k), 1) = ry[k];
  }
  const Eigen::Map<const Eigen::VectorXd> f(field.data(), static_cast<Eigen::Index>(field.size()));
  const Eigen::HouseholderQR<Eigen::MatrixX2d> qr(basis);
  const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(basis.rows(), 2);
  const double norm = f.norm();
  return norm > 0 ? (q.transpose() * f).norm() / norm : 0.0;
}

}  // namespace critter
