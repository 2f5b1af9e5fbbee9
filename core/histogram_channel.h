// The histogram channel of the ranking score (MotionScore's histogram_affinity): how alike a
// query's per-frame strain histograms are to a candidate's. Two aligners, chosen by the model:
// with a frame codebook (MotionModelOptions::frame_codes > 0, docs/method.md#frame-codes) the
// histograms become code sequences (MotionModel::FrameCodes) and the channel is the
// Smith-Waterman rho of the two, O(M M') per candidate; without one it is the subsequence DTW
// of HistogramAffinity, O(M M' bins). The offline commands, the server and the retrieval
// benchmark all score through this, so they rank alike.
#ifndef GALLOP_CORE_HISTOGRAM_CHANNEL_H_
#define GALLOP_CORE_HISTOGRAM_CHANNEL_H_

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "core/analysis/strain_histograms.h"
#include "core/similarity/motion_model.h"

namespace gallop {

// One query against many candidates. Not thread-safe; one per thread.
class HistogramChannel {
 public:
  // Keeps a copy of `query` (frames x bins) of an animation at `frame_rate` frames per second.
  // `model` may be null (subsequence DTW) and must outlive this object; it decides the aligner
  // by has_frame_codes().
  HistogramChannel(const Eigen::MatrixXd& query, double frame_rate, const MotionModel* model);

  // Whether the channel aligns frame codes (else subsequence DTW).
  bool codes() const { return codes_; }

  // The affinity in [0, 1] of the query within `candidate` (an animation at `frame_rate`):
  // codes: delta_qc / sqrt(delta_qq delta_cc) of the code sequences' Smith-Waterman scores under
  // MotionModel::frame_scoring() (0 when a self-score is 0, e.g. an empty sequence); DTW:
  // HistogramAffinity, and with at_least > 0 it may give up early (nullopt) as
  // HistogramMatcher::Affinity says (`envelope`, ComputeHistogramEnvelope(candidate) or null,
  // lets it stop sooner). The codes always return a value and ignore the envelope.
  std::optional<double> Affinity(const Eigen::MatrixXd& candidate, double frame_rate,
                                 double at_least = 0, const HistogramEnvelope* envelope = nullptr);

  // An upper bound of Affinity(candidate, ...) from the candidate's envelope alone: DTW,
  // HistogramMatcher::AffinityBound; codes: 1 (not bounded).
  double AffinityBound(const HistogramEnvelope& envelope);
  // The same from HistogramMatcher::CoarseAffinityBound, O(bins); codes: 1.
  double CoarseAffinityBound(const HistogramEnvelope& envelope) const;

 private:
  const MotionModel* model_;
  bool codes_;
  std::optional<HistogramMatcher> matcher_;
  std::vector<int> query_codes_;
  double query_self_ = 0;
};

// HistogramChannel(q, q_rate, model).Affinity(c, c_rate), for one pair.
double HistogramChannelAffinity(const Eigen::MatrixXd& q, double q_rate, const Eigen::MatrixXd& c,
                                double c_rate, const MotionModel* model);

}  // namespace gallop

#endif  // GALLOP_CORE_HISTOGRAM_CHANNEL_H_
