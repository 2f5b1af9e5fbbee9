// Principal component analysis of weighted points (docs/method.md#cluster-model, thesis
// section 5.4.1): the weighted mean and the eigenvectors of the weighted covariance, kept up to a
// variance fraction or a fixed count. Split as faiss PCAMatrix: FitPca() trains once,
// PcaProjection::Project() applies. Fit costs O(n d^2 + d^3) for n points of dimension d; Project
// costs O(d r).
#ifndef GALLOP_CORE_SIMILARITY_PCA_H_
#define GALLOP_CORE_SIMILARITY_PCA_H_

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace gallop {

struct PcaOptions {
  // Fraction of the total variance the kept components must explain, in (0, 1]. Default 0.95:
  // the smallest r whose leading eigenvalues sum to at least this fraction. Used when
  // `components` is 0.
  double variance = 0.95;
  // Fixed number of components r >= 0; 0 = choose r by `variance`. Values above the dimension d
  // are clamped to d. Default 0.
  int components = 0;

  bool operator==(const PcaOptions&) const = default;
};

// A fitted projection y = basis^T (x - mean). Plain value: copyable, immutable once fitted.
struct PcaProjection {
  // Weighted mean of the training points (d entries).
  Eigen::VectorXd mean;
  // d x r, orthonormal columns ordered by decreasing variance. Each column's entry of largest
  // magnitude (lowest index on ties) is positive, so the basis does not depend on the sign the
  // eigen-solver happens to return.
  Eigen::MatrixXd basis;
  // All d eigenvalues of the weighted covariance (variance along each principal axis), in
  // decreasing order, negative round-off clamped to 0.
  Eigen::VectorXd eigenvalues;

  int dimension() const { return static_cast<int>(mean.size()); }
  int components() const { return static_cast<int>(basis.cols()); }
  // Fraction of the total variance the r kept components explain; 1 when the total is 0.
  double explained_variance() const;

  // Projects one point of dimension() entries to components() coordinates. The summation order
  // is fixed (plain loops, no vectorised reduction), so equal inputs give bit-equal outputs
  // wherever the vector lives; the cluster model relies on that to label training graphs and new
  // graphs identically.
  Eigen::VectorXd Project(const Eigen::VectorXd& x) const;
};

// Fits a PCA to `points` (n x d, one point per row) with optional per-point `weights` (n entries,
// >= 0, not all 0; empty = all 1; a weight w counts as w copies of the point). The covariance is
// normalised by the total weight (population covariance). When the total variance is 0 and
// options.components is 0, one (zero-variance) component is kept so that projections have at
// least one coordinate.
// Errors: INVALID_ARGUMENT for n == 0, d == 0, a weight count other than n, a negative or
// non-finite weight, an all-zero weight vector, a non-finite coordinate, or options outside the
// documented ranges.
absl::StatusOr<PcaProjection> FitPca(const Eigen::MatrixXd& points,
                                     absl::Span<const double> weights = {},
                                     const PcaOptions& options = {});

}  // namespace gallop

#endif  // GALLOP_CORE_SIMILARITY_PCA_H_
