#include "core/analysis/histogram_envelope.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include "core/analysis/strain_histograms.h"

namespace gallop {
namespace {

// Rows of shares (each sums to 1) concentrated around a random bin, so that different clips have
// envelopes of their own; some rows repeat, so that DTW paths tie.
Eigen::MatrixXd ShapedHistograms(int rows, int bins, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const int peak = std::uniform_int_distribution<int>(0, bins - 1)(rng);
  const double spread = 0.2 + 2 * u(rng);
  Eigen::MatrixXd h(rows, bins);
  for (int r = 0; r < rows; ++r) {
    if (r > 0 && u(rng) < 0.3) {
      h.row(r) = h.row(r - 1);
      continue;
    }
    for (int b = 0; b < bins; ++b) {
      h(r, b) = std::exp(-std::abs(b - peak) / spread) * (0.5 + u(rng));
    }
    h.row(r) /= h.row(r).sum();
  }
  return h;
}

TEST(HistogramEnvelopeTest, TheEnvelopeEnclosesEveryRowInFloats) {
  std::mt19937 rng(3);
  const Eigen::MatrixXd h = ShapedHistograms(40, 16, rng);
  const HistogramEnvelope e = ComputeHistogramEnvelope(h);
  ASSERT_EQ(e.rows, 40);
  ASSERT_EQ(e.bins, 16);
  for (Eigen::Index b = 0; b < 16; ++b) {
    EXPECT_LE(e.lower(b), h.col(b).minCoeff());
    EXPECT_GE(e.upper(b), h.col(b).maxCoeff());
    // Rounded outwards by at most one float step.
    EXPECT_GT(std::nextafter(e.lower(b), 2.0f), h.col(b).minCoeff());
    EXPECT_LT(std::nextafter(e.upper(b), -1.0f), h.col(b).maxCoeff());
  }
  for (Eigen::Index r = 0; r < 40; ++r) {
    const Eigen::RowVectorXd row = h.row(r);
    EXPECT_EQ(EnvelopeDistance(row.data(), e), 0);  // a row of its own is inside
  }
  // A row outside: every bin's distance to the envelope, added up.
  Eigen::RowVectorXd outside = Eigen::RowVectorXd::Zero(16);
  outside[0] = e.upper(0) + 0.25;
  double want = 0.25;
  for (Eigen::Index b = 1; b < 16; ++b) want += std::max(0.0, static_cast<double>(e.lower(b)));
  EXPECT_NEAR(EnvelopeDistance(outside.data(), e), want, 1e-12);
  Eigen::MatrixXd bad = h;
  bad(7, 3) = std::numeric_limits<double>::quiet_NaN();
  const HistogramEnvelope unbounded = ComputeHistogramEnvelope(bad);
  EXPECT_EQ(unbounded.lower(3), -std::numeric_limits<float>::infinity());
  EXPECT_EQ(unbounded.upper(3), std::numeric_limits<float>::infinity());
  EXPECT_EQ(unbounded.lower(2), e.lower(2));
  const HistogramEnvelope none = ComputeHistogramEnvelope(Eigen::MatrixXd());
  EXPECT_EQ(none.rows, 0);
  EXPECT_EQ(none.bins, 0);
}

TEST(HistogramEnvelopeTest, TheAffinityBoundNeverFallsBelowTheAffinityAndRulesOutDistantClips) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> rows(1, 40);
  int ruled_out = 0, coarse_ruled_out = 0, stopped = 0, pairs = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int bins = trial % 2 ? 16 : 5;
    const Eigen::MatrixXd q = ShapedHistograms(rows(rng), bins, rng);
    HistogramMatcher matcher(q);
    for (int k = 0; k < 5; ++k) {
      // Every third candidate is a run of the query itself (affinity 1, the bound must say 1).
      const Eigen::MatrixXd c = k % 3 == 0 ? q : ShapedHistograms(rows(rng), bins, rng);
      const HistogramEnvelope envelope = ComputeHistogramEnvelope(c);
      const double affinity = *matcher.Affinity(c);
      const double bound = matcher.AffinityBound(envelope);
      ++pairs;
      EXPECT_GE(bound, affinity) << "trial " << trial << " candidate " << k;
      const double coarse = matcher.CoarseAffinityBound(envelope);
      EXPECT_GE(coarse, bound - 1e-12) << "trial " << trial;  // never tighter (up to rounding)
      if (coarse < 0.95) ++coarse_ruled_out;
      EXPECT_LE(bound, 1);
      if (k % 3 == 0) {
        EXPECT_EQ(bound, 1);
      }
      if (bound < 0.9) ++ruled_out;
      // With the envelope the DTW stops only below the bar (it may stop rows sooner than without
      // it, never on the other side), and returns the same value when it finishes.
      for (double bar : {affinity - 0.02, affinity, affinity + 1e-6, affinity + 0.05}) {
        const std::optional<double> plain = matcher.Affinity(c, bar);
        const std::optional<double> sooner = matcher.Affinity(c, bar, &envelope);
        if (sooner.has_value()) {
          EXPECT_EQ(*sooner, affinity) << "trial " << trial;
          EXPECT_TRUE(plain.has_value()) << "trial " << trial;
        } else {
          EXPECT_LT(affinity, bar) << "trial " << trial;
          ++stopped;
        }
      }
    }
  }
  // The bound is of use: it rules out some clips without a DTW.
  EXPECT_GT(ruled_out, pairs / 10);
  EXPECT_GT(coarse_ruled_out, 0);
  EXPECT_GT(stopped, 0);
}

TEST(HistogramEnvelopeTest, EmptyAndMismatchedHistogramsAreBoundedByTheirAffinityOfZero) {
  std::mt19937 rng(5);
  const Eigen::MatrixXd q = ShapedHistograms(10, 8, rng);
  HistogramMatcher matcher(q);
  const Eigen::MatrixXd other_bins = ShapedHistograms(10, 4, rng);
  EXPECT_EQ(*matcher.Affinity(other_bins), 0);
  EXPECT_EQ(matcher.AffinityBound(ComputeHistogramEnvelope(other_bins)), 0);
  EXPECT_EQ(matcher.CoarseAffinityBound(ComputeHistogramEnvelope(other_bins)), 0);
  EXPECT_EQ(matcher.AffinityBound(ComputeHistogramEnvelope(Eigen::MatrixXd(0, 8))), 0);
  EXPECT_EQ(HistogramMatcher(Eigen::MatrixXd(0, 8)).AffinityBound(ComputeHistogramEnvelope(q)), 0);
  // A NaN bounds nothing.
  Eigen::MatrixXd nan_query = q;
  nan_query(2, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(HistogramMatcher(nan_query).AffinityBound(ComputeHistogramEnvelope(q)), 1);
  EXPECT_EQ(HistogramMatcher(nan_query).CoarseAffinityBound(ComputeHistogramEnvelope(q)), 1);
}

}  // namespace
}  // namespace gallop
