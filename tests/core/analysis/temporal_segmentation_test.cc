#include "core/analysis/temporal_segmentation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <random>
#include <vector>

namespace gallop {
namespace {

using ::testing::ElementsAre;

// A strain field whose frame p is poses[sequence[p]] (each pose one row vector).
StrainField FrameSequence(const std::vector<std::vector<float>>& poses,
                          const std::vector<int>& sequence) {
  StrainField field;
  const int n = static_cast<int>(poses.front().size());
  field.normalized.resize(static_cast<Eigen::Index>(sequence.size()), n);
  for (size_t p = 0; p < sequence.size(); ++p) {
    for (int i = 0; i < n; ++i) field.normalized(p, i) = poses[sequence[p]][i];
  }
  return field;
}

std::vector<int> Held(const std::vector<std::pair<int, int>>& pose_and_frames) {
  std::vector<int> sequence;
  for (const auto& [pose, frames] : pose_and_frames) sequence.insert(sequence.end(), frames, pose);
  return sequence;
}

TEST(TemporalSegmentationTest, DsEqualsTheBruteForceMeanOfPairDistances) {
  // 7 triangles: one Gram product; 9000: a short clip's product split over triangle chunks.
  for (const Eigen::Index n : {7, 9000}) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> unit(0, 1);
    VoxelMatrix frames(13, n);
    for (Eigen::Index k = 0; k < frames.size(); ++k) frames.data()[k] = unit(rng);
    const Eigen::MatrixXd ds = WithinSegmentDissimilarity(frames);
    ASSERT_EQ(ds.rows(), 13);
    ASSERT_EQ(ds.cols(), 13);
    for (int p = 0; p < 13; ++p) {
      EXPECT_EQ(ds(p, p), 0);
      for (int q = p + 1; q < 13; ++q) {
        double sum = 0;
        int pairs = 0;
        for (int a = p; a <= q; ++a) {
          for (int b = a + 1; b <= q; ++b) {
            sum += (frames.row(a).cast<double>() - frames.row(b).cast<double>()).norm();
            ++pairs;
          }
        }
        EXPECT_NEAR(ds(p, q), sum / pairs, 1e-9 * (1 + sum / pairs)) << n << ": " << p << ", " << q;
        EXPECT_EQ(ds(q, p), ds(p, q));
      }
    }
    // The split depends on the sizes only: the thread count changes no bit.
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    const Eigen::MatrixXd one = WithinSegmentDissimilarity(frames);
    omp_set_num_threads(3);
    const Eigen::MatrixXd three = WithinSegmentDissimilarity(frames);
    omp_set_num_threads(threads);
    EXPECT_EQ(one, three) << n;
    EXPECT_EQ(one, ds) << n;
  }
}

TEST(TemporalSegmentationTest, RepeatedFramesAreExactlyZeroApart) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> unit(0, 1);
  std::vector<std::vector<float>> poses(2, std::vector<float>(500));
  for (auto& pose : poses) {
    for (float& x : pose) x = unit(rng);
  }
  const Eigen::MatrixXd ds =
      WithinSegmentDissimilarity(FrameSequence(poses, Held({{0, 6}, {1, 6}})).normalized);
  EXPECT_EQ(ds(0, 5), 0);
  EXPECT_EQ(ds(6, 11), 0);
  EXPECT_GT(ds(5, 6), 1);
}

TEST(TemporalSegmentationTest, HeldPosesGiveTheirBoundaries) {
  // Three poses, pairwise distance 1, each held 20 frames. A window of 20 frames of one pose and
  // one of another has Ds = 20 / 210 = 0.095, so theta1 = 0.05 (rho = 0.05) keeps only pure runs.
  const std::vector<std::vector<float>> poses = {
      {0.70710678f, 0, 0}, {0, 0.70710678f, 0}, {0, 0, 0.70710678f}};
  const StrainField field = FrameSequence(poses, Held({{0, 20}, {1, 20}, {2, 20}}));
  TemporalOptions options;
  options.theta1 = 0.05;
  const TemporalSegmentation result = SegmentTemporally(field, options);
  EXPECT_THAT(result.boundaries, ElementsAre(0, 20, 40));
  EXPECT_THAT(result.segment_ds, ElementsAre(0, 0, 0));
  EXPECT_NEAR(result.max_ds, 1, 1e-6);
  EXPECT_NEAR(result.threshold, 0.05, 1e-7);
}

TEST(TemporalSegmentationTest, LongestQualifyingWindowWinsAtTheDefaultThreshold) {
  // Two poses 1 apart, 20 frames each: max Ds = 1 (two frames across the cut), and the whole
  // sequence has Ds = 400 / 780 = 0.513 < rho = 0.6, so the window search keeps it as one segment.
  const std::vector<std::vector<float>> poses = {{0, 0}, {1, 0}};
  const TemporalSegmentation result =
      SegmentTemporally(FrameSequence(poses, Held({{0, 20}, {1, 20}})));
  EXPECT_THAT(result.boundaries, ElementsAre(0));
  ASSERT_EQ(result.segment_ds.size(), 1u);
  EXPECT_NEAR(result.segment_ds[0], 400.0 / 780.0, 1e-6);
  // At theta1 = 0.5 the longest window under rho is 20 frames of one pose and 14 of the other
  // (Ds = 280 / 561 = 0.499; with 15, 300 / 595 = 0.504); [0,33] and [6,39] tie, the earlier wins.
  TemporalOptions options;
  options.theta1 = 0.5;
  EXPECT_THAT(SegmentTemporally(FrameSequence(poses, Held({{0, 20}, {1, 20}})), options).boundaries,
              ElementsAre(0, 34));
}

TEST(TemporalSegmentationTest, EqualLengthWindowsTieToTheSmallerDsThenTheEarlier) {
  // x0 -- x1 -- x2 on a line. Ds(0,2) = 4/3 = max Ds; rho = 0.8 * 4/3 admits only length 2.
  TemporalOptions options;
  options.theta1 = 0.8;
  options.theta2 = 0;
  const std::vector<std::vector<float>> equal = {{0}, {1}, {2}};
  EXPECT_THAT(SegmentTemporally(FrameSequence(equal, {0, 1, 2}), options).boundaries,
              ElementsAre(0, 2));
  const std::vector<std::vector<float>> closer_end = {{0}, {1}, {1.875f}};
  // Ds(0,2) = (1 + 0.875 + 1.875) / 3 = 1.25; rho = 1.0; [1,2] has the smaller Ds.
  EXPECT_THAT(SegmentTemporally(FrameSequence(closer_end, {0, 1, 2}), options).boundaries,
              ElementsAre(0, 1));
}

TEST(TemporalSegmentationTest, RangesWithNoQualifyingWindowBecomeSingleFrames) {
  const std::vector<std::vector<float>> line = {{0}, {1}, {2}, {3}, {4}};
  TemporalOptions options;
  options.theta1 = 0;  // rho = 0: no window qualifies
  options.theta2 = 0;  // and nothing is merged
  const TemporalSegmentation result =
      SegmentTemporally(FrameSequence(line, {0, 1, 2, 3, 4}), options);
  EXPECT_THAT(result.boundaries, ElementsAre(0, 1, 2, 3, 4));
  EXPECT_THAT(result.segment_ds, ElementsAre(0, 0, 0, 0, 0));
  EXPECT_EQ(result.num_segments_before_merge, 5);
}

TEST(TemporalSegmentationTest, ShortSegmentMergesIntoTheNeighbourWithTheSmallerMergedDs) {
  // 50 frames of A, one frame X, 49 frames of B; d(A,B) = 1. With theta1 = 0.01 the window
  // search isolates X; theta2 = 0.02 of 100 frames makes a one-frame segment short.
  TemporalOptions options;
  options.theta1 = 0.01;
  const std::vector<int> sequence = Held({{0, 50}, {2, 1}, {1, 49}});
  {
    // d(X,A) = 1, d(X,B) = 0.5: Ds(0,50) = 1/25.5 = 0.039 > Ds(50,99) = 0.5/50 = 0.01.
    const std::vector<std::vector<float>> poses = {{0, 0}, {1, 0}, {0.875f, 0.48412292f}};
    const TemporalSegmentation result = SegmentTemporally(FrameSequence(poses, sequence), options);
    EXPECT_EQ(result.num_segments_before_merge, 3);
    EXPECT_THAT(result.boundaries, ElementsAre(0, 50));
  }
  {
    // d(X,A) = 0.5, d(X,B) = 1: the left merge has the smaller Ds.
    const std::vector<std::vector<float>> poses = {{0, 0}, {1, 0}, {0.125f, 0.48412292f}};
    const TemporalSegmentation result = SegmentTemporally(FrameSequence(poses, sequence), options);
    EXPECT_EQ(result.num_segments_before_merge, 3);
    EXPECT_THAT(result.boundaries, ElementsAre(0, 51));
    EXPECT_NEAR(result.segment_ds[0], result.ds(0, 50), 0);
  }
}

TEST(TemporalSegmentationTest, MergingRepeatsUntilNoSegmentIsShort) {
  // Five poses far apart held 1, 1, 1, 1, 16 frames; theta2 = 0.15 of 20 frames = 3 frames.
  const std::vector<std::vector<float>> poses = {{0}, {10}, {20}, {30}, {40}};
  TemporalOptions options;
  options.theta1 = 0.001;
  options.theta2 = 0.15;
  const TemporalSegmentation result = SegmentTemporally(
      FrameSequence(poses, Held({{0, 1}, {1, 1}, {2, 1}, {3, 1}, {4, 16}})), options);
  // Frames 0-3 are single-frame segments: 0 joins 1 (no left neighbour), 2 joins 3 (Ds 10 < 13.3),
  // then [0,1] joins [2,3].
  EXPECT_THAT(result.boundaries, ElementsAre(0, 4));
  for (int k = 0; k < result.num_segments(); ++k) {
    const int end = k + 1 < result.num_segments() ? result.boundaries[k + 1] : 20;
    EXPECT_GE(end - result.boundaries[k], 3) << "segment " << k;
  }
}

// The window search of docs/method.md#temporal-segmentation as written: every length from the
// longest down, every start.
void DirectSearch(const Eigen::MatrixXd& ds, double rho, int a, int b, std::vector<int>* starts) {
  if (a > b) return;
  for (int len = b - a + 1; len >= 2; --len) {
    int best = -1;
    for (int p = a; p + len - 1 <= b; ++p) {
      const double v = ds(p, p + len - 1);
      if (v < rho && (best < 0 || v < ds(best, best + len - 1))) best = p;
    }
    if (best >= 0) {
      starts->push_back(best);
      DirectSearch(ds, rho, a, best - 1, starts);
      DirectSearch(ds, rho, best + len, b, starts);
      return;
    }
  }
  for (int p = a; p <= b; ++p) starts->push_back(p);
}

TEST(TemporalSegmentationTest, WindowSearchMatchesTheDirectScanOnRandomSequences) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> unit(0, 1);
  for (int trial = 0; trial < 20; ++trial) {
    // A random walk, so that windows of every length compete.
    VoxelMatrix frames(60, 5);
    frames.row(0).setZero();
    for (int p = 1; p < 60; ++p) {
      for (int i = 0; i < 5; ++i) frames(p, i) = frames(p - 1, i) + unit(rng) - 0.5f;
    }
    StrainField field;
    field.normalized = frames;
    TemporalOptions options;
    options.theta1 = 0.1 + 0.04 * trial;
    options.theta2 = 0;
    const TemporalSegmentation result = SegmentTemporally(field, options);
    std::vector<int> expected;
    DirectSearch(result.ds, result.threshold, 0, 59, &expected);
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(result.boundaries, expected) << "theta1 = " << options.theta1;
  }
}

TEST(TemporalSegmentationTest, IdenticalFramesGiveOneSegment) {
  const std::vector<std::vector<float>> poses = {{0.3f, 0.2f, 0.9f}};
  const TemporalSegmentation result = SegmentTemporally(FrameSequence(poses, Held({{0, 60}})));
  EXPECT_EQ(result.max_ds, 0);
  EXPECT_THAT(result.boundaries, ElementsAre(0));
  EXPECT_THAT(result.segment_ds, ElementsAre(0));
}

TEST(TemporalSegmentationTest, BoundariesPartitionALongNoisySequence) {
  std::mt19937 rng(9);
  std::normal_distribution<float> noise(0, 0.01f);
  std::vector<std::vector<float>> poses(6, std::vector<float>(40));
  std::uniform_real_distribution<float> unit(0, 1);
  for (auto& pose : poses) {
    for (float& x : pose) x = unit(rng);
  }
  StrainField field = FrameSequence(poses, Held({{0, 30}, {1, 45}, {2, 25}, {3, 40}, {4, 60}}));
  for (Eigen::Index k = 0; k < field.normalized.size(); ++k)
    field.normalized.data()[k] += noise(rng);
  TemporalOptions options;
  options.theta1 = 0.05;
  const TemporalSegmentation result = SegmentTemporally(field, options);
  EXPECT_THAT(result.boundaries, ElementsAre(0, 30, 75, 100, 140));
  for (int k = 0; k < result.num_segments(); ++k) {
    EXPECT_LT(result.segment_ds[k], result.threshold);
  }
}

}  // namespace
}  // namespace gallop
