// Per-frame strain histograms: a motion descriptor that does not depend on where a clip starts,
// compared by subsequence DTW. The issue "Similarity" names them as the retrieval baseline (one
// frame back, unfiltered); with the default method's surface filter and noise floor and a
// previous pose some tenths of a second back they are a strong descriptor of their own
// (docs/benchmarks.md#retrieval-quality). Cost: one ComputeStrain() plus O(M N) to bin; comparing
// two clips of M and M' frames costs O(M M' bins).
#ifndef GALLOP_CORE_ANALYSIS_STRAIN_HISTOGRAMS_H_
#define GALLOP_CORE_ANALYSIS_STRAIN_HISTOGRAMS_H_

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/analysis/histogram_envelope.h"
#include "core/types.h"

namespace gallop {

struct StrainHistogramOptions {
  // Equal bins of normalised strain s_hat in [0, 1), >= 1. Default 16.
  int bins = 16;
  // As StrainOptions::surface_smoothing_iterations and ::noise_sigma_factor (>= 0). Default 0,
  // the baseline's unfiltered strains.
  int surface_smoothing_iterations = 0;
  double noise_sigma_factor = 0;
  // As StrainOptions::surface_smoothing_edge (finite, >= 0). Default 0: iterations fixed.
  double surface_smoothing_edge = 0;
  // When > 0, a mesh at least twice as fine as this (a mean edge as a fraction of the body's
  // size, as CoarsenedMesh measures it) has its histograms taken on CoarsenedMesh(mesh,
  // coarsen_edge), so that vertex noise of one size relative to the body weighs alike at every
  // resolution. Finite, >= 0. Default 0: every mesh as it is.
  double coarsen_edge = 0;
  // Each triangle counts by its share of the surface area in the row's frame rather than as one
  // triangle in N: the rows then describe the surface, whatever its triangulation, where a mesh
  // with finer triangles on its head would otherwise let the head outweigh the body. Each row
  // still depends on its frame and the one a lag back only. Default false: every triangle 1/N
  // (the baseline).
  bool area_weighted = false;
  // Each frame's strain is taken against the pose this many seconds earlier (at least one
  // frame; between frames the metrics are interpolated). 0 = one frame back. >= 0.
  double lag_seconds = 0;
  // As StrainOptions::fixed_sigma: 0 = each clip's own sigma (the baseline). With the clip's own
  // sigma a crop's histograms differ from its source's rows at the same frames; one width for
  // every clip keeps them (docs/benchmarks.md#retrieval-quality). Finite, >= 0.
  double sigma = 0;

  bool operator==(const StrainHistogramOptions&) const = default;
};

// Row p - f (p = f .. M - 1, f = FirstHistogramFrame(M, lag in frames)) holds the histogram of
// frame p's normalised previous-pose strains over the triangles, as fractions of the triangles
// or, with area_weighted, of frame p's surface area (each row sums to 1). Frames before f have no
// pose a whole lag back and get no row, so a clip cut from a longer one has the longer one's rows
// (up to the clip's own normalisation) rather than warm-up rows of its own. Invariant to rigid
// motion and uniform scale of the whole animation. Errors: INVALID_ARGUMENT naming the option out
// of range, or a frame_rate that is not > 0.
absl::StatusOr<Eigen::MatrixXd> ComputeStrainHistograms(const DeformingMesh& mesh,
                                                        double frame_rate,
                                                        const StrainHistogramOptions& options = {});

// The bin of a normalised strain s_hat in [0, 1] among `bins` (>= 1) equal bins; any other
// value, NaN included, goes to the nearest end bin, so the result is always in [0, bins).
int HistogramBin(float s_hat, int bins);

// The first frame with a histogram row: ceil(lag_frames) (lag_frames >= 1), but at most M - 1 so
// that a clip shorter than the lag keeps one row (its last frame against frame 0). 1 when M < 2.
int FirstHistogramFrame(int num_frames, double lag_frames);

// What the rows of ComputeStrainHistograms mean, for stored histograms: 2 since frames before a
// whole lag got no row (1: every frame after the first had one).
inline constexpr int kStrainHistogramsVersion = 2;

// How alike query histograms q are to some contiguous part of c (both with the same number of
// columns): minus the mean L1 distance between aligned rows along the subsequence-DTW path that
// aligns every row of q (AlignSubsequenceDtw). In [-2, 0]; 0 when q equals a contiguous run of
// c's rows. Not symmetric: a short c is not searched for inside a long q. -2 when either is
// empty or their columns differ. Subsequence DTW lets a cropped query find its place in the source;
// the two-sided AlignDtw would let a constant entry (a standing animal) absorb the query's still
// frames at zero cost.
double HistogramSimilarity(const Eigen::MatrixXd& q, const Eigen::MatrixXd& c);

// HistogramSimilarity mapped onto [0, 1] as 1 - the mean total-variation distance between aligned
// rows (half the L1 distance of two distributions): 1 when q equals a contiguous run of c's
// rows, 0 when no aligned pair shares any bin. The scale rho lives on, so the two can be mixed.
double HistogramAffinity(const Eigen::MatrixXd& q, const Eigen::MatrixXd& c);

// The subsequence DTW behind HistogramSimilarity and HistogramAffinity, for one query against
// many candidates without allocating per candidate, and able to stop early. It runs row by row of
// the query, keeping two rows of accumulated cost and path length (the length the traceback of
// AlignSubsequenceDtw would find: the same tie-breaking, so the mean is the one of that path), so
// memory is O(candidate frames). Not thread-safe; one per thread.
class HistogramMatcher {
 public:
  // Keeps a copy of `query`.
  explicit HistogramMatcher(const Eigen::MatrixXd& query);

  // HistogramSimilarity(query, c).
  double Similarity(const Eigen::MatrixXd& c);

  // HistogramAffinity(query, c). With at_least > 0: nullopt as soon as the affinity is proven
  // below at_least (every path crosses each query row and costs only grow, so the cheapest cell
  // of a row bounds the final mean cost from below). `envelope`, when given, must be
  // ComputeHistogramEnvelope(c): it bounds the rows not yet reached too, so the DTW stops
  // sooner; the value returned is the same.
  std::optional<double> Affinity(const Eigen::MatrixXd& c, double at_least = 0,
                                 const HistogramEnvelope* envelope = nullptr);

  // An upper bound in [0, 1] of Affinity(c) for every c whose envelope is `envelope`
  // (ComputeHistogramEnvelope(c)), from the envelope alone: O(query rows x bins) instead of the
  // DTW's O(query rows x c's rows x bins). 0 (exactly the affinity) when either side is empty or
  // the bin counts differ; 1 when the envelope or the query holds a NaN.
  double AffinityBound(const HistogramEnvelope& envelope);
  // A coarser upper bound in O(bins), with the same contract: every query row's distance to the
  // envelope is at least the distance between the query's own per-bin range and the envelope's.
  double CoarseAffinityBound(const HistogramEnvelope& envelope) const;

 private:
  // The mean L1 cost along the path; 2 when either side is empty or the bin counts differ;
  // nullopt as Affinity says.
  std::optional<double> MeanCost(const Eigen::MatrixXd& c, double at_least,
                                 const HistogramEnvelope* envelope);
  // floor_[i] = EnvelopeDistance(query row i, envelope), i < rows_.
  void FillFloors(const HistogramEnvelope& envelope);

  Eigen::Index rows_;
  Eigen::Index bins_;
  std::vector<double> query_;                      // row-major: each query row's bins side by side
  std::vector<double> query_lower_, query_upper_;  // per bin, over the query's rows
  std::vector<double> distance_;
  std::vector<double> floor_;  // per query row, as FillFloors says
  std::vector<double> cost_[2];
  std::vector<int> length_[2];
};

// The ranges ComputeStrainHistograms checks, without a mesh (the histogram entries of the option
// table, core/option_table.h): bins in [1, 256], surface_smoothing_iterations >= 0,
// noise_sigma_factor, surface_smoothing_edge, coarsen_edge, lag_seconds and sigma finite and
// >= 0.
// INVALID_ARGUMENT naming the option otherwise.
absl::Status ValidateStrainHistogramOptions(const StrainHistogramOptions& options);

}  // namespace gallop

#endif  // GALLOP_CORE_ANALYSIS_STRAIN_HISTOGRAMS_H_
