// Gumbel fits and search E-values. See significance.h.
#include "core/similarity/significance.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace gallop {
namespace {

// The scale equation of the maximum-likelihood fit of a Gumbel distribution of minima to y:
// g(b) = b - (sum y e^(y/b) / sum e^(y/b) - mean(y)), increasing in b, its root the ML scale.
// Shifting y leaves g unchanged; `y` is centred on its maximum so the exponentials stay in
// (0, 1].
double ScaleEquation(absl::Span<const double> y, double mean, double b) {
  double weight = 0, weighted = 0;
  for (double v : y) {
    const double e = std::exp(v / b);
    weight += e;
    weighted += v * e;
  }
  return b - (weighted / weight - mean);
}

}  // namespace

absl::StatusOr<GumbelFit> FitGumbel(absl::Span<const double> samples) {
  const int n = static_cast<int>(samples.size());
  if (n < 3) {
    return absl::FailedPreconditionError(
        absl::StrCat("a Gumbel fit needs at least 3 scores, got ", n));
  }
  double lo = HUGE_VAL, hi = -HUGE_VAL, sum = 0;
  for (double s : samples) {
    if (!std::isfinite(s)) return absl::InvalidArgumentError("a score to fit is not finite");
    lo = std::min(lo, s);
    hi = std::max(hi, s);
    sum += s;
  }
  if (!(hi > lo)) return absl::FailedPreconditionError("the scores to fit are all equal");
  // Fit the minima of y = -x (for which the ML equations take the stable form with e^(y/b)),
  // then map back: a Gumbel of maxima of x is a Gumbel of minima of -x.
  std::vector<double> y(samples.size());
  double y_max = -HUGE_VAL;
  for (size_t i = 0; i < samples.size(); ++i) y_max = std::max(y_max, -samples[i]);
  for (size_t i = 0; i < samples.size(); ++i) y[i] = -samples[i] - y_max;  // <= 0
  const double y_mean = -sum / n - y_max;
  // g is increasing in b; bracket its root between a tiny and a generous multiple of the range.
  const double range = hi - lo;
  double a = 1e-9 * range, b = 10 * range;
  for (int it = 0; it < 200 && b - a > 1e-12 * range; ++it) {
    const double mid = 0.5 * (a + b);
    (ScaleEquation(y, y_mean, mid) > 0 ? b : a) = mid;
  }
  const double scale = 0.5 * (a + b);
  double weight = 0;
  for (double v : y) weight += std::exp(v / scale);
  // Minima of y: location_y = b log(mean e^(y/b)) (plus the centring); maxima of x = -y.
  const double location_y = scale * std::log(weight / n) + y_max;
  GumbelFit fit;
  fit.location = -location_y;
  fit.scale = scale;
  fit.samples = n;
  return fit;
}

double GumbelSurvival(const GumbelFit& fit, double s) {
  const double z = (s - fit.location) / fit.scale;
  // 1 - exp(-exp(-z)), written with expm1 so that tiny tails keep their digits.
  return std::clamp(-std::expm1(-std::exp(-z)), 0.0, 1.0);
}

double ChanceScale(double bounded_score) {
  return -std::log1p(-std::min(bounded_score, 1.0 - 1e-9));
}

absl::StatusOr<SearchSignificance> SearchEValues(absl::Span<const double> scores) {
  const double n = static_cast<double>(scores.size());
  std::vector<char> in_null(scores.size(), 1);
  SearchSignificance result;
  for (int round = 0; round < kMaxFitRounds; ++round) {
    std::vector<double> null;
    for (size_t i = 0; i < scores.size(); ++i) {
      if (in_null[i]) null.push_back(scores[i]);
    }
    if (static_cast<int>(null.size()) < kMinNullScores) {
      return absl::FailedPreconditionError(
          absl::StrCat("E-values need at least ", kMinNullScores, " unrelated scores; ",
                       null.size(), " of ", scores.size(), " remain after excluding hits"));
    }
    absl::StatusOr<GumbelFit> fit = FitGumbel(null);
    if (!fit.ok()) return fit.status();
    result.fit = *fit;
    bool changed = false;
    for (size_t i = 0; i < scores.size(); ++i) {
      if (in_null[i] && n * GumbelSurvival(*fit, scores[i]) < 0.01) {
        in_null[i] = 0;
        changed = true;
      }
    }
    if (!changed) break;
  }
  result.e_values.resize(scores.size());
  for (size_t i = 0; i < scores.size(); ++i) {
    result.e_values[i] = n * GumbelSurvival(result.fit, scores[i]);
    result.excluded += !in_null[i];
  }
  return result;
}

}  // namespace gallop
