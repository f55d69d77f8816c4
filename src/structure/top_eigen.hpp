// The few largest eigenpairs of a symmetric matrix (internal): classical MDS needs two of them,
// and a full eigendecomposition of a 1 024 x 1 024 matrix costs far more than the rest of a
// formation candidate.
#pragma once

#include <Eigen/Dense>

namespace critter::detail {

struct TopEigenpairs {
  Eigen::VectorXd values;   // the k largest eigenvalues, in decreasing order
  Eigen::MatrixXd vectors;  // their unit eigenvectors, as columns
  int iterations = 0;       // subspace iterations run (0: the full decomposition was used)
};

// The k largest (algebraic) eigenpairs of the symmetric matrix b. Up to 64 rows, or when the
// subspace iteration does not settle, from a full decomposition; otherwise by subspace iteration
// on a block of 2k + 8 vectors from a fixed seeded start, with a Rayleigh-Ritz step each round,
// until every wanted Ritz pair has a residual |b v - t v| below 1e-10 of the largest Ritz value.
// Deterministic: the same b gives the same bits.
TopEigenpairs top_eigenpairs(const Eigen::MatrixXd& b, int k);

}  // namespace critter::detail
