// Smith-Waterman local alignment with linear gaps (Smith & Waterman 1981; thesis 5.4.2), the
// normalised similarity of thesis 5.5, and DTW / subsequence DTW / mDTW (Kruskal & Liberman
// 1983; thesis 5.6.2). Every aligner is a dynamic programme over the |a| x |b| grid, O(|a| |b|)
// time; the score-only Smith-Waterman keeps one row, the others keep the grid for traceback.
// Cell values are always the maximum (minimum) of the same candidate sums, whatever the
// evaluation order, so the score-only scan and the traceback version agree bit for bit.
#include "core/similarity/alignment.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>

#include "absl/container/inlined_vector.h"

namespace gallop {
namespace {

// Branch-free max; the operands are never NaN for finite scores.
inline double Max(double x, double y) { return x > y ? x : y; }

// One Smith-Waterman cell H = max(0, diag + s, up - gap, left - gap), given up - gap and
// left - gap. H - gap of a cell is both the "up" of the cell below and the "left" of the cell to
// the right, so callers compute it once. Both implementations go through this function, so their
// candidates are the same floating-point values. The left candidate enters last: it is the one on
// the row's serial dependency chain.
inline double SwCell(double diag, double s, double up_gap, double left_gap) {
  return Max(Max(Max(0.0, diag + s), up_gap), left_gap);
}

[[maybe_unused]] bool LabelsInRange(absl::Span<const int> labels, int k) {
  return std::all_of(labels.begin(), labels.end(), [k](int l) { return l >= 0 && l < k; });
}

// How a Smith-Waterman cell was reached; one byte per cell is the whole traceback state.
enum class Step : uint8_t { kStop, kDiagonal, kUp, kLeft };

constexpr double kInf = std::numeric_limits<double>::infinity();

// Traces a filled cost matrix back from `end` to a cell accepted by `is_start`, preferring the
// diagonal, then up, then left predecessor among equal minimal accumulated costs.
template <typename IsStart>
std::vector<std::pair<int, int>> TraceWarpingPath(const Eigen::MatrixXd& cost, int i, int j,
                                                  IsStart is_start) {
  std::vector<std::pair<int, int>> path;
  path.reserve(cost.rows() + cost.cols());
  path.emplace_back(i, j);
  while (!is_start(i, j)) {
    const double diag = (i > 0 && j > 0) ? cost(i - 1, j - 1) : kInf;
    const double up = i > 0 ? cost(i - 1, j) : kInf;
    const double left = j > 0 ? cost(i, j - 1) : kInf;
    if (diag <= up && diag <= left) {
      --i;
      --j;
    } else if (up <= left) {
      --i;
    } else {
      --j;
    }
    path.emplace_back(i, j);
  }
  std::reverse(path.begin(), path.end());
  return path;
}

// Accumulated DTW cost with the steps (1,1), (1,0), (0,1). Row 0 is either anchored at (0, 0)
// (cumulative along the row) or free (each cell may start a path).
Eigen::MatrixXd AccumulateDtw(const Eigen::MatrixXd& d, bool free_first_row) {
  const Eigen::Index n = d.rows();
  const Eigen::Index m = d.cols();
  Eigen::MatrixXd c(n, m);
  // Column-major: the inner loop walks down a column, reading the previous column.
  for (Eigen::Index j = 0; j < m; ++j) {
    c(0, j) = (free_first_row || j == 0) ? d(0, j) : d(0, j) + c(0, j - 1);
    for (Eigen::Index i = 1; i < n; ++i) {
      double best = c(i - 1, j);
      if (j > 0) best = std::min(best, std::min(c(i - 1, j - 1), c(i, j - 1)));
      c(i, j) = d(i, j) + best;
    }
  }
  return c;
}

}  // namespace

LocalAlignment AlignSmithWaterman(absl::Span<const int> a, absl::Span<const int> b,
                                  const ScoringScheme& scoring) {
  const int k = static_cast<int>(scoring.substitution.rows());
  assert(scoring.substitution.cols() == k);
  assert(LabelsInRange(a, k) && LabelsInRange(b, k));
  assert(scoring.gap >= 0);
  (void)k;
  LocalAlignment result;
  const int n = static_cast<int>(a.size());
  const int m = static_cast<int>(b.size());
  if (n == 0 || m == 0) return result;

  const double* sub = scoring.substitution.data();
  const Eigen::Index ld = scoring.substitution.rows();
  const double gap = scoring.gap;
  // steps[i * m + j] says how cell (i, j) (0-based labels; H index (i+1, j+1)) was reached.
  std::vector<Step> steps(static_cast<size_t>(n) * m);
  std::vector<double> row(m, 0.0);  // H(i, j + 1) of the previous row i.
  double best = 0;
  int best_i = -1;
  int best_j = -1;
  for (int i = 0; i < n; ++i) {
    const double* sub_row = sub + a[i];
    Step* step_row = steps.data() + static_cast<size_t>(i) * m;
    double diag = 0;         // H(i, 0)
    double left_gap = -gap;  // H(i + 1, 0) - gap
    for (int j = 0; j < m; ++j) {
      const double up = row[j];
      const double s = sub_row[ld * b[j]];
      const double up_gap = up - gap;
      const double h = SwCell(diag, s, up_gap, left_gap);
      Step step;
      if (h <= 0) {
        step = Step::kStop;
      } else if (h == diag + s) {
        step = Step::kDiagonal;
      } else if (h == up_gap) {
        step = Step::kUp;
      } else {
        step = Step::kLeft;
      }
      step_row[j] = step;
      // Strictly greater keeps the first maximum in row-major order.
      if (h > best) {
        best = h;
        best_i = i;
        best_j = j;
      }
      diag = up;
      left_gap = h - gap;
      row[j] = h;
    }
  }
  if (best_i < 0) return result;

  result.score = best;
  int i = best_i;
  int j = best_j;
  while (i >= 0 && j >= 0) {
    const Step step = steps[static_cast<size_t>(i) * m + j];
    if (step == Step::kStop) break;
    if (step == Step::kDiagonal) {
      result.pairs.emplace_back(i, j);
      --i;
      --j;
    } else if (step == Step::kUp) {
      --i;
    } else {
      --j;
    }
  }
  std::reverse(result.pairs.begin(), result.pairs.end());
  // gap >= 0 makes the best cell a diagonal step, so pairs is never empty here.
  assert(!result.pairs.empty());
  result.a_begin = result.pairs.front().first;
  result.b_begin = result.pairs.front().second;
  result.a_end = result.pairs.back().first + 1;
  result.b_end = result.pairs.back().second + 1;
  return result;
}

double SmithWatermanScore(absl::Span<const int> a, absl::Span<const int> b,
                          const ScoringScheme& scoring) {
  const int k = static_cast<int>(scoring.substitution.rows());
  assert(scoring.substitution.cols() == k);
  assert(LabelsInRange(a, k) && LabelsInRange(b, k));
  assert(scoring.gap >= 0);
  (void)k;
  const size_t n = a.size();
  const size_t m = b.size();
  if (n == 0 || m == 0) return 0;

  const double* sub = scoring.substitution.data();
  const Eigen::Index ld = scoring.substitution.rows();
  const double gap = scoring.gap;
  absl::InlinedVector<double, 256> row(m, 0.0);
  double* h_prev = row.data();

  // Four rows of a per sweep over b. Each cell depends on its left neighbour, so one row is a
  // serial chain of sub+max latencies; four rows give the out-of-order core four chains (a
  // wavefront) and read the substitution column of b[j] once for all four.
  double best0 = 0, best1 = 0, best2 = 0, best3 = 0;
  size_t i = 0;
  for (; i + 4 <= n; i += 4) {
    const int a0 = a[i], a1 = a[i + 1], a2 = a[i + 2], a3 = a[i + 3];
    // d*: H(row - 1, j - 1), the diagonal; g*: H(row, j - 1) - gap, the left candidate.
    double d0 = 0, d1 = 0, d2 = 0, d3 = 0;
    double g0 = -gap, g1 = -gap, g2 = -gap, g3 = -gap;
    for (size_t j = 0; j < m; ++j) {
      const double* col = sub + ld * b[j];
      const double u0 = h_prev[j];
      const double h0 = SwCell(d0, col[a0], u0 - gap, g0);
      const double hg0 = h0 - gap;
      const double h1 = SwCell(d1, col[a1], hg0, g1);
      const double hg1 = h1 - gap;
      const double h2 = SwCell(d2, col[a2], hg1, g2);
      const double hg2 = h2 - gap;
      const double h3 = SwCell(d3, col[a3], hg2, g3);
      d0 = u0;
      d1 = h0;
      d2 = h1;
      d3 = h2;
      g0 = hg0;
      g1 = hg1;
      g2 = hg2;
      g3 = h3 - gap;
      h_prev[j] = h3;
      best0 = Max(best0, h0);
      best1 = Max(best1, h1);
      best2 = Max(best2, h2);
      best3 = Max(best3, h3);
    }
  }
  for (; i < n; ++i) {
    const double* sub_row = sub + a[i];
    double d = 0;
    double g = -gap;
    for (size_t j = 0; j < m; ++j) {
      const double u = h_prev[j];
      const double h = SwCell(d, sub_row[ld * b[j]], u - gap, g);
      d = u;
      g = h - gap;
      h_prev[j] = h;
      best0 = Max(best0, h);
    }
  }
  return Max(Max(best0, best1), Max(best2, best3));
}

Similarity ComputeSimilarity(absl::Span<const int> a, absl::Span<const int> b,
                             const ScoringScheme& scoring) {
  Similarity s;
  s.alignment = AlignSmithWaterman(a, b, scoring);
  s.delta_ab = s.alignment.score;
  s.delta_aa = SmithWatermanScore(a, a, scoring);
  s.delta_bb = SmithWatermanScore(b, b, scoring);
  if (s.delta_aa > 0 && s.delta_bb > 0) {
    s.rho = s.delta_ab / std::sqrt(s.delta_aa * s.delta_bb);
  }
  return s;
}

WarpingPath AlignSubsequenceDtw(const Eigen::MatrixXd& distance) {
  WarpingPath path;
  const Eigen::Index n = distance.rows();
  const Eigen::Index m = distance.cols();
  if (n == 0 || m == 0) return path;
  const Eigen::MatrixXd cost = AccumulateDtw(distance, /*free_first_row=*/true);
  Eigen::Index end_j = 0;
  // minCoeff returns the first minimum, i.e. the smallest end column on a tie.
  path.cost = cost.row(n - 1).minCoeff(&end_j);
  path.pairs = TraceWarpingPath(cost, static_cast<int>(n - 1), static_cast<int>(end_j),
                                [](int i, int) { return i == 0; });
  return path;
}

WarpingPath AlignDtw(const Eigen::MatrixXd& distance) {
  WarpingPath rows_complete = AlignSubsequenceDtw(distance);
  WarpingPath cols_complete = AlignSubsequenceDtw(distance.transpose());
  if (rows_complete.cost <= cols_complete.cost) return rows_complete;
  for (auto& [i, j] : cols_complete.pairs) std::swap(i, j);
  return cols_complete;
}

WarpingPath AlignMdtw(const Eigen::MatrixXd& distance) {
  WarpingPath path;
  const Eigen::Index n = distance.rows();
  const Eigen::Index m = distance.cols();
  if (n == 0 || m == 0) return path;
  const Eigen::MatrixXd cost = AccumulateDtw(distance, /*free_first_row=*/false);
  path.cost = cost(n - 1, m - 1);
  path.pairs = TraceWarpingPath(cost, static_cast<int>(n - 1), static_cast<int>(m - 1),
                                [](int i, int j) { return i == 0 && j == 0; });
  return path;
}

std::vector<std::pair<FrameRange, FrameRange>> MatchedFrameRanges(
    absl::Span<const FrameRange> key_frames_a, absl::Span<const FrameRange> key_frames_b,
    absl::Span<const std::pair<int, int>> pairs) {
  std::vector<std::pair<FrameRange, FrameRange>> blocks;
  for (size_t p = 0; p < pairs.size(); ++p) {
    const auto [i, j] = pairs[p];
    assert(i >= 0 && i < static_cast<int>(key_frames_a.size()));
    assert(j >= 0 && j < static_cast<int>(key_frames_b.size()));
    const bool extends = p > 0 && i == pairs[p - 1].first + 1 && j == pairs[p - 1].second + 1;
    if (extends) {
      blocks.back().first.last = key_frames_a[i].last;
      blocks.back().second.last = key_frames_b[j].last;
    } else {
      blocks.emplace_back(key_frames_a[i], key_frames_b[j]);
    }
  }
  return blocks;
}

namespace {

// frame -> index of the key frame whose range holds it; the ranges partition [0, F) in order.
std::vector<int> FrameToKeyFrame(absl::Span<const FrameRange> key_frames) {
  std::vector<int> owner;
  for (size_t k = 0; k < key_frames.size(); ++k) {
    assert(key_frames[k].first == static_cast<int>(owner.size()));
    assert(key_frames[k].last >= key_frames[k].first);
    owner.resize(key_frames[k].last + 1, static_cast<int>(k));
  }
  return owner;
}

}  // namespace

Eigen::MatrixXd FrameDistanceMatrix(const Eigen::MatrixXd& key_frame_distance,
                                    absl::Span<const FrameRange> key_frames_a,
                                    absl::Span<const FrameRange> key_frames_b) {
  assert(key_frame_distance.rows() == static_cast<Eigen::Index>(key_frames_a.size()));
  assert(key_frame_distance.cols() == static_cast<Eigen::Index>(key_frames_b.size()));
  const std::vector<int> owner_a = FrameToKeyFrame(key_frames_a);
  const std::vector<int> owner_b = FrameToKeyFrame(key_frames_b);
  Eigen::MatrixXd frames(owner_a.size(), owner_b.size());
  for (size_t g = 0; g < owner_b.size(); ++g) {
    for (size_t f = 0; f < owner_a.size(); ++f) {
      frames(f, g) = key_frame_distance(owner_a[f], owner_b[g]);
    }
  }
  return frames;
}

}  // namespace gallop
