#include "server/model_manager.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "core/analysis_pipeline.h"
#include "core/synthetic/library.h"
#include "storage/sqlite_store.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

// Analysed synthetic animations ready to commit (frames are stand-in bytes: the manager never
// decodes them), built once: two bodies x three motions, 8 frames.
const std::vector<storage::NewAnimation>& Animations() {
  static const auto* animations = [] {
    synthetic::LibraryOptions options;
    options.frames = 8;
    options.bodies = {"pony", "greyhound"};
    options.motions = {synthetic::Motion::kWalk, synthetic::Motion::kJump,
                       synthetic::Motion::kHeadNod};
    auto* out = new std::vector<storage::NewAnimation>();
    for (const synthetic::SyntheticAnimation& a : synthetic::GenerateSyntheticLibrary(options)) {
      Analysis analysis = AnalyzeMesh(a.mesh);
      storage::NewAnimation n;
      n.name = a.name;
      n.tags = {a.body};
      n.frame_rate = 24;
      n.num_vertices = a.mesh.num_vertices();
      n.num_triangles = a.mesh.num_triangles();
      for (int p = 0; p < a.mesh.num_frames(); ++p) {
        n.frames.push_back(a.name + "#" + std::to_string(p));
      }
      n.analysis.temporal = analysis.temporal;
      n.analysis.temporal.ds.resize(0, 0);
      n.analysis.spatiotemporal = analysis.spatiotemporal;
      n.evolving_graph = analysis.graph;
      out->push_back(std::move(n));
    }
    return out;
  }();
  return *animations;
}

TrainParams ThreeClusters() {
  TrainParams params;
  params.num_clusters = 3;
  return params;
}

// Options under which a manager trains only when Train() is called: no first automatic
// training and no retraining as the corpus grows.
ModelManagerOptions TrainOnlyWhenTold() {
  ModelManagerOptions options;
  options.auto_train = false;
  options.retrain_factor = 0;
  return options;
}

class ModelManagerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto store = storage::SqliteStore::Open(":memory:");
    ASSERT_THAT(store, IsOk());
    store_ = *std::move(store);
  }

  std::unique_ptr<ModelManager> Manager(ModelManagerOptions options) {
    options.default_params.num_clusters = 4;
    auto manager = ModelManager::Create(store_.get(), options);
    EXPECT_THAT(manager, IsOk());
    return manager.ok() ? *std::move(manager) : nullptr;
  }

  int64_t Commit(ModelManager& m, size_t i) {
    absl::StatusOr<CommitResult> r = m.CommitAnimation(Animations()[i]);
    EXPECT_THAT(r, IsOk());
    return r.ok() ? r->inserted.id : 0;
  }

  static absl::Time Soon() { return absl::Now() + absl::Seconds(120); }

  std::unique_ptr<storage::SqliteStore> store_;
};

TEST_F(ModelManagerTest, FirstModelTrainsOnItsOwnOnceTheCorpusAllows) {
  ModelManagerOptions options;
  options.min_train_animations = 3;
  auto m = Manager(options);
  Commit(*m, 0);
  Commit(*m, 1);
  absl::StatusOr<std::shared_ptr<const ServingState>> none = m->AwaitModel(Soon(), nullptr);
  EXPECT_THAT(none, StatusIs(absl::StatusCode::kFailedPrecondition));
  EXPECT_EQ(none.status().message(),
            "need at least 3 stored animations to train the cluster model, have 2");
  Commit(*m, 2);
  absl::StatusOr<std::shared_ptr<const ServingState>> state = m->AwaitModel(Soon(), nullptr);
  ASSERT_THAT(state, IsOk());
  EXPECT_EQ((*state)->version, 1);
  EXPECT_EQ((*state)->index->size(), 3u);
  EXPECT_EQ((*state)->info.trained_on_animations, 3);
  // Every stored animation carries labels of the active version, in the store and the index.
  EXPECT_TRUE(store_->ListUnlabelled(1)->empty());
}

TEST_F(ModelManagerTest, RetrainsInTheBackgroundOnceTheCorpusDoubled) {
  ModelManagerOptions options;
  options.min_train_animations = 2;
  options.retrain_factor = 2;
  auto m = Manager(options);
  Commit(*m, 0);
  Commit(*m, 1);
  ASSERT_TRUE(m->WaitUntilIdle(Soon()));
  EXPECT_EQ(m->state()->version, 1);
  EXPECT_EQ(m->state()->info.trained_on_animations, 2);
  const int64_t third = Commit(*m, 2);
  ASSERT_TRUE(m->WaitUntilIdle(Soon()));
  EXPECT_EQ(m->state()->version, 1);  // 3 < 2 x 2
  // Labelled with version 1 on ingest, and in the index at once.
  EXPECT_TRUE(m->state()->index->Find(third).has_value());
  Commit(*m, 3);
  ASSERT_TRUE(m->WaitUntilIdle(Soon()));
  EXPECT_EQ(m->state()->version, 2);
  EXPECT_EQ(m->state()->info.trained_on_animations, 4);
  EXPECT_EQ(m->state()->index->size(), 4u);
}

TEST_F(ModelManagerTest, TrainReportsEveryStageRelabelsAndSwitches) {
  ModelManagerOptions options = TrainOnlyWhenTold();
  auto m = Manager(options);
  for (size_t i = 0; i < Animations().size(); ++i) Commit(*m, i);
  EXPECT_EQ(m->state()->version, 0);
  std::vector<TrainProgress> progress;
  absl::StatusOr<ModelInfo> info = m->Train(
      ThreeClusters(), [&](const TrainProgress& p) { progress.push_back(p); }, nullptr);
  ASSERT_THAT(info, IsOk());
  EXPECT_EQ(info->version, 1);
  EXPECT_LE(info->num_clusters, 3);
  EXPECT_EQ(info->cluster_graphs.size(), static_cast<size_t>(info->num_clusters));
  std::set<TrainStage> stages;
  for (size_t i = 0; i < progress.size(); ++i) {
    stages.insert(progress[i].stage);
    if (i > 0) {
      EXPECT_GE(progress[i].fraction, progress[i - 1].fraction);
    }
  }
  EXPECT_EQ(stages.size(), 8u);
  EXPECT_EQ(progress.back().stage, TrainStage::kDone);
  // The in-memory index is the stored label set of the new version.
  const std::shared_ptr<const ServingState> state = m->state();
  absl::StatusOr<std::vector<storage::IndexedAnimation>> stored = store_->LoadLabelSequences(1);
  ASSERT_THAT(stored, IsOk());
  ASSERT_EQ(state->index->size(), stored->size());
  for (const storage::IndexedAnimation& a : *stored) {
    const std::optional<size_t> row = state->index->Find(a.animation_id);
    ASSERT_TRUE(row.has_value());
    EXPECT_EQ(state->index->LabelsAsInts(*row), std::vector<int>(a.labels.begin(), a.labels.end()));
    EXPECT_EQ(state->index->self_score(*row), a.self_score);
  }
  EXPECT_THAT(store_->GetActiveModel(), IsOk());
}

TEST_F(ModelManagerTest, AnimationsIngestedDuringTrainingAreLabelledBeforeTheSwitch) {
  ModelManagerOptions options = TrainOnlyWhenTold();
  auto m = Manager(options);
  for (size_t i = 0; i < 4; ++i) Commit(*m, i);
  int64_t late = 0;
  absl::Status second_training;
  absl::StatusOr<ModelInfo> info = m->Train(
      ThreeClusters(),
      [&](const TrainProgress& p) {
        if (p.stage == TrainStage::kEmbedding && late == 0) {
          late = Commit(*m, 4);  // arrives after the corpus was read
          second_training = m->Train(TrainParams{}, nullptr, nullptr).status();
        }
      },
      nullptr);
  ASSERT_THAT(info, IsOk());
  EXPECT_EQ(info->trained_on_animations, 4);
  EXPECT_THAT(second_training, StatusIs(absl::StatusCode::kAborted));
  ASSERT_NE(late, 0);
  EXPECT_TRUE(m->state()->index->Find(late).has_value());
  EXPECT_EQ(m->state()->index->size(), 5u);
  EXPECT_TRUE(store_->ListUnlabelled(info->version)->empty());
}

TEST_F(ModelManagerTest, CancelledTrainingKeepsTheActiveModel) {
  ModelManagerOptions options = TrainOnlyWhenTold();
  auto m = Manager(options);
  for (size_t i = 0; i < 4; ++i) Commit(*m, i);
  ASSERT_THAT(m->Train(ThreeClusters(), nullptr, nullptr), IsOk());
  bool cancel = false;
  absl::StatusOr<ModelInfo> cancelled = m->Train(
      ThreeClusters(), [&](const TrainProgress& p) { cancel = p.stage == TrainStage::kLabelling; },
      [&] { return cancel; });
  EXPECT_THAT(cancelled, StatusIs(absl::StatusCode::kCancelled));
  EXPECT_EQ(m->state()->version, 1);
  EXPECT_EQ(store_->GetActiveModel()->version, 1);
}

TEST_F(ModelManagerTest, ReopeningLoadsTheModelAndLabelsWhatWasLeftUnlabelled) {
  ModelManagerOptions options = TrainOnlyWhenTold();
  {
    auto m = Manager(options);
    for (size_t i = 0; i < 3; ++i) Commit(*m, i);
    ASSERT_THAT(m->Train(ThreeClusters(), nullptr, nullptr), IsOk());
  }
  // Written behind the manager's back, without labels (as a crash between insert and
  // relabelling would leave it).
  absl::StatusOr<storage::InsertedAnimation> raw = store_->InsertAnimation(Animations()[3]);
  ASSERT_THAT(raw, IsOk());
  auto m = Manager(options);
  EXPECT_EQ(m->state()->version, 1);
  EXPECT_EQ(m->corpus_size(), 4);
  EXPECT_TRUE(m->state()->index->Find(raw->id).has_value());
  EXPECT_TRUE(store_->ListUnlabelled(1)->empty());
}

TEST_F(ModelManagerTest, RetrainAtStartReplacesAModelTrainedOnRedoneAnalyses) {
  ModelManagerOptions options;
  options.retrain_factor = 0;  // only the stale model calls for a training
  {
    auto m = Manager(options);
    for (size_t i = 0; i < 3; ++i) Commit(*m, i);
    ASSERT_TRUE(m->WaitUntilIdle(Soon()));
    ASSERT_EQ(m->state()->version, 1);
  }
  {
    auto m = Manager(options);  // a plain restart trains nothing
    ASSERT_TRUE(m->WaitUntilIdle(Soon()));
    EXPECT_EQ(m->state()->version, 1);
  }
  options.retrain_at_start = true;
  auto m = Manager(options);
  EXPECT_GE(m->state()->version, 1) << "the old model answers until the switch";
  ASSERT_TRUE(m->WaitUntilIdle(Soon()));
  EXPECT_EQ(m->state()->version, 2);
  EXPECT_EQ(m->state()->index->size(), 3u);
  EXPECT_TRUE(store_->ListUnlabelled(2)->empty());
  // Once retrained it is not stale any more: nothing else is trained.
  Commit(*m, 3);
  ASSERT_TRUE(m->WaitUntilIdle(Soon()));
  EXPECT_EQ(m->state()->version, 2);
}

TEST_F(ModelManagerTest, DeleteRemovesTheAnimationFromTheIndex) {
  ModelManagerOptions options;
  auto m = Manager(options);
  const int64_t a = Commit(*m, 0);
  Commit(*m, 1);
  ASSERT_THAT(m->AwaitModel(Soon(), nullptr), IsOk());
  ASSERT_THAT(m->DeleteAnimation(a), IsOk());
  EXPECT_FALSE(m->state()->index->Find(a).has_value());
  EXPECT_EQ(m->corpus_size(), 1);
  EXPECT_THAT(m->DeleteAnimation(a), StatusIs(absl::StatusCode::kNotFound));
}

TEST_F(ModelManagerTest, TrainingKeepsTheLastKeepModelsVersionsAndOnlyTheirLabels) {
  testing::TempDir dir;
  const std::string path = (dir.path() / "gallop.db").string();
  ModelManagerOptions options = TrainOnlyWhenTold();
  options.keep_models = 3;
  constexpr int kAnimations = 4;
  {
    auto store = storage::SqliteStore::Open(path);
    ASSERT_THAT(store, IsOk());
    auto m = ModelManager::Create(store->get(), options);
    ASSERT_THAT(m, IsOk());
    for (size_t i = 0; i < kAnimations; ++i)
      ASSERT_THAT((*m)->CommitAnimation(Animations()[i]), IsOk());
    for (int i = 0; i < 5; ++i) ASSERT_THAT((*m)->Train(ThreeClusters(), nullptr, nullptr), IsOk());
    EXPECT_EQ((*m)->state()->version, 5);
    const std::map<std::string, int64_t> rows = *(*store)->CountRows();
    EXPECT_EQ(rows.at("models"), 3);
    EXPECT_EQ(rows.at("label_sequences"), 3 * kAnimations);
    for (int64_t v : {1, 2}) {
      EXPECT_THAT((*store)->GetModel(v), StatusIs(absl::StatusCode::kNotFound)) << v;
    }
    for (int64_t v : {3, 4, 5}) {
      EXPECT_EQ((*store)->LoadLabelSequences(v)->size(), size_t{kAnimations}) << v;
    }
    EXPECT_EQ((*store)->GetActiveModel()->version, 5);
  }
  auto store = storage::SqliteStore::Open(path);
  ASSERT_THAT(store, IsOk());
  auto m = ModelManager::Create(store->get(), options);
  ASSERT_THAT(m, IsOk());
  EXPECT_EQ((*m)->state()->version, 5);
  EXPECT_EQ((*m)->state()->index->size(), size_t{kAnimations});
}

TEST_F(ModelManagerTest, OptionsOutOfRangeAreRejected) {
  ModelManagerOptions options;
  options.min_train_animations = 1;
  EXPECT_THAT(ModelManager::Create(store_.get(), options).status().message(),
              HasSubstr("min_train_animations"));
  options.min_train_animations = 2;
  options.retrain_factor = 0.5;
  EXPECT_THAT(ModelManager::Create(store_.get(), options).status().message(),
              HasSubstr("retrain_factor"));
  options.retrain_factor = 2;
  options.keep_models = 0;
  EXPECT_THAT(ModelManager::Create(store_.get(), options).status().message(),
              HasSubstr("keep_models is 0, expected >= 1"));
}

}  // namespace
}  // namespace gallop::server
