// Minimum-cost perfect assignment on a square cost matrix: the Hungarian method (Kuhn 1955,
// Munkres 1957) in its shortest-augmenting-path form with row and column potentials, O(n^3)
// time and O(n^2) input. Used by the bipartite graph edit distance bound of Riesen & Bunke
// (2009), where n = |V1| + |V2| is small (usually below 30).
#ifndef GALLOP_CORE_SIMILARITY_LINEAR_ASSIGNMENT_H_
#define GALLOP_CORE_SIMILARITY_LINEAR_ASSIGNMENT_H_

#include <cstdint>
#include <vector>

#include "absl/types/span.h"

namespace gallop {

// An entry at least this large is a forbidden pairing. Costs must stay below it, and a perfect
// assignment avoiding forbidden entries must exist (the bipartite GED matrix always has one).
inline constexpr int64_t kForbiddenAssignment = int64_t{1} << 40;

struct Assignment {
  // Column assigned to each row (n entries, a permutation of 0..n-1).
  std::vector<int32_t> column_of_row;
  // Sum of the chosen entries.
  int64_t cost = 0;
};

// `cost` is n x n, row-major (n * n entries), entries in [0, kForbiddenAssignment]. Returns a
// minimum-cost assignment; deterministic (ties go to the lowest column index reached first).
// n == 0 gives an empty assignment of cost 0.
Assignment SolveLinearAssignment(absl::Span<const int64_t> cost, int n);

}  // namespace gallop

#endif  // GALLOP_CORE_SIMILARITY_LINEAR_ASSIGNMENT_H_
