#include "core/similarity/pca.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// n points of dimension d lying exactly in a random `rank`-dimensional affine subspace.
Eigen::MatrixXd LowRankPoints(int n, int d, int rank, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Eigen::MatrixXd z(n, rank), a(rank, d);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < rank; ++j) z(i, j) = 2 * Uniform(rng) - 1;
  }
  for (int i = 0; i < rank; ++i) {
    for (int j = 0; j < d; ++j) a(i, j) = 2 * Uniform(rng) - 1;
  }
  Eigen::RowVectorXd offset(d);
  for (int j = 0; j < d; ++j) offset[j] = 10 * Uniform(rng);
  return (z * a).rowwise() + offset;
}

// Points +-a_i e_i on four axes, so the covariance is diagonal with variances 8, 4, 2, 1
// (each axis holds two of the eight points: variance 2 a_i^2 / 8).
Eigen::MatrixXd AxisPoints() {
  const double variances[4] = {8, 4, 2, 1};
  Eigen::MatrixXd x = Eigen::MatrixXd::Zero(8, 4);
  for (int i = 0; i < 4; ++i) {
    const double a = std::sqrt(4 * variances[i]);
    x(2 * i, i) = a;
    x(2 * i + 1, i) = -a;
  }
  return x;
}

TEST(PcaTest, FindsTheRankOfLowRankData) {
  const Eigen::MatrixXd x = LowRankPoints(60, 10, 3, 7);
  auto pca = FitPca(x, {}, {.variance = 1.0});
  ASSERT_THAT(pca, IsOk());
  EXPECT_EQ(pca->components(), 3);
  EXPECT_GT(pca->eigenvalues[2], 1e-3);
  EXPECT_LT(pca->eigenvalues[3], 1e-10 * pca->eigenvalues[0]);
  EXPECT_NEAR(pca->explained_variance(), 1.0, 1e-12);
  // Every point is reconstructed from its three coordinates.
  for (int i = 0; i < x.rows(); ++i) {
    const Eigen::VectorXd xi = x.row(i).transpose();
    const Eigen::VectorXd back = pca->mean + pca->basis * pca->Project(xi);
    EXPECT_LT((back - xi).norm(), 1e-9) << "point " << i;
  }
}

TEST(PcaTest, VarianceFractionPicksTheSmallestSufficientComponentCount) {
  const Eigen::MatrixXd x = AxisPoints();
  // Cumulative fractions of 8, 4, 2, 1 out of 15: 0.533, 0.8, 0.933, 1.
  const struct {
    double variance;
    int expected;
  } cases[] = {{0.5, 1}, {0.6, 2}, {0.8, 2}, {0.85, 3}, {0.95, 4}, {1.0, 4}};
  for (const auto& c : cases) {
    auto pca = FitPca(x, {}, {.variance = c.variance});
    ASSERT_THAT(pca, IsOk());
    EXPECT_EQ(pca->components(), c.expected) << "variance " << c.variance;
    EXPECT_GE(pca->explained_variance(), c.variance - 1e-12);
  }
}

TEST(PcaTest, EigenvaluesAreTheVariancesInDecreasingOrder) {
  auto pca = FitPca(AxisPoints());
  ASSERT_THAT(pca, IsOk());
  const double expected[4] = {8, 4, 2, 1};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(pca->eigenvalues[i], expected[i], 1e-12);
  // Axis-aligned data: component i is +e_i (sign-fixed).
  for (int j = 0; j < pca->components(); ++j) {
    EXPECT_NEAR(pca->basis(j, j), 1.0, 1e-12) << "component " << j;
  }
}

TEST(PcaTest, FixedComponentCountOverridesVarianceAndIsClamped) {
  const Eigen::MatrixXd x = LowRankPoints(30, 6, 2, 3);
  auto two = FitPca(x, {}, {.variance = 0.5, .components = 5});
  ASSERT_THAT(two, IsOk());
  EXPECT_EQ(two->components(), 5);
  auto clamped = FitPca(x, {}, {.components = 40});
  ASSERT_THAT(clamped, IsOk());
  EXPECT_EQ(clamped->components(), 6);
}

TEST(PcaTest, BasisIsOrthonormalWithLargestEntryPositive) {
  auto pca = FitPca(LowRankPoints(50, 8, 8, 11), {}, {.variance = 1.0});
  ASSERT_THAT(pca, IsOk());
  const Eigen::MatrixXd gram = pca->basis.transpose() * pca->basis;
  EXPECT_TRUE(gram.isIdentity(1e-10));
  for (int j = 0; j < pca->components(); ++j) {
    Eigen::Index largest = 0;
    pca->basis.col(j).cwiseAbs().maxCoeff(&largest);
    EXPECT_GT(pca->basis(largest, j), 0) << "component " << j;
  }
}

TEST(PcaTest, WeightsActAsRepeatedPoints) {
  const Eigen::MatrixXd x = LowRankPoints(5, 4, 4, 5);
  const std::vector<double> weights = {1, 3, 2, 1, 4};
  Eigen::MatrixXd repeated(11, 4);
  int row = 0;
  for (int i = 0; i < 5; ++i) {
    for (int c = 0; c < weights[i]; ++c) repeated.row(row++) = x.row(i);
  }
  auto weighted = FitPca(x, weights, {.variance = 1.0});
  auto plain = FitPca(repeated, {}, {.variance = 1.0});
  ASSERT_THAT(weighted, IsOk());
  ASSERT_THAT(plain, IsOk());
  EXPECT_TRUE(weighted->mean.isApprox(plain->mean, 1e-12));
  EXPECT_TRUE(weighted->eigenvalues.isApprox(plain->eigenvalues, 1e-10));
  ASSERT_EQ(weighted->components(), plain->components());
  EXPECT_TRUE(weighted->basis.isApprox(plain->basis, 1e-8));
}

TEST(PcaTest, ProjectionsAreCentredAndDecorrelated) {
  const Eigen::MatrixXd x = LowRankPoints(40, 5, 5, 13);
  auto pca = FitPca(x, {}, {.variance = 1.0});
  ASSERT_THAT(pca, IsOk());
  Eigen::MatrixXd y(x.rows(), pca->components());
  for (int i = 0; i < x.rows(); ++i) y.row(i) = pca->Project(x.row(i).transpose()).transpose();
  EXPECT_LT(y.colwise().mean().norm(), 1e-10);
  const Eigen::MatrixXd covariance = y.transpose() * y / static_cast<double>(x.rows());
  const Eigen::MatrixXd expected = pca->eigenvalues.head(pca->components()).asDiagonal();
  EXPECT_TRUE(covariance.isApprox(expected, 1e-9));
}

TEST(PcaTest, ConstantDataKeepsOneZeroVarianceComponent) {
  const Eigen::MatrixXd x = Eigen::MatrixXd::Constant(4, 3, 2.5);
  auto pca = FitPca(x);
  ASSERT_THAT(pca, IsOk());
  EXPECT_EQ(pca->components(), 1);
  EXPECT_EQ(pca->eigenvalues.sum(), 0);
  EXPECT_EQ(pca->explained_variance(), 1.0);
  EXPECT_EQ(pca->Project(x.row(0).transpose())[0], 0);
}

TEST(PcaTest, RejectsInvalidInput) {
  const Eigen::MatrixXd x = AxisPoints();
  Eigen::MatrixXd with_nan = x;
  with_nan(3, 1) = std::nan("");
  const std::vector<double> short_weights = {1, 2};
  const std::vector<double> negative(8, -1.0);
  const std::vector<double> zeros(8, 0.0);
  const struct {
    const char* name;
    Eigen::MatrixXd points;
    std::vector<double> weights;
    PcaOptions options;
  } cases[] = {
      {"no points", Eigen::MatrixXd(0, 3), {}, {}},
      {"no dimensions", Eigen::MatrixXd(3, 0), {}, {}},
      {"weight count", x, short_weights, {}},
      {"negative weight", x, negative, {}},
      {"zero weights", x, zeros, {}},
      {"nan coordinate", with_nan, {}, {}},
      {"variance 0", x, {}, {.variance = 0}},
      {"variance above 1", x, {}, {.variance = 1.5}},
      {"negative components", x, {}, {.components = -1}},
  };
  for (const auto& c : cases) {
    auto pca = FitPca(c.points, c.weights, c.options);
    EXPECT_THAT(pca, StatusIs(absl::StatusCode::kInvalidArgument)) << c.name;
  }
}

}  // namespace
}  // namespace gallop
