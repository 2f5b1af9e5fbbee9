// The histogram channel: frame-code Smith-Waterman or subsequence DTW. See histogram_channel.h.
#include "core/histogram_channel.h"

#include <cmath>

#include "core/similarity/alignment.h"

namespace gallop {

HistogramChannel::HistogramChannel(const Eigen::MatrixXd& query, double frame_rate,
                                   const MotionModel* model)
    : model_(model), codes_(model != nullptr && model->has_frame_codes()) {
  if (codes_) {
    query_codes_ = model_->FrameCodes(query, frame_rate);
    query_self_ = SmithWatermanScore(query_codes_, query_codes_, model_->frame_scoring());
  } else {
    matcher_.emplace(query);
  }
}

std::optional<double> HistogramChannel::Affinity(const Eigen::MatrixXd& candidate,
                                                 double frame_rate, double at_least,
                                                 const HistogramEnvelope* envelope) {
  if (!codes_) return matcher_->Affinity(candidate, at_least, envelope);
  const std::vector<int> codes = model_->FrameCodes(candidate, frame_rate);
  const ScoringScheme& scoring = model_->frame_scoring();
  const double self = SmithWatermanScore(codes, codes, scoring);
  if (!(query_self_ > 0 && self > 0)) return 0.0;
  // The expression of ComputeSimilarity's rho.
  return SmithWatermanScore(query_codes_, codes, scoring) / std::sqrt(query_self_ * self);
}

double HistogramChannel::AffinityBound(const HistogramEnvelope& envelope) {
  return codes_ ? 1.0 : matcher_->AffinityBound(envelope);
}

double HistogramChannel::CoarseAffinityBound(const HistogramEnvelope& envelope) const {
  return codes_ ? 1.0 : matcher_->CoarseAffinityBound(envelope);
}

double HistogramChannelAffinity(const Eigen::MatrixXd& q, double q_rate, const Eigen::MatrixXd& c,
                                double c_rate, const MotionModel* model) {
  return *HistogramChannel(q, q_rate, model).Affinity(c, c_rate);
}

}  // namespace gallop
