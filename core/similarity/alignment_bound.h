// An admissible upper bound of SmithWatermanScore (core/similarity/alignment.h) for one query
// against many stored sequences, computed with integer SIMD (docs/method.md#the-exact-cascade). The
// double substitution matrix and gap are quantised so that every alignment's integer score is at
// least `scale` times its double score: substitution ceil(scale * S), gap floor(scale * gap)
// clamped to [0, 32767]. The integer Smith-Waterman score divided by `scale` therefore bounds the
// double score from above; a lane that saturates 16 bits bounds its sequence by +infinity (the
// caller scores it exactly). The scan runs many stored sequences side by side, one per 16-bit lane
// (16 lanes under AVX2, 8 under SSE4.1), in batches of equal length after a counting sort by
// length; substitution scores come from a query profile by byte shuffles, so K <= 64 labels.
#ifndef GALLOP_CORE_SIMILARITY_ALIGNMENT_BOUND_H_
#define GALLOP_CORE_SIMILARITY_ALIGNMENT_BOUND_H_

#include <cstdint>
#include <vector>

#include "absl/types/span.h"
#include "core/similarity/alignment.h"

namespace gallop {

// The instruction sets the bound scan has kernels for. kScalar computes no bound (every bound is
// +infinity): the fallback for CPUs without SSE4.1 and for more than 64 labels.
enum class SimdIsa { kScalar, kSse41, kAvx2 };

// The best of the three this CPU runs (checked once with __builtin_cpu_supports).
SimdIsa BestSimdIsa();
// Whether this CPU runs `isa` (kScalar always).
bool SimdIsaSupported(SimdIsa isa);
const char* SimdIsaName(SimdIsa isa);

// One query's bound scan. Holds the query profile and reused work buffers: build one per thread and
// call it for many batches; no allocation once the buffers have grown to the largest batch.
// Not thread-safe (the buffers); distinct objects are independent.
class SmithWatermanBounder {
 public:
  // An integer score that saturated 16 bits (IntegerScores).
  static constexpr int32_t kSaturated = -1;

  // `query` labels must be in [0, K), K = scoring.substitution.rows(). `isa` falls back to
  // kScalar when this CPU does not run it (SimdIsaSupported) or K > 64. `scale` > 0 fixes the
  // quantisation scale; 0 (the default) picks the largest for which no alignment of the query can
  // overflow: (32000 / |query| - 1) / max S over the query's rows, at least 1 / max S.
  SmithWatermanBounder(absl::Span<const int> query, const ScoringScheme& scoring,
                       SimdIsa isa = BestSimdIsa(), double scale = 0);

  SimdIsa isa() const { return isa_; }
  double scale() const { return scale_; }

  // The integer Smith-Waterman score of the query against each sequence (labels in [0, K)), in
  // units of 1 / scale(), or kSaturated; scores.size() == sequences.size(). kScalar: all
  // kSaturated. With an integer substitution matrix, an integer gap and scale 1 the scores equal
  // SmithWatermanScore exactly while they stay below 32767.
  void IntegerScores(absl::Span<const absl::Span<const uint8_t>> sequences,
                     absl::Span<int32_t> scores);

  // bounds[s] >= SmithWatermanScore(query, sequences[s]) for every s (+infinity when saturated):
  // (integer score + 1/2) / scale plus a relative 1e-9, a margin far above the rounding of both the
  // quantisation and the double recursion (whose every cell is at most its final score).
  void Bounds(absl::Span<const absl::Span<const uint8_t>> sequences, absl::Span<double> bounds);

 private:
  SimdIsa isa_;
  double scale_ = 1;
  int query_length_ = 0;
  int chunks_ = 1;
  int16_t gap_ = 0;
  // Per query row and 16-label chunk: the low and the high bytes of the 16 scores, each table
  // stored twice (32 bytes, one copy per 128-bit half of an AVX2 register).
  std::vector<uint8_t> profile_;
  std::vector<uint8_t> columns_;  // a batch: column j holds lane l's label j (0x80 past its end)
  std::vector<int16_t> work_;     // one column of H per lane
  std::vector<uint32_t> order_;   // sequences by ascending length
  std::vector<uint32_t> count_;   // the counting sort's histogram
  std::vector<int32_t> scores_;   // Bounds' integer scores
};

}  // namespace gallop

#endif  // GALLOP_CORE_SIMILARITY_ALIGNMENT_BOUND_H_
