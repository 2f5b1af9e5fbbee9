// Significance of search scores: how many unrelated animations would score at least this well
// by chance. Local-alignment scores of unrelated sequences follow an extreme-value (Gumbel)
// distribution; as FASTA's library statistics do, the distribution is fitted to the scores of
// the query against the searched corpus itself, where most members are unrelated to it, after
// excluding the members that are clear outliers of the fit (the hits). The E-value of a score s
// in a corpus of n members is n P(S >= s): the expected number of unrelated members scoring at
// least s. E < 0.01 is a hit a user can trust; E near n is what chance gives. Cost: O(n) per fit
// round, at most kMaxFitRounds rounds.
#ifndef GALLOP_CORE_SIMILARITY_SIGNIFICANCE_H_
#define GALLOP_CORE_SIMILARITY_SIGNIFICANCE_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace gallop {

// A Gumbel distribution of maxima: P(S < s) = exp(-exp(-(s - location) / scale)).
struct GumbelFit {
  double location = 0;
  double scale = 1;  // > 0
  int samples = 0;   // scores the fit was made on
};

// Maximum-likelihood fit of a Gumbel distribution of maxima to `samples` (finite). Errors:
// FAILED_PRECONDITION when there are fewer than 3 samples or their spread is 0 (no distribution
// to fit); INVALID_ARGUMENT for a non-finite sample.
absl::StatusOr<GumbelFit> FitGumbel(absl::Span<const double> samples);

// P(S >= s) under `fit`, in [0, 1].
double GumbelSurvival(const GumbelFit& fit, double s);

// The scale on which scores bounded by 1 (rho, the fused score; 1 = identical motion) are fitted:
// -ln(1 - score). Their upper tail is thinner than a Gumbel's, so a fit on the scores themselves
// overstates how often chance comes close to 1; stretched towards infinity at 1, the tail decays
// about exponentially, as the Gumbel's does. Monotone, so E-values fall as scores rise. Scores
// above 1 - 1e-9 count as 1 - 1e-9, so identical motions stay finite outliers of the fit.
double ChanceScale(double bounded_score);

// Fewest scores left after excluding hits for which a search's statistics are reported.
inline constexpr int kMinNullScores = 20;
// Rounds of hit exclusion and refitting.
inline constexpr int kMaxFitRounds = 5;

struct SearchSignificance {
  GumbelFit fit;
  // Per score, in the input order: scores.size() x GumbelSurvival(fit, score).
  std::vector<double> e_values;
  // Scores excluded from the final fit as hits (E < 0.01 under an earlier round's fit).
  int excluded = 0;
};

// The E-values of one query's scores against every member of the searched corpus (one score per
// member, higher = more alike). The fit starts on every score; each round excludes the scores
// whose E-value under the current fit is below 0.01 and refits on the rest, until nothing more
// is excluded or kMaxFitRounds. Errors: FAILED_PRECONDITION when fewer than kMinNullScores
// scores remain to fit or the remaining scores have no spread (a corpus too small or too uniform
// to tell chance from a hit), as FitGumbel otherwise.
absl::StatusOr<SearchSignificance> SearchEValues(absl::Span<const double> scores);

}  // namespace gallop

#endif  // GALLOP_CORE_SIMILARITY_SIGNIFICANCE_H_
