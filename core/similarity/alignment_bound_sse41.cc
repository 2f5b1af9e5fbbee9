// The bound scan's kernel for SSE4.1, 8 lanes (core/similarity/alignment_bound_kernel.h). Compiled
// with -msse4.1 alone; reached only after __builtin_cpu_supports("sse4.1").
#include <immintrin.h>

#include "core/similarity/alignment_bound_internal.h"

namespace gallop::internal {
namespace {

struct Sse41 {
  using R = __m128i;
  static constexpr int kLanes = 8;
  static R Zero() { return _mm_setzero_si128(); }
  static R Set1(int16_t v) { return _mm_set1_epi16(v); }
  static R Load(const int16_t* p) { return _mm_loadu_si128(reinterpret_cast<const R*>(p)); }
  static void Store(int16_t* p, R v) { _mm_storeu_si128(reinterpret_cast<R*>(p), v); }
  static R Labels(const uint8_t* p) {
    return _mm_cvtepu8_epi16(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(p)));
  }
  static R Table(const uint8_t* p) { return _mm_loadu_si128(reinterpret_cast<const R*>(p)); }
  static R Shuffle(R table, R index) { return _mm_shuffle_epi8(table, index); }
  static R Or(R a, R b) { return _mm_or_si128(a, b); }
  static R And(R a, R b) { return _mm_and_si128(a, b); }
  static R AndNot(R a, R b) { return _mm_andnot_si128(a, b); }
  static R Sub(R a, R b) { return _mm_sub_epi16(a, b); }
  static R ShiftLeft8(R a) { return _mm_slli_epi16(a, 8); }
  static R GreaterThan(R a, R b) { return _mm_cmpgt_epi16(a, b); }
  static R AddSaturate(R a, R b) { return _mm_adds_epi16(a, b); }
  static R SubSaturate(R a, R b) { return _mm_subs_epi16(a, b); }
  static R Max(R a, R b) { return _mm_max_epi16(a, b); }
};

}  // namespace
}  // namespace gallop::internal

#include "core/similarity/alignment_bound_kernel.h"

namespace gallop::internal {

void ScoreBatchSse41(const BoundBatch& batch) { ScoreBatchAnyChunks<Sse41>(batch); }

}  // namespace gallop::internal
