// Temporal segmentation, docs/method.md#temporal-segmentation (thesis section 4.2, Algorithm 4-1).
// A comes from one Gram product (its upper triangle, in parallel GEMM tiles, O(M^2 N)); Ds from
// the column recurrence S(p,q) = S(p,q-1) + sum_{n=p}^{q-1} A(n,q), a 2-D prefix sum
// specialised to the upper triangle, in O(M^2). The longest-first window search is made
// O(range length) per call by a table last[b][p] = the largest q <= b with Ds(p,q) < rho, built
// in O(M^2): the longest qualifying window inside [a,b] is max over p of last[b][p] - p + 1. The
// whole recursion is therefore O(M^2) instead of the O(M^3) of a direct scan, and the merging
// O(K^2) for K segments.
#include "core/analysis/temporal_segmentation.h"

#include <algorithm>
#include <cassert>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace gallop {
namespace {

struct Range {
  int first;
  int last;
};

double SegmentDs(const Eigen::MatrixXd& ds, int first, int last) {
  return first < last ? ds(first, last) : 0.0;
}

}  // namespace

Eigen::MatrixXd WithinSegmentDissimilarity(const VoxelMatrix& frames) {
  const Eigen::Index m = frames.rows();
  const Eigen::Index n = frames.cols();
  const Eigen::MatrixXd x = frames.cast<double>();
  // Gram matrix, upper triangle only (the recurrence below reads d(p,q) for p <= q): square
  // blocks on and above the diagonal, each one GEMM, shared among the threads. Half the flops
  // of x * x^T, and parallel where Eigen's own rank update is not.
  Eigen::MatrixXd d(m, m);
  constexpr Eigen::Index kBlock = 128;
  const Eigen::Index blocks = (m + kBlock - 1) / kBlock;
  std::vector<std::pair<Eigen::Index, Eigen::Index>> tiles;
  for (Eigen::Index bi = 0; bi < blocks; ++bi) {
    for (Eigen::Index bj = bi; bj < blocks; ++bj) tiles.emplace_back(bi, bj);
  }
  const int num_tiles = static_cast<int>(tiles.size());
  // A clip of at most kBlock frames is one tile, which would leave all but one core idle: its
  // triangles are then split into chunks whose partial products are summed in chunk order. The
  // chunking depends on m and n only, never on the thread count, so neither does the result.
  constexpr Eigen::Index kChunkColumns = 4096;
  const int chunks =
      num_tiles > 1 ? 1 : static_cast<int>(std::max<Eigen::Index>(1, n / kChunkColumns));
  if (chunks == 1) {
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < num_tiles; ++k) {
      const Eigen::Index r0 = tiles[k].first * kBlock, c0 = tiles[k].second * kBlock;
      const Eigen::Index rows = std::min(kBlock, m - r0), cols = std::min(kBlock, m - c0);
      d.block(r0, c0, rows, cols).noalias() =
          x.middleRows(r0, rows) * x.middleRows(c0, cols).transpose();
    }
  } else {
    const Eigen::Index width = (n + chunks - 1) / chunks;
    std::vector<Eigen::MatrixXd> partial(static_cast<size_t>(chunks));
#pragma omp parallel for schedule(dynamic, 1)
    for (int chunk = 0; chunk < chunks; ++chunk) {
      const Eigen::Index j0 = chunk * width;
      const Eigen::Index w = std::max<Eigen::Index>(0, std::min(width, n - j0));
      partial[chunk].noalias() = x.middleCols(j0, w) * x.middleCols(j0, w).transpose();
    }
    d = partial[0];
    for (int chunk = 1; chunk < chunks; ++chunk) d += partial[chunk];
  }
  const Eigen::VectorXd norm2 = d.diagonal();
  // A repeated frame must read A == 0 although the Gram entries carry rounding of order
  // n epsilon |x|^2; differences below that level are not information.
  const double tolerance = 8.0 * static_cast<double>(n) * std::numeric_limits<double>::epsilon();

  // In place, column by column: A(p,q) (p < q) is read once, then overwritten by Ds(p,q).
  Eigen::VectorXd prefix = Eigen::VectorXd::Zero(m);  // S(p, q-1) for p < q
  for (Eigen::Index q = 0; q < m; ++q) {
    double* col = d.col(q).data();
    double suffix = 0;  // sum_{n=p}^{q-1} A(n,q)
    for (Eigen::Index p = q - 1; p >= 0; --p) {
      const double scale = norm2[p] + norm2[q];
      const double d2 = scale - 2 * col[p];
      suffix += d2 > tolerance * scale ? std::sqrt(d2) : 0.0;
      prefix[p] += suffix;
      const double len = static_cast<double>(q - p + 1);
      col[p] = prefix[p] / (len * (len - 1) / 2);
    }
    col[q] = 0;
  }
  for (Eigen::Index q = 0; q < m; ++q) {
    for (Eigen::Index p = 0; p < q; ++p) d(q, p) = d(p, q);
  }
  return d;
}

TemporalSegmentation SegmentTemporally(const StrainField& strain, const TemporalOptions& options) {
  const int m = static_cast<int>(strain.normalized.rows());
  assert(m >= 1 && "temporal segmentation needs at least one frame");
  TemporalSegmentation result;
  result.options = options;
  result.ds = WithinSegmentDissimilarity(strain.normalized);
  const Eigen::MatrixXd& ds = result.ds;
  result.max_ds = ds.maxCoeff();  // the diagonal is 0 and Ds >= 0, so this is max over p < q
  const double rho = options.theta1 * result.max_ds;
  result.threshold = rho;

  std::vector<Range> segments;
  if (result.max_ds <= 0) {
    segments.push_back({0, m - 1});
  } else {
    // last[b * m + p], p < b: the largest q in (p, b] with Ds(p,q) < rho, or -1.
    std::vector<int32_t> last(static_cast<size_t>(m) * m, -1);
    for (int b = 1; b < m; ++b) {
      const double* col = ds.col(b).data();
      int32_t* row = last.data() + static_cast<size_t>(b) * m;
      const int32_t* prev = last.data() + static_cast<size_t>(b - 1) * m;
      for (int p = 0; p < b; ++p) row[p] = col[p] < rho ? b : prev[p];
    }

    std::vector<Range> pending = {{0, m - 1}};
    while (!pending.empty()) {
      const Range r = pending.back();
      pending.pop_back();
      if (r.first > r.last) continue;
      const int32_t* row = last.data() + static_cast<size_t>(r.last) * m;
      int best_len = 0;
      for (int p = r.first; p < r.last; ++p) {
        if (row[p] > p) best_len = std::max(best_len, row[p] - p + 1);
      }
      if (best_len == 0) {
        for (int p = r.first; p <= r.last; ++p) segments.push_back({p, p});
        continue;
      }
      int best_start = -1;
      double best_ds = std::numeric_limits<double>::infinity();
      for (int p = r.first; p + best_len - 1 <= r.last; ++p) {
        const double v = ds(p, p + best_len - 1);
        if (v < rho && v < best_ds) {  // strict: ties keep the earliest start
          best_ds = v;
          best_start = p;
        }
      }
      assert(best_start >= 0);
      const int best_end = best_start + best_len - 1;
      segments.push_back({best_start, best_end});
      pending.push_back({best_end + 1, r.last});
      pending.push_back({r.first, best_start - 1});
    }
    std::sort(segments.begin(), segments.end(),
              [](const Range& a, const Range& b) { return a.first < b.first; });
  }
  result.num_segments_before_merge = static_cast<int>(segments.size());

  const double min_len = options.theta2 * m;
  while (segments.size() > 1) {
    int shortest = -1;
    for (int k = 0; k < static_cast<int>(segments.size()); ++k) {
      const int len = segments[k].last - segments[k].first + 1;
      if (len < min_len &&
          (shortest < 0 || len < segments[shortest].last - segments[shortest].first + 1)) {
        shortest = k;
      }
    }
    if (shortest < 0) break;
    const int k = shortest;
    const bool has_left = k > 0;
    const bool has_right = k + 1 < static_cast<int>(segments.size());
    bool into_left = has_left;
    if (has_left && has_right) {
      const double left = SegmentDs(ds, segments[k - 1].first, segments[k].last);
      const double right = SegmentDs(ds, segments[k].first, segments[k + 1].last);
      into_left = left <= right;
    }
    if (into_left) {
      segments[k - 1].last = segments[k].last;
      segments.erase(segments.begin() + k);
    } else {
      segments[k + 1].first = segments[k].first;
      segments.erase(segments.begin() + k);
    }
  }

  result.boundaries.reserve(segments.size());
  result.segment_ds.reserve(segments.size());
  for (const Range& s : segments) {
    result.boundaries.push_back(s.first);
    result.segment_ds.push_back(SegmentDs(ds, s.first, s.last));
  }
  return result;
}

}  // namespace gallop
