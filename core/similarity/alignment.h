// Sequence alignment of key-frame label sequences (docs/method.md#smith-waterman, thesis
// sections 5.4.2 and 5.5): Smith-Waterman local alignment with a substitution (affinity) matrix and
// a linear gap cost, O(|a| |b|) time; the similarity rho = d_AB / sqrt(d_AA d_BB); and DTW / mDTW
// over a key-frame distance matrix as the comparison aligners of section 5.6.2.
#ifndef GALLOP_CORE_SIMILARITY_ALIGNMENT_H_
#define GALLOP_CORE_SIMILARITY_ALIGNMENT_H_

#include <Eigen/Core>
#include <utility>
#include <vector>

#include "absl/types/span.h"

namespace gallop {

struct ScoringScheme {
  // K x K substitution scores between labels (the cluster affinity theta_kl = mean(D) - D_kl).
  Eigen::MatrixXd substitution;
  // Cost epsilon > 0 of each unmatched label inside the alignment (beta * mean(D)).
  double gap = 1;
};

// Optimal local alignment of two label sequences a and b.
struct LocalAlignment {
  // delta_AB of thesis eq. 5-2: sum of substitution(a[i], b[j]) over the matched pairs minus
  // gap times the number of unmatched labels of a and b between the first and the last pair.
  // Always >= 0; 0 exactly when the alignment is empty.
  double score = 0;
  // Matched (i in a, j in b), strictly ascending in both i and j (one-to-one, order kept).
  std::vector<std::pair<int, int>> pairs;
  // Half-open ranges [a_begin, a_end) and [b_begin, b_end) from the first to the last matched
  // pair; all four are 0 for the empty alignment.
  int a_begin = 0;
  int a_end = 0;
  int b_begin = 0;
  int b_end = 0;
};

// Smith-Waterman local alignment of a and b (labels in [0, K), K = substitution.rows() =
// substitution.cols(), checked by assert) with linear gap cost scoring.gap >= 0.
// Tie-breaking, so the result is a function of the input alone:
//  - among cells of equal maximal score the alignment ends at the first in row-major order
//    (smallest i, then smallest j);
//  - the traceback prefers the diagonal (a match), then up (a label of a unmatched), then left
//    (a label of b unmatched); gaps are therefore placed as early as the score allows;
//  - the traceback stops at the first cell whose score is 0, so a zero-sum prefix is dropped.
// O(|a| |b|) time; O(|a| |b|) bytes of traceback (one byte per cell) plus O(|b|) scores.
// Thread-safe (no shared state).
LocalAlignment AlignSmithWaterman(absl::Span<const int> a, absl::Span<const int> b,
                                  const ScoringScheme& scoring);

// The score of AlignSmithWaterman(a, b, scoring), bit for bit, without the traceback: O(|a| |b|)
// time, O(|b|) memory, no heap allocation for |b| <= 256. This is the scan the service runs
// against every stored sequence. Symmetric for a symmetric substitution matrix: the scores of
// (a, b) and (b, a) are equal bit for bit. Thread-safe.
double SmithWatermanScore(absl::Span<const int> a, absl::Span<const int> b,
                          const ScoringScheme& scoring);

// Normalised similarity of thesis eq. 5-3 with its ingredients.
struct Similarity {
  // delta_AB / sqrt(delta_AA * delta_BB); 0 when delta_AA or delta_BB is 0.  With a symmetric
  // substitution matrix whose diagonal is positive and the maximum of its row (true of the
  // cluster affinity mean(D) - D_kl for distinct centres), rho is in [0, 1], symmetric, 1 for
  // equal sequences and sqrt(delta_AA / delta_BB) when a is a contiguous part of b (P.1-P.4).
  double rho = 0;
  double delta_ab = 0;
  double delta_aa = 0;
  double delta_bb = 0;
  // The local alignment of a against b behind delta_ab.
  LocalAlignment alignment;
};

// Aligns a with b (full traceback) and a, b with themselves (scores only). Thread-safe.
Similarity ComputeSimilarity(absl::Span<const int> a, absl::Span<const int> b,
                             const ScoringScheme& scoring);

// A monotone warping path through an n x m distance matrix.
struct WarpingPath {
  // Sum of distance(i, j) over the path's cells (each cell counted once).
  double cost = 0;
  // Cells (i, j) in path order; consecutive cells differ by (1, 0), (0, 1) or (1, 1).
  std::vector<std::pair<int, int>> pairs;
};

// All warping paths below use the steps (1, 1), (1, 0), (0, 1) with unit weight, and break ties
// first by the end cell (smallest index), then in the traceback by preferring the diagonal, then
// up (i - 1), then left (j - 1). Entries of distance must be finite and should be >= 0 (the free
// ends rely on it). An empty matrix gives cost 0 and no pairs. O(n m) time and memory.

// Subsequence (open-begin, open-end) DTW: every row i in [0, n) is aligned; the path starts at
// some (0, j0) and ends at some (n - 1, j1), so only the part [j0, j1] of the column sequence is
// aligned.
WarpingPath AlignSubsequenceDtw(const Eigen::MatrixXd& distance);

// "DTW" of thesis section 5.6.2: classical DTW without the boundary condition of mDTW, i.e. the
// first and last elements are not forced to align. Freeing both ends of both sequences would let
// the minimal sum collapse to a single cell, so one of the two sequences has to be aligned
// completely: this is the cheaper of AlignSubsequenceDtw(distance) (all rows aligned) and its
// transposed counterpart (all columns aligned, rows free), rows-complete on a tie. This is the
// form that can align "only about a half of 'Gorilla' to 'Michael'" (thesis Figure 5-15).
WarpingPath AlignDtw(const Eigen::MatrixXd& distance);

// mDTW of thesis section 5.6.2: DTW with the first and last elements forced to align, so the
// path runs from (0, 0) to (n - 1, m - 1).
WarpingPath AlignMdtw(const Eigen::MatrixXd& distance);

// Inclusive frame span [first, last] that one key frame stands for (as KeyFrame in
// evolving_graph.h).
struct FrameRange {
  int first = 0;
  int last = 0;
};

// Maps matched key-frame pairs (i in a, j in b; as LocalAlignment::pairs or WarpingPath::pairs,
// ascending) back to frames. Maximal runs of pairs that step by (1, 1) merge into one block:
// frames key_frames_a[i0].first .. key_frames_a[i1].last of a correspond to
// key_frames_b[j0].first .. key_frames_b[j1].last of b. Any other step (a gap in a
// Smith-Waterman alignment, a horizontal or vertical DTW step) starts a new block, so a key frame
// repeated by DTW appears in several blocks. Indices must be in range (assert). O(|pairs|).
std::vector<std::pair<FrameRange, FrameRange>> MatchedFrameRanges(
    absl::Span<const FrameRange> key_frames_a, absl::Span<const FrameRange> key_frames_b,
    absl::Span<const std::pair<int, int>> pairs);

// Frame distance matrix of thesis section 5.6.2: every frame is represented by its key frame, so
// entry (f, g) is key_frame_distance(k, l) for the key frames k of a and l of b whose ranges hold
// frames f and g. The ranges of each sequence must partition [0, F) in order (assert), and
// key_frame_distance must be |key_frames_a| x |key_frames_b|. Returns F_a x F_b. O(F_a F_b).
Eigen::MatrixXd FrameDistanceMatrix(const Eigen::MatrixXd& key_frame_distance,
                                    absl::Span<const FrameRange> key_frames_a,
                                    absl::Span<const FrameRange> key_frames_b);

}  // namespace gallop

#endif  // GALLOP_CORE_SIMILARITY_ALIGNMENT_H_
