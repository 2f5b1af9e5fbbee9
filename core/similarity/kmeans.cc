// Weighted Lloyd iterations over the distinct input points, seeded by k-means++. Distances are
// summed in a fixed order with plain loops so that results do not depend on vector alignment or
// thread count; points and centres are stored one per column so those loops run over contiguous
// memory.
#include "core/similarity/kmeans.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace gallop {
namespace {

double SquaredDistance(const double* a, const double* b, int dim) {
  double sum = 0;
  for (int j = 0; j < dim; ++j) {
    const double diff = a[j] - b[j];
    sum += diff * diff;
  }
  return sum;
}

uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Uniform in [0, 1) from the top 53 bits; std::uniform_real_distribution is implementation-defined
// and would make the seeding differ between standard libraries.
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Index i of the first entry whose running sum of mass[0..i] exceeds u * total, skipping zero
// masses; the last positive entry if round-off leaves the target unreached. Some mass is > 0.
int SampleByMass(const std::vector<double>& mass, double u) {
  double total = 0;
  for (double m : mass) total += m;
  assert(total > 0);  // callers only sample while an unchosen distinct point remains
  const double target = u * total;
  double cumulative = 0;
  int last_positive = -1;
  for (int i = 0; i < static_cast<int>(mass.size()); ++i) {
    if (mass[i] <= 0) continue;
    last_positive = i;
    cumulative += mass[i];
    if (cumulative > target) return i;
  }
  return last_positive;
}

struct Run {
  Eigen::MatrixXd centres;  // dim x k, one centre per column
  std::vector<int> labels;  // per distinct point
  double inertia = 0;
  std::vector<KMeansIterationStats> iterations;
};

// Assigns every point to its nearest centre; returns the number of changed labels and fills the
// squared distance of each point to its centre.
int Assign(const Eigen::MatrixXd& x, const Eigen::MatrixXd& centres, std::vector<int>& labels,
           std::vector<double>& distance2) {
  const int dim = static_cast<int>(x.rows());
  const int m = static_cast<int>(x.cols());
  const int k = static_cast<int>(centres.cols());
  int changed = 0;
  for (int i = 0; i < m; ++i) {
    const double* xi = x.col(i).data();
    int best = 0;
    double best_d2 = SquaredDistance(xi, centres.col(0).data(), dim);
    for (int c = 1; c < k; ++c) {
      const double d2 = SquaredDistance(xi, centres.col(c).data(), dim);
      if (d2 < best_d2) {
        best_d2 = d2;
        best = c;
      }
    }
    if (labels[i] != best) ++changed;
    labels[i] = best;
    distance2[i] = best_d2;
  }
  return changed;
}

double Inertia(const std::vector<double>& w, const std::vector<double>& distance2) {
  double sum = 0;
  for (size_t i = 0; i < w.size(); ++i) sum += w[i] * distance2[i];
  return sum;
}

Run RunOnce(const Eigen::MatrixXd& x, const std::vector<double>& w, int k, int max_iterations,
            int restart, uint64_t seed) {
  const int dim = static_cast<int>(x.rows());
  const int m = static_cast<int>(x.cols());
  std::mt19937_64 rng(SplitMix64(seed ^ SplitMix64(static_cast<uint64_t>(restart))));

  Run run;
  run.centres.resize(dim, k);
  std::vector<double> distance2(m, std::numeric_limits<double>::infinity());
  std::vector<double> mass(w);
  int chosen = SampleByMass(mass, Uniform01(rng));
  for (int c = 0;; ++c) {
    run.centres.col(c) = x.col(chosen);
    for (int i = 0; i < m; ++i) {
      distance2[i] =
          std::min(distance2[i], SquaredDistance(x.col(i).data(), x.col(chosen).data(), dim));
    }
    if (c + 1 == k) break;
    for (int i = 0; i < m; ++i) mass[i] = w[i] * distance2[i];
    chosen = SampleByMass(mass, Uniform01(rng));
  }

  run.labels.assign(m, -1);
  Assign(x, run.centres, run.labels, distance2);
  run.iterations.push_back({restart, 0, Inertia(w, distance2), m});

  Eigen::MatrixXd sums(dim, k);
  std::vector<double> cluster_weight(k);
  std::vector<char> reseeded(m);
  for (int iteration = 1; iteration <= max_iterations; ++iteration) {
    sums.setZero();
    std::fill(cluster_weight.begin(), cluster_weight.end(), 0.0);
    for (int i = 0; i < m; ++i) {
      sums.col(run.labels[i]) += w[i] * x.col(i);
      cluster_weight[run.labels[i]] += w[i];
    }
    std::fill(reseeded.begin(), reseeded.end(), 0);
    for (int c = 0; c < k; ++c) {
      if (cluster_weight[c] > 0) {
        run.centres.col(c) = sums.col(c) / cluster_weight[c];
        continue;
      }
      // An empty cluster takes over the point worst served by its centre, the usual repair;
      // each point serves at most one empty cluster per step.
      int farthest = -1;
      for (int i = 0; i < m; ++i) {
        if (reseeded[i] || distance2[i] <= 0) continue;
        if (farthest < 0 || distance2[i] > distance2[farthest]) farthest = i;
      }
      if (farthest >= 0) {
        run.centres.col(c) = x.col(farthest);
        reseeded[farthest] = 1;
      }
    }
    const int changed = Assign(x, run.centres, run.labels, distance2);
    run.iterations.push_back({restart, iteration, Inertia(w, distance2), changed});
    if (changed == 0) break;
  }
  run.inertia = run.iterations.back().inertia;
  return run;
}

}  // namespace

int NearestCentre(const Eigen::MatrixXd& centres, const Eigen::VectorXd& x) {
  assert(centres.rows() >= 1 && centres.cols() == x.size());
  const int k = static_cast<int>(centres.rows());
  const int dim = static_cast<int>(centres.cols());
  int best = 0;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int c = 0; c < k; ++c) {
    double d2 = 0;
    for (int j = 0; j < dim; ++j) {
      const double diff = x[j] - centres(c, j);
      d2 += diff * diff;
    }
    if (d2 < best_d2) {
      best_d2 = d2;
      best = c;
    }
  }
  return best;
}

absl::StatusOr<KMeansResult> KMeans(const Eigen::MatrixXd& points, absl::Span<const double> weights,
                                    const KMeansOptions& options) {
  const int n = static_cast<int>(points.rows());
  const int dim = static_cast<int>(points.cols());
  if (n == 0 || dim == 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("k-means needs at least one point of dimension >= 1, got ", n, " x ", dim));
  }
  if (!weights.empty() && static_cast<int>(weights.size()) != n) {
    return absl::InvalidArgumentError(
        absl::StrCat("k-means got ", weights.size(), " weights for ", n, " points"));
  }
  if (options.k < 1) {
    return absl::InvalidArgumentError(absl::StrCat("k-means k = ", options.k, ", expected >= 1"));
  }
  if (options.restarts < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("k-means restarts = ", options.restarts, ", expected >= 1"));
  }
  if (options.max_iterations < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("k-means max_iterations = ", options.max_iterations, ", expected >= 1"));
  }
  for (int i = 0; i < static_cast<int>(weights.size()); ++i) {
    if (!std::isfinite(weights[i]) || !(weights[i] > 0)) {
      return absl::InvalidArgumentError(
          absl::StrCat("k-means weight of point ", i, " is ", weights[i], ", expected finite > 0"));
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < dim; ++j) {
      if (!std::isfinite(points(i, j))) {
        return absl::InvalidArgumentError(
            absl::StrCat("k-means point ", i, " coordinate ", j, " is ", points(i, j)));
      }
    }
  }

  // Merge equal points: sort row indices lexicographically, then number the groups in order of
  // first appearance so the result does not depend on the sort.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  const auto row_less = [&](int a, int b) {
    for (int j = 0; j < dim; ++j) {
      if (points(a, j) != points(b, j)) return points(a, j) < points(b, j);
    }
    return a < b;
  };
  const auto rows_equal = [&](int a, int b) {
    for (int j = 0; j < dim; ++j) {
      if (points(a, j) != points(b, j)) return false;
    }
    return true;
  };
  std::sort(order.begin(), order.end(), row_less);
  std::vector<int> group_first(n);  // per input point: the first index of its group
  for (int s = 0; s < n;) {
    int e = s + 1;
    while (e < n && rows_equal(order[s], order[e])) ++e;
    for (int t = s; t < e; ++t) group_first[order[t]] = order[s];  // order[s] is the smallest
    s = e;
  }
  std::vector<int> distinct_of(n, -1);
  std::vector<int> representative;
  std::vector<double> w;
  for (int i = 0; i < n; ++i) {
    const int first = group_first[i];
    if (first == i) {
      distinct_of[i] = static_cast<int>(representative.size());
      representative.push_back(i);
      w.push_back(0);
    } else {
      distinct_of[i] = distinct_of[first];
    }
    w[distinct_of[i]] += weights.empty() ? 1.0 : weights[i];
  }
  const int m = static_cast<int>(representative.size());
  Eigen::MatrixXd x(dim, m);
  for (int i = 0; i < m; ++i) x.col(i) = points.row(representative[i]).transpose();

  const int k = std::min(options.k, m);
  std::vector<Run> runs(options.restarts);
  // Small problems finish before a thread team would have started.
  const bool parallel = static_cast<double>(m) * k * dim >= 20000;
#pragma omp parallel for schedule(dynamic, 1) if (parallel)
  for (int r = 0; r < options.restarts; ++r) {
    runs[r] = RunOnce(x, w, k, options.max_iterations, r, options.seed);
  }

  KMeansResult result;
  result.num_distinct_points = m;
  for (int r = 0; r < options.restarts; ++r) {
    result.restart_inertia.push_back(runs[r].inertia);
    if (runs[r].inertia < runs[result.best_restart].inertia) result.best_restart = r;
    result.iterations.insert(result.iterations.end(), runs[r].iterations.begin(),
                             runs[r].iterations.end());
  }
  const Run& best = runs[result.best_restart];
  result.centres = best.centres.transpose();
  result.inertia = best.inertia;
  result.labels.resize(n);
  for (int i = 0; i < n; ++i) result.labels[i] = best.labels[distinct_of[i]];
  return result;
}

}  // namespace gallop
