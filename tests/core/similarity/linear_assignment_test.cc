#include "core/similarity/linear_assignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>
#include <vector>

namespace gallop {
namespace {

int64_t BruteForceCost(const std::vector<int64_t>& cost, int n) {
  std::vector<int> perm(n);
  std::iota(perm.begin(), perm.end(), 0);
  int64_t best = -1;
  do {
    int64_t sum = 0;
    for (int i = 0; i < n; ++i) sum += cost[i * n + perm[i]];
    if (best < 0 || sum < best) best = sum;
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

TEST(LinearAssignmentTest, EmptyMatrixGivesEmptyAssignment) {
  const Assignment a = SolveLinearAssignment({}, 0);
  EXPECT_TRUE(a.column_of_row.empty());
  EXPECT_EQ(a.cost, 0);
}

TEST(LinearAssignmentTest, HandScoredThreeByThree) {
  // Rows pick columns 1, 0, 2: 1 + 2 + 2 = 5; every other permutation costs more.
  const std::vector<int64_t> cost = {4, 1, 3,  //
                                     2, 0, 5,  //
                                     3, 2, 2};
  const Assignment a = SolveLinearAssignment(cost, 3);
  EXPECT_EQ(a.column_of_row, (std::vector<int32_t>{1, 0, 2}));
  EXPECT_EQ(a.cost, 5);
}

TEST(LinearAssignmentTest, MatchesBruteForceOnRandomMatricesWithForbiddenEntries) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 7;
    std::uniform_int_distribution<int64_t> value(0, trial % 3 == 0 ? 3 : 100);
    std::bernoulli_distribution forbidden(0.3);
    std::vector<int64_t> cost(n * n);
    for (auto& c : cost) c = forbidden(rng) ? kForbiddenAssignment : value(rng);
    // Keep one feasible permutation (the diagonal), as the GED matrices do.
    for (int i = 0; i < n; ++i) cost[i * n + i] = value(rng);
    const Assignment a = SolveLinearAssignment(cost, n);
    std::vector<int32_t> sorted = a.column_of_row;
    std::sort(sorted.begin(), sorted.end());
    std::vector<int32_t> identity(n);
    std::iota(identity.begin(), identity.end(), 0);
    ASSERT_EQ(sorted, identity) << "trial " << trial;
    int64_t sum = 0;
    for (int i = 0; i < n; ++i) sum += cost[i * n + a.column_of_row[i]];
    EXPECT_EQ(a.cost, sum);
    EXPECT_EQ(a.cost, BruteForceCost(cost, n)) << "trial " << trial;
  }
}

}  // namespace
}  // namespace gallop
