// Integration tests of gallopd against its database files: the real binary under a file size
// limit (a disk that cannot take more), and the pruning of old model versions (--keep-models).
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop::testing {
namespace {

class GallopdStorageTest : public ::testing::Test {
 protected:
  // Channel first: an idle one would hold up the server's graceful close.
  void TearDown() override {
    stub_.reset();
    if (server_ != nullptr) {
      EXPECT_EQ(server_->Stop(), 0) << server_->Log();
    }
  }

  void StartServer(GallopdOptions options) {
    options.db = db_path().string();
    std::string error;
    server_ = GallopdProcess::Start(GALLOPD_PATH, options, &error);
    ASSERT_NE(server_, nullptr) << error;
    stub_ = server_->NewStub();
  }

  // Ingests SmallLibrary()[first, first + count) in order; returns how many were acknowledged.
  int Ingest(size_t first, size_t count) {
    int stored = 0;
    for (size_t i = first; i < first + count; ++i) {
      const SyntheticUpload& u = SmallLibrary()[i];
      v1::IngestResponse response;
      const grpc::Status status = IngestFrames(*stub_, u.name, {u.body}, u.frames, &response);
      EXPECT_THAT(status, IsOk()) << u.name;
      if (status.ok()) ++stored;
    }
    return stored;
  }

  std::filesystem::path db_path() const { return dir_.path() / "gallop.db"; }

  TempDir dir_;
  std::unique_ptr<GallopdProcess> server_;
  std::unique_ptr<v1::Motion::Stub> stub_;
};

TEST_F(GallopdStorageTest, IngestPastTheFileSizeLimitFailsAsAFullDiskAndTheServerLivesOn) {
  GallopdOptions options;
  // Room for the schema and a few animations of the small library, not for all of them.
  options.file_size_limit_bytes = 1 << 20;
  // No training: the ingests alone fill the log.
  options.args = {"--min-train-animations=1000"};
  StartServer(options);
  grpc::Status failed;
  int stored = 0;
  for (const SyntheticUpload& u : SmallLibrary()) {
    v1::IngestResponse response;
    failed = IngestFrames(*stub_, u.name, {u.body}, u.frames, &response);
    if (!failed.ok()) break;
    ++stored;
  }
  ASSERT_FALSE(failed.ok()) << "the small library fit in " << options.file_size_limit_bytes
                            << " bytes; lower the limit";
  EXPECT_GT(stored, 0);
  EXPECT_EQ(failed.error_code(), grpc::RESOURCE_EXHAUSTED) << failed.error_message();
  EXPECT_NE(failed.error_message().find(
                absl::StrCat("database or disk is full: free space on the volume holding '",
                             db_path().string(), "' or raise the file size limit (ulimit -f)")),
            std::string::npos)
      << failed.error_message();
  EXPECT_EQ(failed.error_message().find("--max"), std::string::npos) << failed.error_message();
  EXPECT_EQ(server_->Health(), 1) << server_->Log();
  // Reads go on; the failed ingest left nothing behind.
  grpc::ClientContext context;
  v1::ListAnimationsResponse list;
  ASSERT_THAT(stub_->ListAnimations(&context, v1::ListAnimationsRequest(), &list), IsOk());
  EXPECT_EQ(list.animations_size(), stored);
}

// The server's message says what to free; the client adds no hint about upload limits, which a
// full disk has nothing to do with (the messages of the upload limits name their own flag).
TEST_F(GallopdStorageTest, TheClientShowsAFullDiskAsOneWithoutBlamingTheUploadLimits) {
  GallopdOptions options;
  options.file_size_limit_bytes = 512 << 10;
  options.args = {"--min-train-animations=1000"};
  StartServer(options);
  std::vector<std::string> args = {"ingest"};
  for (size_t i = 0; i < 4; ++i) {
    const SyntheticUpload& u = SmallLibrary()[i];
    const std::filesystem::path folder = dir_.path() / u.name;
    std::filesystem::create_directories(folder);
    for (size_t p = 0; p < u.frames.size(); ++p) {
      std::ofstream(folder / absl::StrFormat("frame_%03d.drc", p), std::ios::binary) << u.frames[p];
    }
    args.push_back(folder.string());
  }
  args.insert(args.end(), {"--server", server_->address()});
  const CommandResult r = RunCommand(GALLOP_CLI_BINARY, args, dir_.path(), "env -u GALLOP_SERVER");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("database or disk is full: free space on the volume holding"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("RESOURCE_EXHAUSTED"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("--max"), std::string::npos) << r.err;
}

TEST_F(GallopdStorageTest, ShutdownWarnsWhenTheDiskHasNoRoomForTheCheckpointAndLosesNothing) {
  GallopdOptions options;
  options.args = {"--min-train-animations=1000"};
  StartServer(options);
  ASSERT_EQ(Ingest(0, 4), 4);
  stub_.reset();
  ASSERT_EQ(server_->Stop(), 0) << server_->Log();
  // The log of one more ingest fits under the limit; the database file cannot take it in.
  options.file_size_limit_bytes =
      static_cast<int64_t>(std::filesystem::file_size(db_path())) + (16 << 10);
  StartServer(options);
  ASSERT_EQ(Ingest(4, 1), 1);
  stub_.reset();
  EXPECT_EQ(server_->Stop(), 0);
  const std::string log = server_->Log();
  EXPECT_NE(
      log.find(absl::StrCat("database '", db_path().string(), "': the checkpoint at close failed")),
      std::string::npos)
      << log;
  EXPECT_NE(log.find("-wal' keeps every committed transaction and the next open applies it"),
            std::string::npos)
      << log;
  options.file_size_limit_bytes = 0;
  StartServer(options);
  grpc::ClientContext context;
  v1::ListAnimationsResponse list;
  ASSERT_THAT(stub_->ListAnimations(&context, v1::ListAnimationsRequest(), &list), IsOk());
  EXPECT_EQ(list.animations_size(), 5);
}

TEST_F(GallopdStorageTest, KeepModelsKeepsTheNewestVersionsWithTheirLabels) {
  GallopdOptions options;
  options.args = {"--keep-models=2", "--min-train-animations=4"};
  StartServer(options);
  constexpr int kAnimations = 4;
  ASSERT_EQ(Ingest(0, kAnimations), kAnimations);
  for (int i = 0; i < 3; ++i) ASSERT_THAT(TrainModelToEnd(*stub_), IsOk());
  grpc::ClientContext context;
  v1::Model active;
  ASSERT_THAT(stub_->GetModel(&context, v1::GetModelRequest(), &active), IsOk());
  EXPECT_GE(active.version(), 3);
  const std::map<std::string, int64_t> rows = CountRowsReadOnly(db_path());
  EXPECT_EQ(rows.at("models"), 2);
  EXPECT_EQ(rows.at("label_sequences"), 2 * kAnimations);
}

TEST_F(GallopdStorageTest, KeepModelsBelowOneIsRefusedNamingTheFlag) {
  GallopdOptions options;
  options.db = db_path().string();
  options.args = {"--keep-models=0"};
  std::string error;
  EXPECT_EQ(GallopdProcess::Start(GALLOPD_PATH, options, &error), nullptr);
  EXPECT_NE(error.find("--keep-models is 0, expected >= 1"), std::string::npos) << error;
  // The same through the environment (the server inherits the test's).
  options.args.clear();
  setenv("GALLOP_KEEP_MODELS", "-2", 1);
  error.clear();
  EXPECT_EQ(GallopdProcess::Start(GALLOPD_PATH, options, &error), nullptr);
  unsetenv("GALLOP_KEEP_MODELS");
  EXPECT_NE(error.find("--keep-models is -2, expected >= 1"), std::string::npos) << error;
}

}  // namespace
}  // namespace gallop::testing
