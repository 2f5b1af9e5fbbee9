#include "storage/sqlite_store.h"

#include <sqlite3.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "storage/content_hash.h"
#include "storage/postgres_store.h"
#include "tests/postgres_server.h"
#include "tests/test_support.h"

namespace gallop::storage {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

constexpr int kTriangles = 12;

// A small, fully populated record. Frames are arbitrary bytes (storage never decodes them), with
// a NUL inside to prove they are kept as blobs. Distinct seeds give distinct content hashes.
NewAnimation MakeAnimation(int seed, std::vector<std::string> tags = {"walk", "horse"}) {
  NewAnimation a;
  a.name = "animation " + std::to_string(seed);
  a.tags = std::move(tags);
  a.frame_rate = 24 + seed;
  a.num_vertices = 10;
  a.num_triangles = kTriangles;
  const int frames = 8;
  for (int p = 0; p < frames; ++p) {
    a.frames.push_back(std::string("drc") + std::string(1, '\0') + std::to_string(seed) + "/" +
                       std::to_string(p));
  }
  TemporalSegmentation& t = a.analysis.temporal;
  t.boundaries = {0, 4};
  t.segment_ds = {0.25, 0.5};
  t.threshold = 0.375;
  t.options.theta1 = 0.55;
  t.options.theta2 = 0.03;
  SpatioTemporalSegmentation& st = a.analysis.spatiotemporal;
  st.segments = {{{1, 2, 3}, 3, 5, 7}, {{8, 9, 11}, 6, 7, 3 + seed}};
  st.num_frames = frames;
  st.num_triangles = kTriangles;
  st.deformed_voxels = 10 + seed;
  st.num_components = 3;
  st.dropped_components = 1;
  st.dropped_voxels = 2;
  st.options.tau_s = 0.4;
  st.options.min_segment_voxels = 1;
  a.analysis.degenerate_voxels = 4;
  a.analysis.degenerate_triangles = 2;
  a.analysis.options_json = R"({"theta1":0.55,"rest_frame":0})";
  a.analysis.timings = {{"decode", 0.5}, {"strain", 0.25}};

  KeyFrame k0;
  k0.first_frame = 0;
  k0.last_frame = 2;
  k0.graph.kinds = {NodeKind::kRigid};
  k0.graph.sizes = {kTriangles};
  k0.node_of_triangle.assign(kTriangles, 0);
  KeyFrame k1;
  k1.first_frame = 3;
  k1.last_frame = 5;
  k1.active_segments = {0};
  k1.graph.kinds = {NodeKind::kDeformed, NodeKind::kRigid, NodeKind::kRigid};
  k1.graph.sizes = {3, 5, 4};
  k1.graph.edges = {{0, 1}, {0, 2}};
  k1.node_of_triangle = {1, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2, 2};
  KeyFrame k2;
  k2.first_frame = 6;
  k2.last_frame = 7;
  k2.active_segments = {1};
  k2.graph.kinds = {NodeKind::kDeformed, NodeKind::kRigid};
  k2.graph.sizes = {3, 9};
  k2.graph.edges = {{0, 1}};
  k2.node_of_triangle = {1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 1, 0};
  a.evolving_graph.key_frames = {k0, k1, k2};
  // One row of 4 bins per frame after the first; binary fractions, so exact in any arithmetic.
  a.analysis.histogram_bins = 4;
  for (int p = 1; p < frames; ++p) {
    const double moving = (p + seed % 4) / 16.0;
    for (double v : {1 - moving, moving / 2, moving / 4, moving / 4}) {
      a.analysis.histograms.push_back(v);
    }
  }
  return a;
}

void ExpectSameAnalysis(const AnalysisRecord& got, const AnalysisRecord& want) {
  EXPECT_EQ(got.temporal.boundaries, want.temporal.boundaries);
  EXPECT_EQ(got.temporal.segment_ds, want.temporal.segment_ds);
  EXPECT_EQ(got.temporal.threshold, want.temporal.threshold);
  EXPECT_TRUE(got.temporal.options == want.temporal.options);
  const auto& gs = got.spatiotemporal;
  const auto& ws = want.spatiotemporal;
  ASSERT_EQ(gs.segments.size(), ws.segments.size());
  for (size_t k = 0; k < ws.segments.size(); ++k) {
    EXPECT_EQ(gs.segments[k].triangles, ws.segments[k].triangles) << "segment " << k;
    EXPECT_EQ(gs.segments[k].first_frame, ws.segments[k].first_frame) << "segment " << k;
    EXPECT_EQ(gs.segments[k].last_frame, ws.segments[k].last_frame) << "segment " << k;
    EXPECT_EQ(gs.segments[k].deformed_voxels, ws.segments[k].deformed_voxels) << "segment " << k;
  }
  EXPECT_EQ(gs.num_frames, ws.num_frames);
  EXPECT_EQ(gs.num_triangles, ws.num_triangles);
  EXPECT_EQ(gs.deformed_voxels, ws.deformed_voxels);
  EXPECT_EQ(gs.num_components, ws.num_components);
  EXPECT_EQ(gs.dropped_components, ws.dropped_components);
  EXPECT_EQ(gs.dropped_voxels, ws.dropped_voxels);
  EXPECT_EQ(gs.options.tau_s, ws.options.tau_s);
  EXPECT_EQ(gs.options.min_segment_voxels, ws.options.min_segment_voxels);
  EXPECT_EQ(got.degenerate_voxels, want.degenerate_voxels);
  EXPECT_EQ(got.degenerate_triangles, want.degenerate_triangles);
  EXPECT_EQ(got.options_json, want.options_json);
  EXPECT_EQ(got.histogram_bins, want.histogram_bins);
  EXPECT_EQ(got.histograms, want.histograms);
  EXPECT_EQ(got.timings, want.timings);
}

void ExpectSameGraph(const EvolvingGraph& got, const EvolvingGraph& want, bool with_node_map) {
  ASSERT_EQ(got.key_frames.size(), want.key_frames.size());
  for (size_t k = 0; k < want.key_frames.size(); ++k) {
    const KeyFrame& g = got.key_frames[k];
    const KeyFrame& w = want.key_frames[k];
    EXPECT_EQ(g.first_frame, w.first_frame) << "key frame " << k;
    EXPECT_EQ(g.last_frame, w.last_frame) << "key frame " << k;
    EXPECT_EQ(g.active_segments, w.active_segments) << "key frame " << k;
    EXPECT_EQ(g.graph, w.graph) << "key frame " << k;
    if (with_node_map) {
      EXPECT_EQ(g.node_of_triangle, w.node_of_triangle) << "key frame " << k;
    } else {
      EXPECT_TRUE(g.node_of_triangle.empty()) << "key frame " << k;
    }
  }
}

AnimationLabels Labels(int64_t id, std::vector<int32_t> labels, double self_score) {
  return AnimationLabels{id, std::move(labels), self_score};
}

// Sets PRAGMA user_version (and optionally creates a table) behind the store's back.
void RawExec(const std::filesystem::path& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* error = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &error);
  const std::string message = error ? error : "";
  sqlite3_free(error);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << message;
}

int64_t RawQueryInt(const std::filesystem::path& path, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK);
  EXPECT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  const int64_t v = sqlite3_column_int64(stmt, 0);
  sqlite3_finalize(stmt);
  sqlite3_close(db);
  return v;
}

// Every behaviour of the store runs on both backings the service and the tests use.
// kPostgres runs it on a fresh database of a real PostgreSQL server (tests/postgres_server.h).
enum class Backing { kMemory, kFile, kPostgres };

class SqliteStoreTest : public ::testing::TestWithParam<Backing> {
 protected:
  void SetUp() override {
    if (GetParam() == Backing::kPostgres) {
      GALLOP_REQUIRE_POSTGRES_DATABASE(uri);
      auto store = PostgresStore::Open(uri);
      ASSERT_THAT(store, IsOk());
      fail_next_ = [s = store->get()](std::string table) {
        s->FailNextInsertBeforeTableForTesting(std::move(table));
      };
      store_ = *std::move(store);
      return;
    }
    path_ =
        GetParam() == Backing::kMemory ? ":memory:" : (dir_.path() / "db" / "gallop.db").string();
    auto store = SqliteStore::Open(path_);
    ASSERT_THAT(store, IsOk());
    fail_next_ = [s = store->get()](std::string table) {
      s->FailNextInsertBeforeTableForTesting(std::move(table));
    };
    store_ = *std::move(store);
  }

  // SqlStore::FailNextInsertBeforeTableForTesting of whichever backend runs.
  void FailNextInsertBeforeTable(std::string table) { fail_next_(std::move(table)); }

  int64_t Insert(const NewAnimation& a) {
    auto inserted = store_->InsertAnimation(a);
    EXPECT_THAT(inserted, IsOk());
    if (!inserted.ok()) return 0;
    EXPECT_FALSE(inserted->already_existed);
    return inserted->id;
  }

  std::map<std::string, int64_t> Rows() {
    auto rows = store_->CountRows();
    EXPECT_THAT(rows, IsOk());
    return rows.ok() ? *rows : std::map<std::string, int64_t>{};
  }

  // A model with labels for `ids` (each with the fixture's three key frames), keeping
  // `keep_versions` (NewModel).
  int64_t TrainModel(const std::vector<int64_t>& ids, int32_t label, bool activate,
                     int keep_versions = 0) {
    std::vector<AnimationLabels> labels;
    for (int64_t id : ids) labels.push_back(Labels(id, {label, label + 1, label}, 3.0 + label));
    auto model =
        store_->InsertModel(NewModel{"model-blob-" + std::to_string(label),
                                     static_cast<int64_t>(ids.size()), R"({"k":8})", keep_versions},
                            labels, activate);
    EXPECT_THAT(model, IsOk());
    return model.ok() ? model->version : 0;
  }

  gallop::testing::TempDir dir_;
  std::string path_;
  std::unique_ptr<Store> store_;
  std::function<void(std::string)> fail_next_;
};

INSTANTIATE_TEST_SUITE_P(Backings, SqliteStoreTest,
                         ::testing::Values(Backing::kMemory, Backing::kFile, Backing::kPostgres),
                         [](const auto& info) {
                           switch (info.param) {
                             case Backing::kMemory:
                               return "Memory";
                             case Backing::kFile:
                               return "File";
                             case Backing::kPostgres:
                               break;
                           }
                           return "Postgres";
                         });

TEST_P(SqliteStoreTest, InsertedAnimationReadsBackIntact) {
  const NewAnimation a = MakeAnimation(1, {"walk", "horse", "walk"});
  const absl::Time before = absl::Now() - absl::Seconds(1);
  const int64_t id = Insert(a);
  ASSERT_GT(id, 0);

  auto record = store_->GetAnimation(id);
  ASSERT_THAT(record, IsOk());
  EXPECT_EQ(record->id, id);
  EXPECT_EQ(record->name, a.name);
  EXPECT_EQ(record->tags, (std::vector<std::string>{"horse", "walk"}));
  EXPECT_EQ(record->frame_rate, a.frame_rate);
  EXPECT_EQ(record->num_frames, 8);
  EXPECT_EQ(record->num_vertices, 10);
  EXPECT_EQ(record->num_triangles, kTriangles);
  EXPECT_EQ(record->num_key_frames, 3);
  EXPECT_EQ(record->num_temporal_segments, 2);
  EXPECT_EQ(record->num_spatiotemporal_segments, 2);
  EXPECT_EQ(record->content_hash, ContentHash(a.frames));
  int64_t bytes = 0;
  for (const auto& f : a.frames) bytes += static_cast<int64_t>(f.size());
  EXPECT_EQ(record->draco_bytes, bytes);
  EXPECT_GT(record->created_at, before);
  EXPECT_LT(record->created_at, absl::Now() + absl::Seconds(1));

  auto frames = store_->GetFrames(id);
  ASSERT_THAT(frames, IsOk());
  EXPECT_EQ(*frames, a.frames);
  auto frame5 = store_->GetFrame(id, 5);
  ASSERT_THAT(frame5, IsOk());
  EXPECT_EQ(*frame5, a.frames[5]);

  auto analysis = store_->GetAnalysis(id);
  ASSERT_THAT(analysis, IsOk());
  ExpectSameAnalysis(*analysis, a.analysis);
  EXPECT_EQ(analysis->temporal.ds.size(), 0) << "the M x M matrix is not stored";

  auto full = store_->GetEvolvingGraph(id, Detail::kFull);
  ASSERT_THAT(full, IsOk());
  ExpectSameGraph(*full, a.evolving_graph, /*with_node_map=*/true);
  auto summary = store_->GetEvolvingGraph(id, Detail::kSummary);
  ASSERT_THAT(summary, IsOk());
  ExpectSameGraph(*summary, a.evolving_graph, /*with_node_map=*/false);
}

TEST_P(SqliteStoreTest, EmptyOptionalFieldsReadBackEmpty) {
  NewAnimation a = MakeAnimation(2, {});
  a.analysis.options_json.clear();
  a.analysis.timings.clear();
  a.analysis.spatiotemporal.segments.clear();
  a.analysis.histograms.clear();
  a.analysis.histogram_bins = 0;
  for (KeyFrame& kf : a.evolving_graph.key_frames) {
    kf.active_segments.clear();
    kf.node_of_triangle.clear();
  }
  const int64_t id = Insert(a);
  auto record = store_->GetAnimation(id);
  ASSERT_THAT(record, IsOk());
  EXPECT_TRUE(record->tags.empty());
  auto analysis = store_->GetAnalysis(id);
  ASSERT_THAT(analysis, IsOk());
  a.analysis.options_json = "{}";
  ExpectSameAnalysis(*analysis, a.analysis);
  auto graph = store_->GetEvolvingGraph(id, Detail::kFull);
  ASSERT_THAT(graph, IsOk());
  ExpectSameGraph(*graph, a.evolving_graph, /*with_node_map=*/true);
}

TEST_P(SqliteStoreTest, UnknownIdsAreNotFound) {
  const int64_t id = Insert(MakeAnimation(1));
  const int64_t missing = id + 100;
  EXPECT_THAT(store_->GetAnimation(missing), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->GetFrames(missing), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->GetFrame(missing, 0), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->GetFrame(id, 8), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->GetFrame(id, -1), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->GetAnalysis(missing), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->GetEvolvingGraph(missing, Detail::kFull),
              StatusIs(absl::StatusCode::kNotFound));
  const absl::Status deleted = store_->DeleteAnimation(missing);
  EXPECT_THAT(deleted, StatusIs(absl::StatusCode::kNotFound, HasSubstr(std::to_string(missing))));
  auto found = store_->FindByContentHash(ContentHash({"nothing"}));
  ASSERT_THAT(found, IsOk());
  EXPECT_FALSE(found->has_value());
}

TEST_P(SqliteStoreTest, ListPagesInIdOrderUntilTheLastPage) {
  std::vector<int64_t> ids;
  for (int i = 0; i < 7; ++i) ids.push_back(Insert(MakeAnimation(i)));
  std::vector<int64_t> seen;
  ListRequest request;
  request.page_size = 3;
  int pages = 0;
  for (;;) {
    auto page = store_->ListAnimations(request);
    ASSERT_THAT(page, IsOk());
    ++pages;
    EXPECT_LE(page->animations.size(), 3u);
    for (const AnimationRecord& r : page->animations) {
      seen.push_back(r.id);
      EXPECT_EQ(r.tags, (std::vector<std::string>{"horse", "walk"}));
    }
    if (page->next_after_id == 0) break;
    EXPECT_EQ(page->next_after_id, page->animations.back().id);
    request.after_id = page->next_after_id;
  }
  EXPECT_EQ(seen, ids);
  EXPECT_EQ(pages, 3);
  auto count = store_->CountAnimations();
  ASSERT_THAT(count, IsOk());
  EXPECT_EQ(*count, 7);

  // Exactly one full page: no empty page after it.
  request = ListRequest{};
  request.page_size = 7;
  auto page = store_->ListAnimations(request);
  ASSERT_THAT(page, IsOk());
  EXPECT_EQ(page->animations.size(), 7u);
  EXPECT_EQ(page->next_after_id, 0);
}

TEST_P(SqliteStoreTest, ListFiltersByEveryRequiredTag) {
  const int64_t a = Insert(MakeAnimation(1, {"horse", "gallop"}));
  const int64_t b = Insert(MakeAnimation(2, {"horse", "walk"}));
  const int64_t c = Insert(MakeAnimation(3, {"camel", "gallop"}));
  auto ids_with = [&](std::vector<std::string> tags) {
    ListRequest request;
    request.required_tags = std::move(tags);
    auto page = store_->ListAnimations(request);
    EXPECT_THAT(page, IsOk());
    std::vector<int64_t> ids;
    if (page.ok()) {
      for (const auto& r : page->animations) ids.push_back(r.id);
    }
    return ids;
  };
  EXPECT_EQ(ids_with({"horse"}), (std::vector<int64_t>{a, b}));
  EXPECT_EQ(ids_with({"gallop"}), (std::vector<int64_t>{a, c}));
  EXPECT_EQ(ids_with({"gallop", "horse"}), (std::vector<int64_t>{a}));
  EXPECT_EQ(ids_with({"horse", "horse"}), (std::vector<int64_t>{a, b}));
  EXPECT_EQ(ids_with({"zebra"}), (std::vector<int64_t>{}));
  EXPECT_EQ(ids_with({}), (std::vector<int64_t>{a, b, c}));
}

TEST_P(SqliteStoreTest, ListRejectsPageSizesOutOfRange) {
  for (int size : {0, -1, 10001}) {
    ListRequest request;
    request.page_size = size;
    EXPECT_THAT(store_->ListAnimations(request), StatusIs(absl::StatusCode::kInvalidArgument))
        << size;
  }
  ListRequest negative;
  negative.after_id = -5;
  EXPECT_THAT(store_->ListAnimations(negative), StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST_P(SqliteStoreTest, UpdateReplacesOnlyTheFieldsItSetsAndListingsSeeTheNewTags) {
  const int64_t a = Insert(MakeAnimation(1, {"horse", "walk"}));
  const int64_t b = Insert(MakeAnimation(2, {"horse", "walk"}));
  auto before = store_->GetAnimation(a);
  ASSERT_THAT(before, IsOk());

  AnimationUpdate rename;
  rename.name = "renamed";
  auto renamed = store_->UpdateAnimation(a, rename);
  ASSERT_THAT(renamed, IsOk());
  AnimationRecord expected = *before;
  expected.name = "renamed";
  EXPECT_EQ(*renamed, expected);

  AnimationUpdate retag;
  retag.tags = std::vector<std::string>{"gallop", "camel", "gallop"};
  auto retagged = store_->UpdateAnimation(a, retag);
  ASSERT_THAT(retagged, IsOk());
  expected.tags = {"camel", "gallop"};
  EXPECT_EQ(*retagged, expected);
  auto read = store_->GetAnimation(a);
  ASSERT_THAT(read, IsOk());
  EXPECT_EQ(*read, expected);

  ListRequest gallop;
  gallop.required_tags = {"gallop"};
  auto page = store_->ListAnimations(gallop);
  ASSERT_THAT(page, IsOk());
  ASSERT_EQ(page->animations.size(), 1u);
  EXPECT_EQ(page->animations[0], expected);
  ListRequest horse;
  horse.required_tags = {"horse"};
  page = store_->ListAnimations(horse);
  ASSERT_THAT(page, IsOk());
  ASSERT_EQ(page->animations.size(), 1u);
  EXPECT_EQ(page->animations[0].id, b);

  AnimationUpdate untag;
  untag.tags = std::vector<std::string>{};
  auto untagged = store_->UpdateAnimation(a, untag);
  ASSERT_THAT(untagged, IsOk());
  EXPECT_TRUE(untagged->tags.empty());
  EXPECT_EQ(untagged->name, "renamed");
  auto other = store_->GetAnimation(b);
  ASSERT_THAT(other, IsOk());
  EXPECT_EQ(other->tags, (std::vector<std::string>{"horse", "walk"}));
}

TEST_P(SqliteStoreTest, UpdateOfAnUnknownIdOrWithAnEmptyNameOrTagChangesNothing) {
  const int64_t id = Insert(MakeAnimation(1, {"horse"}));
  const std::map<std::string, int64_t> rows = Rows();
  AnimationUpdate rename;
  rename.name = "x";
  EXPECT_THAT(store_->UpdateAnimation(id + 100, rename), StatusIs(absl::StatusCode::kNotFound));
  AnimationUpdate empty_name;
  empty_name.name = "";
  EXPECT_THAT(store_->UpdateAnimation(id, empty_name),
              StatusIs(absl::StatusCode::kInvalidArgument));
  AnimationUpdate empty_tag;
  empty_tag.name = "y";
  empty_tag.tags = std::vector<std::string>{"ok", ""};
  const absl::Status refused = store_->UpdateAnimation(id, empty_tag).status();
  EXPECT_THAT(refused, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("tag 1")));
  auto read = store_->GetAnimation(id);
  ASSERT_THAT(read, IsOk());
  EXPECT_EQ(read->name, MakeAnimation(1).name);
  EXPECT_EQ(read->tags, (std::vector<std::string>{"horse"}));
  EXPECT_EQ(Rows(), rows);
}

TEST_P(SqliteStoreTest, SameFramesReturnTheExistingIdAndWriteNothing) {
  const NewAnimation a = MakeAnimation(1);
  const int64_t id = Insert(a);
  const auto rows = Rows();

  NewAnimation again = MakeAnimation(1, {"other"});
  again.name = "renamed upload";
  auto second = store_->InsertAnimation(again);
  ASSERT_THAT(second, IsOk());
  EXPECT_TRUE(second->already_existed);
  EXPECT_EQ(second->id, id);
  EXPECT_EQ(Rows(), rows);
  auto record = store_->GetAnimation(id);
  ASSERT_THAT(record, IsOk());
  EXPECT_EQ(record->name, a.name) << "the first upload's metadata is kept";

  auto found = store_->FindByContentHash(ContentHash(a.frames));
  ASSERT_THAT(found, IsOk());
  ASSERT_TRUE(found->has_value());
  EXPECT_EQ(**found, id);

  // A hash computed by the caller (while frames streamed in) finds the same animation.
  NewAnimation prehashed = MakeAnimation(1);
  prehashed.content_hash = ContentHash(prehashed.frames);
  auto fourth = store_->InsertAnimation(prehashed);
  ASSERT_THAT(fourth, IsOk());
  EXPECT_TRUE(fourth->already_existed);
  EXPECT_EQ(fourth->id, id);

  // One byte more in one frame is a different animation.
  NewAnimation changed = MakeAnimation(1);
  changed.frames[3] += "x";
  auto third = store_->InsertAnimation(changed);
  ASSERT_THAT(third, IsOk());
  EXPECT_FALSE(third->already_existed);
  EXPECT_NE(third->id, id);
}

TEST_P(SqliteStoreTest, FailureBeforeAnyTableOfTheIngestLeavesNothingBehind) {
  const int64_t model = TrainModel({}, 0, /*activate=*/true);
  Insert(MakeAnimation(100));  // rows already present must survive too
  const auto rows = Rows();
  NewAnimation a = MakeAnimation(1);
  a.model_version = model;
  a.labels = Labels(0, {1, 2, 1}, 4.5);
  for (const char* table :
       {"animations", "animation_tags", "frames", "analyses", "temporal_segments",
        "spatiotemporal_segments", "key_frames", "label_sequences"}) {
    FailNextInsertBeforeTable(table);
    auto inserted = store_->InsertAnimation(a);
    EXPECT_THAT(inserted, StatusIs(absl::StatusCode::kInternal, HasSubstr(table))) << table;
    EXPECT_EQ(Rows(), rows) << "after a fault before " << table;
    auto found = store_->FindByContentHash(ContentHash(a.frames));
    ASSERT_THAT(found, IsOk());
    EXPECT_FALSE(found->has_value()) << table;
  }
  // The hook is one-shot and the store still works.
  auto inserted = store_->InsertAnimation(a);
  ASSERT_THAT(inserted, IsOk());
  EXPECT_FALSE(inserted->already_existed);
  EXPECT_EQ(Rows()["label_sequences"], rows.at("label_sequences") + 1);
}

TEST_P(SqliteStoreTest, ConstraintViolationInTheLastInsertRollsBackTheWholeIngest) {
  Insert(MakeAnimation(100));
  const auto rows = Rows();
  NewAnimation a = MakeAnimation(1);
  a.model_version = 42;  // no such model: the label_sequences foreign key fails, last of all
  a.labels = Labels(0, {1, 2, 1}, 4.5);
  auto inserted = store_->InsertAnimation(a);
  EXPECT_THAT(inserted,
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("model version 42")));
  // SQLite says "FOREIGN KEY constraint failed", PostgreSQL "violates foreign key constraint".
  EXPECT_TRUE(absl::StrContains(absl::AsciiStrToLower(inserted.status().message()), "foreign key"))
      << inserted.status();
  EXPECT_EQ(Rows(), rows);
}

TEST_P(SqliteStoreTest, InvalidRecordsAreRejectedNamingTheField) {
  struct Case {
    const char* name;
    void (*mutate)(NewAnimation&);
    const char* message;
  };
  const Case cases[] = {
      {"empty name", [](NewAnimation& a) { a.name.clear(); }, "name is empty"},
      {"empty tag",
       [](NewAnimation& a) {
         a.tags = {"ok", ""};
       },
       "tag 1 is empty"},
      {"zero frame rate", [](NewAnimation& a) { a.frame_rate = 0; }, "frame_rate"},
      {"nan frame rate", [](NewAnimation& a) { a.frame_rate = std::nan(""); }, "frame_rate"},
      {"no frames", [](NewAnimation& a) { a.frames.clear(); }, "no frames"},
      {"empty frame", [](NewAnimation& a) { a.frames[2].clear(); }, "frame 2 is empty"},
      {"uppercase content hash",
       [](NewAnimation& a) {
         a.content_hash = ContentHash(a.frames);
         a.content_hash[0] = 'A';
       },
       "content_hash"},
      {"short content hash", [](NewAnimation& a) { a.content_hash = "abc"; }, "content_hash"},
      {"no triangles", [](NewAnimation& a) { a.num_triangles = 0; }, "num_triangles"},
      {"histogram rows", [](NewAnimation& a) { a.analysis.histograms.resize(4 * 8); },
       "32 histogram values are not rows of 4 bins for at most 7 frames"},
      {"histogram part row", [](NewAnimation& a) { a.analysis.histograms.resize(4 * 3 + 1); },
       "13 histogram values are not rows of 4 bins"},
      {"histogram bins", [](NewAnimation& a) { a.analysis.histogram_bins = 0; },
       "histogram_bins 0"},
      {"histogram share", [](NewAnimation& a) { a.analysis.histograms[9] = 1.5; },
       "histogram of frame 3 bin 1 is 1.5"},
      {"boundary not at 0",
       [](NewAnimation& a) {
         a.analysis.temporal.boundaries = {1, 4};
       },
       "start at frame 0"},
      {"boundary past the end",
       [](NewAnimation& a) {
         a.analysis.temporal.boundaries = {0, 8};
       },
       "temporal boundary 1"},
      {"ds count", [](NewAnimation& a) { a.analysis.temporal.segment_ds = {0.1}; }, "segment_ds"},
      {"segment span",
       [](NewAnimation& a) { a.analysis.spatiotemporal.segments[1].last_frame = 8; },
       "spatio-temporal segment 1 spans"},
      {"footprint order",
       [](NewAnimation& a) {
         a.analysis.spatiotemporal.segments[0].triangles = {3, 2};
       },
       "spatio-temporal segment 0 triangle 1"},
      {"footprint range",
       [](NewAnimation& a) { a.analysis.spatiotemporal.segments[0].triangles = {12}; },
       "spatio-temporal segment 0 triangle 0"},
      {"no key frames", [](NewAnimation& a) { a.evolving_graph.key_frames.clear(); },
       "no key frames"},
      {"key frame gap", [](NewAnimation& a) { a.evolving_graph.key_frames[1].first_frame = 4; },
       "key frame 1 spans"},
      {"last key frame short",
       [](NewAnimation& a) { a.evolving_graph.key_frames[2].last_frame = 6; }, "last key frame"},
      {"kinds vs sizes", [](NewAnimation& a) { a.evolving_graph.key_frames[1].graph.sizes = {1}; },
       "key frame 1 graph: 3 node kinds but 1 node sizes"},
      {"edge order",
       [](NewAnimation& a) {
         a.evolving_graph.key_frames[1].graph.edges = {{0, 2}, {0, 1}};
       },
       "key frame 1 graph: edge 1"},
      {"edge range",
       [](NewAnimation& a) {
         a.evolving_graph.key_frames[1].graph.edges = {{1, 3}};
       },
       "key frame 1 graph: edge 0"},
      {"active segment range",
       [](NewAnimation& a) { a.evolving_graph.key_frames[1].active_segments = {2}; },
       "key frame 1 active segment 0"},
      {"node map size",
       [](NewAnimation& a) { a.evolving_graph.key_frames[0].node_of_triangle = {0}; },
       "key frame 0 node_of_triangle"},
      {"node map range",
       [](NewAnimation& a) { a.evolving_graph.key_frames[2].node_of_triangle[4] = 2; },
       "key frame 2 triangle 4"},
      {"bad options json", [](NewAnimation& a) { a.analysis.options_json = "{theta1"; },
       "options_json"},
      {"negative timing", [](NewAnimation& a) { a.analysis.timings[1].seconds = -1; }, "timing 1"},
      {"labels without model",
       [](NewAnimation& a) {
         a.labels = AnimationLabels{0, {0, 0, 0}, 1};
       },
       "without a model_version"},
      {"label count",
       [](NewAnimation& a) {
         a.model_version = 1;
         a.labels = AnimationLabels{0, {0, 0}, 1};
       },
       "2 labels for 3 key frames"},
      {"negative self score",
       [](NewAnimation& a) {
         a.model_version = 1;
         a.labels = AnimationLabels{0, {0, 0, 0}, -1};
       },
       "self_score"},
  };
  Insert(MakeAnimation(100));
  const auto rows = Rows();
  for (const Case& c : cases) {
    NewAnimation a = MakeAnimation(1);
    c.mutate(a);
    auto inserted = store_->InsertAnimation(a);
    EXPECT_THAT(inserted, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr(c.message)))
        << c.name;
  }
  EXPECT_EQ(Rows(), rows);
}

TEST_P(SqliteStoreTest, DeleteCascadesToEveryTableAndKeepsOtherAnimations) {
  // The change log keeps a row per write, deletes included: it is compared by its own test.
  auto empty = Rows();
  empty.erase("changes");
  const int64_t keep = Insert(MakeAnimation(1));
  auto one = Rows();
  one.erase("changes");
  const int64_t gone = Insert(MakeAnimation(2));
  const int64_t v1 = TrainModel({keep, gone}, 0, /*activate=*/false);
  const int64_t v2 = TrainModel({keep, gone}, 3, /*activate=*/true);
  EXPECT_EQ(Rows()["label_sequences"], 4);

  ASSERT_THAT(store_->DeleteAnimation(gone), IsOk());
  auto rows = Rows();
  EXPECT_EQ(rows["label_sequences"], 2) << "labels of the deleted animation, under both models";
  rows["label_sequences"] = 0;
  rows["models"] = 0;
  rows.erase("changes");
  EXPECT_EQ(rows, one) << "every other table is back to one animation's rows";
  EXPECT_THAT(store_->GetAnimation(gone), StatusIs(absl::StatusCode::kNotFound));
  for (int64_t v : {v1, v2}) {
    auto index = store_->LoadLabelSequences(v);
    ASSERT_THAT(index, IsOk());
    ASSERT_EQ(index->size(), 1u);
    EXPECT_EQ((*index)[0].animation_id, keep);
  }
  ASSERT_THAT(store_->GetFrames(keep), IsOk());
  ASSERT_THAT(store_->DeleteAnimation(keep), IsOk());
  rows = Rows();
  EXPECT_EQ(rows["label_sequences"], 0);
  rows["models"] = 0;
  rows.erase("changes");
  EXPECT_EQ(rows, empty);
}

TEST_P(SqliteStoreTest, ReplaceAnalysisSwapsAnalysisAndGraphAndDropsOnlyThatAnimationsLabels) {
  const int64_t a = Insert(MakeAnimation(1));
  const int64_t b = Insert(MakeAnimation(2));
  const int64_t v = TrainModel({a, b}, 0, /*activate=*/true);
  const auto frames_before = store_->GetFrames(a);
  ASSERT_THAT(frames_before, IsOk());

  // The replacement: two key frames, one segment, other options (another method).
  NewAnimation re = MakeAnimation(7);
  re.analysis.spatiotemporal.segments.resize(1);
  re.analysis.temporal.boundaries = {0};
  re.analysis.temporal.segment_ds = {0.125};
  re.analysis.options_json = R"({"method":"other"})";
  re.evolving_graph.key_frames[1].last_frame = 7;
  re.evolving_graph.key_frames.resize(2);
  ASSERT_THAT(store_->ReplaceAnalysis(a, re.analysis, re.evolving_graph), IsOk());

  auto analysis = store_->GetAnalysis(a);
  ASSERT_THAT(analysis, IsOk());
  ExpectSameAnalysis(*analysis, re.analysis);
  auto graph = store_->GetEvolvingGraph(a, Detail::kFull);
  ASSERT_THAT(graph, IsOk());
  ExpectSameGraph(*graph, re.evolving_graph, /*with_node_map=*/true);
  auto record = store_->GetAnimation(a);
  ASSERT_THAT(record, IsOk());
  EXPECT_EQ(record->num_key_frames, 2);
  EXPECT_EQ(record->num_temporal_segments, 1);
  EXPECT_EQ(record->num_spatiotemporal_segments, 1);
  EXPECT_EQ(record->name, "animation 1") << "metadata and frames stay";
  EXPECT_EQ(*store_->GetFrames(a), *frames_before);

  // Its labels described the old key frames; the other animation keeps its own.
  auto unlabelled = store_->ListUnlabelled(v);
  ASSERT_THAT(unlabelled, IsOk());
  EXPECT_EQ(*unlabelled, std::vector<int64_t>{a});
  auto other = store_->GetEvolvingGraph(b, Detail::kFull);
  ASSERT_THAT(other, IsOk());
  ExpectSameGraph(*other, MakeAnimation(2).evolving_graph, /*with_node_map=*/true);

  // A method without histograms replaces them with none.
  const int64_t histogram_rows = Rows()["strain_histograms"];
  re.analysis.histograms.clear();
  re.analysis.histogram_bins = 0;
  ASSERT_THAT(store_->ReplaceAnalysis(a, re.analysis, re.evolving_graph), IsOk());
  EXPECT_TRUE(store_->GetAnalysis(a)->histograms.empty());
  EXPECT_EQ(Rows()["strain_histograms"], histogram_rows - 1);
}

TEST_P(SqliteStoreTest, ListAnalysisOptionsGivesEachAnimationsRateAndOptionsInIdOrder) {
  NewAnimation first = MakeAnimation(1);
  NewAnimation second = MakeAnimation(2);
  second.analysis.options_json.clear();  // stored as "{}"
  const int64_t a = Insert(first);
  const int64_t b = Insert(second);
  auto rows = store_->ListAnalysisOptions();
  ASSERT_THAT(rows, IsOk());
  EXPECT_EQ(*rows, (std::vector<StoredAnalysisOptions>{{a, 25, first.analysis.options_json},
                                                       {b, 26, "{}"}}));
  ASSERT_THAT(store_->DeleteAnimation(a), IsOk());
  rows = store_->ListAnalysisOptions();
  ASSERT_THAT(rows, IsOk());
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ((*rows)[0].animation_id, b);
}

TEST_P(SqliteStoreTest, FailedReplaceAnalysisLeavesTheOldAnalysisAndLabels) {
  const int64_t a = Insert(MakeAnimation(1));
  TrainModel({a}, 0, /*activate=*/true);
  const auto rows = Rows();
  const NewAnimation re = MakeAnimation(3);
  for (const char* table :
       {"analyses", "temporal_segments", "spatiotemporal_segments", "key_frames"}) {
    FailNextInsertBeforeTable(table);
    const absl::Status status = store_->ReplaceAnalysis(a, re.analysis, re.evolving_graph);
    EXPECT_THAT(status, StatusIs(absl::StatusCode::kInternal)) << table;
    EXPECT_EQ(Rows(), rows) << "after a fault before " << table;
  }
  ExpectSameAnalysis(*store_->GetAnalysis(a), MakeAnimation(1).analysis);

  // Invalid records name the field and change nothing; unknown ids are NOT_FOUND.
  NewAnimation bad = MakeAnimation(3);
  bad.evolving_graph.key_frames.back().last_frame = 9;  // past the 8 stored frames
  const absl::Status invalid = store_->ReplaceAnalysis(a, bad.analysis, bad.evolving_graph);
  EXPECT_THAT(invalid, StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("key frame 2")));
  EXPECT_THAT(store_->ReplaceAnalysis(a + 100, re.analysis, re.evolving_graph),
              StatusIs(absl::StatusCode::kNotFound));
  EXPECT_EQ(Rows(), rows);
}

TEST_P(SqliteStoreTest, IdsAreNotReusedAfterDelete) {
  const int64_t first = Insert(MakeAnimation(1));
  const int64_t second = Insert(MakeAnimation(2));
  ASSERT_THAT(store_->DeleteAnimation(second), IsOk());
  const int64_t third = Insert(MakeAnimation(3));
  EXPECT_GT(third, second);
  EXPECT_GT(second, first);
}

TEST_P(SqliteStoreTest, NoModelIsActiveBeforeTheFirstOneIsTrained) {
  auto active = store_->GetActiveModel();
  EXPECT_THAT(active, StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->GetModel(1), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->LoadLabelSequences(1), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->ListUnlabelled(1), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->PutLabelSequences(1, {}), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_THAT(store_->ActivateModel(1), StatusIs(absl::StatusCode::kNotFound));
}

TEST_P(SqliteStoreTest, InsertModelWithActivateSwitchesVersionAndLabelsTogether) {
  const int64_t a = Insert(MakeAnimation(1, {"gallop"}));
  const int64_t b = Insert(MakeAnimation(2, {}));
  const int64_t v1 = TrainModel({a, b}, 0, /*activate=*/true);
  auto active = store_->GetActiveModel();
  ASSERT_THAT(active, IsOk());
  EXPECT_EQ(active->version, v1);
  EXPECT_TRUE(active->is_active);
  EXPECT_EQ(active->blob, "model-blob-0");
  EXPECT_EQ(active->trained_on_animations, 2);
  EXPECT_EQ(active->metadata_json, R"({"k":8})");

  // An inactive insert does not switch.
  const int64_t v2 = TrainModel({a, b}, 5, /*activate=*/false);
  EXPECT_GT(v2, v1);
  ASSERT_THAT(store_->GetActiveModel(), IsOk());
  EXPECT_EQ(store_->GetActiveModel()->version, v1);

  const int64_t v3 = TrainModel({a, b}, 2, /*activate=*/true);
  active = store_->GetActiveModel();
  ASSERT_THAT(active, IsOk());
  EXPECT_EQ(active->version, v3);
  for (int64_t v : {v1, v2}) {
    auto m = store_->GetModel(v);
    ASSERT_THAT(m, IsOk());
    EXPECT_FALSE(m->is_active) << "version " << v;
  }

  // Each version keeps its own labels.
  auto index1 = store_->LoadLabelSequences(v1);
  auto index3 = store_->LoadLabelSequences(v3);
  ASSERT_THAT(index1, IsOk());
  ASSERT_THAT(index3, IsOk());
  ASSERT_EQ(index3->size(), 2u);
  const IndexedAnimation want_a{a,
                                "animation 1",
                                {"gallop"},
                                8,
                                {0, 3, 6},
                                {2, 3, 2},
                                5.0,
                                4,
                                MakeAnimation(1).analysis.histograms,
                                MakeAnimation(1).frame_rate};
  const IndexedAnimation want_b{b,
                                "animation 2",
                                {},
                                8,
                                {0, 3, 6},
                                {2, 3, 2},
                                5.0,
                                4,
                                MakeAnimation(2).analysis.histograms,
                                MakeAnimation(2).frame_rate};
  EXPECT_EQ((*index3)[0], want_a);
  EXPECT_EQ((*index3)[1], want_b);
  ASSERT_EQ(index1->size(), 2u);
  EXPECT_EQ((*index1)[0].labels, (std::vector<int32_t>{0, 1, 0}));
  EXPECT_EQ((*index1)[0].self_score, 3.0);

  // Rolling back to an old version is one call.
  ASSERT_THAT(store_->ActivateModel(v1), IsOk());
  EXPECT_EQ(store_->GetActiveModel()->version, v1);
  EXPECT_THAT(store_->ActivateModel(v3 + 10), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_EQ(store_->GetActiveModel()->version, v1) << "a failed activation changes nothing";
}

TEST_P(SqliteStoreTest, InvalidLabelsAbortTheModelInsertAndKeepTheActiveModel) {
  const int64_t a = Insert(MakeAnimation(1));
  const int64_t b = Insert(MakeAnimation(2));
  const int64_t v1 = TrainModel({a, b}, 0, /*activate=*/true);
  const auto rows = Rows();
  const std::vector<std::vector<AnimationLabels>> bad = {
      {Labels(a, {1, 1, 1}, 1), Labels(b, {1, 1}, 1)},     // too few labels for b
      {Labels(a, {1, -1, 1}, 1)},                          // negative label
      {Labels(a, {1, 1, 1}, std::nan(""))},                // non-finite self-score
      {Labels(a, {1, 1, 1}, 1), Labels(a, {1, 1, 1}, 1)},  // the same animation twice
  };
  for (size_t i = 0; i < bad.size(); ++i) {
    auto model = store_->InsertModel(NewModel{"blob", 2, ""}, bad[i], /*activate=*/true);
    EXPECT_THAT(model, StatusIs(absl::StatusCode::kInvalidArgument)) << "case " << i;
    EXPECT_EQ(Rows(), rows) << "case " << i;
    EXPECT_EQ(store_->GetActiveModel()->version, v1) << "case " << i;
  }
  EXPECT_THAT(store_->InsertModel(NewModel{"blob", 2, "[1]"}, {}, true),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

// The versions stored, ascending.
std::vector<int64_t> StoredVersions(Store& store, int64_t up_to) {
  std::vector<int64_t> versions;
  for (int64_t v = 1; v <= up_to; ++v) {
    if (store.GetModel(v).ok()) versions.push_back(v);
  }
  return versions;
}

TEST_P(SqliteStoreTest, ModelInsertKeepsTheNewestVersionsAndTheActiveOneWithTheirLabels) {
  const int64_t a = Insert(MakeAnimation(1));
  const int64_t b = Insert(MakeAnimation(2));
  int64_t newest = 0;
  for (int i = 0; i < 5; ++i) newest = TrainModel({a, b}, i, /*activate=*/true, /*keep=*/3);
  EXPECT_EQ(StoredVersions(*store_, newest), (std::vector<int64_t>{3, 4, 5}));
  EXPECT_EQ(store_->GetActiveModel()->version, 5);
  EXPECT_EQ(Rows()["models"], 3);
  EXPECT_EQ(Rows()["label_sequences"], 3 * 2) << "only the kept versions' labels remain";
  EXPECT_THAT(store_->LoadLabelSequences(1), StatusIs(absl::StatusCode::kNotFound));
  EXPECT_EQ(store_->LoadLabelSequences(3)->size(), 2u);

  // An older active version outlives the newest ones; an inactive insert prunes past it.
  ASSERT_THAT(store_->ActivateModel(3), IsOk());
  auto inserted = store_->InsertModel(NewModel{"blob", 2, "", 2}, {Labels(a, {0, 0, 0}, 1)},
                                      /*activate=*/false);
  ASSERT_THAT(inserted, IsOk());
  EXPECT_EQ(inserted->pruned_versions, 1);
  EXPECT_EQ(StoredVersions(*store_, inserted->version), (std::vector<int64_t>{3, 5, 6}));
  EXPECT_EQ(store_->GetActiveModel()->version, 3);
  EXPECT_EQ(Rows()["label_sequences"], 2 + 2 + 1);
  EXPECT_THAT(store_->LoadLabelSequences(4), StatusIs(absl::StatusCode::kNotFound));
}

TEST_P(SqliteStoreTest, FailedModelInsertPrunesNothing) {
  const int64_t a = Insert(MakeAnimation(1));
  for (int i = 0; i < 3; ++i) TrainModel({a}, i, /*activate=*/true);
  const auto rows = Rows();
  // The labels fail after the prune ran, inside the same transaction.
  auto failed = store_->InsertModel(NewModel{"blob", 1, "", 1}, {Labels(a, {1, 1}, 1)}, true);
  EXPECT_THAT(failed, StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_EQ(Rows(), rows);
  EXPECT_EQ(StoredVersions(*store_, 4), (std::vector<int64_t>{1, 2, 3}));
  EXPECT_EQ(store_->GetActiveModel()->version, 3);
  EXPECT_THAT(store_->InsertModel(NewModel{"blob", 1, "", -1}, {}, true),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST_P(SqliteStoreTest, LabelsOfAnimationsDeletedDuringTrainingAreSkipped) {
  const int64_t a = Insert(MakeAnimation(1));
  const int64_t b = Insert(MakeAnimation(2));
  ASSERT_THAT(store_->DeleteAnimation(b), IsOk());
  auto model = store_->InsertModel(NewModel{"blob", 2, ""},
                                   {Labels(a, {0, 1, 2}, 2), Labels(b, {0, 1, 2}, 2)}, true);
  ASSERT_THAT(model, IsOk());
  EXPECT_EQ(model->labelled_animations, 1);
  auto index = store_->LoadLabelSequences(model->version);
  ASSERT_THAT(index, IsOk());
  ASSERT_EQ(index->size(), 1u);
  EXPECT_EQ((*index)[0].animation_id, a);
  // The frame rate comes with the labels: the frame codes are timed by it.
  EXPECT_EQ((*index)[0].frame_rate, MakeAnimation(1).frame_rate);
}

TEST_P(SqliteStoreTest, AnimationsIngestedAfterTrainingAreListedUnlabelledUntilPut) {
  const int64_t a = Insert(MakeAnimation(1));
  const int64_t v = TrainModel({a}, 0, /*activate=*/true);
  const int64_t late = Insert(MakeAnimation(2));
  NewAnimation labelled = MakeAnimation(3);
  labelled.model_version = v;
  labelled.labels = Labels(0, {4, 4, 1}, 7);
  const int64_t with_labels = Insert(labelled);

  auto unlabelled = store_->ListUnlabelled(v);
  ASSERT_THAT(unlabelled, IsOk());
  EXPECT_EQ(*unlabelled, (std::vector<int64_t>{late}));

  auto written = store_->PutLabelSequences(v, {Labels(late, {2, 2, 2}, 6)});
  ASSERT_THAT(written, IsOk());
  EXPECT_EQ(*written, 1);
  EXPECT_TRUE(store_->ListUnlabelled(v)->empty());

  // Put replaces an existing sequence rather than adding a second one.
  ASSERT_THAT(store_->PutLabelSequences(v, {Labels(late, {3, 3, 3}, 9)}), IsOk());
  auto index = store_->LoadLabelSequences(v);
  ASSERT_THAT(index, IsOk());
  ASSERT_EQ(index->size(), 3u);
  EXPECT_EQ((*index)[0].animation_id, a);
  EXPECT_EQ((*index)[1].animation_id, late);
  EXPECT_EQ((*index)[1].labels, (std::vector<int32_t>{3, 3, 3}));
  EXPECT_EQ((*index)[1].self_score, 9);
  EXPECT_EQ((*index)[2].animation_id, with_labels);
  EXPECT_EQ((*index)[2].labels, (std::vector<int32_t>{4, 4, 1}));
  EXPECT_EQ(Rows()["label_sequences"], 3);
  EXPECT_THAT(store_->PutLabelSequences(v, {Labels(late, {1}, 1)}),
              StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST_P(SqliteStoreTest, EveryCommittedWriteAppendsOneChangeInCommitOrder) {
  EXPECT_EQ(*store_->LatestChange(), 0);
  const int64_t a = Insert(MakeAnimation(1));
  const int64_t b = Insert(MakeAnimation(2));
  // Writes that commit nothing record nothing: a repeated upload, a failed one, an unknown id.
  ASSERT_TRUE(store_->InsertAnimation(MakeAnimation(1))->already_existed);
  FailNextInsertBeforeTable("frames");
  EXPECT_FALSE(store_->InsertAnimation(MakeAnimation(3)).ok());
  EXPECT_THAT(store_->DeleteAnimation(999), StatusIs(absl::StatusCode::kNotFound));
  const int64_t inactive = TrainModel({a, b}, 0, /*activate=*/false);
  const int64_t active = TrainModel({a, b}, 1, /*activate=*/true);
  AnimationUpdate rename;
  rename.name = "renamed";
  ASSERT_THAT(store_->UpdateAnimation(b, rename).status(), IsOk());
  ASSERT_THAT(store_->DeleteAnimation(a), IsOk());
  ASSERT_THAT(store_->ActivateModel(inactive), IsOk());

  auto changes = store_->ChangesSince(0, 100);
  ASSERT_THAT(changes, IsOk());
  const std::vector<std::pair<ChangeKind, int64_t>> expected = {
      {ChangeKind::kInsert, a},   {ChangeKind::kInsert, b}, {ChangeKind::kModel, active},
      {ChangeKind::kMetadata, b}, {ChangeKind::kDelete, a}, {ChangeKind::kModel, inactive}};
  ASSERT_EQ(changes->size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ((*changes)[i].kind, expected[i].first) << i;
    EXPECT_EQ((*changes)[i].subject, expected[i].second) << i;
    if (i > 0) {
      EXPECT_GT((*changes)[i].seq, (*changes)[i - 1].seq);
    }
  }
  EXPECT_EQ(*store_->LatestChange(), changes->back().seq);

  // A follower resumes after the last seq it applied, a page at a time.
  auto rest = store_->ChangesSince((*changes)[1].seq, 2);
  ASSERT_THAT(rest, IsOk());
  EXPECT_EQ(*rest, (std::vector<Change>{(*changes)[2], (*changes)[3]}));
  EXPECT_TRUE(store_->ChangesSince(changes->back().seq, 100)->empty());
  EXPECT_THAT(store_->ChangesSince(-1, 10), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(store_->ChangesSince(0, 0), StatusIs(absl::StatusCode::kInvalidArgument));
}

TEST_P(SqliteStoreTest, LoadLabelSequenceGivesOneAnimationsIndexEntry) {
  const int64_t a = Insert(MakeAnimation(1));
  const int64_t b = Insert(MakeAnimation(2));
  const int64_t v = TrainModel({a}, 0, /*activate=*/true);
  auto all = store_->LoadLabelSequences(v);
  ASSERT_THAT(all, IsOk());
  ASSERT_EQ(all->size(), 1u);
  auto one = store_->LoadLabelSequence(v, a);
  ASSERT_THAT(one, IsOk());
  ASSERT_TRUE(one->has_value());
  EXPECT_EQ(**one, all->front());
  EXPECT_FALSE(store_->LoadLabelSequence(v, b)->has_value());    // not labelled under v
  EXPECT_FALSE(store_->LoadLabelSequence(v, 999)->has_value());  // no such animation
  EXPECT_THAT(store_->LoadLabelSequence(v + 1, a), StatusIs(absl::StatusCode::kNotFound));
}

TEST_P(SqliteStoreTest, TheTrainingLockHasOneHolderAtATime) {
  auto first = store_->TryLockTraining();
  ASSERT_THAT(first, IsOk());
  EXPECT_THAT(store_->TryLockTraining(), StatusIs(absl::StatusCode::kAborted));
  first->reset();
  EXPECT_THAT(store_->TryLockTraining(), IsOk());
}

TEST_P(SqliteStoreTest, ConcurrentInsertsOfTheSameFramesStoreOneAnimation) {
  constexpr int kThreads = 4;
  std::vector<absl::StatusOr<InsertedAnimation>> results(kThreads);
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i) {
    threads.emplace_back([&, i] {
      NewAnimation a = MakeAnimation(7);
      a.name = absl::StrCat("upload ", i);
      results[i] = store_->InsertAnimation(a);
    });
  }
  for (auto& t : threads) t.join();
  int created = 0;
  for (const auto& r : results) {
    ASSERT_THAT(r, IsOk());
    EXPECT_EQ(r->id, results[0]->id);
    created += r->already_existed ? 0 : 1;
  }
  EXPECT_EQ(created, 1);
  EXPECT_EQ(*store_->CountAnimations(), 1);
}

TEST_P(SqliteStoreTest, ConcurrentReadersSeeConsistentStateWhileOneThreadWrites) {
  constexpr int kWrites = 12;
  std::atomic<bool> done{false};
  std::atomic<int> errors{0};
  std::vector<std::thread> readers;
  for (int r = 0; r < 3; ++r) {
    readers.emplace_back([&] {
      while (!done.load()) {
        auto page = store_->ListAnimations(ListRequest{});
        if (!page.ok()) {
          ++errors;
          continue;
        }
        for (const AnimationRecord& rec : page->animations) {
          // Every visible animation is complete: its frames and graph are there too.
          auto frames = store_->GetFrames(rec.id);
          auto graph = store_->GetEvolvingGraph(rec.id, Detail::kSummary);
          if (!frames.ok() || frames->size() != 8u || !graph.ok() ||
              graph->key_frames.size() != 3u) {
            ++errors;
          }
        }
      }
    });
  }
  for (int i = 0; i < kWrites; ++i) Insert(MakeAnimation(i));
  done = true;
  for (auto& t : readers) t.join();
  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(*store_->CountAnimations(), kWrites);
}

// ---- file-only behaviour -----------------------------------------------------------------

class SqliteStoreFileTest : public ::testing::Test {
 protected:
  std::filesystem::path DbPath() const { return dir_.path() / "nested" / "dir" / "gallop.db"; }

  // Creates the database at DbPath() with this build's schema and MakeAnimation(1) in it, then
  // closes it; the animation's id (0, with a failure, when that did not work).
  int64_t CreateWithOneAnimation() {
    auto store = SqliteStore::Open(DbPath().string());
    EXPECT_THAT(store, IsOk());
    if (!store.ok()) return 0;
    auto inserted = (*store)->InsertAnimation(MakeAnimation(1));
    EXPECT_THAT(inserted, IsOk());
    return inserted.ok() ? inserted->id : 0;
  }

  gallop::testing::TempDir dir_;
};

TEST_F(SqliteStoreFileTest, ReopeningKeepsEverythingThatWasAcknowledged) {
  const NewAnimation a = MakeAnimation(1);
  int64_t id = 0, version = 0;
  std::map<std::string, int64_t> rows;
  {
    auto store = SqliteStore::Open(DbPath().string());
    ASSERT_THAT(store, IsOk());
    auto inserted = (*store)->InsertAnimation(a);
    ASSERT_THAT(inserted, IsOk());
    id = inserted->id;
    auto model = (*store)->InsertModel(NewModel{std::string("bl\0b", 4), 1, ""},
                                       {Labels(id, {1, 0, 1}, 2.5)}, true);
    ASSERT_THAT(model, IsOk());
    version = model->version;
    rows = *(*store)->CountRows();
  }
  EXPECT_EQ(RawQueryInt(DbPath(), "PRAGMA user_version"), SchemaMigrations().back().version);
  EXPECT_EQ(RawQueryInt(DbPath(), "PRAGMA application_id"), kGallopApplicationId);

  auto store = SqliteStore::Open(DbPath().string());
  ASSERT_THAT(store, IsOk());
  EXPECT_EQ((*store)->schema_version(), SchemaMigrations().back().version);
  EXPECT_EQ(*(*store)->CountRows(), rows);
  auto frames = (*store)->GetFrames(id);
  ASSERT_THAT(frames, IsOk());
  EXPECT_EQ(*frames, a.frames);
  auto analysis = (*store)->GetAnalysis(id);
  ASSERT_THAT(analysis, IsOk());
  ExpectSameAnalysis(*analysis, a.analysis);
  auto graph = (*store)->GetEvolvingGraph(id, Detail::kFull);
  ASSERT_THAT(graph, IsOk());
  ExpectSameGraph(*graph, a.evolving_graph, true);
  auto model = (*store)->GetActiveModel();
  ASSERT_THAT(model, IsOk());
  EXPECT_EQ(model->version, version);
  EXPECT_EQ(model->blob, std::string("bl\0b", 4));
  auto index = (*store)->LoadLabelSequences(version);
  ASSERT_THAT(index, IsOk());
  ASSERT_EQ(index->size(), 1u);
  EXPECT_EQ((*index)[0].labels, (std::vector<int32_t>{1, 0, 1}));
  // The duplicate check works across restarts.
  auto again = (*store)->InsertAnimation(a);
  ASSERT_THAT(again, IsOk());
  EXPECT_TRUE(again->already_existed);
  EXPECT_EQ(again->id, id);
}

TEST_F(SqliteStoreFileTest, PrunedModelsStayPrunedAfterReopening) {
  int64_t id = 0;
  {
    auto store = SqliteStore::Open(DbPath().string());
    ASSERT_THAT(store, IsOk());
    id = (*store)->InsertAnimation(MakeAnimation(1))->id;
    for (int i = 0; i < 5; ++i) {
      NewModel model{"blob " + std::to_string(i), 1, "", 3};
      ASSERT_THAT((*store)->InsertModel(model, {Labels(id, {i, i, i}, 1)}, true), IsOk());
    }
  }
  EXPECT_EQ(RawQueryInt(DbPath(), "SELECT COUNT(*) FROM models"), 3);
  EXPECT_EQ(RawQueryInt(DbPath(), "SELECT COUNT(*) FROM label_sequences WHERE model_version < 3"),
            0);
  auto store = SqliteStore::Open(DbPath().string());
  ASSERT_THAT(store, IsOk());
  EXPECT_EQ((*store)->GetActiveModel()->version, 5);
  EXPECT_EQ((*store)->GetActiveModel()->blob, "blob 4");
  auto labels = (*store)->LoadLabelSequences(5);
  ASSERT_THAT(labels, IsOk());
  ASSERT_EQ(labels->size(), 1u);
  EXPECT_EQ((*labels)[0].labels, (std::vector<int32_t>{4, 4, 4}));
}

TEST_F(SqliteStoreFileTest, FileDatabasesUseTheWriteAheadLog) {
  auto store = SqliteStore::Open(DbPath().string());
  ASSERT_THAT(store, IsOk());
  store->reset();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(DbPath().c_str(), &db), SQLITE_OK);
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(db, "PRAGMA journal_mode", -1, &stmt, nullptr), SQLITE_OK);
  ASSERT_EQ(sqlite3_step(stmt), SQLITE_ROW);
  EXPECT_STREQ(reinterpret_cast<const char*>(sqlite3_column_text(stmt, 0)), "wal");
  sqlite3_finalize(stmt);
  sqlite3_close(db);
}

TEST_F(SqliteStoreFileTest, NewerSchemaVersionFailsWithoutChangingTheFile) {
  { ASSERT_THAT(SqliteStore::Open(DbPath().string()), IsOk()); }
  RawExec(DbPath(), "PRAGMA user_version = 7");
  auto store = SqliteStore::Open(DbPath().string());
  EXPECT_THAT(store,
              StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("schema version 7")));
  EXPECT_EQ(RawQueryInt(DbPath(), "PRAGMA user_version"), 7);
}

TEST_F(SqliteStoreFileTest, ForeignSqliteDatabaseIsRefused) {
  std::filesystem::create_directories(DbPath().parent_path());
  RawExec(DbPath(), "CREATE TABLE accounts (id INTEGER PRIMARY KEY)");
  auto store = SqliteStore::Open(DbPath().string());
  EXPECT_THAT(store, StatusIs(absl::StatusCode::kFailedPrecondition));
  EXPECT_EQ(RawQueryInt(DbPath(), "SELECT COUNT(*) FROM sqlite_schema"), 1);
}

TEST_F(SqliteStoreFileTest, FileThatIsNotADatabaseIsDataLoss) {
  std::filesystem::create_directories(DbPath().parent_path());
  std::ofstream(DbPath()) << std::string(4096, 'z');
  auto store = SqliteStore::Open(DbPath().string());
  EXPECT_THAT(store, StatusIs(absl::StatusCode::kDataLoss));
}

TEST_F(SqliteStoreFileTest, UnwritableDirectoryIsFailedPrecondition) {
  std::filesystem::create_directories(dir_.path());
  std::ofstream(dir_.path() / "plain-file") << "x";
  auto store = SqliteStore::Open((dir_.path() / "plain-file" / "gallop.db").string());
  EXPECT_THAT(store, StatusIs(absl::StatusCode::kFailedPrecondition));
}

TEST_F(SqliteStoreFileTest, PendingMigrationsRunInOrderOnTheNextOpen) {
  const int64_t id = CreateWithOneAnimation();
  ASSERT_GT(id, 0);
  SqliteStoreOptions options;
  options.migrations = SchemaMigrations();
  const int next = options.migrations.back().version + 1;
  options.migrations.push_back({next, "notes table", "CREATE TABLE notes (body TEXT NOT NULL);"});
  options.migrations.push_back({next + 1, "a first note", "INSERT INTO notes VALUES ('x');"});
  auto store = SqliteStore::Open(DbPath().string(), options);
  ASSERT_THAT(store, IsOk());
  EXPECT_EQ((*store)->schema_version(), next + 1);
  EXPECT_THAT((*store)->GetAnimation(id), IsOk());
  store->reset();
  EXPECT_EQ(RawQueryInt(DbPath(), "PRAGMA user_version"), next + 1);
  EXPECT_EQ(RawQueryInt(DbPath(), "SELECT COUNT(*) FROM notes"), 1);
}

TEST_F(SqliteStoreFileTest, FailedMigrationLeavesThePreviousVersionIntact) {
  const int64_t id = CreateWithOneAnimation();
  ASSERT_GT(id, 0);
  SqliteStoreOptions options;
  options.migrations = SchemaMigrations();
  const int current = options.migrations.back().version;
  options.migrations.push_back({current + 1, "notes table", "CREATE TABLE notes (body TEXT);"});
  options.migrations.push_back({current + 2, "broken", "ALTER TABLE no_such_table ADD COLUMN x;"});
  auto failed = SqliteStore::Open(DbPath().string(), options);
  // The failed step's own SQLite error (no such table) is SQLITE_ERROR, hence INTERNAL.
  EXPECT_THAT(failed,
              StatusIs(absl::StatusCode::kInternal,
                       HasSubstr(absl::StrCat("schema migration ", current + 2, " (broken)"))));
  EXPECT_EQ(RawQueryInt(DbPath(), "PRAGMA user_version"), current);
  EXPECT_EQ(RawQueryInt(DbPath(), "SELECT COUNT(*) FROM sqlite_schema WHERE name = 'notes'"), 0)
      << "step 2 was rolled back with step 3";
  auto store = SqliteStore::Open(DbPath().string());
  ASSERT_THAT(store, IsOk());
  EXPECT_THAT((*store)->GetAnimation(id), IsOk());
}

TEST_F(SqliteStoreFileTest, AVersion1DatabaseGainsTheHistogramTableAndKeepsItsAnimations) {
  int64_t id = 0;
  {
    SqliteStoreOptions v1;
    v1.migrations = {SchemaMigrations().front()};
    auto store = SqliteStore::Open(DbPath().string(), v1);
    ASSERT_THAT(store, IsOk());
    // This build's writes append to the change log (version 3): it exists while the animation
    // is written and is dropped again, leaving a true version 1 file.
    RawExec(DbPath(), SchemaMigrations()[2].sql);
    NewAnimation a = MakeAnimation(1);
    a.analysis.histograms.clear();  // version 1 has nowhere to put them
    a.analysis.histogram_bins = 0;
    id = (*store)->InsertAnimation(a)->id;
  }
  RawExec(DbPath(), "DROP TABLE changes");
  ASSERT_EQ(RawQueryInt(DbPath(), "PRAGMA user_version"), 1);
  auto store = SqliteStore::Open(DbPath().string());
  ASSERT_THAT(store, IsOk());
  EXPECT_EQ((*store)->schema_version(), SchemaMigrations().back().version);
  auto old = (*store)->GetAnalysis(id);
  ASSERT_THAT(old, IsOk());
  EXPECT_TRUE(old->histograms.empty());
  const NewAnimation b = MakeAnimation(2);
  auto inserted = (*store)->InsertAnimation(b);
  ASSERT_THAT(inserted, IsOk());
  EXPECT_EQ((*store)->GetAnalysis(inserted->id)->histograms, b.analysis.histograms);
}

}  // namespace
}  // namespace gallop::storage
