// Temporal segmentation (SPEC.md section 2, thesis section 4.2): frames are vectors of
// normalized rest-pose strains; A(p,q) = ||s_p - s_q||_2 from one Gram matrix; the within-segment
// dissimilarity Ds(p,q) (mean of A over all pairs inside [p,q]) comes from 2-D prefix sums in
// O(M^2); windows are taken longest first under rho = theta1 * max Ds, recursively, and segments
// shorter than theta2 * M frames are merged into the neighbour giving the smaller merged Ds.
#ifndef GALLOP_CORE_TEMPORAL_SEGMENTATION_H_
#define GALLOP_CORE_TEMPORAL_SEGMENTATION_H_

#include <Eigen/Core>
#include <vector>

#include "core/strain.h"

namespace gallop {

struct TemporalOptions {
  // rho = theta1 * max Ds; a window is a segment candidate when Ds < rho. In [0, 1]. Default 0.6.
  double theta1 = 0.6;
  // Segments shorter than theta2 * M frames are merged into a neighbour. In [0, 1]. Default 0.02.
  double theta2 = 0.02;
};

struct TemporalSegmentation {
  // First frame of each segment, ascending; boundaries[0] == 0. Segment k covers
  // [boundaries[k], boundaries[k+1] - 1] (the last one ends at M - 1).
  std::vector<int> boundaries;
  // Ds of each segment (0 for a single-frame segment).
  std::vector<double> segment_ds;
  // M x M within-segment dissimilarity, Ds(p,q) for p < q mirrored to q > p; diagonal 0.
  Eigen::MatrixXd ds;
  // The threshold rho used.
  double threshold = 0;
  TemporalOptions options;

  int num_segments() const { return static_cast<int>(boundaries.size()); }
};

// `strain` must hold rest-pose strains (its normalized matrix is used).
TemporalSegmentation SegmentTemporally(const StrainField& strain,
                                       const TemporalOptions& options = {});

}  // namespace gallop

#endif  // GALLOP_CORE_TEMPORAL_SEGMENTATION_H_
