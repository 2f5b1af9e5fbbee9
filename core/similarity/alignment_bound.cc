// The generic half of the bound scan (core/similarity/alignment_bound.h): quantisation, query
// profile, batching by length and dispatch to the per-instruction-set kernels.
#include "core/similarity/alignment_bound.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "core/similarity/alignment_bound_internal.h"

namespace gallop {
namespace {

constexpr int kMaxLabels = 64;  // four 16-entry shuffle tables
constexpr uint8_t kPadLabel = 0x80;

// ceil(x) clamped to int16; NaN counts as the largest score (a bound must not shrink).
int16_t CeilToInt16(double x) {
  if (!(x < 32767)) return 32767;
  if (x <= -32768) return -32768;
  return static_cast<int16_t>(std::ceil(x));
}

int Lanes(SimdIsa isa) {
  switch (isa) {
    case SimdIsa::kAvx2:
      return 16;
    case SimdIsa::kSse41:
      return 8;
    case SimdIsa::kScalar:
      break;
  }
  return 1;
}

}  // namespace

bool SimdIsaSupported(SimdIsa isa) {
#if defined(__x86_64__)
  switch (isa) {
    case SimdIsa::kAvx2:
      return __builtin_cpu_supports("avx2");
    case SimdIsa::kSse41:
      return __builtin_cpu_supports("sse4.1");
    case SimdIsa::kScalar:
      return true;
  }
  return false;
#else
  return isa == SimdIsa::kScalar;
#endif
}

SimdIsa BestSimdIsa() {
  static const SimdIsa best = SimdIsaSupported(SimdIsa::kAvx2)    ? SimdIsa::kAvx2
                              : SimdIsaSupported(SimdIsa::kSse41) ? SimdIsa::kSse41
                                                                  : SimdIsa::kScalar;
  return best;
}

const char* SimdIsaName(SimdIsa isa) {
  switch (isa) {
    case SimdIsa::kAvx2:
      return "avx2";
    case SimdIsa::kSse41:
      return "sse4.1";
    case SimdIsa::kScalar:
      break;
  }
  return "scalar";
}

SmithWatermanBounder::SmithWatermanBounder(absl::Span<const int> query,
                                           const ScoringScheme& scoring, SimdIsa isa, double scale)
    : isa_(isa), query_length_(static_cast<int>(query.size())) {
  if (!SimdIsaSupported(isa_)) isa_ = SimdIsa::kScalar;  // never an illegal instruction
  const int k = static_cast<int>(scoring.substitution.rows());
  assert(scoring.substitution.cols() == k);
  if (k > kMaxLabels || query_length_ > std::numeric_limits<int>::max() / (64 * 4)) {
    isa_ = SimdIsa::kScalar;
  }
  if (isa_ == SimdIsa::kScalar) return;
  double max_score = 0;
  for (int q : query) {
    assert(q >= 0 && q < k);
    max_score = std::max(max_score, scoring.substitution.row(q).maxCoeff());
  }
  if (scale > 0) {
    scale_ = scale;
  } else if (max_score > 0 && std::isfinite(max_score)) {
    // No alignment matches more than |query| pairs, each worth at most ceil(scale * max S) <=
    // scale * max S + 1: the whole score stays at or below 32000.
    scale_ = std::max(32000.0 / std::max(query_length_, 1) - 1, 1.0) / max_score;
  }
  const double gap = std::floor(scale_ * scoring.gap);
  gap_ = gap >= 0 ? static_cast<int16_t>(std::min(gap, 32767.0)) : 0;
  chunks_ = std::max(1, (k + 15) / 16);
  profile_.assign(static_cast<size_t>(query_length_) * chunks_ * 64, 0);
  for (int i = 0; i < query_length_; ++i) {
    for (int label = 0; label < 16 * chunks_; ++label) {
      // Labels past K do not occur (labels are in [0, K)); the largest score keeps it a bound.
      const int16_t v =
          label < k ? CeilToInt16(scale_ * scoring.substitution(query[i], label)) : int16_t{32767};
      const uint16_t bits = static_cast<uint16_t>(v);
      uint8_t* tables = profile_.data() + (static_cast<size_t>(i) * chunks_ + label / 16) * 64;
      for (int copy = 0; copy < 2; ++copy) {
        tables[16 * copy + label % 16] = static_cast<uint8_t>(bits & 0xff);
        tables[32 + 16 * copy + label % 16] = static_cast<uint8_t>(bits >> 8);
      }
    }
  }
}

void SmithWatermanBounder::IntegerScores(absl::Span<const absl::Span<const uint8_t>> sequences,
                                         absl::Span<int32_t> scores) {
  assert(scores.size() == sequences.size());
  if (isa_ == SimdIsa::kScalar) {
    std::fill(scores.begin(), scores.end(), kSaturated);
    return;
  }
  const size_t n = sequences.size();
  const int lanes = Lanes(isa_);
  // Counting sort by length, stable: batches of near-equal length waste little on padding.
  size_t longest = 0;
  for (const absl::Span<const uint8_t>& s : sequences) longest = std::max(longest, s.size());
  count_.assign(longest + 2, 0);
  for (const absl::Span<const uint8_t>& s : sequences) ++count_[s.size() + 1];
  for (size_t l = 1; l < count_.size(); ++l) count_[l] += count_[l - 1];
  order_.resize(n);
  for (size_t s = 0; s < n; ++s) order_[count_[sequences[s].size()]++] = static_cast<uint32_t>(s);

  work_.resize(static_cast<size_t>(query_length_) * lanes + lanes);
  int16_t* best = work_.data() + static_cast<size_t>(query_length_) * lanes;
  internal::BoundBatch batch;
  batch.profile = profile_.data();
  batch.query_length = query_length_;
  batch.chunks = chunks_;
  batch.gap = gap_;
  batch.work = work_.data();
  batch.best = best;
  for (size_t first = 0; first < n; first += lanes) {
    const size_t count = std::min<size_t>(lanes, n - first);
    const size_t length = sequences[order_[first + count - 1]].size();
    columns_.assign(length * lanes, kPadLabel);
    for (size_t l = 0; l < count; ++l) {
      const absl::Span<const uint8_t> s = sequences[order_[first + l]];
      for (size_t j = 0; j < s.size(); ++j) columns_[j * lanes + l] = s[j];
    }
    // A batch longer than int columns cannot come from the index (< 2^32 labels in all), but a
    // bound of +infinity is still right for it.
    if (length > static_cast<size_t>(std::numeric_limits<int>::max())) {
      for (size_t l = 0; l < count; ++l) scores[order_[first + l]] = kSaturated;
      continue;
    }
    batch.columns = columns_.data();
    batch.length = static_cast<int>(length);
#if defined(__x86_64__)
    if (isa_ == SimdIsa::kAvx2) {
      internal::ScoreBatchAvx2(batch);
    } else {
      internal::ScoreBatchSse41(batch);
    }
#endif
    for (size_t l = 0; l < count; ++l) {
      scores[order_[first + l]] = best[l] == 32767 ? kSaturated : best[l];
    }
  }
}

void SmithWatermanBounder::Bounds(absl::Span<const absl::Span<const uint8_t>> sequences,
                                  absl::Span<double> bounds) {
  assert(bounds.size() == sequences.size());
  scores_.resize(sequences.size());
  IntegerScores(sequences, absl::MakeSpan(scores_));
  for (size_t s = 0; s < sequences.size(); ++s) {
    if (scores_[s] == kSaturated) {
      bounds[s] = std::numeric_limits<double>::infinity();
    } else {
      const double b = (scores_[s] + 0.5) / scale_;
      bounds[s] = b + 1e-9 * (1 + b);
    }
  }
}

}  // namespace gallop
