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
    grpc::ClientContext context;
    SetDeadline(context);
    v1::QueryResponse response;
    std::unique_ptr<grpc::ClientWriter<v1::QueryRequest>> writer =
        stub_->Query(&context, &response);
    v1::QueryRequest request;
    request.mutable_header()->set_animation_id(bend.animation_id());
    request.mutable_header()->set_top_k(10);
    request.mutable_header()->set_exclude_target(true);
    ASSERT_TRUE(writer->Write(request));
    writer->WritesDone();
    ASSERT_THAT(FromGrpc(writer->Finish()), IsOk());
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
