// The interface between core/similarity/alignment_bound.cc and its per-instruction-set kernels.
// Internal to gallop_similarity.
#ifndef GALLOP_CORE_SIMILARITY_ALIGNMENT_BOUND_INTERNAL_H_
#define GALLOP_CORE_SIMILARITY_ALIGNMENT_BOUND_INTERNAL_H_

#include <cstdint>

namespace gallop::internal {

// One batch of stored sequences, one per lane, all `length` columns long (shorter ones padded).
struct BoundBatch {
  // query_length rows x chunks x {low, high} tables of 32 bytes (see SmithWatermanBounder).
  const uint8_t* profile = nullptr;
  int query_length = 0;
  int chunks = 1;  // 1..4
  // length x lanes labels: column j at columns + j * lanes; 0x80 scores 0 (padding).
  const uint8_t* columns = nullptr;
  int length = 0;
  int16_t gap = 0;  // >= 0
  // query_length x lanes int16 of scratch.
  int16_t* work = nullptr;
  // lanes int16: each lane's maximum cell, in [0, 32767].
  int16_t* best = nullptr;
};

// 16 lanes; needs AVX2.
void ScoreBatchAvx2(const BoundBatch& batch);
// 8 lanes; needs SSE4.1.
void ScoreBatchSse41(const BoundBatch& batch);

}  // namespace gallop::internal

#endif  // GALLOP_CORE_SIMILARITY_ALIGNMENT_BOUND_INTERNAL_H_
