// The bound scan's kernel for AVX2, 16 lanes (core/similarity/alignment_bound_kernel.h). Compiled
// with -mavx2 alone; reached only after __builtin_cpu_supports("avx2").
#include <immintrin.h>

#include "core/similarity/alignment_bound_internal.h"

namespace gallop::internal {
namespace {

struct Avx2 {
  using R = __m256i;
  static constexpr int kLanes = 16;
  static R Zero() { return _mm256_setzero_si256(); }
  static R Set1(int16_t v) { return _mm256_set1_epi16(v); }
  static R Load(const int16_t* p) { return _mm256_loadu_si256(reinterpret_cast<const R*>(p)); }
  static void Store(int16_t* p, R v) { _mm256_storeu_si256(reinterpret_cast<R*>(p), v); }
  static R Labels(const uint8_t* p) {
    return _mm256_cvtepu8_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(p)));
  }
  static R Table(const uint8_t* p) { return _mm256_loadu_si256(reinterpret_cast<const R*>(p)); }
  static R Shuffle(R table, R index) { return _mm256_shuffle_epi8(table, index); }
  static R Or(R a, R b) { return _mm256_or_si256(a, b); }
  static R And(R a, R b) { return _mm256_and_si256(a, b); }
  static R AndNot(R a, R b) { return _mm256_andnot_si256(a, b); }
  static R Sub(R a, R b) { return _mm256_sub_epi16(a, b); }
  static R ShiftLeft8(R a) { return _mm256_slli_epi16(a, 8); }
  static R GreaterThan(R a, R b) { return _mm256_cmpgt_epi16(a, b); }
  static R AddSaturate(R a, R b) { return _mm256_adds_epi16(a, b); }
  static R SubSaturate(R a, R b) { return _mm256_subs_epi16(a, b); }
  static R Max(R a, R b) { return _mm256_max_epi16(a, b); }
};

}  // namespace
}  // namespace gallop::internal

#include "core/similarity/alignment_bound_kernel.h"

namespace gallop::internal {

void ScoreBatchAvx2(const BoundBatch& batch) { ScoreBatchAnyChunks<Avx2>(batch); }

}  // namespace gallop::internal
