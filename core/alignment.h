// Sequence alignment of key-frame label sequences (SPEC.md section 6, thesis sections 5.4.2 and
// 5.5): Smith-Waterman local alignment with a substitution (affinity) matrix and a linear gap
// cost, O(|a| |b|) time; the similarity rho = d_AB / sqrt(d_AA d_BB); and DTW / mDTW over a
// key-frame distance matrix as the comparison aligners of section 5.6.2.
#ifndef GALLOP_CORE_ALIGNMENT_H_
#define GALLOP_CORE_ALIGNMENT_H_

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "absl/types/span.h"

namespace gallop {

struct ScoringScheme {
  // K x K substitution scores between labels (the cluster affinity theta_kl = mean(D) - D_kl).
  Eigen::MatrixXd substitution;
  // Cost epsilon > 0 of each unmatched label inside the alignment (beta * mean(D)).
  double gap = 1;
};

}  // namespace gallop

#endif  // GALLOP_CORE_ALIGNMENT_H_
