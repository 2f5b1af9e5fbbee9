// Hungarian method, shortest-augmenting-path form: after a greedy start, the unassigned rows
// are inserted one at a time; each insertion grows a Dijkstra-like tree over columns with
// reduced costs c(i, j) - u(i) - v(j) >= 0 until it reaches a free column, then flips the path.
// At most n insertions of O(n^2) each: O(n^3).
#include "core/similarity/linear_assignment.h"

#include <algorithm>
#include <cassert>
#include <limits>

namespace gallop {

Assignment SolveLinearAssignment(absl::Span<const int64_t> cost, int n) {
  assert(n >= 0 && cost.size() == static_cast<size_t>(n) * n);
  Assignment result;
  if (n == 0) return result;
  constexpr int64_t kInf = std::numeric_limits<int64_t>::max() / 4;
  // 1-based columns; column 0 is the virtual start of each augmenting path.
  std::vector<int64_t> row_potential(n + 1, 0), col_potential(n + 1, 0), min_slack(n + 1);
  std::vector<int32_t> row_of_col(n + 1, 0), previous_col(n + 1, 0);
  std::vector<char> in_tree(n + 1), assigned(n + 1, 0);
  auto c = [&](int i, int j) { return cost[static_cast<size_t>(i - 1) * n + (j - 1)]; };
  // Column then row reduction give feasible potentials (every reduced cost >= 0), and a row
  // whose tight column is still free takes it at once (the initialisation of Jonker & Volgenant
  // 1987): on the tie-rich edit distance matrices few rows are left for augmenting paths.
  for (int j = 1; j <= n; ++j) {
    col_potential[j] = c(1, j);
    for (int i = 2; i <= n; ++i) col_potential[j] = std::min(col_potential[j], c(i, j));
  }
  for (int i = 1; i <= n; ++i) {
    row_potential[i] = kInf;
    for (int j = 1; j <= n; ++j) {
      row_potential[i] = std::min(row_potential[i], c(i, j) - col_potential[j]);
    }
    for (int j = 1; j <= n; ++j) {
      if (row_of_col[j] == 0 && c(i, j) - row_potential[i] - col_potential[j] == 0) {
        row_of_col[j] = i;
        assigned[i] = 1;
        break;
      }
    }
  }
  for (int row = 1; row <= n; ++row) {
    if (assigned[row]) continue;
    row_of_col[0] = row;
    int col = 0;
    std::fill(min_slack.begin(), min_slack.end(), kInf);
    std::fill(in_tree.begin(), in_tree.end(), 0);
    do {
      in_tree[col] = 1;
      const int i = row_of_col[col];
      const int64_t* cost_row = cost.data() + static_cast<size_t>(i - 1) * n;
      int64_t delta = kInf;
      int next_col = 0;
      for (int j = 1; j <= n; ++j) {
        if (in_tree[j]) continue;
        const int64_t slack = cost_row[j - 1] - row_potential[i] - col_potential[j];
        if (slack < min_slack[j]) {
          min_slack[j] = slack;
          previous_col[j] = col;
        }
        if (min_slack[j] < delta) {
          delta = min_slack[j];
          next_col = j;
        }
      }
      // Keeps every reduced cost non-negative and the tree edges tight.
      for (int j = 0; j <= n; ++j) {
        if (in_tree[j]) {
          row_potential[row_of_col[j]] += delta;
          col_potential[j] -= delta;
        } else {
          min_slack[j] -= delta;
        }
      }
      col = next_col;
    } while (row_of_col[col] != 0);
    do {
      const int prev = previous_col[col];
      row_of_col[col] = row_of_col[prev];
      col = prev;
    } while (col != 0);
  }
  result.column_of_row.assign(n, 0);
  for (int j = 1; j <= n; ++j) {
    const int i = row_of_col[j] - 1;
    result.column_of_row[i] = j - 1;
    result.cost += cost[static_cast<size_t>(i) * n + (j - 1)];
  }
  return result;
}

}  // namespace gallop
