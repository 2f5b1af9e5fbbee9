#include "core/analysis/strain_histograms.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <optional>
#include <random>
#include <vector>

#include "core/similarity/alignment.h"
#include "core/synthetic/tube.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;

// Every frame of `mesh` put through x -> rotation * (scale * x) + offset.
DeformingMesh Transformed(const DeformingMesh& mesh, double scale) {
  const Eigen::Isometry3d m = Eigen::Translation3d(3, -2, 5) *
                              Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized());
  std::vector<float> positions;
  positions.reserve(mesh.positions().size());
  for (int p = 0; p < mesh.num_frames(); ++p) {
    for (int v = 0; v < mesh.num_vertices(); ++v) {
      const Eigen::Vector3d x = m * (scale * mesh.frame(p).row(v).transpose().cast<double>());
      for (int k = 0; k < 3; ++k) positions.push_back(static_cast<float>(x[k]));
    }
  }
  return *DeformingMesh::Create(mesh.triangles(), mesh.num_vertices(), std::move(positions));
}

// The frames [first, first + count) of `mesh`.
DeformingMesh Frames(const DeformingMesh& mesh, int first, int count) {
  const size_t per_frame = static_cast<size_t>(mesh.num_vertices()) * 3;
  std::vector<float> positions(mesh.positions().begin() + first * per_frame,
                               mesh.positions().begin() + (first + count) * per_frame);
  return *DeformingMesh::Create(mesh.triangles(), mesh.num_vertices(), std::move(positions));
}

// `mesh` with its first `count` triangles split into four at their edges' midpoints (in every
// frame); the edges shared with unsplit triangles get a vertex the neighbour does not use.
DeformingMesh SplitFirstTriangles(const DeformingMesh& mesh, int count) {
  const int v = mesh.num_vertices();
  TriangleMatrix triangles(mesh.num_triangles() + 3 * count, 3);
  std::vector<std::array<int32_t, 2>> midpoints;
  int row = 0;
  for (int t = 0; t < mesh.num_triangles(); ++t) {
    const int32_t a = mesh.triangles()(t, 0), b = mesh.triangles()(t, 1),
                  c = mesh.triangles()(t, 2);
    if (t >= count) {
      triangles.row(row++) << a, b, c;
      continue;
    }
    const int32_t ab = v + static_cast<int32_t>(midpoints.size());
    midpoints.push_back({a, b});
    const int32_t bc = ab + 1, ca = ab + 2;
    midpoints.push_back({b, c});
    midpoints.push_back({c, a});
    triangles.row(row++) << a, ab, ca;
    triangles.row(row++) << ab, b, bc;
    triangles.row(row++) << ca, bc, c;
    triangles.row(row++) << ab, bc, ca;
  }
  const int total = v + static_cast<int>(midpoints.size());
  std::vector<float> positions;
  for (int p = 0; p < mesh.num_frames(); ++p) {
    const float* frame = mesh.positions().data() + static_cast<size_t>(p) * v * 3;
    positions.insert(positions.end(), frame, frame + static_cast<size_t>(v) * 3);
    for (const auto& [a, b] : midpoints) {
      for (int k = 0; k < 3; ++k) positions.push_back(0.5f * (frame[a * 3 + k] + frame[b * 3 + k]));
    }
  }
  return *DeformingMesh::Create(std::move(triangles), total, std::move(positions));
}

// HistogramSimilarity as its definition states it: the full L1 distance matrix and the
// subsequence-DTW path with its traceback.
double OracleSimilarity(const Eigen::MatrixXd& q, const Eigen::MatrixXd& c) {
  if (q.rows() == 0 || c.rows() == 0) return -2;
  Eigen::MatrixXd d(q.rows(), c.rows());
  for (Eigen::Index i = 0; i < q.rows(); ++i) {
    for (Eigen::Index j = 0; j < c.rows(); ++j) d(i, j) = (q.row(i) - c.row(j)).cwiseAbs().sum();
  }
  const WarpingPath path = AlignSubsequenceDtw(d);
  return -path.cost / static_cast<double>(path.pairs.size());
}

TEST(StrainHistogramsTest, OneRowPerFrameAfterTheFirstEachAShareOfTheTriangles) {
  const DeformingMesh tube = synthetic::Figure522Tube();
  StrainHistogramOptions options;
  options.bins = 8;
  const absl::StatusOr<Eigen::MatrixXd> h = ComputeStrainHistograms(tube, 30, options);
  ASSERT_THAT(h, IsOk());
  ASSERT_EQ(h->rows(), tube.num_frames() - 1);
  ASSERT_EQ(h->cols(), 8);
  for (Eigen::Index r = 0; r < h->rows(); ++r) EXPECT_NEAR(h->row(r).sum(), 1, 1e-9) << r;
  EXPECT_GE(h->minCoeff(), 0);
  // The bending tube deforms: some frame has triangles above the lowest bin, and the straight
  // frames before the bend starts have every triangle in it.
  EXPECT_LT(h->col(0).minCoeff(), 1 - 1e-3);
  EXPECT_NEAR((*h)(0, 0), 1, 1e-9);
}

TEST(StrainHistogramsTest, RigidMotionAndUniformScaleChangeNothing) {
  const DeformingMesh tube = synthetic::Figure522Tube();
  StrainHistogramOptions options;
  options.surface_smoothing_iterations = 20;
  options.lag_seconds = 0.1;
  const Eigen::MatrixXd base = *ComputeStrainHistograms(tube, 30, options);
  for (double scale : {0.1, 1.0, 10.0}) {
    const Eigen::MatrixXd moved = *ComputeStrainHistograms(Transformed(tube, scale), 30, options);
    ASSERT_EQ(moved.rows(), base.rows());
    // Float positions round differently once moved, so a triangle near a bin edge may change
    // bins: a few in a thousand, where two different motions differ by tenths.
    EXPECT_LT((moved - base).cwiseAbs().maxCoeff(), 5e-3) << scale;
    EXPECT_GT(HistogramSimilarity(moved, base), -5e-3) << scale;
  }
}

TEST(StrainHistogramsTest, TheLagIsInSecondsOfTheGivenFrameRate) {
  const DeformingMesh tube = synthetic::Figure522Tube();
  StrainHistogramOptions options;
  options.lag_seconds = 0.2;  // 6 frames at 30 fps
  const Eigen::MatrixXd at_30 = *ComputeStrainHistograms(tube, 30, options);
  options.lag_seconds = 0.1;  // 6 frames at 60 fps
  const Eigen::MatrixXd at_60 = *ComputeStrainHistograms(tube, 60, options);
  EXPECT_EQ(at_30, at_60);
  // Six frames back is not one frame back: the bend accumulates over the lag.
  const Eigen::MatrixXd one_frame = *ComputeStrainHistograms(tube, 30, {});
  EXPECT_LT(HistogramSimilarity(at_30, one_frame), -0.05);
  // A lag shorter than a frame is one frame.
  options.lag_seconds = 0.01;
  EXPECT_EQ(*ComputeStrainHistograms(tube, 30, options), one_frame);
}

TEST(StrainHistogramsTest, FramesWithoutAPoseAWholeLagBackGetNoRow) {
  const DeformingMesh tube = synthetic::Figure522Tube();
  StrainHistogramOptions options;
  options.lag_seconds = 0.2;  // 6 frames at 30 fps: frames 1 to 5 would reach before frame 0
  EXPECT_EQ(ComputeStrainHistograms(tube, 30, options)->rows(), tube.num_frames() - 6);
  options.lag_seconds = 0.19;  // 5.7 frames: frame 5 too
  EXPECT_EQ(ComputeStrainHistograms(tube, 30, options)->rows(), tube.num_frames() - 6);
  // A clip shorter than the lag keeps its last frame, against frame 0.
  options.lag_seconds = 10;
  EXPECT_EQ(ComputeStrainHistograms(Frames(tube, 0, 4), 30, options)->rows(), 1);
  EXPECT_EQ(FirstHistogramFrame(1, 6), 1);
  EXPECT_EQ(FirstHistogramFrame(0, 1), 1);
}

TEST(StrainHistogramsTest, AClipCutFromALongerOneFindsItselfThereUnderALag) {
  // With a row for every frame, the cut's first frames would be strains against the cut's own
  // frame 0, which the whole does not have; now only the normalisation by each clip's own mean
  // strain differs.
  const DeformingMesh tube = synthetic::Figure522Tube();
  StrainHistogramOptions options;
  options.lag_seconds = 0.2;
  const Eigen::MatrixXd whole = *ComputeStrainHistograms(tube, 30, options);
  const Eigen::MatrixXd cut = *ComputeStrainHistograms(Frames(tube, 15, 30), 30, options);
  ASSERT_EQ(cut.rows(), 30 - 6);
  const double found = HistogramAffinity(cut, whole);
  const Eigen::MatrixXd still = *ComputeStrainHistograms(Frames(tube, 0, 8), 30, options);
  const Eigen::MatrixXd other = *ComputeStrainHistograms(synthetic::Figure520Tube(), 30, options);
  EXPECT_GT(found, HistogramAffinity(cut, still) + 0.1);
  // The other tube bends too, elsewhere and at another pace. With warm-up rows the cut told the
  // two apart by 0.016 (0.860 / 0.845); without them by 0.049 (0.873 / 0.824).
  EXPECT_GT(found, HistogramAffinity(cut, other) + 0.03);
}

TEST(StrainHistogramsTest, UnderOneWidthForEveryClipACutHasItsSourcesRowsExactly) {
  // Each frame's strain against the pose a lag back does not depend on where the clip starts;
  // only the clip's own sigma did (0.873 above). The surface filter is per frame and the tube's
  // noise estimate is 0, so with a fixed width the cut's rows are the whole's, bit for bit.
  const DeformingMesh tube = synthetic::Figure522Tube();
  StrainHistogramOptions options;
  options.lag_seconds = 0.2;
  options.surface_smoothing_iterations = 20;
  options.noise_sigma_factor = 2.25;
  options.sigma = 0.6;
  const Eigen::MatrixXd whole = *ComputeStrainHistograms(tube, 30, options);
  const Eigen::MatrixXd cut = *ComputeStrainHistograms(Frames(tube, 15, 30), 30, options);
  ASSERT_EQ(cut.rows(), 30 - 6);
  EXPECT_EQ(cut, whole.middleRows(15, 30 - 6));
  EXPECT_EQ(HistogramAffinity(cut, whole), 1);
  // The width matters: a wider one puts the same strains in lower bins.
  options.sigma = 1.2;
  const Eigen::MatrixXd wider = *ComputeStrainHistograms(tube, 30, options);
  EXPECT_LT(HistogramAffinity(cut, wider), 1 - 1e-3);
  Eigen::VectorXd low(whole.rows()), low_wider(whole.rows());
  for (Eigen::Index r = 0; r < whole.rows(); ++r) {
    low[r] = whole.row(r).head(4).sum();
    low_wider[r] = wider.row(r).head(4).sum();
  }
  EXPECT_TRUE((low_wider.array() >= low.array() - 1e-12).all());
  EXPECT_GT(low_wider.sum(), low.sum() + 1e-3);
  // Rows by area weigh each row by its own frame's areas: still the whole's rows.
  options.sigma = 0.6;
  options.area_weighted = true;
  EXPECT_EQ(*ComputeStrainHistograms(Frames(tube, 15, 30), 30, options),
            ComputeStrainHistograms(tube, 30, options)->middleRows(15, 30 - 6));
}

TEST(StrainHistogramsTest, AreaWeightedRowsDoNotDependOnTheTriangulation) {
  // A split triangle's four parts deform as it does; without a surface filter (which sees the
  // new vertices) their strains are its strain. Counted by area the rows stay; counted by
  // triangle the split part weighs four times as much.
  const DeformingMesh tube = synthetic::Figure522Tube();
  const DeformingMesh split = SplitFirstTriangles(tube, tube.num_triangles() / 3);
  StrainHistogramOptions options;
  options.lag_seconds = 0.2;
  options.sigma = 0.6;
  options.area_weighted = true;
  const Eigen::MatrixXd by_area = *ComputeStrainHistograms(tube, 30, options);
  const Eigen::MatrixXd split_by_area = *ComputeStrainHistograms(split, 30, options);
  ASSERT_EQ(split_by_area.rows(), by_area.rows());
  EXPECT_LT((split_by_area - by_area).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((by_area.rowwise().sum().array() - 1).abs().maxCoeff(), 1e-12);
  // Rigid motion and scale move a strain across a bin edge at most by rounding, as by triangle.
  const Eigen::MatrixXd moved = *ComputeStrainHistograms(Transformed(tube, 2.5), 30, options);
  EXPECT_LT((moved - by_area).cwiseAbs().maxCoeff(), 5e-3);
  options.area_weighted = false;
  EXPECT_GT(
      (*ComputeStrainHistograms(split, 30, options) - *ComputeStrainHistograms(tube, 30, options))
          .cwiseAbs()
          .maxCoeff(),
      0.02);
}

TEST(StrainHistogramsTest, AContiguousPartIsFoundInsideTheWholeButNotTheOtherWayRound) {
  const DeformingMesh tube = synthetic::Figure522Tube();
  const Eigen::MatrixXd whole = *ComputeStrainHistograms(tube, 30, {});
  const Eigen::MatrixXd part = whole.middleRows(20, 25);
  EXPECT_EQ(HistogramSimilarity(part, whole), 0);
  EXPECT_EQ(HistogramSimilarity(whole, whole), 0);
  // Aligning all of the whole inside its part has to match frames the part has not.
  EXPECT_LT(HistogramSimilarity(whole, part), -1e-3);
  // A clip that stays straight is further from the bending than the part is, and within range.
  const Eigen::MatrixXd still = *ComputeStrainHistograms(Frames(tube, 0, 3), 30, {});
  EXPECT_LT(HistogramSimilarity(whole, still), HistogramSimilarity(whole, part));
  EXPECT_GE(HistogramSimilarity(whole, still), -2);
  EXPECT_EQ(HistogramSimilarity(Eigen::MatrixXd(0, 16), whole), -2);
}

// Rows of random shares (each row sums to 1), some rows repeated so that DTW paths tie.
Eigen::MatrixXd RandomHistograms(int rows, int bins, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::MatrixXd h(rows, bins);
  for (int r = 0; r < rows; ++r) {
    if (r > 0 && u(rng) < 0.3) {
      h.row(r) = h.row(r - 1);
      continue;
    }
    for (int b = 0; b < bins; ++b) h(r, b) = std::floor(u(rng) * 4) / 4;  // coarse: ties
    if (h.row(r).sum() == 0) h(r, 0) = 1;
    h.row(r) /= h.row(r).sum();
  }
  return h;
}

TEST(StrainHistogramsTest, TheMatcherFollowsTheTracebacksPathBitForBitAndStopsOnlyBelowTheBar) {
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> rows(1, 30);
  int stopped = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Eigen::MatrixXd q = RandomHistograms(rows(rng), 4, rng);
    HistogramMatcher matcher(q);
    for (int k = 0; k < 4; ++k) {
      const Eigen::MatrixXd c = RandomHistograms(rows(rng), 4, rng);
      const double similarity = OracleSimilarity(q, c);
      EXPECT_EQ(matcher.Similarity(c), similarity) << "trial " << trial;  // the same path length
      EXPECT_EQ(HistogramSimilarity(q, c), similarity) << "trial " << trial;
      const double want = 1 + similarity / 2;
      EXPECT_EQ(HistogramAffinity(q, c), want) << "trial " << trial;
      const std::optional<double> got = matcher.Affinity(c);
      ASSERT_TRUE(got.has_value());
      EXPECT_EQ(*got, want) << "trial " << trial;
      for (double bar : {want - 0.05, want, want + 0.05}) {
        const std::optional<double> early = matcher.Affinity(c, bar);
        if (early.has_value()) {
          EXPECT_EQ(*early, want);
        } else {
          EXPECT_LT(want, bar) << "trial " << trial;
          ++stopped;
        }
      }
    }
  }
  EXPECT_GT(stopped, 0) << "the bound never stopped a hopeless candidate";
  // Real histograms, and the empty cases.
  const DeformingMesh tube = synthetic::Figure522Tube();
  const Eigen::MatrixXd whole = *ComputeStrainHistograms(tube, 30, {});
  const Eigen::MatrixXd part = whole.middleRows(20, 25);
  EXPECT_EQ(HistogramSimilarity(part, whole), OracleSimilarity(part, whole));
  EXPECT_EQ(HistogramSimilarity(whole, part), OracleSimilarity(whole, part));
  EXPECT_EQ(*HistogramMatcher(Eigen::MatrixXd(0, 16)).Affinity(whole), 0);
  EXPECT_EQ(HistogramMatcher(whole).Similarity(Eigen::MatrixXd(0, 16)), -2);
  EXPECT_EQ(HistogramSimilarity(whole, Eigen::MatrixXd::Constant(40, 8, 0.125)), -2);
}

TEST(StrainHistogramsTest, OptionsOutOfRangeAreNamed) {
  const DeformingMesh tube = synthetic::Figure522Tube();
  const auto error = [&](StrainHistogramOptions o, double fps = 30) {
    const absl::StatusOr<Eigen::MatrixXd> h = ComputeStrainHistograms(tube, fps, o);
    EXPECT_THAT(h, StatusIs(absl::StatusCode::kInvalidArgument));
    return std::string(h.status().message());
  };
  StrainHistogramOptions o;
  o.bins = 0;
  EXPECT_NE(error(o).find("bins"), std::string::npos);
  o = {};
  o.surface_smoothing_iterations = -1;
  EXPECT_NE(error(o).find("surface_smoothing_iterations"), std::string::npos);
  o = {};
  o.noise_sigma_factor = -0.5;
  EXPECT_NE(error(o).find("noise_sigma_factor"), std::string::npos);
  o = {};
  o.lag_seconds = -1;
  EXPECT_NE(error(o).find("lag_seconds"), std::string::npos);
  o = {};
  o.sigma = -0.1;
  EXPECT_NE(error(o).find("histogram sigma"), std::string::npos);
  o.sigma = std::nan("");
  EXPECT_NE(error(o).find("histogram sigma"), std::string::npos);
  EXPECT_NE(error({}, 0).find("frame_rate"), std::string::npos);
}

}  // namespace
}  // namespace gallop
