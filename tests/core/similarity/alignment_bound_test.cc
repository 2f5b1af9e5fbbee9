#include "core/similarity/alignment_bound.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "core/similarity/alignment.h"
#include "tests/scoring_support.h"

namespace gallop {
namespace {

// The vector paths of this CPU; each test runs on every one of them (SSE4.1 forced as well).
std::vector<SimdIsa> VectorIsas() {
  std::vector<SimdIsa> isas;
  for (SimdIsa isa : {SimdIsa::kSse41, SimdIsa::kAvx2}) {
    if (SimdIsaSupported(isa)) isas.push_back(isa);
  }
  return isas;
}

// Integer scores in [-9, 9] with a larger diagonal, integer gap in [0, 4].
ScoringScheme IntegerScoring(int k, std::mt19937& rng) {
  std::uniform_int_distribution<int> score(-9, 9);
  ScoringScheme s;
  s.substitution.resize(k, k);
  for (int i = 0; i < k; ++i) {
    for (int j = 0; j < k; ++j) s.substitution(i, j) = i == j ? 10 + score(rng) : score(rng);
  }
  s.gap = std::uniform_int_distribution<int>(0, 4)(rng);
  return s;
}

// Stored sequences of lengths 0..max_length in random order, as bytes and as ints.
struct Corpus {
  std::vector<std::vector<uint8_t>> bytes;
  std::vector<std::vector<int>> ints;
  std::vector<absl::Span<const uint8_t>> spans;
};

Corpus RandomCorpus(int count, int max_length, int k, std::mt19937& rng) {
  Corpus c;
  std::uniform_int_distribution<int> length(0, max_length);
  for (int s = 0; s < count; ++s) {
    c.ints.push_back(RandomLabels(length(rng), k, rng));
    c.bytes.emplace_back(c.ints.back().begin(), c.ints.back().end());
  }
  for (const std::vector<uint8_t>& b : c.bytes) c.spans.emplace_back(b);
  return c;
}

TEST(AlignmentBoundTest, IntegerScoresEqualSmithWatermanForAnIntegerScoringOnEveryIsa) {
  ASSERT_FALSE(VectorIsas().empty()) << "an x86-64 CPU without SSE4.1";
  std::mt19937 rng(1);
  for (SimdIsa isa : VectorIsas()) {
    // K across the 1-4 shuffle chunks, including each chunk's edges.
    for (int k : {1, 3, 8, 16, 17, 33, 48, 64}) {
      const ScoringScheme scoring = IntegerScoring(k, rng);
      const Corpus corpus = RandomCorpus(203, 70, k, rng);  // a partial last batch
      for (int query_length : {0, 1, 5, 23, 60}) {
        const std::vector<int> query = RandomLabels(query_length, k, rng);
        SmithWatermanBounder bounder(query, scoring, isa, /*scale=*/1);
        std::vector<int32_t> scores(corpus.spans.size());
        bounder.IntegerScores(corpus.spans, absl::MakeSpan(scores));
        for (size_t s = 0; s < scores.size(); ++s) {
          ASSERT_EQ(scores[s], SmithWatermanScore(query, corpus.ints[s], scoring))
              << SimdIsaName(isa) << " K " << k << " |q| " << query_length << " sequence " << s;
        }
      }
    }
  }
}

TEST(AlignmentBoundTest, BoundsAreAtLeastTheScoreAndWithinTheQuantisationOfIt) {
  std::mt19937 rng(2);
  for (SimdIsa isa : VectorIsas()) {
    for (int k : {4, 8, 20, 64}) {
      const ScoringScheme scoring = ClusterScoring(k, rng);
      const Corpus corpus = RandomCorpus(300, 60, k, rng);
      for (int query_length : {1, 7, 20, 45}) {
        const std::vector<int> query = RandomLabels(query_length, k, rng);
        SmithWatermanBounder bounder(query, scoring, isa);
        std::vector<double> bounds(corpus.spans.size());
        bounder.Bounds(corpus.spans, absl::MakeSpan(bounds));
        for (size_t s = 0; s < bounds.size(); ++s) {
          const double exact = SmithWatermanScore(query, corpus.ints[s], scoring);
          ASSERT_GE(bounds[s], exact) << SimdIsaName(isa) << " K " << k << " sequence " << s;
          // Each matched pair gains under one unit by rounding up, each gap under one unit by
          // rounding down: at most |q| + |s| units, plus the half unit of the margin.
          const double units = query_length + static_cast<double>(corpus.ints[s].size()) + 1;
          EXPECT_LE(bounds[s] - exact, units / bounder.scale() + 1e-6)
              << SimdIsaName(isa) << " K " << k << " sequence " << s;
        }
      }
    }
  }
}

TEST(AlignmentBoundTest, IntegerScoresAreTheSmithWatermanScoresOfTheQuantisedScoring) {
  std::mt19937 rng(7);
  for (SimdIsa isa : VectorIsas()) {
    for (int k : {8, 30}) {
      const ScoringScheme scoring = ClusterScoring(k, rng);
      const Corpus corpus = RandomCorpus(200, 60, k, rng);
      const std::vector<int> query = RandomLabels(20, k, rng);
      SmithWatermanBounder bounder(query, scoring, isa);
      // The quantisation the header states, in doubles (exact for these integers).
      ScoringScheme quantised;
      quantised.substitution = (bounder.scale() * scoring.substitution).array().ceil();
      quantised.gap = std::floor(bounder.scale() * scoring.gap);
      std::vector<int32_t> scores(corpus.spans.size());
      bounder.IntegerScores(corpus.spans, absl::MakeSpan(scores));
      for (size_t s = 0; s < scores.size(); ++s) {
        ASSERT_EQ(scores[s], SmithWatermanScore(query, corpus.ints[s], quantised))
            << SimdIsaName(isa) << " K " << k << " sequence " << s;
      }
    }
  }
}

TEST(AlignmentBoundTest, BothIsasGiveTheSameIntegerScores) {
  if (VectorIsas().size() < 2) GTEST_SKIP() << "this CPU has no AVX2";
  std::mt19937 rng(3);
  const ScoringScheme scoring = ClusterScoring(12, rng);
  const Corpus corpus = RandomCorpus(500, 80, 12, rng);
  const std::vector<int> query = RandomLabels(30, 12, rng);
  SmithWatermanBounder sse(query, scoring, SimdIsa::kSse41);
  SmithWatermanBounder avx(query, scoring, SimdIsa::kAvx2);
  std::vector<int32_t> a(corpus.spans.size()), b(corpus.spans.size());
  sse.IntegerScores(corpus.spans, absl::MakeSpan(a));
  avx.IntegerScores(corpus.spans, absl::MakeSpan(b));
  EXPECT_EQ(a, b);
}

TEST(AlignmentBoundTest, ASaturatedLaneIsBoundedByInfinityAndItsNeighboursStayExact) {
  std::mt19937 rng(4);
  ScoringScheme scoring;
  scoring.substitution = Eigen::MatrixXd::Constant(4, 4, -1);
  scoring.substitution.diagonal().setConstant(50);
  scoring.gap = 2;
  const std::vector<int> query = RandomLabels(40, 4, rng);
  // Scale 20: matching the whole query scores 40 * 50 * 20 = 40000 > 32767 units; a short
  // sequence stays far below.
  Corpus corpus;
  corpus.ints = {query, {query[0], query[1]}, RandomLabels(3, 4, rng)};
  for (int copies = 0; copies < 20; ++copies) corpus.ints.push_back(query);
  for (const std::vector<int>& s : corpus.ints) corpus.bytes.emplace_back(s.begin(), s.end());
  for (const std::vector<uint8_t>& b : corpus.bytes) corpus.spans.emplace_back(b);
  for (SimdIsa isa : VectorIsas()) {
    SmithWatermanBounder bounder(query, scoring, isa, /*scale=*/20);
    std::vector<int32_t> scores(corpus.spans.size());
    bounder.IntegerScores(corpus.spans, absl::MakeSpan(scores));
    std::vector<double> bounds(corpus.spans.size());
    bounder.Bounds(corpus.spans, absl::MakeSpan(bounds));
    EXPECT_EQ(scores[0], SmithWatermanBounder::kSaturated) << SimdIsaName(isa);
    EXPECT_EQ(bounds[0], std::numeric_limits<double>::infinity());
    EXPECT_EQ(scores[1], 20 * SmithWatermanScore(query, corpus.ints[1], scoring));
    EXPECT_EQ(scores[2], 20 * SmithWatermanScore(query, corpus.ints[2], scoring));
    for (size_t s = 3; s < scores.size(); ++s)
      EXPECT_EQ(scores[s], SmithWatermanBounder::kSaturated);
  }
}

TEST(AlignmentBoundTest, TheAutomaticScaleNeverSaturatesTheQueryAgainstItself) {
  std::mt19937 rng(5);
  for (SimdIsa isa : VectorIsas()) {
    for (int query_length : {1, 20, 300, 2000}) {
      const ScoringScheme scoring = ClusterScoring(8, rng);
      const std::vector<int> query = RandomLabels(query_length, 8, rng);
      const std::vector<uint8_t> bytes(query.begin(), query.end());
      const std::vector<absl::Span<const uint8_t>> spans = {bytes};
      SmithWatermanBounder bounder(query, scoring, isa);
      std::vector<double> bound(1);
      bounder.Bounds(spans, absl::MakeSpan(bound));
      EXPECT_TRUE(std::isfinite(bound[0])) << SimdIsaName(isa) << " |q| " << query_length;
      EXPECT_GE(bound[0], SmithWatermanScore(query, query, scoring));
    }
  }
}

TEST(AlignmentBoundTest, TheScalarPathAndMoreThan64LabelsBoundEverythingByInfinity) {
  std::mt19937 rng(6);
  const ScoringScheme wide = ClusterScoring(65, rng);
  const Corpus corpus = RandomCorpus(10, 10, 65, rng);
  const std::vector<int> query = RandomLabels(8, 65, rng);
  SmithWatermanBounder too_many(query, wide);
  EXPECT_EQ(too_many.isa(), SimdIsa::kScalar);
  SmithWatermanBounder scalar(query, wide, SimdIsa::kScalar);
  for (SmithWatermanBounder* bounder : {&too_many, &scalar}) {
    std::vector<double> bounds(corpus.spans.size());
    bounder->Bounds(corpus.spans, absl::MakeSpan(bounds));
    for (double b : bounds) EXPECT_EQ(b, std::numeric_limits<double>::infinity());
  }
}

}  // namespace
}  // namespace gallop
