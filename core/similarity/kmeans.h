// Weighted K-means (Lloyd 1982) with k-means++ seeding (Arthur & Vassilvitskii 2007) and several
// restarts keeping the lowest inertia (docs/method.md#cluster-model). Deterministic: every restart
// draws from its own std::mt19937_64 derived from one seed, ties go to the lower index, and
// restarts run in parallel without changing the result. O(restarts * iterations * m * k * dim) for
// m distinct points.
#ifndef GALLOP_CORE_SIMILARITY_KMEANS_H_
#define GALLOP_CORE_SIMILARITY_KMEANS_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace gallop {

struct KMeansOptions {
  // Number of clusters K >= 1. Default 8 (thesis: 5-8). Clamped to the number of distinct
  // points, since more centres than distinct points cannot all be non-empty.
  int k = 8;
  // Independent k-means++ seedings >= 1; the run with the lowest inertia wins (ties: the lower
  // restart index). Default 10.
  int restarts = 10;
  // Lloyd update steps per restart >= 1; a restart stops earlier once no assignment changes.
  // Default 100.
  int max_iterations = 100;
  // Seed of the random generators (faiss's default). The same seed and input give the same
  // result on every platform.
  uint64_t seed = 1234;

  bool operator==(const KMeansOptions&) const = default;
};

// One assignment step of one restart (faiss ClusteringIterationStats in spirit). Iteration 0 is
// the assignment to the k-means++ seeds.
struct KMeansIterationStats {
  int restart = 0;
  int iteration = 0;
  // Weighted sum of squared distances of the points to their assigned centres after this step.
  double inertia = 0;
  // Distinct points whose assignment changed in this step (all of them at iteration 0).
  int changed = 0;
  bool operator==(const KMeansIterationStats&) const = default;
};

struct KMeansResult {
  // k x dim, one centre per row; k = min(options.k, num_distinct_points).
  Eigen::MatrixXd centres;
  // Per input point, the index of its nearest centre (ties: lowest index).
  std::vector<int> labels;
  // Weighted sum of squared distances of the points to their centres.
  double inertia = 0;
  // Input points counted up to exact equality of their coordinates.
  int num_distinct_points = 0;
  // Restart whose result this is, and the final inertia of every restart.
  int best_restart = 0;
  std::vector<double> restart_inertia;
  // Every assignment step of every restart, restart-major.
  std::vector<KMeansIterationStats> iterations;

  int k() const { return static_cast<int>(centres.rows()); }
};

// Clusters `points` (n x dim, one point per row) with optional per-point `weights` (n entries,
// finite, > 0; empty = all 1; a weight w counts as w copies of the point). Equal points are
// merged before clustering, so duplicates cost nothing and always share a label.
// Errors: INVALID_ARGUMENT for n == 0, dim == 0, a weight count other than n, a weight that is
// not finite and positive, a non-finite coordinate, or options outside the documented ranges.
absl::StatusOr<KMeansResult> KMeans(const Eigen::MatrixXd& points,
                                    absl::Span<const double> weights = {},
                                    const KMeansOptions& options = {});

// Index of the row of `centres` (k x dim, k >= 1) nearest to `x` (dim entries) in Euclidean
// distance; ties go to the lowest index. The summation order is fixed, so equal inputs give the
// same answer wherever they are stored.
int NearestCentre(const Eigen::MatrixXd& centres, const Eigen::VectorXd& x);

}  // namespace gallop

#endif  // GALLOP_CORE_SIMILARITY_KMEANS_H_
