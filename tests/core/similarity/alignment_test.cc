#include "core/similarity/alignment.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "tests/scoring_support.h"

namespace gallop {
namespace {

using ::testing::ElementsAre;
using ::testing::Pair;
using Pairs = std::vector<std::pair<int, int>>;

// K labels scoring `match` with themselves and `mismatch` with every other label.
ScoringScheme MatchMismatch(int k, double match, double mismatch, double gap) {
  ScoringScheme s;
  s.substitution = Eigen::MatrixXd::Constant(k, k, mismatch);
  s.substitution.diagonal().setConstant(match);
  s.gap = gap;
  return s;
}

// Thesis eq. 5-2 evaluated on a given set of pairs.
double ScoreOfPairs(const std::vector<int>& a, const std::vector<int>& b, const Pairs& pairs,
                    const ScoringScheme& s) {
  if (pairs.empty()) return 0;
  double total = 0;
  for (auto [i, j] : pairs) total += s.substitution(a[i], b[j]);
  const int n = static_cast<int>(pairs.size());
  const int unmatched = (pairs.back().first - pairs.front().first + 1 - n) +
                        (pairs.back().second - pairs.front().second + 1 - n);
  return total - s.gap * unmatched;
}

// Oracle independent of the Smith-Waterman recurrence: the best chain of pairs, where chain(i, j)
// is the best alignment whose first pair is (i, j), extended by any later pair (i', j') at the
// cost of the labels skipped in between. O(n^2 m^2).
double BestChainScore(const std::vector<int>& a, const std::vector<int>& b,
                      const ScoringScheme& s) {
  const int n = static_cast<int>(a.size());
  const int m = static_cast<int>(b.size());
  std::vector<double> chain(static_cast<size_t>(n) * m, 0.0);
  double best = 0;
  for (int i = n - 1; i >= 0; --i) {
    for (int j = m - 1; j >= 0; --j) {
      double tail = 0;
      for (int i2 = i + 1; i2 < n; ++i2) {
        for (int j2 = j + 1; j2 < m; ++j2) {
          tail = std::max(tail, chain[i2 * m + j2] - s.gap * ((i2 - i - 1) + (j2 - j - 1)));
        }
      }
      chain[i * m + j] = s.substitution(a[i], b[j]) + tail;
      best = std::max(best, chain[i * m + j]);
    }
  }
  return best;
}

bool IsContiguousPart(const std::vector<int>& part, const std::vector<int>& whole) {
  return std::search(whole.begin(), whole.end(), part.begin(), part.end()) != whole.end();
}

void ExpectValidAlignment(const LocalAlignment& al, const std::vector<int>& a,
                          const std::vector<int>& b, const ScoringScheme& s) {
  EXPECT_GE(al.score, 0);
  if (al.pairs.empty()) {
    EXPECT_EQ(al.score, 0);
    EXPECT_EQ(al.a_begin, 0);
    EXPECT_EQ(al.a_end, 0);
    EXPECT_EQ(al.b_begin, 0);
    EXPECT_EQ(al.b_end, 0);
    return;
  }
  for (size_t p = 1; p < al.pairs.size(); ++p) {
    EXPECT_LT(al.pairs[p - 1].first, al.pairs[p].first);
    EXPECT_LT(al.pairs[p - 1].second, al.pairs[p].second);
  }
  EXPECT_EQ(al.a_begin, al.pairs.front().first);
  EXPECT_EQ(al.b_begin, al.pairs.front().second);
  EXPECT_EQ(al.a_end, al.pairs.back().first + 1);
  EXPECT_EQ(al.b_end, al.pairs.back().second + 1);
  EXPECT_GE(al.a_begin, 0);
  EXPECT_LE(al.a_end, static_cast<int>(a.size()));
  EXPECT_LE(al.b_end, static_cast<int>(b.size()));
  EXPECT_NEAR(ScoreOfPairs(a, b, al.pairs, s), al.score, 1e-9 * (1 + al.score));
}

// Hand-scored Smith-Waterman alignments.

TEST(SmithWatermanTest, IdenticalSequencesAlignWholly) {
  const ScoringScheme s = MatchMismatch(3, 3, -1, 2);
  const std::vector<int> a = {0, 1, 2, 1};
  const LocalAlignment al = AlignSmithWaterman(a, a, s);
  EXPECT_EQ(al.score, 4 * 3.0);
  EXPECT_THAT(al.pairs, ElementsAre(Pair(0, 0), Pair(1, 1), Pair(2, 2), Pair(3, 3)));
  EXPECT_EQ(al.a_begin, 0);
  EXPECT_EQ(al.a_end, 4);
  EXPECT_EQ(al.b_begin, 0);
  EXPECT_EQ(al.b_end, 4);
}

TEST(SmithWatermanTest, MismatchInsideIsKeptWhenCheaperThanTwoGaps) {
  // Matching through the mismatch: 3 - 1 + 3 = 5. Skipping a[1] only: 3 - 2 + 3 = 4.
  // Skipping a[1] and b[1]: 3 - 2 * 2 + 3 = 2. A single match: 3.
  const ScoringScheme s = MatchMismatch(3, 3, -1, 2);
  const std::vector<int> a = {0, 1, 2};
  const std::vector<int> b = {0, 2, 2};
  const LocalAlignment al = AlignSmithWaterman(a, b, s);
  EXPECT_EQ(al.score, 5);
  EXPECT_THAT(al.pairs, ElementsAre(Pair(0, 0), Pair(1, 1), Pair(2, 2)));
}

TEST(SmithWatermanTest, GapInAIsTakenWhenCheaperThanMismatch) {
  // (0,0) (1,1), a[2] unmatched, (3,2): 3 + 3 - 1 + 3 = 8; through the mismatch a[2]-b[2]:
  // 3 + 3 - 3 = 3; the first two pairs alone: 6.
  const ScoringScheme s = MatchMismatch(3, 3, -3, 1);
  const std::vector<int> a = {0, 1, 2, 0};
  const std::vector<int> b = {0, 1, 0};
  const LocalAlignment al = AlignSmithWaterman(a, b, s);
  EXPECT_EQ(al.score, 8);
  EXPECT_THAT(al.pairs, ElementsAre(Pair(0, 0), Pair(1, 1), Pair(3, 2)));
  EXPECT_EQ(al.a_begin, 0);
  EXPECT_EQ(al.a_end, 4);
  EXPECT_EQ(al.b_begin, 0);
  EXPECT_EQ(al.b_end, 3);
}

TEST(SmithWatermanTest, BestLocalAlignmentInTheMiddleIsFound) {
  // "0 1" is the only common run: a[1..2] against b[2..3], 3 + 3 = 6. Extending it meets a
  // mismatch (-3) on either side, and gaps cost 4.
  const ScoringScheme s = MatchMismatch(3, 3, -3, 4);
  const std::vector<int> a = {2, 0, 1, 2};
  const std::vector<int> b = {1, 1, 0, 1, 1};
  const LocalAlignment al = AlignSmithWaterman(a, b, s);
  EXPECT_EQ(al.score, 6);
  EXPECT_THAT(al.pairs, ElementsAre(Pair(1, 2), Pair(2, 3)));
  EXPECT_EQ(al.a_begin, 1);
  EXPECT_EQ(al.a_end, 3);
  EXPECT_EQ(al.b_begin, 2);
  EXPECT_EQ(al.b_end, 4);
}

TEST(SmithWatermanTest, AllMismatchesGiveTheEmptyAlignment) {
  const ScoringScheme s = MatchMismatch(3, 3, -1, 2);
  const std::vector<int> a = {0, 0};
  const std::vector<int> b = {1, 2, 1};
  const LocalAlignment al = AlignSmithWaterman(a, b, s);
  EXPECT_EQ(al.score, 0);
  EXPECT_TRUE(al.pairs.empty());
  EXPECT_EQ(al.a_end, 0);
  EXPECT_EQ(al.b_end, 0);
  EXPECT_EQ(SmithWatermanScore(a, b, s), 0);
}

TEST(SmithWatermanTest, EmptyInputGivesTheEmptyAlignment) {
  const ScoringScheme s = MatchMismatch(3, 3, -1, 2);
  const std::vector<int> a = {0, 1};
  const std::vector<int> none;
  EXPECT_EQ(AlignSmithWaterman(a, none, s).score, 0);
  EXPECT_TRUE(AlignSmithWaterman(none, a, s).pairs.empty());
  EXPECT_EQ(SmithWatermanScore(none, none, s), 0);
}

TEST(SmithWatermanTest, EqualMaximaEndAtTheFirstCellInRowMajorOrder) {
  // a[0]-b[0] and a[2]-b[0] both score 2 (reaching a[2] from a[0] costs 2 - 2 - 1 < 0).
  const ScoringScheme s = MatchMismatch(3, 2, -2, 1);
  const std::vector<int> a = {0, 1, 0};
  const std::vector<int> b = {0};
  EXPECT_THAT(AlignSmithWaterman(a, b, s).pairs, ElementsAre(Pair(0, 0)));
  EXPECT_THAT(AlignSmithWaterman(b, a, s).pairs, ElementsAre(Pair(0, 0)));
}

TEST(SmithWatermanTest, TracebackPrefersDiagonalSoTheGapComesFirst) {
  // a = 0 1 1 2, b = 0 1 2: either a[1] or a[2] is left unmatched, both 2 + 2 - 1 + 2 = 5. At
  // cell (a[2], b[1]) the diagonal (via a[1] unmatched) ties with up (via a[2] unmatched); the
  // diagonal wins, so the pairs are (0,0) (2,1) (3,2).
  const ScoringScheme s = MatchMismatch(3, 2, -2, 1);
  const std::vector<int> a = {0, 1, 1, 2};
  const std::vector<int> b = {0, 1, 2};
  const LocalAlignment al = AlignSmithWaterman(a, b, s);
  EXPECT_EQ(al.score, 5);
  EXPECT_THAT(al.pairs, ElementsAre(Pair(0, 0), Pair(2, 1), Pair(3, 2)));
}

TEST(SmithWatermanTest, ZeroSumPrefixIsDropped) {
  // 0-0 then 1-3 sums to 1 - 1 = 0, so the alignment starts at 2-2: 1 + 1 = 2, the same score
  // as the whole diagonal.
  const ScoringScheme s = MatchMismatch(4, 1, -1, 5);
  const std::vector<int> a = {0, 1, 2, 3};
  const std::vector<int> b = {0, 3, 2, 3};
  const LocalAlignment al = AlignSmithWaterman(a, b, s);
  EXPECT_EQ(al.score, 2);
  EXPECT_THAT(al.pairs, ElementsAre(Pair(2, 2), Pair(3, 3)));
}

TEST(SmithWatermanTest, UsesTheSubstitutionEntryOfEachPair) {
  // Asymmetric entries catch a transposed lookup: S(0,1) = 5 while S(1,0) = -5.
  ScoringScheme s = MatchMismatch(2, 1, -1, 1);
  s.substitution(0, 1) = 5;
  s.substitution(1, 0) = -5;
  const std::vector<int> a = {0};
  const std::vector<int> b = {1};
  EXPECT_EQ(AlignSmithWaterman(a, b, s).score, 5);
  EXPECT_EQ(SmithWatermanScore(a, b, s), 5);
  EXPECT_EQ(AlignSmithWaterman(b, a, s).score, 0);
  EXPECT_EQ(SmithWatermanScore(b, a, s), 0);
}

// Smith-Waterman against oracles on random input.

TEST(SmithWatermanTest, ScoreMatchesAnIndependentChainOracle) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> length(0, 9);
  for (int trial = 0; trial < 300; ++trial) {
    const int k = 2 + trial % 5;
    ScoringScheme s = ClusterScoring(k, rng);
    // Vary the gap so that gaps are sometimes taken and sometimes not.
    s.gap *= 0.25 * (trial % 8);
    const std::vector<int> a = RandomLabels(length(rng), k, rng);
    const std::vector<int> b = RandomLabels(length(rng), k, rng);
    const LocalAlignment al = AlignSmithWaterman(a, b, s);
    EXPECT_NEAR(al.score, BestChainScore(a, b, s), 1e-9) << "trial " << trial;
    ExpectValidAlignment(al, a, b, s);
  }
}

TEST(SmithWatermanTest, ScoreOnlyScanEqualsTracebackScoreBitForBit) {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> length(0, 70);
  for (int trial = 0; trial < 300; ++trial) {
    const int k = 8;
    const ScoringScheme s = ClusterScoring(k, rng);
    const std::vector<int> a = RandomLabels(length(rng), k, rng);
    const std::vector<int> b = RandomLabels(length(rng), k, rng);
    const LocalAlignment al = AlignSmithWaterman(a, b, s);
    EXPECT_EQ(SmithWatermanScore(a, b, s), al.score) << "trial " << trial;
    ExpectValidAlignment(al, a, b, s);
  }
  // Longer than the inline buffer of the scan.
  const ScoringScheme s = ClusterScoring(8, rng);
  const std::vector<int> a = RandomLabels(37, 8, rng);
  const std::vector<int> b = RandomLabels(300, 8, rng);
  EXPECT_EQ(SmithWatermanScore(a, b, s), AlignSmithWaterman(a, b, s).score);
}

// Similarity: thesis properties P.1-P.4.

TEST(SimilarityTest, SelfScoreIsTheSumOfTheDiagonal) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const ScoringScheme s = ClusterScoring(8, rng);
    const std::vector<int> a = RandomLabels(1 + trial, 8, rng);
    double diagonal = 0;
    for (int l : a) diagonal += s.substitution(l, l);
    EXPECT_NEAR(SmithWatermanScore(a, a, s), diagonal, 1e-9 * diagonal);
  }
}

TEST(SimilarityTest, RandomPairsSatisfyThesisPropertiesP1ToP4) {
  std::mt19937 rng(2024);
  std::uniform_int_distribution<int> length(1, 40);
  int substrings = 0;
  for (int trial = 0; trial < 400; ++trial) {
    // Few labels make long shared runs and contiguous parts likely.
    const int k = 2 + trial % 7;
    const ScoringScheme s = ClusterScoring(k, rng);
    const std::vector<int> a = RandomLabels(1 + length(rng) / 8, k, rng);
    const std::vector<int> b = RandomLabels(length(rng), k, rng);
    const Similarity ab = ComputeSimilarity(a, b, s);
    const Similarity ba = ComputeSimilarity(b, a, s);
    // P.1
    EXPECT_GE(ab.rho, 0);
    // P.2
    EXPECT_EQ(ab.delta_ab, ba.delta_ab);
    EXPECT_EQ(ab.rho, ba.rho);
    // P.3
    const double lo = std::min(ab.delta_aa, ab.delta_bb);
    const double hi = std::max(ab.delta_aa, ab.delta_bb);
    const double bound = std::sqrt(lo / hi);
    EXPECT_LE(bound, 1);
    EXPECT_LE(ab.rho, bound * (1 + 1e-12));
    // P.3 tight and P.4: the bound is reached exactly when the shorter-scoring sequence is a
    // contiguous part of the other.
    const std::vector<int>& part = ab.delta_aa <= ab.delta_bb ? a : b;
    const std::vector<int>& whole = ab.delta_aa <= ab.delta_bb ? b : a;
    if (IsContiguousPart(part, whole)) {
      ++substrings;
      EXPECT_DOUBLE_EQ(ab.rho, bound) << "trial " << trial;
    } else {
      EXPECT_LT(ab.rho, bound * (1 - 1e-9)) << "trial " << trial;
    }
    EXPECT_EQ(ab.delta_ab, ab.alignment.score);
  }
  // The loop must have exercised both branches.
  EXPECT_GT(substrings, 20);
  EXPECT_LT(substrings, 380);
}

TEST(SimilarityTest, EqualSequencesHaveRhoOne) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 50; ++trial) {
    const ScoringScheme s = ClusterScoring(8, rng);
    const std::vector<int> a = RandomLabels(1 + trial, 8, rng);
    EXPECT_DOUBLE_EQ(ComputeSimilarity(a, a, s).rho, 1.0);
  }
}

TEST(SimilarityTest, ContiguousSubsequenceReachesTheBoundExactly) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 200; ++trial) {
    const ScoringScheme s = ClusterScoring(8, rng);
    const std::vector<int> b = RandomLabels(2 + trial % 50, 8, rng);
    std::uniform_int_distribution<int> pos(0, static_cast<int>(b.size()) - 1);
    int first = pos(rng);
    int last = pos(rng);
    if (first > last) std::swap(first, last);
    const std::vector<int> a(b.begin() + first, b.begin() + last + 1);
    const Similarity sim = ComputeSimilarity(a, b, s);
    EXPECT_DOUBLE_EQ(sim.delta_ab, sim.delta_aa);
    EXPECT_DOUBLE_EQ(sim.rho, std::sqrt(sim.delta_aa / sim.delta_bb));
  }
}

TEST(SimilarityTest, PerturbedSubsequenceFallsBelowTheBound) {
  // P.4 from the other side: change one label of a contiguous part, or insert one, and rho drops
  // strictly below sqrt(d_AA / d_BB) unless the result happens to occur in b.
  std::mt19937 rng(13);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const ScoringScheme s = ClusterScoring(8, rng);
    const std::vector<int> b = RandomLabels(30, 8, rng);
    std::vector<int> a(b.begin() + 5, b.begin() + 15);
    if (trial % 2 == 0) {
      a[trial % 10] = (a[trial % 10] + 1 + trial % 7) % 8;
    } else {
      a.insert(a.begin() + 1 + trial % 8, trial % 8);
    }
    if (IsContiguousPart(a, b)) continue;
    ++checked;
    const Similarity sim = ComputeSimilarity(a, b, s);
    ASSERT_LE(sim.delta_aa, sim.delta_bb);
    EXPECT_LT(sim.rho, std::sqrt(sim.delta_aa / sim.delta_bb) * (1 - 1e-9));
  }
  EXPECT_GT(checked, 150);
}

TEST(SimilarityTest, ZeroSelfScoreGivesRhoZero) {
  // A label with a non-positive self score makes d_AA = 0; rho is then defined as 0.
  ScoringScheme s = MatchMismatch(2, 1, -1, 1);
  s.substitution(1, 1) = 0;
  const std::vector<int> a = {1, 1};
  const std::vector<int> b = {0, 1};
  const Similarity sim = ComputeSimilarity(a, b, s);
  EXPECT_EQ(sim.delta_aa, 0);
  EXPECT_EQ(sim.rho, 0);
  EXPECT_EQ(ComputeSimilarity({}, b, s).rho, 0);
}

// DTW, subsequence DTW and mDTW.

Eigen::MatrixXd Matrix(int rows, int cols, std::initializer_list<double> values) {
  Eigen::MatrixXd m(rows, cols);
  auto it = values.begin();
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) m(i, j) = *it++;
  }
  return m;
}

// Every warping path from an allowed start to an allowed end, by depth-first enumeration.
double BruteForceWarpingCost(const Eigen::MatrixXd& d,
                             const std::function<bool(int, int)>& is_start,
                             const std::function<bool(int, int)>& is_end) {
  double best = std::numeric_limits<double>::infinity();
  std::function<void(int, int, double)> walk = [&](int i, int j, double cost) {
    cost += d(i, j);
    if (is_end(i, j)) best = std::min(best, cost);
    if (i + 1 < d.rows()) walk(i + 1, j, cost);
    if (j + 1 < d.cols()) walk(i, j + 1, cost);
    if (i + 1 < d.rows() && j + 1 < d.cols()) walk(i + 1, j + 1, cost);
  };
  for (int i = 0; i < d.rows(); ++i) {
    for (int j = 0; j < d.cols(); ++j) {
      if (is_start(i, j)) walk(i, j, 0);
    }
  }
  return best;
}

void ExpectValidPath(const WarpingPath& path, const Eigen::MatrixXd& d) {
  ASSERT_FALSE(path.pairs.empty());
  double cost = 0;
  for (size_t p = 0; p < path.pairs.size(); ++p) {
    const auto [i, j] = path.pairs[p];
    cost += d(i, j);
    if (p == 0) continue;
    const int di = i - path.pairs[p - 1].first;
    const int dj = j - path.pairs[p - 1].second;
    EXPECT_TRUE((di == 1 && dj == 0) || (di == 0 && dj == 1) || (di == 1 && dj == 1))
        << "step " << p;
  }
  EXPECT_NEAR(cost, path.cost, 1e-12);
}

TEST(DtwTest, MdtwFollowsTheOnlyZeroPathWithAHorizontalStep) {
  const Eigen::MatrixXd d = Matrix(3, 4,
                                   {0, 0, 9, 9,  //
                                    9, 9, 0, 9,  //
                                    9, 9, 9, 0});
  const WarpingPath path = AlignMdtw(d);
  EXPECT_EQ(path.cost, 0);
  EXPECT_THAT(path.pairs, ElementsAre(Pair(0, 0), Pair(0, 1), Pair(1, 2), Pair(2, 3)));
}

TEST(DtwTest, DtwSkipsAnExpensiveFirstRowThatMdtwMustPay) {
  // Aligning all of b needs no part of row 0: (1,0) (2,1) (2,2) (3,3) costs 0. mDTW has to
  // start at (0,0) = 5 and then takes the same zeros.
  const Eigen::MatrixXd d = Matrix(4, 4,
                                   {5, 5, 5, 5,  //
                                    0, 5, 5, 5,  //
                                    5, 0, 0, 5,  //
                                    5, 5, 5, 0});
  const WarpingPath dtw = AlignDtw(d);
  EXPECT_EQ(dtw.cost, 0);
  EXPECT_THAT(dtw.pairs, ElementsAre(Pair(1, 0), Pair(2, 1), Pair(2, 2), Pair(3, 3)));
  const WarpingPath mdtw = AlignMdtw(d);
  EXPECT_EQ(mdtw.cost, 5);
  EXPECT_THAT(mdtw.pairs, ElementsAre(Pair(0, 0), Pair(1, 0), Pair(2, 1), Pair(2, 2), Pair(3, 3)));
  // The transposed problem gives the transposed path.
  const WarpingPath transposed = AlignDtw(d.transpose());
  EXPECT_EQ(transposed.cost, 0);
  EXPECT_THAT(transposed.pairs, ElementsAre(Pair(0, 1), Pair(1, 2), Pair(2, 2), Pair(3, 3)));
}

TEST(DtwTest, SubsequenceDtwAlignsEveryRowAndFindsTheBestColumns) {
  // Row sequence "x y" occurs in columns 2..3.
  const Eigen::MatrixXd d = Matrix(2, 5,
                                   {4, 4, 0, 4, 4,  //
                                    4, 4, 4, 0, 4});
  const WarpingPath path = AlignSubsequenceDtw(d);
  EXPECT_EQ(path.cost, 0);
  EXPECT_THAT(path.pairs, ElementsAre(Pair(0, 2), Pair(1, 3)));
}

TEST(DtwTest, TiesPreferTheDiagonal) {
  const Eigen::MatrixXd zeros = Eigen::MatrixXd::Zero(3, 3);
  EXPECT_THAT(AlignMdtw(zeros).pairs, ElementsAre(Pair(0, 0), Pair(1, 1), Pair(2, 2)));
  // Free ends: the first end column, then straight up to row 0.
  EXPECT_THAT(AlignSubsequenceDtw(zeros).pairs, ElementsAre(Pair(0, 0), Pair(1, 0), Pair(2, 0)));
  // Both orientations cost 0: DTW keeps the one that aligns every row.
  EXPECT_THAT(AlignDtw(Eigen::MatrixXd::Zero(2, 3)).pairs, ElementsAre(Pair(0, 0), Pair(1, 0)));
  EXPECT_THAT(AlignDtw(Eigen::MatrixXd::Zero(3, 2)).pairs,
              ElementsAre(Pair(0, 0), Pair(1, 0), Pair(2, 0)));
}

TEST(DtwTest, MdtwPathRunsCornerToCorner) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> value(0, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 1 + trial % 7;
    const int m = 1 + (trial * 3) % 11;
    Eigen::MatrixXd d(n, m);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) d(i, j) = value(rng);
    }
    const WarpingPath path = AlignMdtw(d);
    ASSERT_FALSE(path.pairs.empty());
    EXPECT_EQ(path.pairs.front(), std::make_pair(0, 0));
    EXPECT_EQ(path.pairs.back(), std::make_pair(n - 1, m - 1));
    ExpectValidPath(path, d);
  }
}

TEST(DtwTest, CostsMatchBruteForceEnumerationOfPaths) {
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> value(0, 1);
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 1 + trial % 4;
    const int m = 1 + (trial / 4) % 5;
    Eigen::MatrixXd d(n, m);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < m; ++j) d(i, j) = value(rng);
    }
    const double mdtw = BruteForceWarpingCost(
        d, [](int i, int j) { return i == 0 && j == 0; },
        [&](int i, int j) { return i == n - 1 && j == m - 1; });
    const double rows_complete = BruteForceWarpingCost(
        d, [](int i, int) { return i == 0; }, [&](int i, int) { return i == n - 1; });
    const double cols_complete = BruteForceWarpingCost(
        d, [](int, int j) { return j == 0; }, [&](int, int j) { return j == m - 1; });

    const WarpingPath m_path = AlignMdtw(d);
    const WarpingPath s_path = AlignSubsequenceDtw(d);
    const WarpingPath d_path = AlignDtw(d);
    EXPECT_NEAR(m_path.cost, mdtw, 1e-12) << "trial " << trial;
    EXPECT_NEAR(s_path.cost, rows_complete, 1e-12) << "trial " << trial;
    EXPECT_NEAR(d_path.cost, std::min(rows_complete, cols_complete), 1e-12) << "trial " << trial;
    ExpectValidPath(m_path, d);
    ExpectValidPath(s_path, d);
    ExpectValidPath(d_path, d);
    EXPECT_EQ(s_path.pairs.front().first, 0);
    EXPECT_EQ(s_path.pairs.back().first, n - 1);
    const bool all_rows = d_path.pairs.front().first == 0 && d_path.pairs.back().first == n - 1;
    const bool all_cols = d_path.pairs.front().second == 0 && d_path.pairs.back().second == m - 1;
    EXPECT_TRUE(all_rows || all_cols) << "trial " << trial;
  }
}

TEST(DtwTest, EmptyMatrixGivesAnEmptyPath) {
  const Eigen::MatrixXd empty(0, 3);
  EXPECT_TRUE(AlignDtw(empty).pairs.empty());
  EXPECT_TRUE(AlignMdtw(empty).pairs.empty());
  EXPECT_EQ(AlignSubsequenceDtw(empty).cost, 0);
}

// Key frames back to frames.

MATCHER_P4(IsBlock, a_first, a_last, b_first, b_last, "") {
  return arg.first.first == a_first && arg.first.last == a_last && arg.second.first == b_first &&
         arg.second.last == b_last;
}

TEST(MatchedFrameRangesTest, DiagonalRunsMergeAndGapsSplit) {
  const std::vector<FrameRange> a = {{0, 2}, {3, 3}, {4, 7}, {8, 9}};
  const std::vector<FrameRange> b = {{0, 1}, {2, 5}, {6, 6}, {7, 9}};
  // Key frames 0-1 of a match 0-1 of b, key frame 2 of a is a gap, 3 matches 2.
  const Pairs pairs = {{0, 0}, {1, 1}, {3, 2}};
  EXPECT_THAT(MatchedFrameRanges(a, b, pairs),
              ElementsAre(IsBlock(0, 3, 0, 5), IsBlock(8, 9, 6, 6)));
}

TEST(MatchedFrameRangesTest, RepeatedKeyFrameOfAWarpingPathStartsANewBlock) {
  const std::vector<FrameRange> a = {{0, 2}, {3, 3}, {4, 7}, {8, 9}};
  const std::vector<FrameRange> b = {{0, 1}, {2, 5}, {6, 6}, {7, 9}};
  const Pairs pairs = {{0, 0}, {0, 1}, {1, 2}, {2, 2}, {3, 3}};
  EXPECT_THAT(MatchedFrameRanges(a, b, pairs),
              ElementsAre(IsBlock(0, 2, 0, 1), IsBlock(0, 3, 2, 6), IsBlock(4, 9, 6, 9)));
  EXPECT_TRUE(MatchedFrameRanges(a, b, {}).empty());
}

TEST(FrameDistanceMatrixTest, EveryFrameTakesItsKeyFramesDistance) {
  const Eigen::MatrixXd key = Matrix(2, 2,
                                     {1, 2,  //
                                      3, 4});
  const std::vector<FrameRange> a = {{0, 1}, {2, 2}};
  const std::vector<FrameRange> b = {{0, 0}, {1, 2}};
  const Eigen::MatrixXd expected = Matrix(3, 3,
                                          {1, 2, 2,  //
                                           1, 2, 2,  //
                                           3, 4, 4});
  EXPECT_EQ(FrameDistanceMatrix(key, a, b), expected);
}

}  // namespace
}  // namespace gallop
