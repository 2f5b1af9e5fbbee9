// gallopd against hostile clients: uploads that used to crash it or exhaust its memory, uploads
// that end without the client's half-close, and every limit that holds across requests. Each
// test runs the real binary and checks both what the client hears and what the database holds.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "core/io/draco_frames.h"
#include "draco/attributes/point_attribute.h"
#include "draco/compression/encode.h"
#include "draco/core/encoder_buffer.h"
#include "draco/mesh/mesh.h"
#include "draco/metadata/geometry_metadata.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop::testing {
namespace {

class HardenedGallopdTest : public ::testing::Test {
 protected:
  void TearDown() override {
    stub_.reset();
    if (server_ != nullptr) {
      EXPECT_EQ(server_->Stop(), 0) << server_->Log();
    }
  }

  void Start(std::vector<std::string> args = {}) {
    GallopdOptions options;
    options.db = (dir_.path() / "gallop.db").string();
    options.args = std::move(args);
    std::string error;
    server_ = GallopdProcess::Start(GALLOPD_PATH, options, &error);
    ASSERT_NE(server_, nullptr) << error;
    stub_ = server_->NewStub();
  }

  int64_t StoredAnimations() { return CountRowsReadOnly(dir_.path() / "gallop.db")["animations"]; }

  // Waits until the server's log holds `text` (a request's log line is written when it ends).
  bool LogEventually(const std::string& text, int seconds = 30) {
    const absl::Time until = absl::Now() + absl::Seconds(seconds);
    while (absl::Now() < until) {
      if (server_->Log().find(text) != std::string::npos) return true;
      absl::SleepFor(absl::Milliseconds(50));
    }
    return false;
  }

  TempDir dir_;
  std::unique_ptr<GallopdProcess> server_;
  std::unique_ptr<v1::Motion::Stub> stub_;
};

v1::IngestRequest Header(const std::string& name) {
  v1::IngestRequest m;
  m.mutable_header()->set_name(name);
  m.mutable_header()->set_frame_rate(24);
  return m;
}

v1::IngestRequest Frame(const std::string& bytes) {
  v1::IngestRequest m;
  m.set_frame(bytes);
  return m;
}

// A 4 x 4 grid (18 triangles) over 6 frames with every coordinate near the largest float: the
// smoothing of such positions overflowed to inf - inf, and the NaN strains became negative
// histogram bins (a crash of the whole server).
std::vector<std::string> ExtremeFrames() {
  constexpr int kSide = 4;
  const TriangleMatrix triangles = GridTriangles(kSide);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> unit(-1, 1);
  std::vector<float> positions;
  for (int k = 0; k < 6 * kSide * kSide * 3; ++k) positions.push_back(3e38f * unit(rng));
  positions[5 * 3] = 3.6e-43f;  // and one denormal
  const DeformingMesh mesh = *DeformingMesh::Create(triangles, kSide * kSide, positions);
  return *EncodeDracoFrames(mesh, {.method = DracoMethod::kSequential});
}

// One Draco frame of a single triangle whose metadata claims `claimed_vertices` vertices, in
// the layout EncodeDracoFrames writes: a few hundred bytes.
std::string FrameClaimingVertices(int32_t claimed_vertices) {
  draco::Mesh mesh;
  mesh.set_num_points(3);
  mesh.SetNumFaces(1);
  mesh.SetFace(draco::FaceIndex(0),
               {draco::PointIndex(0), draco::PointIndex(1), draco::PointIndex(2)});
  auto position = std::make_unique<draco::PointAttribute>();
  position->Init(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32, false, 3);
  auto ids = std::make_unique<draco::PointAttribute>();
  ids->Init(draco::GeometryAttribute::GENERIC, 1, draco::DT_INT32, false, 3);
  for (int v = 0; v < 3; ++v) {
    const float xyz[3] = {static_cast<float>(v == 1), static_cast<float>(v == 2), 0};
    position->SetAttributeValue(draco::AttributeValueIndex(v), xyz);
    const int32_t id = v;
    ids->SetAttributeValue(draco::AttributeValueIndex(v), &id);
  }
  mesh.AddAttribute(std::move(position));
  const int id_attribute = mesh.AddAttribute(std::move(ids));
  auto name = std::make_unique<draco::AttributeMetadata>();
  name->AddEntryString("name", "gallop_vertex_id");
  mesh.AddAttributeMetadata(id_attribute, std::move(name));
  mesh.metadata()->AddEntryInt("gallop_num_vertices", claimed_vertices);
  draco::Encoder encoder;
  encoder.SetEncodingMethod(draco::MESH_SEQUENTIAL_ENCODING);
  draco::EncoderBuffer buffer;
  EXPECT_TRUE(encoder.EncodeMeshToBuffer(mesh, &buffer).ok());
  return std::string(buffer.data(), buffer.size());
}

TEST_F(HardenedGallopdTest, ExtremeCoordinatesNeitherCrashIngestNorQuery) {
  Start();
  const std::vector<std::string> frames = ExtremeFrames();
  v1::IngestResponse ingested;
  const grpc::Status ingest = IngestFrames(*stub_, "extreme", {}, frames, &ingested);
  EXPECT_TRUE(ingest.ok() || ingest.error_code() == grpc::INVALID_ARGUMENT)
      << ingest.error_message();
  v1::QueryResponse queried;
  const grpc::Status query = QueryUpload(*stub_, frames, 5, &queried);
  // One animation at most is stored, so no model can exist: the query is refused for that.
  EXPECT_EQ(query.error_code(), grpc::FAILED_PRECONDITION) << query.error_message();
  EXPECT_EQ(server_->Health(), 1) << server_->Log();
}

TEST_F(HardenedGallopdTest, ACancelledUploadStoresNothing) {
  Start();
  const std::vector<std::string>& frames = SmallLibrary()[0].frames;
  grpc::ClientContext context;
  v1::IngestResponse response;
  auto writer = stub_->Ingest(&context, &response);
  ASSERT_TRUE(writer->Write(Header("cancelled")));
  ASSERT_TRUE(writer->Write(Frame(frames[0])));
  ASSERT_TRUE(writer->Write(Frame(frames[1])));
  context.TryCancel();
  EXPECT_EQ(writer->Finish().error_code(), grpc::CANCELLED);
  ASSERT_TRUE(LogEventually("Ingest CANCELLED")) << server_->Log();
  EXPECT_EQ(StoredAnimations(), 0);
  // The same frames uploaded whole are stored: nothing of the first attempt is in the way.
  v1::IngestResponse whole;
  ASSERT_THAT(IngestFrames(*stub_, "whole", {}, frames, &whole), IsOk());
  EXPECT_FALSE(whole.already_existed());
  EXPECT_EQ(whole.summary().frames(), static_cast<int>(frames.size()));
}

TEST_F(HardenedGallopdTest, AnUploadWhoseDeadlinePassesStoresNothing) {
  Start();
  const std::vector<std::string>& frames = SmallLibrary()[0].frames;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::milliseconds(1500));
  v1::IngestResponse response;
  auto writer = stub_->Ingest(&context, &response);
  ASSERT_TRUE(writer->Write(Header("late")));
  for (int p = 0; p < 3; ++p) ASSERT_TRUE(writer->Write(Frame(frames[p])));
  absl::SleepFor(absl::Seconds(3));
  EXPECT_EQ(writer->Finish().error_code(), grpc::DEADLINE_EXCEEDED);
  // The server hears a passed deadline as a cancellation.
  ASSERT_TRUE(LogEventually("upload ended after 3 frame(s)")) << server_->Log();
  EXPECT_EQ(StoredAnimations(), 0);
}

// Not a test on its own: the client half of AClientKilledMidUploadStoresNothing, run in a child
// process (this binary again) that streams half an upload, says so on stdout and waits to be
// killed. Skipped unless the parent set GALLOP_KILLED_CLIENT_SERVER.
TEST(KilledClient, StreamsHalfAnUploadAndWaitsToBeKilled) {
  const char* address = std::getenv("GALLOP_KILLED_CLIENT_SERVER");
  if (address == nullptr) GTEST_SKIP() << "run by AClientKilledMidUploadStoresNothing";
  const std::vector<std::string>& frames = SmallLibrary()[0].frames;
  auto stub = v1::Motion::NewStub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  v1::IngestResponse response;
  auto writer = stub->Ingest(&context, &response);
  ASSERT_TRUE(writer->Write(Header("killed")));
  for (size_t p = 0; p < frames.size() / 2; ++p) ASSERT_TRUE(writer->Write(Frame(frames[p])));
  std::printf("streaming\n");
  std::fflush(stdout);
  absl::SleepFor(absl::Seconds(60));
}

TEST_F(HardenedGallopdTest, AClientKilledMidUploadStoresNothing) {
  Start();
  int out[2];
  ASSERT_EQ(pipe(out), 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, out[0]);
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const std::string filter = "--gtest_filter=KilledClient.*";
  const std::string env = absl::StrCat("GALLOP_KILLED_CLIENT_SERVER=", server_->address());
  char* argv[] = {const_cast<char*>(self.c_str()), const_cast<char*>(filter.c_str()), nullptr};
  char* envp[] = {const_cast<char*>(env.c_str()), nullptr};
  pid_t child = -1;
  ASSERT_EQ(posix_spawn(&child, self.c_str(), &actions, nullptr, argv, envp), 0);
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  // Kill it by its pid once it has streamed half the upload: it never half-closes.
  std::string said;
  char buffer[256];
  for (ssize_t n; said.find("streaming") == std::string::npos &&
                  (n = read(out[0], buffer, sizeof(buffer))) > 0;) {
    said.append(buffer, static_cast<size_t>(n));
  }
  close(out[0]);
  ASSERT_NE(said.find("streaming"), std::string::npos) << said;
  ASSERT_EQ(kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(LogEventually("Ingest CANCELLED")) << server_->Log();
  EXPECT_EQ(StoredAnimations(), 0);
  EXPECT_EQ(server_->Health(), 1);
}

TEST_F(HardenedGallopdTest, AFrameThatClaimsBillionsOfVerticesIsRefusedByWhatItHolds) {
  Start();
  const std::string frame = FrameClaimingVertices(2'000'000'000);
  ASSERT_LT(frame.size(), 1000u);
  v1::IngestResponse response;
  const grpc::Status status = IngestFrames(*stub_, "liar", {}, {frame, frame}, &response);
  EXPECT_EQ(status.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("frame 0: vertex count 2000000000"), std::string::npos)
      << status.error_message();
  // The refusal cost kilobytes: the server never grew by the 2 GB the count asked for.
  EXPECT_LT(server_->PeakRssKb(), 1'000'000) << "kB";
  EXPECT_EQ(StoredAnimations(), 0);
}

TEST_F(HardenedGallopdTest, AFaultyFrameIsReportedWhenItArrives) {
  Start();
  const std::vector<std::string>& frames = SmallLibrary()[0].frames;
  grpc::ClientContext context;
  v1::IngestResponse response;
  auto writer = stub_->Ingest(&context, &response);
  ASSERT_TRUE(writer->Write(Header("faulty")));
  ASSERT_TRUE(writer->Write(Frame(frames[0])));
  ASSERT_TRUE(writer->Write(Frame("not a Draco frame")));
  // The stream stays open: the server must answer without waiting for the rest.
  EXPECT_TRUE(LogEventually("Ingest INVALID_ARGUMENT")) << server_->Log();
  const grpc::Status status = writer->Finish();
  EXPECT_EQ(status.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_NE(status.error_message().find("frame 1"), std::string::npos) << status.error_message();
}

TEST_F(HardenedGallopdTest, UploadsPastTheConcurrencyLimitAreRefusedAtOnce) {
  Start({"--max-concurrent-uploads=2"});
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<v1::IngestResponse> responses(3);
  std::vector<std::unique_ptr<grpc::ClientWriter<v1::IngestRequest>>> writers;
  for (int i = 0; i < 2; ++i) {
    contexts.push_back(std::make_unique<grpc::ClientContext>());
    writers.push_back(stub_->Ingest(contexts.back().get(), &responses[i]));
    ASSERT_TRUE(writers.back()->Write(Header(absl::StrCat("open ", i))));
  }
  absl::SleepFor(absl::Milliseconds(500));  // both are admitted before the third comes
  v1::IngestResponse third;
  const grpc::Status refused = IngestFrames(*stub_, "third", {}, SmallLibrary()[0].frames, &third);
  EXPECT_EQ(refused.error_code(), grpc::RESOURCE_EXHAUSTED);
  EXPECT_NE(refused.error_message().find("--max-concurrent-uploads"), std::string::npos)
      << refused.error_message();
  for (auto& context : contexts) context->TryCancel();
  for (auto& writer : writers) writer->Finish();
  // With the places free again the same upload goes through.
  ASSERT_TRUE(LogEventually("Ingest CANCELLED"));
  absl::SleepFor(absl::Milliseconds(200));
  EXPECT_THAT(IngestFrames(*stub_, "third", {}, SmallLibrary()[0].frames, &third), IsOk());
}

TEST_F(HardenedGallopdTest, AnIdleUploadIsCancelledAndStoresNothing) {
  Start({"--upload-idle-timeout=1"});
  const std::vector<std::string>& frames = SmallLibrary()[0].frames;
  grpc::ClientContext context;
  v1::IngestResponse response;
  auto writer = stub_->Ingest(&context, &response);
  ASSERT_TRUE(writer->Write(Header("idle")));
  ASSERT_TRUE(writer->Write(Frame(frames[0])));
  ASSERT_TRUE(LogEventually("--upload-idle-timeout", 10)) << server_->Log();
  EXPECT_NE(writer->Finish().error_code(), grpc::OK);
  EXPECT_EQ(StoredAnimations(), 0);
}

TEST_F(HardenedGallopdTest, BufferedBytesAcrossUploadsAreBounded) {
  const std::vector<std::string>& frames = SmallLibrary()[0].frames;
  int64_t one_upload = 0;
  for (const std::string& f : frames) one_upload += static_cast<int64_t>(f.size());
  // Room for one upload's frames and positions, not for two.
  const int64_t positions = int64_t{12} * SmallLibrary()[0].num_vertices * frames.size();
  Start({absl::StrCat("--max-buffered-bytes=", one_upload + positions + 4096)});
  grpc::ClientContext holder_context;
  v1::IngestResponse held;
  auto holder = stub_->Ingest(&holder_context, &held);
  ASSERT_TRUE(holder->Write(Header("holder")));
  for (const std::string& f : frames) ASSERT_TRUE(holder->Write(Frame(f)));
  absl::SleepFor(absl::Milliseconds(500));  // the holder's frames are all in
  v1::IngestResponse second;
  const grpc::Status refused =
      IngestFrames(*stub_, "second", {}, SmallLibrary()[1].frames, &second);
  EXPECT_EQ(refused.error_code(), grpc::RESOURCE_EXHAUSTED);
  EXPECT_NE(refused.error_message().find("--max-buffered-bytes"), std::string::npos)
      << refused.error_message();
  holder->WritesDone();
  EXPECT_THAT(holder->Finish(), IsOk());
  // The holder's bytes are given back once it is done.
  EXPECT_THAT(IngestFrames(*stub_, "second", {}, SmallLibrary()[1].frames, &second), IsOk());
}

TEST_F(HardenedGallopdTest, IdleStreamsCannotMultiplyThreads) {
  Start({"--max-server-threads=8"});
  // Calls that never send a message each hold a handler thread while they wait; past the quota
  // they wait in gRPC's queue for a thread instead of getting one each.
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<v1::QueryResponse> responses(40);
  std::vector<std::unique_ptr<grpc::ClientWriter<v1::QueryRequest>>> writers;
  for (int i = 0; i < 40; ++i) {
    contexts.push_back(std::make_unique<grpc::ClientContext>());
    writers.push_back(stub_->Query(contexts.back().get(), &responses[i]));
  }
  absl::SleepFor(absl::Seconds(1));
  std::ifstream status(absl::StrCat("/proc/", server_->pid(), "/status"));
  int threads = -1;
  for (std::string line; std::getline(status, line);) {
    if (line.rfind("Threads:", 0) == 0) threads = std::stoi(line.substr(8));
  }
  // The quota counts gRPC's handler threads; the process has a fixed few more of its own.
  EXPECT_GT(threads, 0);
  EXPECT_LE(threads, 8 + 16);
  std::printf("40 idle streams under --max-server-threads=8: %d threads\n", threads);
  for (auto& context : contexts) context->TryCancel();
  for (auto& writer : writers) writer->Finish();
  // The calls that waited for a thread end with the others; the server serves on.
  EXPECT_EQ(server_->Health(), 1);
  v1::IngestResponse response;
  EXPECT_THAT(IngestFrames(*stub_, "after", {}, SmallLibrary()[0].frames, &response), IsOk());
}

TEST_F(HardenedGallopdTest, AClientThatPingsTooOftenIsDisconnected) {
  Start({"--keepalive-time=1"});
  // Pings every 100 ms with no data between them: past the server's 10 s minimum interval the
  // server answers with GOAWAY, and the upload that was open on the connection stores nothing.
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, 100);
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  args.SetInt(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  args.SetInt(GRPC_ARG_HTTP2_MIN_SENT_PING_INTERVAL_WITHOUT_DATA_MS, 100);
  auto stub = v1::Motion::NewStub(
      grpc::CreateCustomChannel(server_->address(), grpc::InsecureChannelCredentials(), args));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(20));
  v1::IngestResponse response;
  auto writer = stub->Ingest(&context, &response);
  ASSERT_TRUE(writer->Write(Header("pinger")));
  ASSERT_TRUE(writer->Write(Frame(SmallLibrary()[0].frames[0])));
  const grpc::Status status = writer->Finish();
  EXPECT_EQ(status.error_code(), grpc::UNAVAILABLE) << status.error_message();
  ASSERT_TRUE(LogEventually("Ingest CANCELLED")) << server_->Log();
  EXPECT_EQ(StoredAnimations(), 0);
  EXPECT_EQ(server_->Health(), 1);
}

TEST_F(HardenedGallopdTest, NamesAndTagsMustBeDisplayableText) {
  Start();
  const std::vector<std::string>& frames = SmallLibrary()[0].frames;
  const std::vector<std::pair<std::string, std::string>> bad_names = {
      {std::string("nul\0inside", 10), "control character U+0000"},
      {"bell\a", "control character U+0007"},
      {"right-to-left \xE2\x80\xAE override", "bidirectional formatting character U+202E"},
      {"   \t", "control character"},
      {"   ", "only white space"},
      {"\xE3\x80\x80", "only white space"},  // an ideographic space
  };
  for (const auto& [name, problem] : bad_names) {
    v1::IngestResponse response;
    const grpc::Status status = IngestFrames(*stub_, name, {}, frames, &response);
    EXPECT_EQ(status.error_code(), grpc::INVALID_ARGUMENT) << problem;
    EXPECT_NE(status.error_message().find("header.name"), std::string::npos)
        << status.error_message();
    EXPECT_NE(status.error_message().find(problem), std::string::npos) << status.error_message();
  }
  v1::IngestResponse response;
  const grpc::Status tag = IngestFrames(*stub_, "tagged", {"ok", "esc\x1b[2J"}, frames, &response);
  EXPECT_EQ(tag.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_NE(tag.error_message().find("header.tags[1]"), std::string::npos) << tag.error_message();
  EXPECT_EQ(StoredAnimations(), 0);
  // Ordinary non-ASCII names are fine.
  EXPECT_THAT(IngestFrames(*stub_, "galop \xC3\xA0 cheval", {"\xE9\xA6\xAC"}, frames, &response),
              IsOk());
}

TEST_F(HardenedGallopdTest, QueryAndListTakeTheSameRequiredTagLimit) {
  Start();
  std::vector<std::string> tags;
  for (int i = 0; i < 65; ++i) tags.push_back(absl::StrCat("tag", i));
  std::vector<v1::QueryRequest> query(1);
  query[0].mutable_header()->set_animation_id(1);
  for (const std::string& t : tags) query[0].mutable_header()->add_required_tags(t);
  v1::QueryResponse queried;
  const grpc::Status q = QueryMessages(*stub_, query, &queried);
  EXPECT_EQ(q.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_NE(q.error_message().find("header.required_tags holds 65 distinct tags, expected at most "
                                   "64"),
            std::string::npos)
      << q.error_message();
  grpc::ClientContext context;
  v1::ListAnimationsRequest list;
  for (const std::string& t : tags) list.add_required_tags(t);
  v1::ListAnimationsResponse listed;
  const grpc::Status l = stub_->ListAnimations(&context, list, &listed);
  EXPECT_EQ(l.error_code(), grpc::INVALID_ARGUMENT);
  EXPECT_NE(l.error_message().find("required_tags holds 65 distinct tags"), std::string::npos)
      << l.error_message();
}

}  // namespace
}  // namespace gallop::testing
