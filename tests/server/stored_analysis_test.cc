#include "server/stored_analysis.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/io/draco_frames.h"
#include "core/synthetic/tube.h"
#include "nlohmann/json.hpp"
#include "server/proto_convert.h"
#include "storage/sqlite_store.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

std::vector<std::string> Encode(const DeformingMesh& mesh) {
  absl::StatusOr<std::vector<std::string>> encoded = EncodeDracoFrames(mesh);
  EXPECT_THAT(encoded, IsOk());
  return encoded.ok() ? *encoded : std::vector<std::string>{};
}

// Two animations of different content.
const std::vector<std::string>& TubeFrames() {
  static const auto* frames = new std::vector<std::string>(Encode(synthetic::Figure522Tube()));
  return *frames;
}
const std::vector<std::string>& OtherTubeFrames() {
  static const auto* frames = new std::vector<std::string>(Encode(synthetic::Figure520Tube()));
  return *frames;
}

class StoredAnalysisTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = storage::SqliteStore::Open(":memory:");
    ASSERT_THAT(store, IsOk());
    store_ = *std::move(store);
    ASSERT_FALSE(TubeFrames().empty());
    ASSERT_FALSE(OtherTubeFrames().empty());
  }

  // Ingests the tube as the service does, analysed under `method` with the upload's tau_s;
  // a non-empty `options_json` replaces the options JSON stored with it.
  int64_t Ingest(const std::vector<std::string>& frames, const MethodOptions& method,
                 const std::string& name, double tau_s, const std::string& options_json = "") {
    AnalysisOptions options = method.analysis;
    options.spatiotemporal.tau_s = tau_s;
    options.frame_rate = 24;
    absl::StatusOr<AnalysedFrames> analysed = AnalyseFrames(frames, options, name);
    EXPECT_THAT(analysed, IsOk());
    storage::NewAnimation a;
    a.name = name;
    a.frame_rate = 24;
    a.num_vertices = analysed->analysis.vertices;
    a.num_triangles = analysed->analysis.triangles;
    a.frames = frames;
    a.analysis = TakeAnalysisRecord(&*analysed, options, method);
    if (!options_json.empty()) a.analysis.options_json = options_json;
    a.evolving_graph = analysed->analysis.graph;
    absl::StatusOr<storage::InsertedAnimation> inserted = store_->InsertAnimation(a);
    EXPECT_THAT(inserted, IsOk());
    return inserted.ok() ? inserted->id : 0;
  }

  // Re-analyses under the graphs method and expects `good_id` redone and the one other
  // animation listed as DATA_LOSS with a message containing `naming`.
  void ExpectRedoneExceptOne(int64_t good_id, const std::string& naming) {
    absl::StatusOr<ReanalysisReport> report = ReanalyseStale(store_.get(), GraphsMethod());
    ASSERT_THAT(report, IsOk());
    EXPECT_EQ(report->checked, 2);
    EXPECT_EQ(report->reanalysed, std::vector<int64_t>{good_id});
    ASSERT_EQ(report->failed.size(), 1u);
    EXPECT_THAT(report->failed[0], StatusIs(absl::StatusCode::kDataLoss, HasSubstr(naming)));
  }

  std::unique_ptr<storage::SqliteStore> store_;
};

TEST_F(StoredAnalysisTest, AnalysesOfAnotherMethodAreRedoneKeepingTheUploadOptions) {
  const int64_t old_id = Ingest(TubeFrames(), ThesisMethod(), "under thesis", 0.45);
  const int64_t current_id = Ingest(OtherTubeFrames(), GraphsMethod(), "under default", 0.5);
  ASSERT_TRUE(old_id > 0 && current_id > 0);
  const std::string current_json = store_->GetAnalysis(current_id)->options_json;

  int64_t last_done = 0;
  absl::StatusOr<ReanalysisReport> report =
      ReanalyseStale(store_.get(), GraphsMethod(), [&](int64_t done, int64_t total) {
        EXPECT_EQ(total, 2);
        last_done = done;
      });
  ASSERT_THAT(report, IsOk());
  EXPECT_EQ(report->checked, 2);
  EXPECT_EQ(report->reanalysed, std::vector<int64_t>{old_id});
  EXPECT_EQ(last_done, 2);

  // Now stored as the default method gives it, with the upload's own tau_s.
  const nlohmann::json j = nlohmann::json::parse(store_->GetAnalysis(old_id)->options_json);
  EXPECT_EQ(j["method"], "graphs");
  EXPECT_DOUBLE_EQ(j["tau_s"].get<double>(), 0.45);
  AnalysisOptions want = GraphsMethod().analysis;
  want.spatiotemporal.tau_s = 0.45;
  want.frame_rate = 24;
  absl::StatusOr<AnalysedFrames> fresh = AnalyseFrames(TubeFrames(), want, "oracle");
  ASSERT_THAT(fresh, IsOk());
  absl::StatusOr<EvolvingGraph> graph = store_->GetEvolvingGraph(old_id, storage::Detail::kFull);
  ASSERT_THAT(graph, IsOk());
  ASSERT_EQ(graph->key_frames.size(), fresh->analysis.graph.key_frames.size());
  for (size_t k = 0; k < graph->key_frames.size(); ++k) {
    EXPECT_EQ(graph->key_frames[k].graph, fresh->analysis.graph.key_frames[k].graph) << k;
  }
  EXPECT_EQ(store_->GetAnimation(old_id)->num_key_frames,
            static_cast<int>(fresh->analysis.graph.key_frames.size()));
  EXPECT_EQ(store_->GetAnalysis(current_id)->options_json, current_json) << "left alone";

  // A second start finds nothing to do; a start under the thesis method redoes both.
  report = ReanalyseStale(store_.get(), GraphsMethod());
  ASSERT_THAT(report, IsOk());
  EXPECT_TRUE(report->reanalysed.empty());
  report = ReanalyseStale(store_.get(), ThesisMethod());
  ASSERT_THAT(report, IsOk());
  EXPECT_EQ(report->reanalysed.size(), 2u);
}

TEST_F(StoredAnalysisTest, APresetRenamedWithTheSameOptionsRedoesNothing) {
  // A database may hold the graphs preset under the name "default": same options, same analysis.
  MethodOptions old_name = GraphsMethod();
  old_name.name = "default";
  const int64_t id = Ingest(TubeFrames(), old_name, "under the old name", 0.5);
  const std::string stored = store_->GetAnalysis(id)->options_json;
  ASSERT_NE(stored.find("\"method\":\"default\""), std::string::npos);
  absl::StatusOr<ReanalysisReport> report = ReanalyseStale(store_.get(), GraphsMethod());
  ASSERT_THAT(report, IsOk());
  EXPECT_EQ(report->checked, 1);
  EXPECT_TRUE(report->reanalysed.empty());
  EXPECT_EQ(store_->GetAnalysis(id)->options_json, stored);
  // Other options under the same name are another analysis.
  MethodOptions changed = GraphsMethod();
  changed.name = "default";
  changed.analysis.spatiotemporal.fill_holes_fraction = 0.02;
  report = ReanalyseStale(store_.get(), changed);
  ASSERT_THAT(report, IsOk());
  EXPECT_EQ(report->reanalysed, std::vector<int64_t>{id});
}

TEST_F(StoredAnalysisTest, UndecodableStoredFramesAreReportedAsDataLossAndTheRestIsRedone) {
  storage::NewAnimation a;
  a.name = "broken";
  a.frame_rate = 24;
  a.num_triangles = 1;
  a.frames = {"not draco", "still not draco"};
  a.analysis.temporal.boundaries = {0};
  a.analysis.temporal.segment_ds = {0};
  a.analysis.options_json = R"({"method":"thesis"})";
  KeyFrame k;
  k.first_frame = 0;
  k.last_frame = 1;
  k.graph.kinds = {NodeKind::kRigid};
  k.graph.sizes = {1};
  a.evolving_graph.key_frames = {k};
  absl::StatusOr<storage::InsertedAnimation> inserted = store_->InsertAnimation(a);
  ASSERT_THAT(inserted, IsOk());
  const int64_t good_id = Ingest(TubeFrames(), ThesisMethod(), "under thesis", 0.5);
  const auto broken_before = store_->GetAnalysis(inserted->id);
  ASSERT_THAT(broken_before, IsOk());
  const auto broken_graph = store_->GetEvolvingGraph(inserted->id, storage::Detail::kFull);
  ASSERT_THAT(broken_graph, IsOk());

  ExpectRedoneExceptOne(good_id, absl::StrCat("stored animation ", inserted->id));
  // The broken animation keeps its rows as they were.
  EXPECT_EQ(store_->GetAnalysis(inserted->id)->options_json, broken_before->options_json);
  EXPECT_EQ(store_->GetEvolvingGraph(inserted->id, storage::Detail::kFull)->key_frames.size(),
            broken_graph->key_frames.size());
  EXPECT_NE(store_->GetAnalysis(good_id)->options_json.find("\"method\":\"graphs\""),
            std::string::npos);
}

TEST_F(StoredAnalysisTest, StoredOptionsOutOfRangeAreReportedAsDataLossAndTheRestIsRedone) {
  const int64_t broken_id =
      Ingest(OtherTubeFrames(), ThesisMethod(), "broken options", 0.5, R"({"tau_s": 7})");
  const int64_t good_id = Ingest(TubeFrames(), ThesisMethod(), "under thesis", 0.5);
  ASSERT_TRUE(broken_id > 0 && good_id > 0);

  ExpectRedoneExceptOne(good_id, absl::StrCat("animation ", broken_id));
  EXPECT_EQ(store_->GetAnalysis(broken_id)->options_json, R"({"tau_s": 7})");
}

}  // namespace
}  // namespace gallop::server
