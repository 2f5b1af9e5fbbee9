// Scoring schemes and label sequences for the alignment tests and benchmarks, header-only.
#ifndef GALLOP_TESTS_SCORING_SUPPORT_H_
#define GALLOP_TESTS_SCORING_SUPPORT_H_

#include <Eigen/Core>
#include <random>
#include <vector>

#include "core/similarity/alignment.h"

namespace gallop {

// The thesis' scoring: affinity mean(D) - D_kl between K random cluster centres (coordinates
// uniform in [-1, 1]^dims), gap mean(D) / 6.
inline ScoringScheme ClusterScoring(int k, std::mt19937& rng, int dims = 3) {
  std::uniform_real_distribution<double> coord(-1.0, 1.0);
  Eigen::MatrixXd centres(k, dims);
  for (int r = 0; r < k; ++r) {
    for (int c = 0; c < dims; ++c) centres(r, c) = coord(rng);
  }
  Eigen::MatrixXd d(k, k);
  for (int r = 0; r < k; ++r) {
    for (int c = 0; c < k; ++c) d(r, c) = (centres.row(r) - centres.row(c)).norm();
  }
  ScoringScheme s;
  s.substitution = Eigen::MatrixXd::Constant(k, k, d.mean()) - d;
  s.gap = d.mean() / 6;
  return s;
}

// `length` labels uniform in [0, k).
inline std::vector<int> RandomLabels(int length, int k, std::mt19937& rng) {
  std::uniform_int_distribution<int> label(0, k - 1);
  std::vector<int> v(length);
  for (int& l : v) l = label(rng);
  return v;
}

}  // namespace gallop

#endif  // GALLOP_TESTS_SCORING_SUPPORT_H_
