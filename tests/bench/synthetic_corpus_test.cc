#include "tests/bench/synthetic_corpus.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <numeric>

#include "storage/open_store.h"
#include "tests/bench/corpus_seed.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop::bench {
namespace {

using ::gallop::testing::IsOk;

// The real part, seeded once by a real gallopd; each test works on its own copy.
class SyntheticCorpusTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    seed_dir_ = new testing::TempDir();
    seed_status_ = new absl::Status(SeedWithRealAnalyses(
        GALLOPD_PATH, (seed_dir_->path() / "seed.db").string(), {}, std::nullopt));
  }
  static void TearDownTestSuite() {
    delete seed_status_;
    delete seed_dir_;
  }

  void SetUp() override {
    ASSERT_THAT(*seed_status_, IsOk());
    db_ = (dir_.path() / "corpus.db").string();
    std::filesystem::copy_file(seed_dir_->path() / "seed.db", db_);
    absl::StatusOr<storage::OpenedStore> opened = storage::OpenStore(db_);
    ASSERT_THAT(opened.status(), IsOk());
    opened_ = std::move(*opened);
    absl::StatusOr<CorpusStatistics> stats = FitCorpusStatistics(*opened_.store);
    ASSERT_THAT(stats.status(), IsOk());
    stats_ = std::move(*stats);
  }

  static testing::TempDir* seed_dir_;
  static absl::Status* seed_status_;
  testing::TempDir dir_;
  std::string db_;
  storage::OpenedStore opened_;
  CorpusStatistics stats_;
};

testing::TempDir* SyntheticCorpusTest::seed_dir_ = nullptr;
absl::Status* SyntheticCorpusTest::seed_status_ = nullptr;

TEST_F(SyntheticCorpusTest, FitsTheRealUploadsUnderTheActiveModel) {
  EXPECT_EQ(stats_.templates.size(), testing::SmallLibrary().size());
  ASSERT_GT(stats_.num_clusters, 0);
  // Running sums: the last entry of every row is the row's total, which is positive.
  const size_t k = static_cast<size_t>(stats_.num_clusters);
  ASSERT_EQ(stats_.transition_weights.size(), k * k);
  for (size_t row = 0; row < k; ++row) EXPECT_GT(stats_.transition_weights[row * k + k - 1], 0);
}

TEST_F(SyntheticCorpusTest, SynthesisedRowsFollowATemplateAndAreDeterministic) {
  const storage::NewAnimation a = SynthesiseAnimation(stats_, 7, 42);
  const storage::NewAnimation again = SynthesiseAnimation(stats_, 7, 42);
  const storage::NewAnimation other = SynthesiseAnimation(stats_, 7, 43);
  EXPECT_EQ(a.frames, again.frames);
  ASSERT_TRUE(a.labels.has_value() && again.labels.has_value() && other.labels.has_value());
  EXPECT_EQ(a.labels->labels, again.labels->labels);
  EXPECT_EQ(a.analysis.histograms, again.analysis.histograms);
  EXPECT_NE(a.frames, other.frames);

  ASSERT_EQ(a.labels->labels.size(), a.evolving_graph.key_frames.size());
  for (int32_t label : a.labels->labels) {
    EXPECT_GE(label, 0);
    EXPECT_LT(label, stats_.num_clusters);
  }
  EXPECT_EQ(a.evolving_graph.key_frames.back().last_frame, static_cast<int>(a.frames.size()) - 1);
  ASSERT_GT(a.analysis.histogram_bins, 0);
  const size_t bins = static_cast<size_t>(a.analysis.histogram_bins);
  ASSERT_EQ(a.analysis.histograms.size() % bins, 0u);
  for (size_t row = 0; row < a.analysis.histograms.size(); row += bins) {
    const double sum = std::accumulate(a.analysis.histograms.begin() + row,
                                       a.analysis.histograms.begin() + row + bins, 0.0);
    EXPECT_NEAR(sum, 1, 1e-9);
  }
}

TEST_F(SyntheticCorpusTest, AServerOnTheWrittenCorpusRanksItAll) {
  ASSERT_THAT(WriteCorpus(*opened_.store, stats_, 1, 0, 300), IsOk());
  absl::StatusOr<int64_t> count = opened_.store->CountAnimations();
  ASSERT_THAT(count.status(), IsOk());
  const int64_t expected = 300 + static_cast<int64_t>(testing::SmallLibrary().size());
  EXPECT_EQ(*count, expected);
  ASSERT_THAT(opened_.store->Close(), IsOk());

  // The server takes the synthesised rows for current analyses (no re-analysis of their
  // placeholder frames) and answers over all of them.
  testing::GallopdOptions options;
  options.db = db_;
  options.args = {"--retrain-factor=0"};
  std::string error;
  auto server = testing::GallopdProcess::Start(GALLOPD_PATH, options, &error);
  ASSERT_NE(server, nullptr) << error;
  auto stub = server->NewStub();
  v1::QueryResponse response;
  ASSERT_THAT(testing::QueryById(*stub, expected, 5, &response), IsOk());
  EXPECT_EQ(response.candidates(), expected);
  EXPECT_EQ(response.results_size(), 5);
  stub.reset();
  EXPECT_EQ(server->Stop(), 0) << server->Log();
}

}  // namespace
}  // namespace gallop::bench
