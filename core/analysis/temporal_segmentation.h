// Temporal segmentation (docs/method.md#temporal-segmentation, thesis section 4.2): frames are
// vectors of normalized rest-pose strains; A(p,q) = ||s_p - s_q||_2 from one Gram matrix; the
// within-segment dissimilarity Ds(p,q) (mean of A over all pairs inside [p,q]) comes from 2-D
// prefix sums in O(M^2); windows are taken longest first under rho = theta1 * max Ds, recursively,
// and segments shorter than theta2 * M frames are merged into the neighbour giving the smaller
// merged Ds. Cost: the Gram matrix O(M^2 N) (Eigen GEMM), everything else O(M^2) time and memory.
#ifndef GALLOP_CORE_ANALYSIS_TEMPORAL_SEGMENTATION_H_
#define GALLOP_CORE_ANALYSIS_TEMPORAL_SEGMENTATION_H_

#include <Eigen/Core>
#include <vector>

#include "core/analysis/strain.h"

namespace gallop {

struct TemporalOptions {
  // rho = theta1 * max Ds; a window is a segment candidate when Ds < rho. In [0, 1]. Default 0.6.
  double theta1 = 0.6;
  // Segments shorter than theta2 * M frames are merged into a neighbour. In [0, 1]. Default 0.02.
  double theta2 = 0.02;

  bool operator==(const TemporalOptions&) const = default;
};

struct TemporalSegmentation {
  // First frame of each segment, ascending; boundaries[0] == 0. Segment k covers
  // [boundaries[k], boundaries[k+1] - 1] (the last one ends at M - 1).
  std::vector<int> boundaries;
  // Ds of each segment (0 for a single-frame segment).
  std::vector<double> segment_ds;
  // M x M within-segment dissimilarity, Ds(p,q) for p < q mirrored to q > p; diagonal 0.
  Eigen::MatrixXd ds;
  // The threshold rho used, and max Ds over all windows of two frames or more.
  double threshold = 0;
  double max_ds = 0;
  // Segments the window search produced, before the theta2 merging.
  int num_segments_before_merge = 0;
  TemporalOptions options;

  int num_segments() const { return static_cast<int>(boundaries.size()); }
};

// Segments the frames of strain.normalized (M x N, M >= 1); `strain` should hold rest-pose
// strains. Decisions the thesis leaves open: when max Ds == 0 (every frame alike) the result is
// one segment, since no window can satisfy Ds < rho = 0; the theta2 merging takes the shortest
// short segment first (ties: the earliest) and, when both merged Ds are equal, the left
// neighbour. Squared frame distances below the Gram product's rounding level
// (8 N epsilon (|x|^2 + |y|^2)) read 0, so repeated frames have A == 0 exactly.
// Deterministic; thread-safe.
TemporalSegmentation SegmentTemporally(const StrainField& strain,
                                       const TemporalOptions& options = {});

// The M x M within-segment dissimilarity of docs/method.md#temporal-segmentation for frame vectors
// `frames` (M x N, one row per frame): Ds(p,q) = mean of ||x_n - x_m|| over p <= n < m <= q,
// mirrored, diagonal 0. SegmentTemporally uses it; exposed for inspection and tests.
Eigen::MatrixXd WithinSegmentDissimilarity(const VoxelMatrix& frames);

}  // namespace gallop

#endif  // GALLOP_CORE_ANALYSIS_TEMPORAL_SEGMENTATION_H_
