// Integration test of gallopd on the PostgreSQL backend: the real binary with --db naming a
// fresh database of a real PostgreSQL server (tests/postgres_server.h), through ingest, query,
// list, delete and a restart that finds everything it had acknowledged.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "tests/postgres_server.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop::testing {
namespace {

class GallopdPostgresTest : public ::testing::Test {
 protected:
  void SetUp() override {
    GALLOP_REQUIRE_POSTGRES_DATABASE(uri);
    uri_ = uri;
  }

  void TearDown() override { StopServer(); }

  void StartServer() {
    GallopdOptions options;
    options.db = uri_;
    std::string error;
    server_ = GallopdProcess::Start(GALLOPD_PATH, options, &error);
    ASSERT_NE(server_, nullptr) << error;
    stub_ = server_->NewStub();
  }

  // Channel first: an idle one would hold up the server's graceful close.
  void StopServer() {
    stub_.reset();
    if (server_ != nullptr) {
      EXPECT_EQ(server_->Stop(), 0) << server_->Log();
    }
    server_.reset();
  }

  std::vector<int64_t> ListedIds() {
    grpc::ClientContext context;
    v1::ListAnimationsResponse listed;
    EXPECT_THAT(stub_->ListAnimations(&context, v1::ListAnimationsRequest(), &listed), IsOk());
    std::vector<int64_t> ids;
    for (const auto& a : listed.animations()) ids.push_back(a.id());
    return ids;
  }

  // The animation ids a query ranked, ascending.
  static std::vector<int64_t> ResultIds(const v1::QueryResponse& response) {
    std::vector<int64_t> ids;
    for (const v1::QueryResult& r : response.results()) ids.push_back(r.animation_id());
    std::sort(ids.begin(), ids.end());
    return ids;
  }

  std::string uri_;
  std::unique_ptr<GallopdProcess> server_;
  std::unique_ptr<v1::Motion::Stub> stub_;
};

TEST_F(GallopdPostgresTest, IngestQueryListDeleteAndRestartKeepTheData) {
  ASSERT_NO_FATAL_FAILURE(StartServer());
  std::vector<int64_t> ids;
  for (size_t i = 0; i < 4; ++i) {
    const SyntheticUpload& u = SmallLibrary()[i];
    v1::IngestResponse response;
    const grpc::Status status = IngestFrames(*stub_, u.name, {u.body}, u.frames, &response);
    ASSERT_THAT(status, IsOk()) << u.name;
    ids.push_back(response.animation_id());
  }
  // The same frames again: the stored id, nothing new.
  {
    const SyntheticUpload& u = SmallLibrary()[0];
    v1::IngestResponse again;
    ASSERT_THAT(IngestFrames(*stub_, "again", {}, u.frames, &again), IsOk());
    EXPECT_EQ(again.animation_id(), ids[0]);
  }
  const grpc::Status trained = TrainModelToEnd(*stub_);
  ASSERT_THAT(trained, IsOk());
  v1::QueryResponse before;
  ASSERT_THAT(QueryById(*stub_, ids[0], 10, &before), IsOk());
  EXPECT_EQ(ResultIds(before), ids);  // every stored animation, the target included
  EXPECT_EQ(ListedIds(), ids);

  {
    grpc::ClientContext context;
    v1::DeleteAnimationRequest del;
    del.set_id(ids[3]);
    v1::DeleteAnimationResponse deleted;
    ASSERT_THAT(stub_->DeleteAnimation(&context, del, &deleted), IsOk());
  }
  ids.pop_back();
  EXPECT_EQ(ListedIds(), ids);

  StopServer();
  ASSERT_NO_FATAL_FAILURE(StartServer());
  EXPECT_EQ(ListedIds(), ids);
  v1::QueryResponse after;
  ASSERT_THAT(QueryById(*stub_, ids[0], 10, &after), IsOk());
  EXPECT_EQ(ResultIds(after), ids);
}

}  // namespace
}  // namespace gallop::testing
