#include "core/analysis/spatiotemporal_segmentation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <utility>
#include <vector>

#include "core/mesh_topology.h"

namespace gallop {
namespace {

using ::testing::ElementsAre;

// A strip of n triangles (t, t+1, t+2): triangle t is adjacent to t-1 and t+1 only, so the
// voxel grid reads like the triangle x time plot of thesis Figure 5-6(b).
TriangleAdjacency Strip(int n) {
  TriangleMatrix t(n, 3);
  for (int i = 0; i < n; ++i) t.row(i) << i, i + 1, i + 2;
  return BuildTriangleAdjacency(t);
}

// A w x h grid of square cells, two triangles per cell: cell (x, y) holds triangles
// 2 (y w + x) (lower-right) and 2 (y w + x) + 1 (upper-left).
TriangleAdjacency Grid(int w, int h) {
  TriangleMatrix t(2 * w * h, 3);
  auto v = [w](int x, int y) { return y * (w + 1) + x; };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const int c = 2 * (y * w + x);
      t.row(c) << v(x, y), v(x + 1, y), v(x + 1, y + 1);
      t.row(c + 1) << v(x, y), v(x + 1, y + 1), v(x, y + 1);
    }
  }
  return BuildTriangleAdjacency(t);
}

// Normalized strains: 1 at the listed (triangle, frame) voxels, 0 elsewhere.
StrainField Labels(int frames, int triangles, const std::vector<std::pair<int, int>>& deformed) {
  StrainField field;
  field.normalized = VoxelMatrix::Zero(frames, triangles);
  for (const auto& [t, p] : deformed) field.normalized(p, t) = 1;
  return field;
}

TEST(SpatioTemporalSegmentationTest, RegionsJoinedLaterInTimeFormOneSegment) {
  // Figure 5-6(b): two separate regions at frame 2 meet at frame 3.
  const StrainField labels = Labels(5, 8, {{1, 2}, {5, 2}, {1, 3}, {2, 3}, {3, 3}, {4, 3}, {5, 3}});
  const SpatioTemporalSegmentation result = SegmentSpatioTemporally(labels, Strip(8));
  EXPECT_EQ(result.num_components, 1);
  EXPECT_EQ(result.deformed_voxels, 7);
  ASSERT_EQ(result.segments.size(), 1u);
  EXPECT_THAT(result.segments[0].triangles, ElementsAre(1, 2, 3, 4, 5));
  EXPECT_EQ(result.segments[0].first_frame, 2);
  EXPECT_EQ(result.segments[0].last_frame, 3);
  EXPECT_EQ(result.segments[0].deformed_voxels, 7);
  EXPECT_EQ(result.num_frames, 5);
  EXPECT_EQ(result.num_triangles, 8);
}

TEST(SpatioTemporalSegmentationTest, SameTrianglesAtSeparateTimesStaySeparate) {
  const StrainField labels = Labels(6, 5, {{2, 0}, {2, 1}, {3, 1}, {2, 3}, {2, 4}});
  const SpatioTemporalSegmentation result = SegmentSpatioTemporally(labels, Strip(5));
  ASSERT_EQ(result.segments.size(), 2u);
  EXPECT_THAT(result.segments[0].triangles, ElementsAre(2, 3));
  EXPECT_EQ(result.segments[0].first_frame, 0);
  EXPECT_EQ(result.segments[0].last_frame, 1);
  EXPECT_THAT(result.segments[1].triangles, ElementsAre(2));
  EXPECT_EQ(result.segments[1].first_frame, 3);
  EXPECT_EQ(result.segments[1].last_frame, 4);
  EXPECT_EQ(result.merge_rounds, 0);
}

TEST(SpatioTemporalSegmentationTest, RectanglesSharingAVoxelAreMergedTransitively) {
  // X: footprint {1,2} over [0,1]. Y: {2,3,4} over [1,2] -- shares voxel (2,1) with X's
  // rectangle though no deformed voxels touch. Z: {0,1} over [2,3] -- overlaps neither X nor Y,
  // only their union {1..4} x [0,2].
  const StrainField labels = Labels(5, 7,
                                    {{1, 0},
                                     {1, 1},
                                     {2, 0},  // X
                                     {4, 1},
                                     {4, 2},
                                     {3, 2},
                                     {2, 2},  // Y
                                     {0, 3},
                                     {0, 2},
                                     {1, 3}});  // Z
  const SpatioTemporalSegmentation result = SegmentSpatioTemporally(labels, Strip(7));
  EXPECT_EQ(result.num_components, 3);
  EXPECT_THAT(result.component_voxels, ElementsAre(3, 4, 3));
  ASSERT_EQ(result.segments.size(), 1u);
  EXPECT_THAT(result.segments[0].triangles, ElementsAre(0, 1, 2, 3, 4));
  EXPECT_EQ(result.segments[0].first_frame, 0);
  EXPECT_EQ(result.segments[0].last_frame, 3);
  EXPECT_EQ(result.segments[0].deformed_voxels, 10);
  EXPECT_GE(result.merge_rounds, 1);
}

TEST(SpatioTemporalSegmentationTest, DisjointFootprintsWithOverlappingSpansAreNotMerged) {
  const StrainField labels = Labels(4, 9, {{1, 0}, {1, 1}, {1, 2}, {6, 1}, {7, 1}, {7, 2}});
  const SpatioTemporalSegmentation result = SegmentSpatioTemporally(labels, Strip(9));
  ASSERT_EQ(result.segments.size(), 2u);
  EXPECT_THAT(result.segments[0].triangles, ElementsAre(1));
  EXPECT_THAT(result.segments[1].triangles, ElementsAre(6, 7));
}

TEST(SpatioTemporalSegmentationTest, MinSegmentVoxelsDropsSmallComponentsAndReportsThem) {
  const StrainField labels =
      Labels(4, 10, {{1, 0}, {5, 0}, {5, 1}, {6, 1}, {6, 2}, {9, 3}, {8, 3}});
  SpatioTemporalOptions options;
  options.min_segment_voxels = 3;
  const SpatioTemporalSegmentation result = SegmentSpatioTemporally(labels, Strip(10), options);
  EXPECT_EQ(result.num_components, 3);
  EXPECT_THAT(result.component_voxels, ElementsAre(1, 4, 2));
  EXPECT_EQ(result.dropped_components, 2);
  EXPECT_EQ(result.dropped_voxels, 3);
  EXPECT_EQ(result.deformed_voxels, 7);
  ASSERT_EQ(result.segments.size(), 1u);
  EXPECT_THAT(result.segments[0].triangles, ElementsAre(5, 6));
  // The default keeps every component (the thesis).
  EXPECT_EQ(SegmentSpatioTemporally(labels, Strip(10)).segments.size(), 3u);
}

TEST(SpatioTemporalSegmentationTest, TauSIsAnInclusiveThreshold) {
  StrainField field = Labels(2, 3, {});
  field.normalized(0, 0) = 0.5f;
  field.normalized(1, 2) = 0.49f;
  const SpatioTemporalSegmentation result = SegmentSpatioTemporally(field, Strip(3));
  ASSERT_EQ(result.segments.size(), 1u);
  EXPECT_THAT(result.segments[0].triangles, ElementsAre(0));
  SpatioTemporalOptions options;
  options.tau_s = 0.45;
  EXPECT_EQ(SegmentSpatioTemporally(field, Strip(3), options).segments.size(), 2u);
}

TEST(SpatioTemporalSegmentationTest, SegmentsAreOrderedByFirstFrameThenSmallestTriangle) {
  const StrainField labels = Labels(5, 12, {{9, 1}, {3, 1}, {7, 0}, {0, 3}, {11, 1}});
  const SpatioTemporalSegmentation result = SegmentSpatioTemporally(labels, Strip(12));
  ASSERT_EQ(result.segments.size(), 5u);
  std::vector<std::pair<int, int>> order;
  for (const auto& s : result.segments) order.emplace_back(s.first_frame, s.triangles.front());
  EXPECT_THAT(order, ElementsAre(std::pair(0, 7), std::pair(1, 3), std::pair(1, 9),
                                 std::pair(1, 11), std::pair(3, 0)));
}

TEST(SpatioTemporalSegmentationTest, NoDeformedVoxelGivesNoSegment) {
  const SpatioTemporalSegmentation result = SegmentSpatioTemporally(Labels(3, 4, {}), Strip(4));
  EXPECT_TRUE(result.segments.empty());
  EXPECT_EQ(result.num_components, 0);
  EXPECT_EQ(result.deformed_voxels, 0);
}

// The ring of 8 cells around cell (2,2) of a 5 x 5 grid, at frames 0 and 1.
std::vector<std::pair<int, int>> RingAroundCentre() {
  std::vector<std::pair<int, int>> voxels;
  for (int y = 1; y <= 3; ++y) {
    for (int x = 1; x <= 3; ++x) {
      if (x == 2 && y == 2) continue;
      for (int p = 0; p < 2; ++p) {
        voxels.emplace_back(2 * (y * 5 + x), p);
        voxels.emplace_back(2 * (y * 5 + x) + 1, p);
      }
    }
  }
  return voxels;
}

TEST(SpatioTemporalSegmentationTest, FillHolesAddsSmallEnclosedRegionsOnly) {
  const StrainField labels = Labels(3, 50, RingAroundCentre());
  const SpatioTemporalSegmentation plain = SegmentSpatioTemporally(labels, Grid(5, 5));
  ASSERT_EQ(plain.segments.size(), 1u);
  EXPECT_EQ(plain.segments[0].triangles.size(), 16u);
  EXPECT_EQ(plain.filled_triangles, 0);

  SpatioTemporalOptions options;
  options.fill_holes_fraction = 0.05;  // holes of up to 2 of the 50 triangles
  const SpatioTemporalSegmentation filled = SegmentSpatioTemporally(labels, Grid(5, 5), options);
  ASSERT_EQ(filled.segments.size(), 1u);
  // The centre cell (triangles 24, 25) is filled; the 32-triangle outside is not.
  EXPECT_EQ(filled.segments[0].triangles.size(), 18u);
  EXPECT_THAT(filled.segments[0].triangles, ::testing::Contains(24));
  EXPECT_THAT(filled.segments[0].triangles, ::testing::Contains(25));
  EXPECT_EQ(filled.filled_triangles, 2);
  EXPECT_EQ(filled.segments[0].deformed_voxels, 32);

  options.fill_holes_fraction = 0.02;  // floor(0.02 * 50) = 1: the 2-triangle hole stays open
  EXPECT_EQ(SegmentSpatioTemporally(labels, Grid(5, 5), options).segments[0].triangles.size(), 16u);
}

TEST(SpatioTemporalSegmentationTest, FilledHoleMergesTheSegmentInsideIt) {
  // The ring over [0,1] keeps one corner cell (1,1) deformed at frame 2; a lone voxel of the
  // centre cell at frame 2 touches no deformed voxel, so it is a component of its own.
  std::vector<std::pair<int, int>> voxels = RingAroundCentre();
  voxels.emplace_back(2 * (1 * 5 + 1), 2);
  voxels.emplace_back(24, 2);
  const StrainField labels = Labels(4, 50, voxels);
  const SpatioTemporalSegmentation plain = SegmentSpatioTemporally(labels, Grid(5, 5));
  EXPECT_EQ(plain.num_components, 2);
  EXPECT_EQ(plain.segments.size(), 2u);

  SpatioTemporalOptions options;
  options.fill_holes_fraction = 0.05;
  const SpatioTemporalSegmentation filled = SegmentSpatioTemporally(labels, Grid(5, 5), options);
  ASSERT_EQ(filled.segments.size(), 1u);
  EXPECT_EQ(filled.segments[0].triangles.size(), 18u);
  EXPECT_EQ(filled.segments[0].first_frame, 0);
  EXPECT_EQ(filled.segments[0].last_frame, 2);
  EXPECT_EQ(filled.segments[0].deformed_voxels, 34);
}

}  // namespace
}  // namespace gallop
