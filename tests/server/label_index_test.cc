#include "server/label_index.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <optional>
#include <random>

#include "core/analysis/strain_histograms.h"
#include "core/histogram_channel.h"
#include "core/method.h"
#include "core/similarity/alignment.h"
#include "core/similarity/motion_model.h"
#include "tests/scoring_support.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// The cluster affinity of docs/method.md#cluster-model for random centres: theta = mean(D) - D, gap
// = mean(D) / 6.
ScoringScheme RandomScoring(int k, uint32_t seed) {
  std::mt19937 rng(seed);
  return ClusterScoring(k, rng);
}

storage::IndexedAnimation Entry(int64_t id, std::vector<int32_t> labels,
                                const ScoringScheme& scoring, std::vector<std::string> tags = {}) {
  storage::IndexedAnimation a;
  a.animation_id = id;
  a.name = "anim" + std::to_string(id);
  a.tags = std::move(tags);
  a.num_frames = static_cast<int>(labels.size()) * 3;
  for (size_t k = 0; k < labels.size(); ++k) a.key_frame_starts.push_back(static_cast<int>(k) * 3);
  const std::vector<int> ints(labels.begin(), labels.end());
  a.self_score = SmithWatermanScore(ints, ints, scoring);
  a.labels = std::move(labels);
  return a;
}

std::vector<storage::IndexedAnimation> RandomCorpus(int n, int k, const ScoringScheme& scoring,
                                                    uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> label(0, k - 1);
  std::uniform_int_distribution<int> length(1, 24);
  std::vector<storage::IndexedAnimation> corpus;
  for (int i = 0; i < n; ++i) {
    std::vector<int32_t> labels(length(rng));
    for (int32_t& l : labels) l = label(rng);
    // Ids out of order and with gaps: the ranking must not depend on insertion order.
    corpus.push_back(Entry(1000 - 7 * i, labels, scoring, {i % 2 ? "odd" : "even", "all"}));
  }
  return corpus;
}

// Brute force: ComputeSimilarity against every candidate, sorted by (rho desc, id asc).
std::vector<std::pair<int64_t, double>> Oracle(const std::vector<storage::IndexedAnimation>& corpus,
                                               const std::vector<int>& query,
                                               const ScoringScheme& scoring, size_t k) {
  std::vector<std::pair<int64_t, double>> all;
  for (const storage::IndexedAnimation& a : corpus) {
    const std::vector<int> labels(a.labels.begin(), a.labels.end());
    all.push_back({a.animation_id, ComputeSimilarity(query, labels, scoring).rho});
  }
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second > b.second : a.first < b.first;
  });
  all.resize(std::min(all.size(), k));
  return all;
}

TEST(LabelIndexTest, SearchEqualsBruteForceSimilarityRanking) {
  const ScoringScheme scoring = RandomScoring(6, 1);
  const std::vector<storage::IndexedAnimation> corpus = RandomCorpus(300, 6, scoring, 2);
  auto index = LabelIndex::Build(3, corpus);
  ASSERT_THAT(index, IsOk());
  for (int q = 0; q < 20; ++q) {
    const std::vector<int> query((*index)->LabelsAsInts(q));
    SearchOptions options;
    options.top_k = 15;
    const SearchResult result = (*index)->Search(query, (*index)->self_score(q), scoring, options);
    const auto expected = Oracle(corpus, query, scoring, 15);
    ASSERT_EQ(result.hits.size(), expected.size());
    EXPECT_EQ(result.candidates, 300);
    for (size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(result.hits[i].animation_id, expected[i].first) << "query " << q << " rank " << i;
      EXPECT_EQ(result.hits[i].rho, expected[i].second);  // bit for bit
    }
  }
}

TEST(LabelIndexTest, ParallelScanGivesTheSerialResult) {
  const ScoringScheme scoring = RandomScoring(5, 3);
  auto index = LabelIndex::Build(1, RandomCorpus(500, 5, scoring, 4));
  ASSERT_THAT(index, IsOk());
  const std::vector<int> query = (*index)->LabelsAsInts(7);
  SearchOptions serial;
  serial.top_k = 50;
  serial.threads = 1;
  SearchOptions parallel = serial;
  parallel.threads = 2;
  parallel.parallel_threshold = 1;
  const SearchResult a = (*index)->Search(query, (*index)->self_score(7), scoring, serial);
  const SearchResult b = (*index)->Search(query, (*index)->self_score(7), scoring, parallel);
  ASSERT_EQ(a.hits.size(), b.hits.size());
  for (size_t i = 0; i < a.hits.size(); ++i) {
    EXPECT_EQ(a.hits[i].animation_id, b.hits[i].animation_id);
    EXPECT_EQ(a.hits[i].rho, b.hits[i].rho);
  }
  EXPECT_EQ(a.candidates, b.candidates);
}

TEST(LabelIndexTest, CopiesOfTheQueryGetSmallEValuesAndChanceMatchesDoNot) {
  const ScoringScheme scoring = RandomScoring(8, 5);
  std::vector<storage::IndexedAnimation> corpus = RandomCorpus(400, 8, scoring, 6);
  const std::vector<int32_t> motion = {0, 3, 3, 5, 1, 7, 2, 6, 4, 0, 5, 2, 7, 1, 3, 6, 2, 4};
  for (int64_t id : {5001, 5002, 5003}) corpus.push_back(Entry(id, motion, scoring));
  auto index = LabelIndex::Build(1, corpus);
  ASSERT_THAT(index, IsOk());
  const std::vector<int> query(motion.begin(), motion.end());
  const double self = SmithWatermanScore(query, query, scoring);
  SearchOptions options;
  options.top_k = 30;
  const SearchResult result = (*index)->Search(query, self, scoring, options);
  ASSERT_TRUE(result.chance.has_value());
  ASSERT_EQ(result.hits.size(), 30u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(result.hits[i].animation_id, 5001 + i);
    ASSERT_TRUE(result.hits[i].e_value.has_value());
    EXPECT_LT(*result.hits[i].e_value, 0.01) << "copy " << i;
  }
  // The best random sequence of 400 is what chance gives: an E-value of 1 or more (the fit errs
  // on the side of chance), never below 0.01.
  int chance_hits = 0;
  for (size_t i = 3; i < result.hits.size(); ++i) {
    ASSERT_TRUE(result.hits[i].e_value.has_value());
    EXPECT_GE(*result.hits[i].e_value, *result.hits[i - 1].e_value);  // E falls with the score
    chance_hits += *result.hits[i].e_value < 0.01;
  }
  EXPECT_EQ(chance_hits, 0);
  EXPECT_GT(*result.hits[3].e_value, 0.5);

  options.significance = false;
  const SearchResult without = (*index)->Search(query, self, scoring, options);
  EXPECT_FALSE(without.chance.has_value());
  EXPECT_FALSE(without.hits[0].e_value.has_value());
  EXPECT_EQ(without.hits[0].score, result.hits[0].score);
}

TEST(LabelIndexTest, ACorpusTooSmallToFitGivesNoEValues) {
  const ScoringScheme scoring = RandomScoring(6, 7);
  auto index = LabelIndex::Build(1, RandomCorpus(kMinNullScores - 1, 6, scoring, 8));
  ASSERT_THAT(index, IsOk());
  const std::vector<int> query = (*index)->LabelsAsInts(0);
  const SearchResult result =
      (*index)->Search(query, (*index)->self_score(0), scoring, SearchOptions{});
  EXPECT_FALSE(result.chance.has_value());
  for (const SearchHit& hit : result.hits) EXPECT_FALSE(hit.e_value.has_value());
}

TEST(LabelIndexTest, EqualSequencesTieAndTheSmallerIdRanksFirst) {
  const ScoringScheme scoring = RandomScoring(4, 5);
  auto index = LabelIndex::Build(
      1, {Entry(9, {0, 1, 2}, scoring), Entry(4, {0, 1, 2}, scoring), Entry(6, {3}, scoring)});
  ASSERT_THAT(index, IsOk());
  const std::vector<int> query = {0, 1, 2};
  SearchOptions options;
  options.top_k = 2;
  const SearchResult r =
      (*index)->Search(query, SmithWatermanScore(query, query, scoring), scoring, options);
  ASSERT_EQ(r.hits.size(), 2u);
  EXPECT_EQ(r.hits[0].animation_id, 4);
  EXPECT_EQ(r.hits[1].animation_id, 9);
  EXPECT_EQ(r.hits[0].rho, 1.0);
  EXPECT_EQ(r.hits[1].rho, 1.0);
}

TEST(LabelIndexTest, TagsExclusionAndMinRhoFilterCandidates) {
  const ScoringScheme scoring = RandomScoring(6, 6);
  const std::vector<storage::IndexedAnimation> corpus = RandomCorpus(100, 6, scoring, 7);
  auto index = LabelIndex::Build(1, corpus);
  ASSERT_THAT(index, IsOk());
  const std::vector<int> query = (*index)->LabelsAsInts(0);
  SearchOptions options;
  options.top_k = 100;
  options.required_tags = {"odd", "all", "odd"};
  options.exclude_id = corpus[1].animation_id;  // an odd one
  options.min_rho = 0.3;
  const SearchResult r = (*index)->Search(query, (*index)->self_score(0), scoring, options);
  EXPECT_EQ(r.candidates, 49);
  for (const SearchHit& hit : r.hits) {
    EXPECT_NE(hit.animation_id, corpus[1].animation_id);
    EXPECT_GE(hit.rho, 0.3);
    EXPECT_THAT((*index)->tags(hit.row), ::testing::Contains("odd"));
  }
  options.required_tags = {"no such tag"};
  EXPECT_EQ((*index)->Search(query, 1, scoring, options).candidates, 0);
}

TEST(LabelIndexTest, UpdatesAreCopyOnWrite) {
  const ScoringScheme scoring = RandomScoring(3, 8);
  auto index = LabelIndex::Build(2, {Entry(1, {0, 1}, scoring), Entry(2, {2}, scoring)});
  ASSERT_THAT(index, IsOk());
  const std::shared_ptr<const LabelIndex> old = *index;
  auto added = old->WithAnimation(Entry(3, {1, 1, 2}, scoring, {"new"}));
  ASSERT_THAT(added, IsOk());
  EXPECT_EQ(old->size(), 2u);
  EXPECT_EQ((*added)->size(), 3u);
  EXPECT_EQ((*added)->model_version(), 2);
  ASSERT_TRUE((*added)->Find(3).has_value());
  EXPECT_THAT((*added)->labels(*(*added)->Find(3)), ElementsAre(1, 1, 2));
  const std::shared_ptr<const LabelIndex> removed = (*added)->WithoutAnimation(1);
  EXPECT_EQ(removed->size(), 2u);
  EXPECT_FALSE(removed->Find(1).has_value());
  EXPECT_THAT(removed->labels(*removed->Find(2)), ElementsAre(2));
  EXPECT_THAT(removed->labels(*removed->Find(3)), ElementsAre(1, 1, 2));
  EXPECT_EQ(removed->name(*removed->Find(3)), "anim3");
  EXPECT_EQ(removed->label_bytes(), 4u);
  // Replacing an id keeps one entry.
  auto replaced = removed->WithAnimation(Entry(2, {0, 0}, scoring));
  ASSERT_THAT(replaced, IsOk());
  EXPECT_EQ((*replaced)->size(), 2u);
  EXPECT_THAT((*replaced)->labels(*(*replaced)->Find(2)), ElementsAre(0, 0));
}

TEST(LabelIndexTest, NewMetadataChangesOneRowsNameAndTagsInACopyAndTheTagFilterFollows) {
  const ScoringScheme scoring = RandomScoring(3, 8);
  auto index =
      LabelIndex::Build(2, {Entry(1, {0, 1}, scoring, {"old"}), Entry(2, {2}, scoring, {"old"})});
  ASSERT_THAT(index, IsOk());
  const std::shared_ptr<const LabelIndex> old = *index;
  const std::shared_ptr<const LabelIndex> renamed = old->WithMetadata(1, "renamed", {"new"});
  const size_t row = *renamed->Find(1);
  EXPECT_EQ(row, *old->Find(1));
  EXPECT_EQ(renamed->name(row), "renamed");
  EXPECT_THAT(renamed->tags(row), ElementsAre("new"));
  EXPECT_THAT(renamed->labels(row), ElementsAre(0, 1));
  EXPECT_EQ(renamed->self_score(row), old->self_score(row));
  EXPECT_EQ(old->name(row), "anim1");  // the snapshot readers hold is unchanged
  EXPECT_THAT(old->tags(row), ElementsAre("old"));
  EXPECT_EQ(renamed->name(*renamed->Find(2)), "anim2");

  SearchOptions options;
  options.required_tags = {"new"};
  const std::vector<int> query = {0, 1};
  const SearchResult hits = renamed->Search(query, old->self_score(row), scoring, options);
  EXPECT_EQ(hits.candidates, 1);
  ASSERT_EQ(hits.hits.size(), 1u);
  EXPECT_EQ(hits.hits[0].animation_id, 1);
  EXPECT_EQ(old->Search(query, old->self_score(row), scoring, options).candidates, 0);
  EXPECT_EQ(renamed->WithMetadata(99, "absent", {})->size(), 2u);
}

// Random per-frame histograms of 4 bins for `a` (rows sum to 1), stored row-major.
void AddHistograms(storage::IndexedAnimation* a, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  a->histogram_bins = 4;
  a->histograms.clear();
  for (int p = 1; p < a->num_frames; ++p) {
    double row[4], sum = 0;
    for (double& v : row) sum += (v = u(rng));
    for (double v : row) a->histograms.push_back(v / sum);
  }
}

// Histograms of 4 bins for `a` with most of each row's share near one bin, drawn per animation:
// animations with different peaks have envelopes apart, so that the cascade's histogram bound can
// rule some out. Shares are ratios of small integers, so that equal rows and DTW costs recur.
void AddPeakedHistograms(storage::IndexedAnimation* a, std::mt19937& rng) {
  const int peak = static_cast<int>(rng() % 4);
  a->histogram_bins = 4;
  a->histograms.clear();
  for (int p = 1; p < a->num_frames; ++p) {
    double row[4], sum = 0;
    for (int b = 0; b < 4; ++b) sum += (row[b] = b == peak ? 4 + rng() % 4 : rng() % 2);
    for (double v : row) a->histograms.push_back(v / sum);
  }
}

Eigen::MatrixXd HistogramMatrix(const storage::IndexedAnimation& a) {
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      a.histograms.data(), static_cast<Eigen::Index>(a.histograms.size()) / a.histogram_bins,
      a.histogram_bins);
}

TEST(LabelIndexTest, AHistogramWeightRanksByTheMixedScoreOfEveryCandidate) {
  const ScoringScheme scoring = RandomScoring(6, 11);
  std::vector<storage::IndexedAnimation> corpus = RandomCorpus(300, 6, scoring, 12);
  std::mt19937 rng(13);
  for (storage::IndexedAnimation& a : corpus) AddHistograms(&a, rng);
  auto index = LabelIndex::Build(3, corpus);
  ASSERT_THAT(index, IsOk());
  const double w = 0.75;
  for (int q = 0; q < 10; ++q) {
    const std::vector<int> query = (*index)->LabelsAsInts(q);
    const Eigen::MatrixXd query_histograms = HistogramMatrix(corpus[q]);
    EXPECT_EQ((*index)->histograms(q), query_histograms);
    // Brute force: the offline formula for every candidate, sorted by (score desc, id asc).
    std::vector<std::pair<double, int64_t>> expected;
    for (const storage::IndexedAnimation& a : corpus) {
      const std::vector<int> labels(a.labels.begin(), a.labels.end());
      const double rho = ComputeSimilarity(query, labels, scoring).rho;
      expected.push_back(
          {MotionScore(w, rho, HistogramAffinity(query_histograms, HistogramMatrix(a))),
           a.animation_id});
    }
    std::sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    for (int threads : {1, 2}) {
      SearchOptions options;
      options.top_k = 12;
      options.histogram_weight = w;
      options.query_histograms = &query_histograms;
      options.threads = threads;
      options.parallel_threshold = 1;
      const SearchResult result =
          (*index)->Search(query, (*index)->self_score(q), scoring, options);
      ASSERT_EQ(result.hits.size(), 12u);
      for (size_t i = 0; i < result.hits.size(); ++i) {
        EXPECT_EQ(result.hits[i].animation_id, expected[i].second) << "query " << q << " #" << i;
        EXPECT_EQ(result.hits[i].score, expected[i].first);  // bit for bit
        ASSERT_TRUE(result.hits[i].histogram_affinity.has_value());
      }
    }
    // Weight 0 is the rho ranking, with the score equal to rho and no affinity.
    SearchOptions plain;
    plain.top_k = 5;
    const SearchResult by_rho = (*index)->Search(query, (*index)->self_score(q), scoring, plain);
    for (const SearchHit& hit : by_rho.hits) {
      EXPECT_EQ(hit.score, hit.rho);
      EXPECT_FALSE(hit.histogram_affinity.has_value());
    }
  }
}

TEST(LabelIndexTest, WithAFrameCodebookTheScanRanksByTheCodeAffinityOfEveryCandidate) {
  const ScoringScheme scoring = RandomScoring(6, 21);
  std::vector<storage::IndexedAnimation> corpus = RandomCorpus(200, 6, scoring, 22);
  std::mt19937 rng(23);
  std::vector<Eigen::MatrixXd> training;
  for (size_t i = 0; i < corpus.size(); ++i) {
    AddHistograms(&corpus[i], rng);
    // Two frame rates, so the codes' time step samples rows differently.
    corpus[i].frame_rate = i % 3 ? 30 : 15;
    training.push_back(HistogramMatrix(corpus[i]));
  }
  Graph g;
  g.kinds = {NodeKind::kDeformed};
  g.sizes = {1};
  MotionModelOptions options;
  options.num_clusters = 1;
  options.frame_codes = 8;
  options.frame_code_step_seconds = 1.0 / 30;
  absl::StatusOr<MotionModel> model = MotionModel::Train({g}, training, options);
  ASSERT_THAT(model, IsOk());
  ASSERT_TRUE(model->has_frame_codes());
  auto index = LabelIndex::Build(3, corpus);
  ASSERT_THAT(index, IsOk());
  const double w = 0.85;
  for (int q = 0; q < 6; ++q) {
    const std::vector<int> query = (*index)->LabelsAsInts(q);
    const Eigen::MatrixXd query_histograms = HistogramMatrix(corpus[q]);
    EXPECT_EQ((*index)->frame_rate(q), corpus[q].frame_rate);
    std::vector<std::pair<double, int64_t>> expected;
    for (const storage::IndexedAnimation& a : corpus) {
      const std::vector<int> labels(a.labels.begin(), a.labels.end());
      const double rho = ComputeSimilarity(query, labels, scoring).rho;
      const double affinity = HistogramChannelAffinity(query_histograms, corpus[q].frame_rate,
                                                       HistogramMatrix(a), a.frame_rate, &*model);
      expected.push_back({MotionScore(w, rho, affinity), a.animation_id});
    }
    std::sort(expected.begin(), expected.end(), [](const auto& a, const auto& b) {
      return a.first != b.first ? a.first > b.first : a.second < b.second;
    });
    for (bool cascade : {true, false}) {
      SearchOptions search;
      search.top_k = 10;
      search.histogram_weight = w;
      search.query_histograms = &query_histograms;
      search.query_frame_rate = corpus[q].frame_rate;
      search.model = &*model;
      search.cascade = cascade;
      const SearchResult result = (*index)->Search(query, (*index)->self_score(q), scoring, search);
      ASSERT_EQ(result.hits.size(), 10u);
      for (size_t i = 0; i < result.hits.size(); ++i) {
        EXPECT_EQ(result.hits[i].animation_id, expected[i].second) << "query " << q << " #" << i;
        EXPECT_EQ(result.hits[i].score, expected[i].first);  // bit for bit
      }
    }
  }
}

TEST(LabelIndexTest, BuildRejectsEntriesThatBreakTheLayout) {
  const ScoringScheme scoring = RandomScoring(3, 9);
  storage::IndexedAnimation big_label = Entry(1, {0}, scoring);
  big_label.labels = {300};
  storage::IndexedAnimation mismatch = Entry(2, {0, 1}, scoring);
  mismatch.key_frame_starts = {0};
  storage::IndexedAnimation negative = Entry(3, {0}, scoring);
  negative.self_score = -1;
  storage::IndexedAnimation short_histograms = Entry(5, {0, 1}, scoring);  // 6 frames
  short_histograms.histogram_bins = 4;
  short_histograms.histograms.assign(4 * 6, 0.25);
  const struct {
    std::vector<storage::IndexedAnimation> entries;
    std::string message;
  } cases[] = {
      {{big_label}, "outside [0, 256)"},
      {{mismatch}, "2 labels for 1 key frames"},
      {{negative}, "self-score"},
      {{short_histograms}, "24 histogram values are not rows of 4 bins for at most 5 frames"},
      {{Entry(4, {0}, scoring), Entry(4, {1}, scoring)}, "listed twice"},
  };
  for (const auto& c : cases) {
    auto index = LabelIndex::Build(1, c.entries);
    EXPECT_THAT(index, StatusIs(absl::StatusCode::kInvalidArgument));
    EXPECT_THAT(index.status().message(), HasSubstr(c.message));
  }
}

TEST(LabelIndexTest, KeyFrameStartsBecomeInclusiveRanges) {
  const std::vector<FrameRange> r = KeyFrameRangesFromStarts({0, 3, 4}, 10);
  ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(r[0].first, 0);
  EXPECT_EQ(r[0].last, 2);
  EXPECT_EQ(r[1].first, 3);
  EXPECT_EQ(r[1].last, 3);
  EXPECT_EQ(r[2].first, 4);
  EXPECT_EQ(r[2].last, 9);
}

// Every field of two results, compared bit for bit.
void ExpectSameResult(const SearchResult& cascade, const SearchResult& brute,
                      const std::string& what) {
  EXPECT_EQ(cascade.candidates, brute.candidates) << what;
  ASSERT_EQ(cascade.hits.size(), brute.hits.size()) << what;
  for (size_t i = 0; i < brute.hits.size(); ++i) {
    const SearchHit& a = cascade.hits[i];
    const SearchHit& b = brute.hits[i];
    EXPECT_EQ(a.animation_id, b.animation_id) << what << " #" << i;
    EXPECT_EQ(a.row, b.row) << what << " #" << i;
    EXPECT_EQ(a.rho, b.rho) << what << " #" << i;
    EXPECT_EQ(a.delta_ab, b.delta_ab) << what << " #" << i;
    EXPECT_EQ(a.delta_bb, b.delta_bb) << what << " #" << i;
    EXPECT_EQ(a.score, b.score) << what << " #" << i;
    EXPECT_EQ(a.histogram_affinity, b.histogram_affinity) << what << " #" << i;
    EXPECT_EQ(a.e_value, b.e_value) << what << " #" << i;
  }
  ASSERT_EQ(cascade.chance.has_value(), brute.chance.has_value()) << what;
  if (brute.chance.has_value()) {
    EXPECT_EQ(cascade.chance->location, brute.chance->location) << what;
    EXPECT_EQ(cascade.chance->scale, brute.chance->scale) << what;
    EXPECT_EQ(cascade.chance->samples, brute.chance->samples) << what;
  }
}

TEST(LabelIndexTest, TheCascadeReturnsTheBruteForceResultsBitForBit) {
  std::mt19937 rng(21);
  const std::vector<std::string> tag_pool = {"a", "b", "c"};
  // Histogram alignments (DTWs) the cascade and the brute force started over the fused trials.
  int64_t cascade_alignments = 0, brute_alignments = 0;
  for (int trial = 0; trial < 80; ++trial) {
    const int k = std::vector<int>{1, 2, 5, 8, 16, 17, 40, 64}[trial % 8];
    const ScoringScheme scoring = RandomScoring(k, 100 + trial);
    const bool fused = trial % 3 == 2;
    const int n = std::uniform_int_distribution<int>(1, 400)(rng);
    std::uniform_int_distribution<int> label(0, k - 1);
    std::uniform_int_distribution<int> length(1, 40);
    std::vector<storage::IndexedAnimation> corpus;
    for (int i = 0; i < n; ++i) {
      std::vector<int32_t> labels(length(rng));
      for (int32_t& l : labels) l = label(rng);
      // Repeated sequences (with their histograms): ties in every score, broken by id.
      // An index, not a pointer: the push_back below may move the corpus.
      std::optional<size_t> copied;
      if (i > 0 && rng() % 5 == 0) {
        copied = rng() % corpus.size();
        labels = corpus[*copied].labels;
      }
      std::vector<std::string> tags;
      for (const std::string& t : tag_pool) {
        if (rng() % 2) tags.push_back(t);
      }
      corpus.push_back(
          Entry(5000 - 3 * i + static_cast<int64_t>(rng() % 3), labels, scoring, tags));
      if (fused && copied.has_value()) {
        corpus.back().histogram_bins = corpus[*copied].histogram_bins;
        corpus.back().histograms = corpus[*copied].histograms;
      } else if (fused && trial % 2 == 0) {
        AddPeakedHistograms(&corpus.back(), rng);
      } else if (fused) {
        AddHistograms(&corpus.back(), rng);
      }
    }
    std::sort(corpus.begin(), corpus.end(),
              [](const auto& a, const auto& b) { return a.animation_id < b.animation_id; });
    corpus.erase(
        std::unique(corpus.begin(), corpus.end(),
                    [](const auto& a, const auto& b) { return a.animation_id == b.animation_id; }),
        corpus.end());
    std::shuffle(corpus.begin(), corpus.end(), rng);
    auto index = LabelIndex::Build(1, corpus);
    ASSERT_THAT(index, IsOk());
    // Queries of length 0 and 1, random ones and copies of stored sequences.
    std::vector<int> query;
    if (trial % 4 == 0) {
      query = (*index)->LabelsAsInts(rng() % (*index)->size());
    } else {
      query.resize(std::vector<int>{0, 1, 2, 9, 25}[rng() % 5]);
      for (int& l : query) l = label(rng);
    }
    const Eigen::MatrixXd query_histograms = fused ? HistogramMatrix(corpus[0]) : Eigen::MatrixXd();
    SearchOptions options;
    options.top_k = std::uniform_int_distribution<int>(1, static_cast<int>(corpus.size()) + 2)(rng);
    if (rng() % 2) options.min_rho = std::uniform_real_distribution<double>(0, 0.8)(rng);
    if (rng() % 3 == 0) options.required_tags = {tag_pool[rng() % 3]};
    if (rng() % 2) options.exclude_id = corpus[rng() % corpus.size()].animation_id;
    if (fused) {
      options.histogram_weight = rng() % 2 ? 0.5 : 1.0;
      options.query_histograms = &query_histograms;
    }
    options.threads = 1 + trial % 2;
    options.parallel_threshold = 1;
    SearchOptions brute = options;
    brute.cascade = false;
    const double self = SmithWatermanScore(query, query, scoring);
    const std::string what = "trial " + std::to_string(trial);
    const SearchResult by_cascade = (*index)->Search(query, self, scoring, options);
    const SearchResult by_brute_force = (*index)->Search(query, self, scoring, brute);
    ExpectSameResult(by_cascade, by_brute_force, what);
    if (::testing::Test::HasFailure()) return;
    cascade_alignments += by_cascade.histogram_alignments;
    brute_alignments += by_brute_force.histogram_alignments;
  }
  // The histogram bound rules candidates out that the brute force aligns.
  EXPECT_LT(cascade_alignments, brute_alignments);
}

}  // namespace
}  // namespace gallop::server
