#include "core/similarity/kmeans.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// `per_blob` points around each of the given centres, each coordinate within +-spread.
Eigen::MatrixXd Blobs(const Eigen::MatrixXd& centres, int per_blob, double spread, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd x(centres.rows() * per_blob, centres.cols());
  for (int b = 0; b < centres.rows(); ++b) {
    for (int p = 0; p < per_blob; ++p) {
      for (int j = 0; j < centres.cols(); ++j) {
        x(b * per_blob + p, j) = centres(b, j) + spread * (2 * Uniform(rng) - 1);
      }
    }
  }
  return x;
}

Eigen::MatrixXd SquareCorners() {
  Eigen::MatrixXd c(4, 2);
  c << 0, 0, 10, 0, 0, 10, 10, 10;
  return c;
}

TEST(KMeansTest, RecoversWellSeparatedBlobs) {
  const Eigen::MatrixXd corners = SquareCorners();
  const int per_blob = 25;
  const Eigen::MatrixXd x = Blobs(corners, per_blob, 1.0, 42);
  auto result = KMeans(x, {}, {.k = 4, .restarts = 5, .seed = 1234});
  ASSERT_THAT(result, IsOk());
  ASSERT_EQ(result->k(), 4);
  std::set<int> blob_labels;
  for (int b = 0; b < 4; ++b) {
    const int label = result->labels[b * per_blob];
    for (int p = 1; p < per_blob; ++p) {
      EXPECT_EQ(result->labels[b * per_blob + p], label) << "blob " << b << " point " << p;
    }
    blob_labels.insert(label);
    // The centre is the blob mean, within the noise of 25 uniform samples.
    EXPECT_LT((result->centres.row(label) - corners.row(b)).norm(), 0.5) << "blob " << b;
  }
  EXPECT_EQ(blob_labels.size(), 4u);
}

TEST(KMeansTest, RecoversBlobsInTenDimensionsDeterministicallyWithParallelRestarts) {
  // Large enough (points x k x dim) for the restarts to run on several threads.
  Eigen::MatrixXd corners = Eigen::MatrixXd::Zero(4, 10);
  for (int b = 0; b < 4; ++b) corners(b, b) = 20;
  const int per_blob = 500;
  const Eigen::MatrixXd x = Blobs(corners, per_blob, 2.0, 17);
  const KMeansOptions options{.k = 4, .restarts = 6};
  auto first = KMeans(x, {}, options);
  auto second = KMeans(x, {}, options);
  ASSERT_THAT(first, IsOk());
  ASSERT_THAT(second, IsOk());
  std::set<int> blob_labels;
  for (int b = 0; b < 4; ++b) {
    for (int p = 0; p < per_blob; ++p) {
      ASSERT_EQ(first->labels[b * per_blob + p], first->labels[b * per_blob]) << b << " " << p;
    }
    blob_labels.insert(first->labels[b * per_blob]);
  }
  EXPECT_EQ(blob_labels.size(), 4u);
  EXPECT_EQ(first->labels, second->labels);
  EXPECT_EQ(first->centres, second->centres);
  EXPECT_EQ(first->iterations, second->iterations);
}

TEST(KMeansTest, SameSeedGivesIdenticalResults) {
  const Eigen::MatrixXd x = Blobs(SquareCorners(), 20, 3.0, 9);
  const KMeansOptions options{.k = 3, .restarts = 4, .seed = 77};
  auto first = KMeans(x, {}, options);
  auto second = KMeans(x, {}, options);
  ASSERT_THAT(first, IsOk());
  ASSERT_THAT(second, IsOk());
  EXPECT_EQ(first->labels, second->labels);
  EXPECT_EQ(first->centres, second->centres);  // bit-equal
  EXPECT_EQ(first->inertia, second->inertia);
  EXPECT_EQ(first->iterations, second->iterations);
  EXPECT_EQ(first->restart_inertia, second->restart_inertia);
}

TEST(KMeansTest, DifferentSeedsSeedDifferently) {
  // Loosely clustered data, where seedings visibly differ in their first inertia.
  const Eigen::MatrixXd x = Blobs(SquareCorners(), 20, 6.0, 5);
  auto a = KMeans(x, {}, {.k = 5, .restarts = 1, .seed = 1});
  auto b = KMeans(x, {}, {.k = 5, .restarts = 1, .seed = 2});
  ASSERT_THAT(a, IsOk());
  ASSERT_THAT(b, IsOk());
  EXPECT_NE(a->iterations.front().inertia, b->iterations.front().inertia);
}

TEST(KMeansTest, KIsClampedToTheDistinctPoints) {
  Eigen::MatrixXd x(6, 2);
  x << 0, 0, 1, 1, 0, 0, 5, 5, 1, 1, 5, 5;
  auto result = KMeans(x, {}, {.k = 5});
  ASSERT_THAT(result, IsOk());
  EXPECT_EQ(result->num_distinct_points, 3);
  EXPECT_EQ(result->k(), 3);
  EXPECT_EQ(result->inertia, 0);
  EXPECT_EQ(result->labels[0], result->labels[2]);
  EXPECT_EQ(result->labels[1], result->labels[4]);
  EXPECT_EQ(result->labels[3], result->labels[5]);
  EXPECT_EQ(std::set<int>(result->labels.begin(), result->labels.end()).size(), 3u);
}

TEST(KMeansTest, WeightsEqualRepeatedPoints) {
  const Eigen::MatrixXd x = Blobs(SquareCorners(), 5, 4.0, 3);
  std::vector<double> weights(x.rows());
  std::vector<int> source;
  for (int i = 0; i < x.rows(); ++i) {
    weights[i] = 1 + i % 3;
    for (int c = 0; c < weights[i]; ++c) source.push_back(i);
  }
  Eigen::MatrixXd repeated(source.size(), x.cols());
  for (size_t r = 0; r < source.size(); ++r) repeated.row(r) = x.row(source[r]);
  const KMeansOptions options{.k = 3, .restarts = 3};
  auto weighted = KMeans(x, weights, options);
  auto plain = KMeans(repeated, {}, options);
  ASSERT_THAT(weighted, IsOk());
  ASSERT_THAT(plain, IsOk());
  // Both reduce to the same weighted distinct points, hence the same runs bit for bit.
  EXPECT_EQ(weighted->centres, plain->centres);
  EXPECT_EQ(weighted->inertia, plain->inertia);
  for (size_t r = 0; r < source.size(); ++r) {
    EXPECT_EQ(plain->labels[r], weighted->labels[source[r]]) << "row " << r;
  }
}

TEST(KMeansTest, BestRestartHasTheLowestInertiaAndTheLowestIndexOnTies) {
  const Eigen::MatrixXd x = Blobs(SquareCorners(), 15, 5.0, 21);
  auto result = KMeans(x, {}, {.k = 4, .restarts = 8});
  ASSERT_THAT(result, IsOk());
  ASSERT_EQ(result->restart_inertia.size(), 8u);
  const auto min_it =
      std::min_element(result->restart_inertia.begin(), result->restart_inertia.end());
  EXPECT_EQ(result->best_restart, min_it - result->restart_inertia.begin());
  EXPECT_EQ(result->inertia, *min_it);
}

TEST(KMeansTest, IterationStatsTraceEachRestart) {
  const Eigen::MatrixXd x = Blobs(SquareCorners(), 15, 5.0, 8);
  const int max_iterations = 50;
  auto result = KMeans(x, {}, {.k = 4, .restarts = 3, .max_iterations = max_iterations});
  ASSERT_THAT(result, IsOk());
  int expected_restart = 0;
  for (size_t i = 0; i < result->iterations.size(); ++i) {
    const KMeansIterationStats& it = result->iterations[i];
    if (it.iteration == 0) {
      EXPECT_EQ(it.restart, expected_restart++);
      EXPECT_EQ(it.changed, result->num_distinct_points);
      continue;
    }
    const KMeansIterationStats& previous = result->iterations[i - 1];
    EXPECT_EQ(it.restart, previous.restart);
    EXPECT_EQ(it.iteration, previous.iteration + 1);
    // Lloyd steps never increase the inertia.
    EXPECT_LE(it.inertia, previous.inertia * (1 + 1e-12));
    const bool last =
        i + 1 == result->iterations.size() || result->iterations[i + 1].iteration == 0;
    if (last) {
      EXPECT_TRUE(it.changed == 0 || it.iteration == max_iterations);
      EXPECT_EQ(result->restart_inertia[it.restart], it.inertia);
    }
  }
  EXPECT_EQ(expected_restart, 3);
}

TEST(KMeansTest, LabelsAreNearestCentres) {
  const Eigen::MatrixXd x = Blobs(SquareCorners(), 12, 6.0, 4);
  auto result = KMeans(x, {}, {.k = 5, .max_iterations = 2});
  ASSERT_THAT(result, IsOk());
  for (int i = 0; i < x.rows(); ++i) {
    EXPECT_EQ(result->labels[i], NearestCentre(result->centres, x.row(i).transpose())) << i;
  }
}

TEST(KMeansTest, OneClusterIsTheWeightedMean) {
  Eigen::MatrixXd x(3, 1);
  x << 0, 1, 4;
  const std::vector<double> weights = {1, 2, 1};
  auto result = KMeans(x, weights, {.k = 1});
  ASSERT_THAT(result, IsOk());
  EXPECT_DOUBLE_EQ(result->centres(0, 0), 1.5);
  EXPECT_DOUBLE_EQ(result->inertia, 1 * 2.25 + 2 * 0.25 + 1 * 6.25);
}

TEST(KMeansTest, NearestCentreBreaksTiesByLowestIndex) {
  Eigen::MatrixXd centres(3, 1);
  centres << 2, 0, 2;
  Eigen::VectorXd x(1);
  x << 1;
  EXPECT_EQ(NearestCentre(centres, x), 0);
  x << 3;
  EXPECT_EQ(NearestCentre(centres, x), 0);
  x << 0.5;
  EXPECT_EQ(NearestCentre(centres, x), 1);
}

TEST(KMeansTest, RejectsInvalidInput) {
  const Eigen::MatrixXd x = SquareCorners();
  Eigen::MatrixXd with_inf = x;
  with_inf(1, 1) = INFINITY;
  const std::vector<double> short_weights = {1};
  const std::vector<double> zero_weight = {1, 0, 1, 1};
  const struct {
    const char* name;
    Eigen::MatrixXd points;
    std::vector<double> weights;
    KMeansOptions options;
  } cases[] = {
      {"no points", Eigen::MatrixXd(0, 2), {}, {}},
      {"no dimensions", Eigen::MatrixXd(4, 0), {}, {}},
      {"weight count", x, short_weights, {}},
      {"zero weight", x, zero_weight, {}},
      {"infinite coordinate", with_inf, {}, {}},
      {"k 0", x, {}, {.k = 0}},
      {"restarts 0", x, {}, {.restarts = 0}},
      {"iterations 0", x, {}, {.max_iterations = 0}},
  };
  for (const auto& c : cases) {
    auto result = KMeans(c.points, c.weights, c.options);
    EXPECT_THAT(result, StatusIs(absl::StatusCode::kInvalidArgument)) << c.name;
  }
}

}  // namespace
}  // namespace gallop
