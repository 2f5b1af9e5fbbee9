// Integration test of two gallopd replicas on one real PostgreSQL database
// (tests/postgres_server.h): what one replica commits (ingest, delete, rename and retag, a new
// model) reaches the other's in-memory index through the change log and its notifications;
// identical uploads to both give one animation; a replica killed mid-ingest leaves nothing
// half-written, the other keeps serving, and the restarted one catches up; a replica that found
// the training lock taken trains by itself once the holder lets go without a model. Visibility
// is polled with a generous deadline: the tests assert that it happens, not how fast (that is
// in the benchmark).
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <thread>

#include "storage/postgres_store.h"
#include "tests/postgres_server.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop::testing {
namespace {

// How long a change may take to reach the other replica before the test gives up; far above
// the notification path's delay, and above the follower's safety poll.
constexpr auto kVisibleWithin = std::chrono::seconds(20);

// Polls `condition` every 50 ms until it holds (true) or kVisibleWithin passes (false).
bool Eventually(const std::function<bool()>& condition) {
  const auto deadline = std::chrono::steady_clock::now() + kVisibleWithin;
  while (std::chrono::steady_clock::now() < deadline) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return condition();
}

struct Replica {
  std::unique_ptr<GallopdProcess> process;
  std::unique_ptr<v1::Motion::Stub> stub;
};

class GallopdReplicasTest : public ::testing::Test {
 protected:
  void SetUp() override {
    GALLOP_REQUIRE_POSTGRES_DATABASE(uri);
    uri_ = uri;
  }

  void TearDown() override {
    for (Replica* r : {&a_, &b_}) Stop(*r);
  }

  // No automatic retraining, so the model versions the tests see are the ones they train.
  void Start(Replica& r) {
    GallopdOptions options;
    options.db = uri_;
    options.args = {"--min-train-animations=4", "--retrain-factor=0"};
    std::string error;
    r.process = GallopdProcess::Start(GALLOPD_PATH, options, &error);
    ASSERT_NE(r.process, nullptr) << error;
    r.stub = r.process->NewStub();
  }

  // Channel first: an idle one would hold up the server's graceful close.
  static void Stop(Replica& r) {
    r.stub.reset();
    if (r.process != nullptr) {
      EXPECT_EQ(r.process->Stop(), 0) << r.process->Log();
    }
    r.process.reset();
  }

  static int64_t Ingest(Replica& r, size_t library_index) {
    const SyntheticUpload& u = SmallLibrary()[library_index];
    v1::IngestResponse response;
    const grpc::Status status = IngestFrames(*r.stub, u.name, {u.body}, u.frames, &response);
    EXPECT_THAT(status, IsOk()) << u.name;
    return response.animation_id();
  }

  // The ids a query of `target` on `r` ranks, ascending; empty when the query fails.
  static std::vector<int64_t> RankedIds(Replica& r, int64_t target, int64_t* model_version) {
    v1::QueryResponse response;
    if (!QueryById(*r.stub, target, 50, &response).ok()) return {};
    if (model_version != nullptr) *model_version = response.model_version();
    std::vector<int64_t> ids;
    for (const v1::QueryResult& result : response.results()) ids.push_back(result.animation_id());
    std::sort(ids.begin(), ids.end());
    return ids;
  }

  // Ingests the first four library animations on `r`: the corpus the first model is trained
  // on automatically.
  std::vector<int64_t> IngestCorpus(Replica& r) {
    std::vector<int64_t> ids;
    for (size_t i = 0; i < 4; ++i) ids.push_back(Ingest(r, i));
    return ids;
  }

  static std::unique_ptr<storage::PostgresStore> OpenDirect(const std::string& uri) {
    absl::StatusOr<std::unique_ptr<storage::PostgresStore>> store =
        storage::PostgresStore::Open(uri);
    EXPECT_THAT(store, IsOk());
    return store.ok() ? *std::move(store) : nullptr;
  }

  std::string uri_;
  Replica a_;
  Replica b_;
};

TEST_F(GallopdReplicasTest, AnIngestOnOneReplicaIsRankedByTheOther) {
  ASSERT_NO_FATAL_FAILURE(Start(a_));
  ASSERT_NO_FATAL_FAILURE(Start(b_));
  std::vector<int64_t> ids = IngestCorpus(a_);
  EXPECT_TRUE(Eventually([&] { return RankedIds(b_, ids[0], nullptr) == ids; }))
      << b_.process->Log();

  // Once both serve a model, a new animation is indexed by the replica that did not store it.
  ids.push_back(Ingest(a_, 4));
  EXPECT_TRUE(Eventually([&] { return RankedIds(b_, ids[0], nullptr) == ids; }))
      << b_.process->Log();
  EXPECT_EQ(RankedIds(b_, ids[4], nullptr), ids);
}

TEST_F(GallopdReplicasTest, ADeleteOnOneReplicaIsGoneFromTheOther) {
  ASSERT_NO_FATAL_FAILURE(Start(a_));
  ASSERT_NO_FATAL_FAILURE(Start(b_));
  std::vector<int64_t> ids = IngestCorpus(a_);
  ids.push_back(Ingest(a_, 4));
  ASSERT_TRUE(Eventually([&] { return RankedIds(a_, ids[0], nullptr) == ids; }));
  ASSERT_TRUE(Eventually([&] { return RankedIds(b_, ids[0], nullptr) == ids; }));

  {
    grpc::ClientContext context;
    v1::DeleteAnimationRequest request;
    request.set_id(ids[4]);
    v1::DeleteAnimationResponse response;
    ASSERT_THAT(b_.stub->DeleteAnimation(&context, request, &response), IsOk());
  }
  ids.pop_back();
  EXPECT_TRUE(Eventually([&] { return RankedIds(a_, ids[0], nullptr) == ids; }))
      << a_.process->Log();
}

TEST_F(GallopdReplicasTest, ARenameAndRetagOnOneReplicaIsWhatTheOtherRanks) {
  ASSERT_NO_FATAL_FAILURE(Start(a_));
  ASSERT_NO_FATAL_FAILURE(Start(b_));
  const std::vector<int64_t> ids = IngestCorpus(a_);
  ASSERT_TRUE(Eventually([&] { return RankedIds(b_, ids[0], nullptr) == ids; }));

  {
    grpc::ClientContext context;
    v1::UpdateAnimationRequest request;
    request.mutable_animation()->set_id(ids[1]);
    request.mutable_animation()->set_name("renamed");
    request.mutable_animation()->add_tags("retagged");
    request.mutable_update_mask()->add_paths("name");
    request.mutable_update_mask()->add_paths("tags");
    v1::Animation response;
    const grpc::Status status = a_.stub->UpdateAnimation(&context, request, &response);
    ASSERT_THAT(status, IsOk());
  }
  // B's in-memory index gets the new name and tags from the change log.
  const auto b_shows_the_update = [&] {
    v1::QueryResponse response;
    if (!QueryById(*b_.stub, ids[0], 50, &response).ok()) return false;
    for (const v1::QueryResult& result : response.results()) {
      if (result.animation_id() != ids[1]) continue;
      return result.name() == "renamed" && result.tags_size() == 1 && result.tags(0) == "retagged";
    }
    return false;
  };
  EXPECT_TRUE(Eventually(b_shows_the_update)) << b_.process->Log();
}

TEST_F(GallopdReplicasTest, ATrainingOnOneReplicaSwitchesTheOtherWhileItServes) {
  ASSERT_NO_FATAL_FAILURE(Start(a_));
  ASSERT_NO_FATAL_FAILURE(Start(b_));
  std::vector<int64_t> ids = IngestCorpus(a_);
  int64_t first_version = 0;
  ASSERT_TRUE(Eventually([&] { return RankedIds(b_, ids[0], &first_version) == ids; }));
  ASSERT_GT(first_version, 0);

  std::atomic<bool> training_done{false};
  grpc::Status trained;
  std::thread trainer([&] {
    v1::TrainModelRequest request;
    request.set_num_clusters(3);
    trained = TrainModelToEnd(*a_.stub, request);
    training_done = true;
  });
  // B answers every query meanwhile, from the model it has.
  int answered = 0;
  int failed = 0;
  while (!training_done.load()) {
    (RankedIds(b_, ids[1], nullptr) == ids ? answered : failed)++;
  }
  trainer.join();
  ASSERT_THAT(trained, IsOk());
  EXPECT_GT(answered, 0);
  EXPECT_EQ(failed, 0);

  int64_t a_version = 0;
  ASSERT_EQ(RankedIds(a_, ids[0], &a_version), ids);
  EXPECT_GT(a_version, first_version);
  int64_t b_version = 0;
  EXPECT_TRUE(Eventually([&] {
    return RankedIds(b_, ids[0], &b_version) == ids && b_version == a_version;
  })) << "B serves version "
      << b_version << ", A " << a_version << "\n"
      << b_.process->Log();
}

// The replica holding the training lock may end without committing a model (stopped, or its
// training failed); a replica that found the lock taken must then train by itself rather than
// wait for a model that never comes.
TEST_F(GallopdReplicasTest, AReplicaTrainsItselfWhenTheLockHolderEndsWithoutAModel) {
  absl::StatusOr<std::unique_ptr<storage::PostgresStore>> holder =
      storage::PostgresStore::Open(uri_);
  ASSERT_THAT(holder, IsOk());
  absl::StatusOr<std::unique_ptr<storage::TrainingLock>> lock = (*holder)->TryLockTraining();
  ASSERT_THAT(lock, IsOk());
  ASSERT_NO_FATAL_FAILURE(Start(a_));
  const std::vector<int64_t> ids = IngestCorpus(a_);
  ASSERT_TRUE(Eventually([&] {
    return a_.process->Log().find("in progress on another replica") != std::string::npos;
  })) << a_.process->Log();

  lock->reset();
  EXPECT_TRUE(Eventually([&] { return RankedIds(a_, ids[0], nullptr) == ids; }))
      << a_.process->Log();
}

TEST_F(GallopdReplicasTest, TheSameFramesUploadedToBothAtOnceGiveOneAnimation) {
  ASSERT_NO_FATAL_FAILURE(Start(a_));
  ASSERT_NO_FATAL_FAILURE(Start(b_));
  for (size_t i = 0; i < 3; ++i) {
    const SyntheticUpload& u = SmallLibrary()[i];
    v1::IngestResponse on_a;
    v1::IngestResponse on_b;
    grpc::Status status_a;
    grpc::Status status_b;
    std::thread to_a([&] { status_a = IngestFrames(*a_.stub, "a", {}, u.frames, &on_a); });
    std::thread to_b([&] { status_b = IngestFrames(*b_.stub, "b", {}, u.frames, &on_b); });
    to_a.join();
    to_b.join();
    ASSERT_THAT(status_a, IsOk());
    ASSERT_THAT(status_b, IsOk());
    EXPECT_EQ(on_a.animation_id(), on_b.animation_id()) << u.name;
  }
  std::unique_ptr<storage::PostgresStore> direct = OpenDirect(uri_);
  ASSERT_NE(direct, nullptr);
  EXPECT_EQ(*direct->CountAnimations(), 3);
}

TEST_F(GallopdReplicasTest, AReplicaKilledMidIngestLeavesNothingHalfWrittenAndCatchesUp) {
  ASSERT_NO_FATAL_FAILURE(Start(a_));
  ASSERT_NO_FATAL_FAILURE(Start(b_));
  std::vector<int64_t> ids = IngestCorpus(b_);
  ASSERT_TRUE(Eventually([&] { return RankedIds(a_, ids[0], nullptr) == ids; }));

  // On A: one upload whose stream stays open, one sent whole (being analysed or written when
  // the kill comes).
  const SyntheticUpload& open_upload = SmallLibrary()[5];
  const SyntheticUpload& whole_upload = SmallLibrary()[6];
  grpc::ClientContext open_context;
  v1::IngestResponse open_response;
  auto open_stream = a_.stub->Ingest(&open_context, &open_response);
  {
    v1::IngestRequest header;
    header.mutable_header()->set_name(open_upload.name);
    header.mutable_header()->set_frame_rate(24);
    ASSERT_TRUE(open_stream->Write(header));
    for (size_t p = 0; p < open_upload.frames.size() / 2; ++p) {
      v1::IngestRequest frame;
      frame.set_frame(open_upload.frames[p]);
      ASSERT_TRUE(open_stream->Write(frame));
    }
  }
  grpc::ClientContext whole_context;
  v1::IngestResponse whole_response;
  auto whole_stream = a_.stub->Ingest(&whole_context, &whole_response);
  {
    v1::IngestRequest header;
    header.mutable_header()->set_name(whole_upload.name);
    header.mutable_header()->set_frame_rate(24);
    ASSERT_TRUE(whole_stream->Write(header));
    for (const std::string& f : whole_upload.frames) {
      v1::IngestRequest frame;
      frame.set_frame(f);
      ASSERT_TRUE(whole_stream->Write(frame));
    }
    whole_stream->WritesDone();
  }
  EXPECT_EQ(a_.process->Kill(), 137);
  open_context.TryCancel();
  whole_stream->Finish().IgnoreError();
  open_stream->Finish().IgnoreError();
  a_.stub.reset();
  a_.process.reset();

  // B keeps serving, and every stored animation is whole: all its frames, analysis and graph.
  EXPECT_EQ(RankedIds(b_, ids[0], nullptr).size() >= ids.size(), true) << b_.process->Log();
  std::unique_ptr<storage::PostgresStore> direct = OpenDirect(uri_);
  ASSERT_NE(direct, nullptr);
  absl::StatusOr<storage::AnimationPage> page = direct->ListAnimations({});
  ASSERT_THAT(page, IsOk());
  EXPECT_GE(page->animations.size(), ids.size());
  EXPECT_LE(page->animations.size(), ids.size() + 1);  // the whole upload, if it committed
  int64_t frames = 0;
  for (const storage::AnimationRecord& a : page->animations) {
    EXPECT_THAT(direct->GetFrames(a.id), IsOk());
    EXPECT_THAT(direct->GetAnalysis(a.id), IsOk());
    EXPECT_THAT(direct->GetEvolvingGraph(a.id, storage::Detail::kFull), IsOk());
    frames += a.num_frames;
  }
  absl::StatusOr<std::map<std::string, int64_t>> rows = direct->CountRows();
  ASSERT_THAT(rows, IsOk());
  EXPECT_EQ(rows->at("frames"), frames);
  EXPECT_EQ(rows->at("analyses"), static_cast<int64_t>(page->animations.size()));
  for (const storage::AnimationRecord& a : page->animations) {
    if (std::find(ids.begin(), ids.end(), a.id) == ids.end()) ids.push_back(a.id);
  }
  std::sort(ids.begin(), ids.end());

  // B ingests while A is down; the restarted A serves it, and what B ingests next.
  ids.push_back(Ingest(b_, 7));
  ASSERT_NO_FATAL_FAILURE(Start(a_));
  EXPECT_TRUE(Eventually([&] { return RankedIds(a_, ids[0], nullptr) == ids; }))
      << a_.process->Log();
  ids.push_back(Ingest(b_, 8));
  EXPECT_TRUE(Eventually([&] { return RankedIds(a_, ids[0], nullptr) == ids; }))
      << a_.process->Log();
}

}  // namespace
}  // namespace gallop::testing
