// Weighted PCA by a symmetric eigen-decomposition of the d x d covariance (Abdi & Williams 2010,
// as the thesis cites). d is the prototype count (at most a few hundred), so the d^3 solve is
// cheap next to the graph edit distances that produced the points.
#include "core/similarity/pca.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace gallop {
namespace {

// Relative slack when comparing a cumulative variance with its target, so that data of exact rank
// r and variance = 1 yields r components despite round-off in the trailing eigenvalues.
constexpr double kVarianceSlack = 1e-12;

}  // namespace

double PcaProjection::explained_variance() const {
  const double total = eigenvalues.sum();
  if (!(total > 0)) return 1.0;
  return eigenvalues.head(components()).sum() / total;
}

Eigen::VectorXd PcaProjection::Project(const Eigen::VectorXd& x) const {
  assert(x.size() == mean.size());  // caller embeds against the same prototypes
  const int d = dimension();
  const int r = components();
  Eigen::VectorXd y(r);
  for (int j = 0; j < r; ++j) {
    const double* column = basis.col(j).data();
    double sum = 0;
    for (int i = 0; i < d; ++i) sum += column[i] * (x[i] - mean[i]);
    y[j] = sum;
  }
  return y;
}

absl::StatusOr<PcaProjection> FitPca(const Eigen::MatrixXd& points,
                                     absl::Span<const double> weights, const PcaOptions& options) {
  const Eigen::Index n = points.rows();
  const Eigen::Index d = points.cols();
  if (n == 0 || d == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("PCA needs at least one point of dimension >= 1, got ", n, " x ", d));
  }
  if (!weights.empty() && static_cast<Eigen::Index>(weights.size()) != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("PCA got ", weights.size(), " weights for ", n, " points"));
  }
  if (!(options.variance > 0 && options.variance <= 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("PCA variance fraction ", options.variance, " is outside (0, 1]"));
  }
  if (options.components < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("PCA component count ", options.components, " is negative"));
  }
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(weights.size()); ++i) {
    if (!std::isfinite(weights[i]) || weights[i] < 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("PCA weight of point ", i, " is ", weights[i], ", expected finite >= 0"));
    }
    w[i] = weights[i];
  }
  const double total_weight = w.sum();
  if (!(total_weight > 0)) return absl::InvalidArgumentError("PCA weights are all zero");
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < d; ++j) {
      if (!std::isfinite(points(i, j))) {
        return absl::InvalidArgumentError(
            absl::StrCat("PCA point ", i, " coordinate ", j, " is ", points(i, j)));
      }
    }
  }

  PcaProjection pca;
  pca.mean = (points.transpose() * w) / total_weight;
  const Eigen::MatrixXd centred = points.rowwise() - pca.mean.transpose();
  Eigen::MatrixXd covariance = centred.transpose() * (w.asDiagonal() * centred) / total_weight;
  // Exact symmetry, so the solver sees the same matrix however the product rounded.
  covariance = (0.5 * (covariance + covariance.transpose())).eval();

  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(covariance);
  if (solver.info() != Eigen::Success) {
    return absl::InternalError("PCA eigen-decomposition did not converge");
  }
  // The solver sorts ascending; principal components come largest first.
  pca.eigenvalues = solver.eigenvalues().reverse().cwiseMax(0.0);
  const Eigen::MatrixXd vectors = solver.eigenvectors().rowwise().reverse();

  const double total = pca.eigenvalues.sum();
  Eigen::Index r = 1;
  if (options.components > 0) {
    r = std::min<Eigen::Index>(options.components, d);
  } else if (total > 0) {
    const double target = options.variance * total - kVarianceSlack * total;
    double cumulative = 0;
    r = d;
    for (Eigen::Index i = 0; i < d; ++i) {
      cumulative += pca.eigenvalues[i];
      if (cumulative >= target) {
        r = i + 1;
        break;
      }
    }
  }

  pca.basis = vectors.leftCols(r);
  for (Eigen::Index j = 0; j < r; ++j) {
    Eigen::Index largest = 0;
    for (Eigen::Index i = 1; i < d; ++i) {
      if (std::abs(pca.basis(i, j)) > std::abs(pca.basis(largest, j))) largest = i;
    }
    if (pca.basis(largest, j) < 0) pca.basis.col(j) *= -1.0;
  }
  return pca;
}

}  // namespace gallop
