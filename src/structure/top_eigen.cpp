#include "structure/top_eigen.hpp"

#include <algorithm>
#include <cmath>

#include "util/rng.hpp"

namespace critter::detail {
namespace {

constexpr Eigen::Index kFullUpTo = 64;
constexpr int kMaxIterations = 500;
constexpr double kTolerance = 1e-10;

TopEigenpairs full(const Eigen::MatrixXd& b, int k) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(b);
  const Eigen::Index m = b.rows();
  TopEigenpairs out;
  out.values.resize(k);
  out.vectors.resize(m, k);
  for (int c = 0; c < k; ++c) {
    out.values(c) = eigen.eigenvalues()(m - 1 - c);  // eigenvalues come in increasing order
    out.vectors.col(c) = eigen.eigenvectors().col(m - 1 - c);
  }
  return out;
}

// An orthonormal basis of the columns of z (thin Householder QR).
Eigen::MatrixXd orthonormal(const Eigen::MatrixXd& z) {
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(z);
  return qr.householderQ() * Eigen::MatrixXd::Identity(z.rows(), z.cols());
}

}  // namespace

TopEigenpairs top_eigenpairs(const Eigen::MatrixXd& b, int k) {
  const Eigen::Index m = b.rows();
  const Eigen::Index p = 2 * k + 8;
  if (m <= std::max(kFullUpTo, 2 * p)) return full(b, k);
  Eigen::MatrixXd q(m, p);
  Rng rng(1, 7);
  for (Eigen::Index c = 0; c < p; ++c) {
    for (Eigen::Index r = 0; r < m; ++r) q(r, c) = rng.uniform(-1.0, 1.0);
  }
  q = orthonormal(q);
  for (int iteration = 1; iteration <= kMaxIterations; ++iteration) {
    const Eigen::MatrixXd z = b * q;
    // Rayleigh-Ritz in the subspace: t = q' b q, symmetric up to rounding.
    Eigen::MatrixXd t = q.transpose() * z;
    t = 0.5 * (t + t.transpose()).eval();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> small(t);
    const Eigen::VectorXd& theta = small.eigenvalues();  // increasing
    const Eigen::MatrixXd ritz = q * small.eigenvectors();
    const Eigen::MatrixXd image = z * small.eigenvectors();  // b * ritz
    const double scale = theta.cwiseAbs().maxCoeff();
    bool settled = scale > 0.0;
    for (int c = 0; c < k && settled; ++c) {
      const Eigen::Index at = p - 1 - c;
      settled = (image.col(at) - theta(at) * ritz.col(at)).norm() <= kTolerance * scale;
    }
    if (settled) {
      TopEigenpairs out;
      out.values.resize(k);
      out.vectors.resize(m, k);
      for (int c = 0; c < k; ++c) {
        out.values(c) = theta(p - 1 - c);
        out.vectors.col(c) = ritz.col(p - 1 - c).normalized();
      }
      out.iterations = iteration;
      return out;
    }
    q = orthonormal(z);
  }
  return full(b, k);
}

}  // namespace critter::detail
