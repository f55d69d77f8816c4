// The few-eigenpair solver of classical MDS (src/top_eigen.hpp) against Eigen's full
// decomposition.
#include "structure/top_eigen.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "critter/formation.hpp"
#include "testing/synthetic.hpp"
#include "util/rng.hpp"

namespace critter::detail {
namespace {

// -1/2 J S J of the squared geodesic distances over the 4-nearest-neighbour graph of points.
Eigen::MatrixXd mds_matrix(const std::vector<Point>& points) {
  const std::size_t m = points.size();
  std::vector<double> d(m * m);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < m; ++j) {
      d[i * m + j] = std::hypot(points[i][0] - points[j][0], points[i][1] - points[j][1]);
    }
  }
  const std::vector<double> g = geodesic_distances(d, m, 4);
  const auto n = static_cast<Eigen::Index>(m);
  Eigen::MatrixXd s(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) s(i, j) = std::pow(g[i * m + j], 2);
  }
  const Eigen::MatrixXd centring = Eigen::MatrixXd::Identity(n, n) -
                                   Eigen::MatrixXd::Constant(n, n, 1.0 / static_cast<double>(n));
  return -0.5 * centring * s * centring;
}

// The top-k pairs agree with the full decomposition: values to 1e-9 of the largest, and the
// subspace of the vectors (which a repeated eigenvalue leaves free within it).
void expect_like_full(const Eigen::MatrixXd& b, int k) {
  const TopEigenpairs top = top_eigenpairs(b, k);
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> full(b);
  const Eigen::Index m = b.rows();
  const double largest = full.eigenvalues().cwiseAbs().maxCoeff();
  ASSERT_EQ(top.values.size(), k);
  for (int c = 0; c < k; ++c) {
    EXPECT_NEAR(top.values(c), full.eigenvalues()(m - 1 - c), 1e-9 * largest) << "pair " << c;
    EXPECT_NEAR(top.vectors.col(c).norm(), 1.0, 1e-12);
    // b v = t v.
    EXPECT_LT((b * top.vectors.col(c) - top.values(c) * top.vectors.col(c)).norm(), 1e-8 * largest);
  }
  // The projection onto the full decomposition's top-k vectors keeps each vector whole.
  const Eigen::MatrixXd basis = full.eigenvectors().rightCols(k);
  for (int c = 0; c < k; ++c) {
    EXPECT_NEAR((basis.transpose() * top.vectors.col(c)).norm(), 1.0, 1e-6) << "pair " << c;
  }
}

TEST(TopEigenpairs, AGridsRepeatedLeadingPair) {
  // A 20 x 20 grid: its two leading eigenvalues are within 2e-4 of each other (the neighbour
  // graph's ties, broken by index, are all that tells the axes apart).
  const Eigen::MatrixXd b = mds_matrix(grid_positions(20, 20));
  const TopEigenpairs top = top_eigenpairs(b, 2);
  EXPECT_GT(top.iterations, 0);   // the subspace iteration, not the full decomposition
  EXPECT_LT(top.iterations, 50);  // 8 here
  EXPECT_NEAR(top.values(0), top.values(1), 1e-3 * top.values(0));
  expect_like_full(b, 2);
}

TEST(TopEigenpairs, ARingAndAScatteredDisc) {
  expect_like_full(mds_matrix(ring_positions(300)), 2);
  std::vector<Point> disc;
  Rng rng(5);
  while (disc.size() < 250) {
    const double x = rng.uniform(-1, 1), y = rng.uniform(-1, 1);
    if (x * x + y * y <= 1) disc.push_back({x, y});
  }
  expect_like_full(mds_matrix(disc), 2);
}

TEST(TopEigenpairs, NegativeEigenvaluesLargerThanTheWantedOnesAreSkipped) {
  // Eigenvalues 5, 4, then -9 and -8 (larger in magnitude), then small ones: the largest
  // algebraic pair is wanted.
  const Eigen::Index m = 200;
  Eigen::VectorXd values = Eigen::VectorXd::LinSpaced(m, -0.5, 0.5);
  values(0) = 5.0;
  values(1) = 4.0;
  values(2) = -9.0;
  values(3) = -8.0;
  Rng rng(2);
  Eigen::MatrixXd z(m, m);
  for (Eigen::Index i = 0; i < m; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) z(i, j) = rng.uniform(-1, 1);
  }
  const Eigen::MatrixXd basis = Eigen::HouseholderQR<Eigen::MatrixXd>(z).householderQ();
  const Eigen::MatrixXd b = basis * values.asDiagonal() * basis.transpose();
  const TopEigenpairs top = top_eigenpairs(b, 2);
  EXPECT_NEAR(top.values(0), 5.0, 1e-9);
  EXPECT_NEAR(top.values(1), 4.0, 1e-9);
  expect_like_full(b, 2);
}

TEST(TopEigenpairs, SmallMatricesUseTheFullDecomposition) {
  const Eigen::MatrixXd b = mds_matrix(ring_positions(16));
  EXPECT_EQ(top_eigenpairs(b, 2).iterations, 0);
  expect_like_full(b, 2);
}

TEST(TopEigenpairs, TheSameBitsEveryTime) {
  const Eigen::MatrixXd b = mds_matrix(grid_positions(12, 12));
  const TopEigenpairs a = top_eigenpairs(b, 2), c = top_eigenpairs(b, 2);
  EXPECT_EQ(a.values, c.values);
  EXPECT_EQ(a.vectors, c.vectors);
}

}  // namespace
}  // namespace critter::detail
