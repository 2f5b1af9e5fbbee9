// The gRPC handlers of MotionServiceImpl in process: a real grpc::Server over a real SQLite store
// in a temporary folder, reached through the server's in-process channel, so the sanitizer build
// runs the handlers, the upload stream and the background training without spawning gallopd.
#include "server/motion_service.h"

#include <gmock/gmock.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/io/draco_frames.h"
#include "core/synthetic/tube.h"
#include "gallop/v1/gallop.grpc.pb.h"
#include "server/model_manager.h"
#include "storage/sqlite_store.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using testing::IsOk;
using testing::StatusIs;

std::vector<std::string> Encode(const DeformingMesh& mesh) {
  absl::StatusOr<std::vector<std::string>> encoded = EncodeDracoFrames(mesh);
  EXPECT_THAT(encoded, IsOk());
  return encoded.ok() ? *encoded : std::vector<std::string>{};
}

// Two animations of different motion, encoded once.
const std::vector<std::string>& BendFrames() {
  static const auto* frames = new std::vector<std::string>(Encode(synthetic::Figure520Tube()));
  return *frames;
}
const std::vector<std::string>& TwoBendFrames() {
  static const auto* frames = new std::vector<std::string>(Encode(synthetic::Figure522Tube()));
  return *frames;
}

// A grpc::Status as absl::Status, so the status matchers apply to call results.
absl::Status FromGrpc(const grpc::Status& status) {
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

class MotionServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::unique_ptr<storage::SqliteStore>> store =
        storage::SqliteStore::Open((dir_.path() / "gallop.db").string());
    ASSERT_THAT(store, IsOk());
    store_ = *std::move(store);
    // The first model trains in the background once two animations are stored.
    ModelManagerOptions model_options;
    model_options.min_train_animations = 2;
    model_options.default_params.num_clusters = 2;
    absl::StatusOr<std::unique_ptr<ModelManager>> models =
        ModelManager::Create(store_.get(), model_options);
    ASSERT_THAT(models, IsOk());
    models_ = *std::move(models);
    service_ = std::make_unique<MotionServiceImpl>(store_.get(), models_.get(), ServiceOptions{});
    grpc::ServerBuilder builder;
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    stub_ = v1::Motion::NewStub(server_->InProcessChannel(grpc::ChannelArguments()));
    ASSERT_FALSE(BendFrames().empty());
    ASSERT_FALSE(TwoBendFrames().empty());
  }

  void TearDown() override {
    if (server_ != nullptr) server_->Shutdown();
    if (models_ != nullptr) models_->Stop();
  }

  // A generous deadline: the first query waits for the background training.
  static void SetDeadline(grpc::ClientContext& context) {
    context.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(10));
  }

  // Streams `messages` to Ingest and returns the call's status.
  absl::Status Ingest(const std::vector<v1::IngestRequest>& messages,
                      v1::IngestResponse* response) {
    grpc::ClientContext context;
    SetDeadline(context);
    std::unique_ptr<grpc::ClientWriter<v1::IngestRequest>> writer =
        stub_->Ingest(&context, response);
    for (const v1::IngestRequest& message : messages) {
      if (!writer->Write(message)) break;  // the server has answered early
    }
    writer->WritesDone();
    return FromGrpc(writer->Finish());
  }

  static std::vector<v1::IngestRequest> Upload(const std::string& name,
                                               const std::vector<std::string>& frames) {
    std::vector<v1::IngestRequest> messages(1);
    v1::AnimationHeader* header = messages[0].mutable_header();
    header->set_name(name);
    header->add_tags("tube");
    header->set_frame_rate(24);
    for (const std::string& frame : frames) messages.emplace_back().set_frame(frame);
    return messages;
  }

  // A Query with `header` (a stored target: nothing follows it).
  absl::Status QueryStored(const v1::QueryHeader& header, v1::QueryResponse* response) {
    grpc::ClientContext context;
    SetDeadline(context);
    std::unique_ptr<grpc::ClientWriter<v1::QueryRequest>> writer = stub_->Query(&context, response);
    v1::QueryRequest request;
    *request.mutable_header() = header;
    writer->Write(request);
    writer->WritesDone();
    return FromGrpc(writer->Finish());
  }

  // Ingests the bend (tagged "tube", named "bend") and then the two bends ("two-bends").
  void IngestBothTubes(v1::IngestResponse* bend, v1::IngestResponse* two_bends) {
    ASSERT_THAT(Ingest(Upload("bend", BendFrames()), bend), IsOk());
    ASSERT_THAT(Ingest(Upload("two-bends", TwoBendFrames()), two_bends), IsOk());
  }

  std::vector<int64_t> ListedIds() {
    grpc::ClientContext context;
    SetDeadline(context);
    v1::ListAnimationsRequest request;
    v1::ListAnimationsResponse response;
    EXPECT_THAT(FromGrpc(stub_->ListAnimations(&context, request, &response)), IsOk());
    std::vector<int64_t> ids;
    for (const v1::Animation& a : response.animations()) ids.push_back(a.id());
    EXPECT_EQ(response.total_count(), static_cast<int64_t>(ids.size()));
    return ids;
  }

  absl::Status Delete(int64_t id) {
    grpc::ClientContext context;
    SetDeadline(context);
    v1::DeleteAnimationRequest request;
    request.set_id(id);
    v1::DeleteAnimationResponse response;
    return FromGrpc(stub_->DeleteAnimation(&context, request, &response));
  }

  testing::TempDir dir_;
  std::unique_ptr<storage::SqliteStore> store_;
  std::unique_ptr<ModelManager> models_;
  std::unique_ptr<MotionServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::Motion::Stub> stub_;
};

TEST_F(MotionServiceTest, IngestListQueryDeleteRoundTrip) {
  v1::IngestResponse bend;
  ASSERT_THAT(Ingest(Upload("bend", BendFrames()), &bend), IsOk());
  EXPECT_GT(bend.animation_id(), 0);
  EXPECT_FALSE(bend.already_existed());
  EXPECT_EQ(bend.summary().frames(), static_cast<int>(BendFrames().size()));
  EXPECT_GT(bend.summary().key_frames(), 0);

  v1::IngestResponse two_bends;
  ASSERT_THAT(Ingest(Upload("two-bends", TwoBendFrames()), &two_bends), IsOk());
  EXPECT_NE(two_bends.animation_id(), bend.animation_id());

  // The same frames again are recognised by content and stored once.
  v1::IngestResponse again;
  ASSERT_THAT(Ingest(Upload("bend copy", BendFrames()), &again), IsOk());
  EXPECT_TRUE(again.already_existed());
  EXPECT_EQ(again.animation_id(), bend.animation_id());
  EXPECT_EQ(again.content_hash(), bend.content_hash());

  EXPECT_THAT(ListedIds(), ElementsAre(bend.animation_id(), two_bends.animation_id()));

  {
    v1::QueryHeader header;
    header.set_animation_id(bend.animation_id());
    header.set_top_k(10);
    header.set_exclude_target(true);
    v1::QueryResponse response;
    ASSERT_THAT(QueryStored(header, &response), IsOk());
    EXPECT_GE(response.model_version(), 1);
    EXPECT_EQ(response.aligner(), v1::ALIGNER_SMITH_WATERMAN);
    ASSERT_EQ(response.results_size(), 1);
    EXPECT_EQ(response.results(0).animation_id(), two_bends.animation_id());
    EXPECT_EQ(response.results(0).name(), "two-bends");
    EXPECT_GE(response.results(0).rho(), 0);
    EXPECT_LE(response.results(0).rho(), 1);
  }

  ASSERT_THAT(Delete(two_bends.animation_id()), IsOk());
  EXPECT_THAT(ListedIds(), ElementsAre(bend.animation_id()));
  EXPECT_THAT(Delete(two_bends.animation_id()), StatusIs(absl::StatusCode::kNotFound));
  {
    grpc::ClientContext context;
    SetDeadline(context);
    v1::GetAnimationRequest request;
    request.set_id(two_bends.animation_id());
    v1::Animation response;
    EXPECT_THAT(FromGrpc(stub_->GetAnimation(&context, request, &response)),
                StatusIs(absl::StatusCode::kNotFound));
  }
}

TEST_F(MotionServiceTest, UpdatedNameAndTagsAreWhatListingsAndQueriesSeeAtOnce) {
  v1::IngestResponse bend, two_bends;
  ASSERT_NO_FATAL_FAILURE(IngestBothTubes(&bend, &two_bends));

  v1::UpdateAnimationRequest update;
  update.mutable_animation()->set_id(bend.animation_id());
  update.mutable_animation()->set_name("bend, renamed");
  update.mutable_animation()->add_tags("renamed");
  update.mutable_animation()->add_tags("elbow");
  update.mutable_update_mask()->add_paths("name");
  update.mutable_update_mask()->add_paths("tags");
  v1::Animation updated;
  {
    grpc::ClientContext context;
    SetDeadline(context);
    ASSERT_THAT(FromGrpc(stub_->UpdateAnimation(&context, update, &updated)), IsOk());
  }
  EXPECT_EQ(updated.name(), "bend, renamed");
  EXPECT_THAT(updated.tags(), ElementsAre("elbow", "renamed"));
  EXPECT_EQ(updated.content_hash(), bend.content_hash());
  EXPECT_EQ(updated.summary().deformed_voxels(), bend.summary().deformed_voxels());
  {
    grpc::ClientContext context;
    SetDeadline(context);
    v1::GetAnimationRequest request;
    request.set_id(bend.animation_id());
    v1::Animation got;
    ASSERT_THAT(FromGrpc(stub_->GetAnimation(&context, request, &got)), IsOk());
    EXPECT_EQ(got.SerializeAsString(), updated.SerializeAsString());
  }

  // Queries filter by the new tags and report the new name (the label index follows).
  {
    v1::QueryHeader header;
    header.set_animation_id(two_bends.animation_id());
    header.add_required_tags("renamed");
    v1::QueryResponse response;
    ASSERT_THAT(QueryStored(header, &response), IsOk());
    EXPECT_EQ(response.candidates(), 1);
    ASSERT_EQ(response.results_size(), 1);
    EXPECT_EQ(response.results(0).animation_id(), bend.animation_id());
    EXPECT_EQ(response.results(0).name(), "bend, renamed");
    EXPECT_THAT(response.results(0).tags(), ElementsAre("elbow", "renamed"));
  }

  // Only the masked field changes: clearing the tags keeps the name.
  update.mutable_update_mask()->Clear();
  update.mutable_update_mask()->add_paths("tags");
  update.mutable_animation()->set_name("ignored");
  update.mutable_animation()->clear_tags();
  {
    grpc::ClientContext context;
    SetDeadline(context);
    ASSERT_THAT(FromGrpc(stub_->UpdateAnimation(&context, update, &updated)), IsOk());
  }
  EXPECT_EQ(updated.name(), "bend, renamed");
  EXPECT_TRUE(updated.tags().empty());

  const auto update_status = [&](const v1::UpdateAnimationRequest& request) {
    grpc::ClientContext context;
    SetDeadline(context);
    v1::Animation ignored;
    return FromGrpc(stub_->UpdateAnimation(&context, request, &ignored));
  };
  v1::UpdateAnimationRequest missing = update;
  missing.mutable_animation()->set_id(two_bends.animation_id() + 100);
  EXPECT_THAT(update_status(missing), StatusIs(absl::StatusCode::kNotFound));
  v1::UpdateAnimationRequest unknown_path = update;
  unknown_path.mutable_update_mask()->add_paths("frame_rate");
  EXPECT_THAT(update_status(unknown_path),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("update_mask.paths[1]")));
  v1::UpdateAnimationRequest empty_mask = update;
  empty_mask.clear_update_mask();
  EXPECT_THAT(update_status(empty_mask),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("update_mask")));
}

TEST_F(MotionServiceTest, FullListingsGiveWhatGetAnimationGivesAndBasicOnesLeaveFourCountsZero) {
  v1::IngestResponse bend;
  ASSERT_THAT(Ingest(Upload("bend", BendFrames()), &bend), IsOk());
  ASSERT_GT(bend.summary().deformed_voxels(), 0);
  v1::Animation got;
  {
    grpc::ClientContext context;
    SetDeadline(context);
    v1::GetAnimationRequest request;
    request.set_id(bend.animation_id());
    ASSERT_THAT(FromGrpc(stub_->GetAnimation(&context, request, &got)), IsOk());
  }
  const auto list = [&](v1::AnimationView view) {
    grpc::ClientContext context;
    SetDeadline(context);
    v1::ListAnimationsRequest request;
    request.set_view(view);
    v1::ListAnimationsResponse response;
    EXPECT_THAT(FromGrpc(stub_->ListAnimations(&context, request, &response)), IsOk());
    EXPECT_EQ(response.animations_size(), 1);
    return response.animations_size() == 1 ? response.animations(0) : v1::Animation();
  };
  EXPECT_EQ(list(v1::ANIMATION_VIEW_FULL).SerializeAsString(), got.SerializeAsString());
  v1::Animation expected_basic = got;
  expected_basic.mutable_summary()->clear_deformed_voxels();
  expected_basic.mutable_summary()->clear_dropped_components();
  expected_basic.mutable_summary()->clear_dropped_voxels();
  expected_basic.mutable_summary()->clear_degenerate_triangles();
  EXPECT_EQ(list(v1::ANIMATION_VIEW_BASIC).SerializeAsString(), expected_basic.SerializeAsString());
  EXPECT_EQ(list(v1::ANIMATION_VIEW_UNSPECIFIED).SerializeAsString(),
            expected_basic.SerializeAsString());

  grpc::ClientContext context;
  SetDeadline(context);
  v1::ListAnimationsRequest request;
  request.set_view(static_cast<v1::AnimationView>(9));
  v1::ListAnimationsResponse response;
  EXPECT_THAT(FromGrpc(stub_->ListAnimations(&context, request, &response)),
              StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("view")));
}

TEST_F(MotionServiceTest, PageTokensContinueOnlyTheListingTheyCameFrom) {
  v1::IngestResponse bend, two_bends;
  ASSERT_NO_FATAL_FAILURE(IngestBothTubes(&bend, &two_bends));
  v1::ListAnimationsRequest request;
  request.set_page_size(1);
  request.add_required_tags("tube");
  v1::ListAnimationsResponse first;
  {
    grpc::ClientContext context;
    SetDeadline(context);
    ASSERT_THAT(FromGrpc(stub_->ListAnimations(&context, request, &first)), IsOk());
  }
  ASSERT_FALSE(first.next_page_token().empty());
  request.set_page_token(first.next_page_token());
  v1::ListAnimationsResponse second;
  {
    grpc::ClientContext context;
    SetDeadline(context);
    ASSERT_THAT(FromGrpc(stub_->ListAnimations(&context, request, &second)), IsOk());
  }
  ASSERT_EQ(second.animations_size(), 1);
  EXPECT_EQ(second.animations(0).id(), two_bends.animation_id());
  EXPECT_TRUE(second.next_page_token().empty());

  for (const std::string& tag : {std::string(), std::string("other")}) {
    v1::ListAnimationsRequest other = request;
    other.clear_required_tags();
    if (!tag.empty()) other.add_required_tags(tag);
    grpc::ClientContext context;
    SetDeadline(context);
    v1::ListAnimationsResponse refused;
    EXPECT_THAT(FromGrpc(stub_->ListAnimations(&context, other, &refused)),
                StatusIs(absl::StatusCode::kInvalidArgument, HasSubstr("page_token")))
        << tag;
  }
}

TEST_F(MotionServiceTest, BadUploadsAreInvalidArgumentAndStoreNothing) {
  // A frame before the header.
  std::vector<v1::IngestRequest> headless(1);
  headless[0].set_frame(BendFrames()[0]);
  v1::IngestResponse response;
  EXPECT_THAT(Ingest(headless, &response),
              StatusIs(absl::StatusCode::kInvalidArgument,
                       HasSubstr("the first message must carry the header")));

  // A frame that is not a Draco bitstream.
  std::vector<v1::IngestRequest> garbled = Upload("garbled", BendFrames());
  garbled[2].set_frame("not a draco frame");
  EXPECT_THAT(Ingest(garbled, &response), StatusIs(absl::StatusCode::kInvalidArgument));

  EXPECT_THAT(Delete(0), StatusIs(absl::StatusCode::kInvalidArgument));
  EXPECT_THAT(ListedIds(), ElementsAre());
}

}  // namespace
}  // namespace gallop::server
