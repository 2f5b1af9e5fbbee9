// The integer Smith-Waterman batch kernel of core/similarity/alignment_bound.h, written once over a
// vector traits type V and included by one file per instruction set (alignment_bound_avx2.cc,
// alignment_bound_sse41.cc), each compiled with its own -m flag. The templates live in an anonymous
// namespace: every instantiation stays local to its file, so the linker never substitutes an AVX2
// copy for an SSE4.1 one. Uses no standard-library code for the same reason.
//
// V provides: type R (a register of V::kLanes int16 lanes), Zero(), Set1(int16), Load(const
// int16*), Store(int16*, R), Labels(const uint8*) (kLanes bytes widened to int16), Table(const
// uint8*) (a 32-byte profile table), Shuffle(table, index) (pshufb), Or, And, AndNot(a, b) = ~a &
// b, Sub, ShiftLeft8, GreaterThan, AddSaturate, SubSaturate and Max, all on int16 lanes.
#ifndef GALLOP_CORE_SIMILARITY_ALIGNMENT_BOUND_KERNEL_H_
#define GALLOP_CORE_SIMILARITY_ALIGNMENT_BOUND_KERNEL_H_

#include "core/similarity/alignment_bound_internal.h"

namespace gallop::internal {
namespace {

template <typename V, int kChunks>
void ScoreBatch(const BoundBatch& b) {
  using R = typename V::R;
  constexpr int L = V::kLanes;
  const int n = b.query_length;
  for (int i = 0; i < n; ++i) V::Store(b.work + i * L, V::Zero());
  const R zero = V::Zero();
  const R gap = V::Set1(b.gap);
  const R pad = V::Set1(static_cast<int16_t>(0x8080));
  const R high_flag = V::Set1(static_cast<int16_t>(0x8000));
  const R low_flag = V::Set1(0x0080);
  const R minus_one = V::Set1(-1);
  const R sixteen = V::Set1(16);
  R best = zero;
  for (int j = 0; j < b.length; ++j) {
    // Shuffle indices of this column, one pair per chunk: the low byte of lane l's score comes from
    // byte 2l of the low table, the high byte from byte 2l + 1 of the high table; an index with
    // bit 7 set yields 0, so a label outside the chunk (or the 0x80 padding) adds nothing there.
    const R x = V::Labels(b.columns + j * L);
    R index_low[kChunks];
    R index_high[kChunks];
    for (int c = 0; c < kChunks; ++c) {
      const R y = V::Sub(x, V::Set1(static_cast<int16_t>(16 * c)));
      const R in = V::And(V::GreaterThan(y, minus_one), V::GreaterThan(sixteen, y));
      index_low[c] = V::Or(V::And(in, V::Or(y, high_flag)), V::AndNot(in, pad));
      index_high[c] = V::Or(V::And(in, V::Or(V::ShiftLeft8(y), low_flag)), V::AndNot(in, pad));
    }
    R diag = zero;  // H(i - 1, j - 1); row -1 is 0
    R up = zero;    // H(i - 1, j)
    const uint8_t* tables = b.profile;
    for (int i = 0; i < n; ++i) {
      const R left = V::Load(b.work + i * L);  // H(i, j - 1)
      R s = V::Or(V::Shuffle(V::Table(tables), index_low[0]),
                  V::Shuffle(V::Table(tables + 32), index_high[0]));
      for (int c = 1; c < kChunks; ++c) {
        s = V::Or(s, V::Or(V::Shuffle(V::Table(tables + 64 * c), index_low[c]),
                           V::Shuffle(V::Table(tables + 64 * c + 32), index_high[c])));
      }
      tables += 64 * kChunks;
      // Saturating arithmetic: a sum clipped at -32768 only rises (still a bound, and max(0, .)
      // hides it); one clipped at 32767 makes the lane's maximum 32767, which the caller reads as
      // saturated.
      R h = V::Max(V::Max(V::AddSaturate(diag, s), V::SubSaturate(left, gap)), zero);
      h = V::Max(h, V::SubSaturate(up, gap));
      best = V::Max(best, h);
      V::Store(b.work + i * L, h);
      diag = left;
      up = h;
    }
  }
  V::Store(b.best, best);
}

template <typename V>
void ScoreBatchAnyChunks(const BoundBatch& b) {
  switch (b.chunks) {
    case 1:
      return ScoreBatch<V, 1>(b);
    case 2:
      return ScoreBatch<V, 2>(b);
    case 3:
      return ScoreBatch<V, 3>(b);
    default:
      return ScoreBatch<V, 4>(b);
  }
}

}  // namespace
}  // namespace gallop::internal

#endif  // GALLOP_CORE_SIMILARITY_ALIGNMENT_BOUND_KERNEL_H_
