// Per-bin envelopes of strain histograms. See histogram_envelope.h.
#include "core/analysis/histogram_envelope.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gallop {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// The largest float <= x, and the smallest float >= x.
float FloatBelow(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) > x ? std::nextafter(f, -kInf) : f;
}
float FloatAbove(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) < x ? std::nextafter(f, kInf) : f;
}

}  // namespace

HistogramEnvelope ComputeHistogramEnvelope(const Eigen::MatrixXd& histograms) {
  HistogramEnvelope envelope;
  envelope.rows = histograms.rows();
  envelope.bins = histograms.cols();
  envelope.bounds.resize(static_cast<size_t>(2 * envelope.bins));
  for (Eigen::Index b = 0; b < envelope.bins; ++b) {
    float lower = kInf, upper = -kInf;
    if (!histograms.col(b).allFinite()) {
      lower = -kInf;
      upper = kInf;
    } else if (envelope.rows > 0) {
      lower = FloatBelow(histograms.col(b).minCoeff());
      upper = FloatAbove(histograms.col(b).maxCoeff());
    }
    envelope.bounds[static_cast<size_t>(b)] = lower;
    envelope.bounds[static_cast<size_t>(envelope.bins + b)] = upper;
  }
  return envelope;
}

double EnvelopeDistance(const double* row, const HistogramEnvelope& envelope) {
  double sum = 0;
  for (Eigen::Index b = 0; b < envelope.bins; ++b) {
    const double lower = envelope.lower(b);
    const double upper = envelope.upper(b);
    const double q = row[b];
    // Written so that a NaN in the row propagates rather than counting as inside.
    const double gap = q < lower ? lower - q : (q > upper ? q - upper : (q == q ? 0.0 : q));
    sum += gap;
  }
  return sum;
}

}  // namespace gallop
