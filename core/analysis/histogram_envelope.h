// A compact summary of one animation's strain histograms that bounds every L1 distance to its
// rows from below without reading them: per bin, the smallest and the largest share over the
// rows (the envelope of LB_Keogh, taken over the whole sequence since a subsequence DTW may place
// a query row against any candidate row). HistogramMatcher turns it into an upper bound of
// HistogramAffinity (docs/method.md#the-exact-cascade), which is how the server's cascade skips
// the subsequence DTW of candidates whose score cannot reach the k best. Cost: O(rows x bins) to
// build, O(bins) per query row to use; 8 x bins bytes of floats.
#ifndef GALLOP_CORE_ANALYSIS_HISTOGRAM_ENVELOPE_H_
#define GALLOP_CORE_ANALYSIS_HISTOGRAM_ENVELOPE_H_

#include <Eigen/Core>
#include <vector>

namespace gallop {

struct HistogramEnvelope {
  // Rows and bins of the histograms it summarises (0 x 0 for none).
  Eigen::Index rows = 0;
  Eigen::Index bins = 0;
  // bounds[b] <= every row's bin b <= bounds[bins + b], rounded outwards to float (so the floats
  // still enclose the doubles). A bin holding a non-finite value gets [-inf, +inf]: no bound.
  std::vector<float> bounds;

  float lower(Eigen::Index b) const { return bounds[static_cast<size_t>(b)]; }
  float upper(Eigen::Index b) const { return bounds[static_cast<size_t>(bins + b)]; }
};

// The envelope of `histograms` (frames x bins, any values).
HistogramEnvelope ComputeHistogramEnvelope(const Eigen::MatrixXd& histograms);

// A lower bound of sum_b |row[b] - c[b]| over every row c inside `envelope`: sum_b of the
// distance of row[b] to [lower(b), upper(b)], added in bin order. Exact in floating point, not
// only in real numbers: each term is at most the rounded |row[b] - c[b]| (rounding is monotone),
// and a sum of smaller terms in the same order rounds to no more. `row` holds envelope.bins
// values; a NaN among them gives NaN.
double EnvelopeDistance(const double* row, const HistogramEnvelope& envelope);

}  // namespace gallop

#endif  // GALLOP_CORE_ANALYSIS_HISTOGRAM_ENVELOPE_H_
