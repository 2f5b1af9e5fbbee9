// Integration tests of gallopd: the real binary on a free loopback port with a temporary
// database, driven through the generated stub. Every test stops its server with SIGTERM and
// expects exit code 0 (a clean shutdown that closed the database).
#include <gmock/gmock.h>
#include <google/protobuf/util/message_differencer.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "absl/time/time.h"
#include "core/io/draco_frames.h"
#include "core/io/read_any.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop::testing {
namespace {

using google::protobuf::util::MessageDifferencer;

class GallopdTest : public ::testing::Test {
 protected:
  void TearDown() override {
    // An idle client channel keeps its connection open, and the server's graceful close then
    // waits for it; close ours first, as a finished client would.
    stub_.reset();
    if (server_ != nullptr) {
      EXPECT_EQ(server_->Stop(), 0) << server_->Log();
      if (getenv("GALLOPD_TEST_LOG")) std::cerr << server_->Log();
    }
  }

  // Starts gallopd on db_path() with `args`; fails the test when it does not come up.
  void StartServer(std::vector<std::string> args = {}) {
    GallopdOptions options;
    options.db = db_path().string();
    options.args = std::move(args);
    std::string error;
    server_ = GallopdProcess::Start(GALLOPD_PATH, options, &error);
    ASSERT_NE(server_, nullptr) << error;
    stub_ = server_->NewStub();
  }

  void RestartServer(std::vector<std::string> args = {}) {
    stub_.reset();
    ASSERT_EQ(server_->Stop(), 0) << server_->Log();
    server_.reset();
    StartServer(std::move(args));
  }

  std::filesystem::path db_path() const { return dir_.path() / "gallop.db"; }
  std::map<std::string, int64_t> Rows() const { return CountRowsReadOnly(db_path()); }

  // Ingests the small library in order; returns the ids (index = library position).
  std::vector<int64_t> IngestLibrary() {
    std::vector<int64_t> ids;
    for (const SyntheticUpload& u : SmallLibrary()) {
      v1::IngestResponse response;
      const grpc::Status status =
          IngestFrames(*stub_, u.name, {u.body, u.motion}, u.frames, &response);
      EXPECT_THAT(status, IsOk()) << u.name;
      ids.push_back(response.animation_id());
    }
    return ids;
  }

  TempDir dir_;
  std::unique_ptr<GallopdProcess> server_;
  std::unique_ptr<v1::Motion::Stub> stub_;
};

std::string LibrarySizeFlag() {
  return absl::StrCat("--min-train-animations=", SmallLibrary().size());
}

// Results in ranking order are sorted by (rho desc, id asc).
bool RankedBySimilarity(const v1::QueryResponse& response) {
  for (int i = 1; i < response.results_size(); ++i) {
    const v1::QueryResult& a = response.results(i - 1);
    const v1::QueryResult& b = response.results(i);
    if (a.score() < b.score() || (a.score() == b.score() && a.animation_id() >= b.animation_id())) {
      return false;
    }
  }
  return true;
}

// The target's own result has rho 1 and score 1 (its histograms are found exactly) and nothing
// ranks above it but other score-1 results (ties go to the smaller id).
void ExpectTargetFirstWithRhoOne(const v1::QueryResponse& response, int64_t target) {
  ASSERT_GT(response.results_size(), 0);
  int self = -1;
  for (int i = 0; i < response.results_size(); ++i) {
    if (response.results(i).animation_id() == target) self = i;
  }
  ASSERT_GE(self, 0) << "target " << target << " missing from its own results";
  EXPECT_EQ(response.results(self).rho(), 1.0);
  EXPECT_EQ(response.results(self).score(), 1.0);
  for (int i = 0; i < self; ++i) EXPECT_EQ(response.results(i).score(), 1.0);
}

TEST(GallopdCommandLine, VersionPrintsTheProjectVersion) {
  TempDir dir;
  const CommandResult r = RunCommand(GALLOPD_PATH, {"--version"}, dir.path(), "timeout 60");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, "gallopd " GALLOP_PROJECT_VERSION "\n");
}

TEST(GallopdCommandLine, UsageErrorsExitTwoNamingTheFlagAndNeverListen) {
  TempDir dir;
  // `timeout`: a server that wrongly starts must not hang the test.
  const auto run = [&](std::vector<std::string> args) {
    args.insert(args.end(), {"--listen", "127.0.0.1:0", "--db", ":memory:"});
    return RunCommand(GALLOPD_PATH, args, dir.path(), "timeout 60");
  };
  const CommandResult unknown = run({"--frobnicate"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, ::testing::HasSubstr("--frobnicate"));
  const CommandResult level = run({"--log-level", "loud"});
  EXPECT_EQ(level.exit_code, 2);
  EXPECT_THAT(level.err, ::testing::HasSubstr("--log-level"));
  const CommandResult range = run({"--max-frames", "1"});
  EXPECT_EQ(range.exit_code, 2);
  EXPECT_THAT(range.err, ::testing::HasSubstr("--max-frames is 1, expected >= 2"));
  for (const CommandResult* r : {&unknown, &level, &range}) {
    EXPECT_EQ(r->out.find("listening"), std::string::npos) << r->out;
  }
}

TEST(GallopdCommandLine, AConfigFileWithAnUnknownKeyOrMissingExitsTwo) {
  TempDir dir;
  const std::filesystem::path config = dir.path() / "gallopd.toml";
  std::ofstream(config) << "max-frames = 100\nfrobnicate = 3\n";
  const auto run = [&](const std::filesystem::path& file) {
    return RunCommand(GALLOPD_PATH,
                      {"--config", file.string(), "--listen", "127.0.0.1:0", "--db", ":memory:"},
                      dir.path(), "timeout 60");
  };
  const CommandResult unknown = run(config);
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_THAT(unknown.err, ::testing::HasSubstr("frobnicate"));
  const CommandResult missing = run(dir.path() / "absent.toml");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_THAT(missing.err, ::testing::HasSubstr("absent.toml"));
  for (const CommandResult* r : {&unknown, &missing}) {
    EXPECT_EQ(r->out.find("listening"), std::string::npos) << r->out;
  }
}

TEST_F(GallopdTest, AConfigFileSetsFlagsAndTheCommandLineWins) {
  const std::vector<std::string>& frames = SmallLibrary()[0].frames;  // 16 frames
  const std::filesystem::path config = dir_.path() / "gallopd.toml";
  std::ofstream(config) << "# limits of this deployment\nmax-frames = 8\nmax-vertices = 100\n";
  StartServer({"--config", config.string(), "--max-vertices=1000000"});
  v1::IngestResponse response;
  // max-frames from the file applies ...
  const grpc::Status too_long = IngestFrames(
      *stub_, "nine", {}, std::vector<std::string>(frames.begin(), frames.begin() + 9), &response);
  EXPECT_EQ(too_long.error_code(), grpc::RESOURCE_EXHAUSTED);
  EXPECT_THAT(too_long.error_message(), ::testing::HasSubstr("--max-frames"));
  // ... and the command line's --max-vertices overrides the file's.
  EXPECT_THAT(IngestFrames(*stub_, "eight", {},
                           std::vector<std::string>(frames.begin(), frames.begin() + 8), &response),
              IsOk());
}

// Every line of `log` that is not empty, parsed as JSON; fails the test on one that is not.
std::vector<nlohmann::json> JsonLines(const std::string& log) {
  std::vector<nlohmann::json> lines;
  for (absl::string_view line : absl::StrSplit(log, '\n', absl::SkipEmpty())) {
    nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    EXPECT_FALSE(j.is_discarded()) << "not JSON: " << line;
    if (!j.is_discarded()) lines.push_back(std::move(j));
  }
  return lines;
}

TEST_F(GallopdTest, JsonLogsAreOneObjectPerLineAndCarryGrpcsOwnLines) {
  StartServer({"--log-format=json"});
  // A second server on the same port: gRPC itself logs why it cannot bind.
  const CommandResult second = RunCommand(
      GALLOPD_PATH, {"--listen", server_->address(), "--db", ":memory:", "--log-format", "json"},
      dir_.path(), "timeout 60");
  EXPECT_EQ(second.exit_code, 1) << second.err;
  bool grpc_line = false, gallopd_line = false;
  for (const nlohmann::json& line : JsonLines(second.err)) {
    for (const char* key : {"time", "level", "logger", "message"}) {
      EXPECT_TRUE(line.contains(key)) << line.dump();
    }
    const std::string message = line.value("message", "");
    grpc_line |= line.value("logger", "") == "grpc" &&
                 message.find("Address already in use") != std::string::npos;
    gallopd_line |= line.value("logger", "") == "gallopd" &&
                    message.find("cannot listen on " + server_->address()) != std::string::npos;
  }
  EXPECT_TRUE(grpc_line) << second.err;
  EXPECT_TRUE(gallopd_line) << second.err;
  const std::vector<nlohmann::json> first = JsonLines(server_->Log());
  ASSERT_FALSE(first.empty());
  EXPECT_EQ(first.front().value("level", ""), "info");
}

TEST_F(GallopdTest, HealthIsServingAndReflectionListsTheMotionService) {
  StartServer();
  EXPECT_EQ(server_->Health(), 1);
  const std::vector<std::string> services = server_->ReflectedServices();
  EXPECT_NE(std::find(services.begin(), services.end(), "gallop.v1.Motion"), services.end());
  EXPECT_NE(std::find(services.begin(), services.end(), "grpc.health.v1.Health"), services.end());
  // Reflection describes both, so a tool such as grpcurl can call them without .proto files.
  EXPECT_TRUE(server_->ReflectionDescribes("gallop.v1.Motion"));
  EXPECT_TRUE(server_->ReflectionDescribes("grpc.health.v1.Health"));
  EXPECT_FALSE(server_->ReflectionDescribes("no.such.Service"));
}

TEST_F(GallopdTest, ServesOverTlsWithTheGivenCertificate) {
  const std::filesystem::path dir = std::filesystem::path(GALLOP_TESTS_SERVER_DIR) / "testdata";
  GallopdOptions options;
  options.db = db_path().string();
  options.args = {"--tls-cert", (dir / "tls_cert.pem").string(), "--tls-key",
                  (dir / "tls_key.pem").string()};
  options.tls_root_pem = ReadFileOrEmpty(dir / "tls_cert.pem");
  ASSERT_FALSE(options.tls_root_pem.empty());
  std::string error;
  server_ = GallopdProcess::Start(GALLOPD_PATH, options, &error);
  ASSERT_NE(server_, nullptr) << error;
  stub_ = server_->NewStub();
  v1::IngestResponse response;
  ASSERT_THAT(IngestFrames(*stub_, "over tls", {}, SmallLibrary()[0].frames, &response), IsOk());
  // A plaintext client gets nowhere.
  auto plain = v1::Motion::NewStub(
      grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
  v1::GetModelRequest request;
  v1::Model model;
  EXPECT_EQ(plain->GetModel(&context, request, &model).error_code(), grpc::UNAVAILABLE);
}

TEST_F(GallopdTest, FreshServerAnswersQueriesWithTheAutomaticallyTrainedModel) {
  // The first model trains in the background after the ingest that completes the corpus; the
  // queries that follow at once wait for it.
  StartServer({LibrarySizeFlag()});
  const std::vector<SyntheticUpload>& library = SmallLibrary();
  const std::vector<int64_t> ids = IngestLibrary();
  ASSERT_EQ(ids.size(), library.size());

  int top_same_motion = 0, queries = 0, pairs_above = 0, pairs = 0;
  for (size_t q = 0; q < ids.size(); ++q) {
    v1::QueryResponse response;
    const grpc::Status status = QueryById(*stub_, ids[q], static_cast<int>(ids.size()), &response);
    ASSERT_THAT(status, IsOk());
    EXPECT_EQ(response.model_version(), 1);
    EXPECT_EQ(response.candidates(), static_cast<int64_t>(ids.size()));
    EXPECT_EQ(response.results_size(), static_cast<int>(ids.size()));
    EXPECT_TRUE(RankedBySimilarity(response));
    ExpectTargetFirstWithRhoOne(response, ids[q]);

    // Retrieval quality: the best other animation doing the same motion (10 of 12 when last
    // measured), and pairs (same motion, other body) against (same body, other motion), which
    // must mostly go to motion (65 of 72 when last measured).
    std::map<int64_t, double> score;
    for (const v1::QueryResult& r : response.results()) score[r.animation_id()] = r.score();
    for (const v1::QueryResult& r : response.results()) {
      if (r.animation_id() == ids[q]) continue;
      const size_t c = std::find(ids.begin(), ids.end(), r.animation_id()) - ids.begin();
      top_same_motion += library[c].motion == library[q].motion;
      break;
    }
    ++queries;
    for (size_t a = 0; a < ids.size(); ++a) {
      if (library[a].motion != library[q].motion || library[a].body == library[q].body) continue;
      for (size_t b = 0; b < ids.size(); ++b) {
        if (library[b].body != library[q].body || library[b].motion == library[q].motion) continue;
        ++pairs;
        pairs_above += score[ids[a]] > score[ids[b]];
      }
    }
  }
  const std::string figures = absl::StrFormat(
      "best other result has the same motion for %d/%d queries; same motion "
      "on another body above same body doing another motion in %d/%d pairs",
      top_same_motion, queries, pairs_above, pairs);
  std::cout << "[ retrieval ] " << figures << "\n";
  RecordProperty("retrieval", figures);
  // Motion, not shape: at least two thirds of the queries and of the pairs (chance: a quarter
  // of the queries, half of the pairs).
  EXPECT_GE(3 * top_same_motion, 2 * queries) << figures;
  EXPECT_GE(3 * pairs_above, 2 * pairs) << figures;

  v1::Model model;
  grpc::ClientContext context;
  ASSERT_THAT(stub_->GetModel(&context, v1::GetModelRequest(), &model), IsOk());
  EXPECT_EQ(model.version(), 1);
  EXPECT_EQ(model.trained_on_animations(), static_cast<int64_t>(ids.size()));
  EXPECT_EQ(model.corpus_animations(), static_cast<int64_t>(ids.size()));
  EXPECT_EQ(model.clusters_size(), model.num_clusters());
}

TEST_F(GallopdTest, UploadedQueryIsAnalysedAndStoresNothing) {
  StartServer({LibrarySizeFlag()});
  const std::vector<int64_t> ids = IngestLibrary();
  v1::QueryResponse response;
  ASSERT_THAT(QueryById(*stub_, ids[0], 1, &response), IsOk());  // the first model is in place
  const std::map<std::string, int64_t> before = Rows();
  // A stored animation sent again as a query upload finds itself with rho 1.
  const grpc::Status status = QueryUpload(*stub_, SmallLibrary()[4].frames, 5, &response);
  ASSERT_THAT(status, IsOk());
  ExpectTargetFirstWithRhoOne(response, ids[4]);
  EXPECT_EQ(response.target_summary().frames(), 16);
  EXPECT_GT(response.timings_size(), 0);
  EXPECT_EQ(Rows(), before);
}

TEST_F(GallopdTest, IngestIsIdempotentByContent) {
  StartServer();
  const SyntheticUpload& u = SmallLibrary()[0];
  v1::IngestResponse first;
  ASSERT_THAT(IngestFrames(*stub_, u.name, {"a"}, u.frames, &first), IsOk());
  EXPECT_FALSE(first.already_existed());
  EXPECT_EQ(first.summary().frames(), 16);
  EXPECT_EQ(first.content_hash().size(), 64u);
  const std::map<std::string, int64_t> rows = Rows();
  EXPECT_EQ(rows.at("animations"), 1);

  v1::IngestResponse again;
  ASSERT_THAT(IngestFrames(*stub_, "another name", {"b"}, u.frames, &again), IsOk());
  EXPECT_TRUE(again.already_existed());
  EXPECT_EQ(again.animation_id(), first.animation_id());
  EXPECT_EQ(again.content_hash(), first.content_hash());
  EXPECT_TRUE(MessageDifferencer::Equals(again.summary(), first.summary()));
  EXPECT_EQ(Rows(), rows);

  v1::Animation stored;
  grpc::ClientContext context;
  v1::GetAnimationRequest get;
  get.set_id(first.animation_id());
  ASSERT_THAT(stub_->GetAnimation(&context, get, &stored), IsOk());
  EXPECT_EQ(stored.name(), u.name);  // the second header was ignored
}

TEST_F(GallopdTest, RestartOnTheSameDatabaseGivesIdenticalAnswers) {
  StartServer({LibrarySizeFlag()});
  const std::vector<int64_t> ids = IngestLibrary();
  const auto answers = [&] {
    std::vector<v1::QueryResponse> out;
    for (int64_t id : ids) {
      v1::QueryResponse r;
      EXPECT_THAT(QueryById(*stub_, id, 5, &r), IsOk());
      r.clear_timings();
      out.push_back(r);
    }
    v1::CompareRequest compare;
    compare.set_first_id(ids[0]);
    compare.set_second_id(ids[5]);
    v1::CompareResponse compared;
    grpc::ClientContext context;
    EXPECT_THAT(stub_->Compare(&context, compare, &compared), IsOk());
    v1::QueryResponse as_query;
    as_query.set_model_version(compared.model_version());
    v1::QueryResult* r = as_query.add_results();
    r->set_rho(compared.rho());
    *r->mutable_matches() = compared.matches();
    out.push_back(as_query);
    return out;
  };
  const std::vector<v1::QueryResponse> before = answers();
  const std::map<std::string, int64_t> rows = Rows();
  RestartServer({LibrarySizeFlag()});
  EXPECT_EQ(Rows(), rows);
  const std::vector<v1::QueryResponse> after = answers();
  ASSERT_EQ(after.size(), before.size());
  for (size_t i = 0; i < before.size(); ++i) {
    EXPECT_TRUE(MessageDifferencer::Equals(before[i], after[i]))
        << "answer " << i << " differs:\n"
        << before[i].DebugString() << "\nvs\n"
        << after[i].DebugString();
  }
}

// The active model's version, polled until it reaches `version` or `timeout` passes.
int64_t AwaitModelVersion(v1::Motion::Stub& stub, int64_t version,
                          absl::Duration timeout = absl::Seconds(60)) {
  const absl::Time deadline = absl::Now() + timeout;
  int64_t seen = 0;
  while (absl::Now() < deadline) {
    v1::Model model;
    grpc::ClientContext context;
    if (stub.GetModel(&context, v1::GetModelRequest(), &model).ok()) seen = model.version();
    if (seen >= version) break;
    absl::SleepFor(absl::Milliseconds(50));
  }
  return seen;
}

TEST_F(GallopdTest, ThePortOpensAtOnceAndServesOnceStoredAnalysesAreRedone) {
  StartServer({LibrarySizeFlag(), "--method=thesis"});
  IngestLibrary();
  stub_.reset();
  ASSERT_EQ(server_->Stop(), 0) << server_->Log();
  server_.reset();
  // Under the default method every stored analysis is redone before the service serves.
  GallopdOptions options;
  options.db = db_path().string();
  options.args = {LibrarySizeFlag()};
  options.wait_until_serving = false;
  std::string error;
  server_ = GallopdProcess::Start(GALLOPD_PATH, options, &error);
  ASSERT_NE(server_, nullptr) << error;
  stub_ = server_->NewStub();
  // The address line comes first: health answers at once, and NOT_SERVING until then.
  EXPECT_EQ(server_->ServiceHealth("gallop.v1.Motion"), 2) << server_->Log();
  grpc::ClientContext context;
  v1::ListAnimationsResponse listed;
  const grpc::Status early = stub_->ListAnimations(&context, v1::ListAnimationsRequest(), &listed);
  EXPECT_EQ(early.error_code(), grpc::UNAVAILABLE) << early.error_message();
  EXPECT_EQ(ErrorInfoOf(early).reason(), "STARTING");
  EXPECT_THAT(early.error_message(), ::testing::HasSubstr("gallopd is starting"));

  ASSERT_TRUE(server_->WaitUntilServing(120, &error)) << error;
  EXPECT_EQ(server_->ServiceHealth("gallop.v1.Motion"), 1);
  EXPECT_EQ(server_->ServiceHealth(""), 1);
  grpc::ClientContext later;
  EXPECT_THAT(stub_->ListAnimations(&later, v1::ListAnimationsRequest(), &listed), IsOk());
  EXPECT_EQ(listed.animations_size(), static_cast<int>(SmallLibrary().size()));
}

TEST_F(GallopdTest, MethodChangeReanalysesStoredAnimationsAndRetrainsTheModel) {
  StartServer({LibrarySizeFlag()});
  const std::vector<int64_t> ids = IngestLibrary();
  ASSERT_EQ(AwaitModelVersion(*stub_, 1), 1);
  v1::GetAnalysisRequest request;
  request.set_id(ids[0]);
  const auto key_frames = [&] {
    v1::Analysis analysis;
    grpc::ClientContext context;
    EXPECT_THAT(stub_->GetAnalysis(&context, request, &analysis), IsOk());
    return analysis.key_frames_size();
  };
  const int default_key_frames = key_frames();
  const std::map<std::string, int64_t> rows = Rows();

  // The thesis method segments previous-pose strains with no minimum size: other graphs, which
  // must not be labelled by a model trained on the default method's.
  RestartServer({LibrarySizeFlag(), "--method=thesis"});
  EXPECT_NE(server_->Log().find(absl::StrCat(ids.size(), " of ", ids.size(),
                                             " stored animations were analysed under another")),
            std::string::npos)
      << server_->Log();
  EXPECT_NE(key_frames(), default_key_frames);
  EXPECT_EQ(AwaitModelVersion(*stub_, 2), 2) << server_->Log();
  EXPECT_EQ(Rows()["animations"], rows.at("animations"));
  EXPECT_EQ(Rows()["frames"], rows.at("frames"));
  for (int64_t id : {ids[0], ids[5]}) {
    v1::QueryResponse response;
    ASSERT_THAT(QueryById(*stub_, id, 5, &response), IsOk());
    EXPECT_EQ(response.model_version(), 2);
    ExpectTargetFirstWithRhoOne(response, id);
  }

  // Under the same method again nothing is redone and the model stays.
  RestartServer({LibrarySizeFlag(), "--method=thesis"});
  EXPECT_EQ(server_->Log().find("analysed under another method"), std::string::npos);
  EXPECT_EQ(AwaitModelVersion(*stub_, 3, absl::Seconds(1)), 2) << "no training was due";
}

// One bad request: what it sends, the status it must get, and a part of the message.
struct BadIngest {
  std::string what;
  std::vector<v1::IngestRequest> messages;
  grpc::StatusCode code;
  std::string message_part;
};

v1::IngestRequest HeaderMessage(double frame_rate = 24) {
  v1::IngestRequest m;
  m.mutable_header()->set_name("bad");
  m.mutable_header()->set_frame_rate(frame_rate);
  return m;
}

v1::IngestRequest FrameMessage(const std::string& bytes) {
  v1::IngestRequest m;
  m.set_frame(bytes);
  return m;
}

std::vector<v1::IngestRequest> Stream(const std::vector<std::string>& frames,
                                      std::optional<v1::IngestRequest> header = HeaderMessage()) {
  std::vector<v1::IngestRequest> messages;
  if (header.has_value()) messages.push_back(*header);
  for (const std::string& f : frames) messages.push_back(FrameMessage(f));
  return messages;
}

// Draco frames of a small tube mesh whose vertex 0 at `nan_frame` has a NaN x: the mesh is
// encoded losslessly with a marker coordinate, and the marker's float bytes in that frame are
// replaced by a quiet NaN.
std::vector<std::string> FramesWithNan(const std::vector<std::string>& frames_in, int nan_frame,
                                       bool* patched) {
  std::vector<std::string> frames = frames_in;
  *patched = false;
  absl::StatusOr<DeformingMesh> mesh = DecodeDracoFrames(frames);
  if (!mesh.ok()) return frames;
  std::vector<float> positions = mesh->positions();
  const float marker = 4321.125f;
  positions[static_cast<size_t>(nan_frame) * mesh->num_vertices() * 3] = marker;
  absl::StatusOr<DeformingMesh> marked =
      DeformingMesh::Create(mesh->triangles(), mesh->num_vertices(), positions);
  if (!marked.ok()) return frames;
  DracoEncodeOptions lossless;
  lossless.position_quantization_bits = 0;
  lossless.method = DracoMethod::kSequential;
  absl::StatusOr<std::vector<std::string>> encoded = EncodeDracoFrames(*marked, lossless);
  if (!encoded.ok()) return frames;
  frames = *std::move(encoded);
  std::string& f = frames[nan_frame];
  char marker_bytes[4], nan_bytes[4];
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(marker_bytes, &marker, 4);
  std::memcpy(nan_bytes, &nan, 4);
  const size_t at = f.find(std::string(marker_bytes, 4));
  if (at == std::string::npos) return frames;
  f.replace(at, 4, std::string(nan_bytes, 4));
  *patched = true;
  return frames;
}

TEST_F(GallopdTest, EveryBadInputGetsItsStatusAndChangesNothing) {
  StartServer();
  const std::vector<std::string>& good = SmallLibrary()[0].frames;
  const std::vector<std::string>& other_body = SmallLibrary()[4].frames;
  // One animation stored first, so "nothing changed" is checked against a non-empty database.
  v1::IngestResponse stored;
  ASSERT_THAT(IngestFrames(*stub_, "kept", {}, SmallLibrary()[1].frames, &stored), IsOk());

  std::vector<std::string> garbage_at_3(good.begin(), good.begin() + 6);
  garbage_at_3[3] = "this is not a Draco bitstream";
  std::vector<std::string> topology_change(good.begin(), good.begin() + 5);
  topology_change.insert(topology_change.end(), other_body.begin(), other_body.begin() + 3);
  bool patched = false;
  const std::vector<std::string> nan =
      FramesWithNan(std::vector<std::string>(good.begin(), good.begin() + 4), 2, &patched);
  ASSERT_TRUE(patched) << "could not place a NaN in a lossless Draco frame";
  v1::IngestRequest no_name = HeaderMessage();
  no_name.mutable_header()->clear_name();
  v1::IngestRequest bad_theta = HeaderMessage();
  bad_theta.mutable_header()->mutable_options()->set_theta1(2);
  v1::IngestRequest bad_rest = HeaderMessage();
  bad_rest.mutable_header()->mutable_options()->set_rest_frame(99);
  std::vector<v1::IngestRequest> header_after_frames = Stream({good[0], good[1]});
  header_after_frames.push_back(HeaderMessage());
  std::vector<v1::IngestRequest> empty_message = Stream({good[0]});
  empty_message.emplace_back();

  const std::vector<BadIngest> cases = {
      {"undecodable frame 0", Stream({"garbage", good[1]}), grpc::INVALID_ARGUMENT, "frame 0"},
      {"undecodable frame 3", Stream(garbage_at_3), grpc::INVALID_ARGUMENT, "frame 3"},
      {"connectivity change at frame 5", Stream(topology_change), grpc::INVALID_ARGUMENT,
       "frame 5"},
      {"NaN coordinate", Stream(nan), grpc::INVALID_ARGUMENT, "non-finite"},
      {"zero frames", Stream({}), grpc::INVALID_ARGUMENT, "0 frame"},
      {"one frame", Stream({good[0]}), grpc::INVALID_ARGUMENT, "1 frame"},
      {"frames without a header", Stream({good[0], good[1]}, std::nullopt), grpc::INVALID_ARGUMENT,
       "header missing or out of order"},
      {"header after frames", header_after_frames, grpc::INVALID_ARGUMENT,
       "header missing or out of order"},
      {"empty stream", {}, grpc::INVALID_ARGUMENT, "header missing or out of order"},
      {"message without payload", empty_message, grpc::INVALID_ARGUMENT, "neither"},
      {"frame rate 0", Stream({good[0], good[1]}, HeaderMessage(0)), grpc::INVALID_ARGUMENT,
       "frame_rate"},
      {"no name", Stream({good[0], good[1]}, no_name), grpc::INVALID_ARGUMENT, "name"},
      {"theta1 out of range", Stream({good[0], good[1]}, bad_theta), grpc::INVALID_ARGUMENT,
       "theta1"},
      {"rest frame beyond the frames", Stream({good[0], good[1]}, bad_rest), grpc::INVALID_ARGUMENT,
       "rest_frame"},
  };
  const std::map<std::string, int64_t> before = Rows();
  ASSERT_FALSE(before.empty());
  // A request field at fault is named for programs too: ErrorInfo and BadRequest details.
  v1::IngestResponse refused;
  const grpc::Status zero_rate =
      IngestMessages(*stub_, Stream({good[0], good[1]}, HeaderMessage(0)), &refused);
  EXPECT_EQ(ErrorInfoOf(zero_rate).reason(), "INVALID_FIELD");
  EXPECT_THAT(BadRequestFieldsOf(zero_rate), ::testing::ElementsAre("header.frame_rate"));
  for (const BadIngest& c : cases) {
    v1::IngestResponse response;
    const grpc::Status status = IngestMessages(*stub_, c.messages, &response);
    EXPECT_EQ(status.error_code(), c.code) << c.what << ": " << status.error_message();
    EXPECT_NE(status.error_message().find(c.message_part), std::string::npos)
        << c.what << ": '" << status.error_message() << "' lacks '" << c.message_part << "'";
    EXPECT_EQ(Rows(), before) << c.what;
  }

  // A bad query upload is refused the same way and stores nothing either.
  {
    std::vector<v1::QueryRequest> messages(3);
    messages[0].mutable_header()->mutable_upload()->set_frame_rate(24);
    messages[1].set_frame(good[0]);
    messages[2].set_frame("garbage");
    v1::QueryResponse response;
    // Only one animation is stored: no model can exist yet.
    EXPECT_EQ(QueryMessages(*stub_, messages, &response).error_code(), grpc::FAILED_PRECONDITION);
  }

  // Unknown and invalid ids.
  const int64_t unknown = stored.animation_id() + 1000;
  {
    grpc::ClientContext c1, c2, c3, c4, c5;
    v1::GetAnimationRequest get;
    get.set_id(unknown);
    v1::Animation animation;
    EXPECT_EQ(stub_->GetAnimation(&c1, get, &animation).error_code(), grpc::NOT_FOUND);
    v1::DeleteAnimationRequest del;
    del.set_id(unknown);
    v1::DeleteAnimationResponse deleted;
    EXPECT_EQ(stub_->DeleteAnimation(&c2, del, &deleted).error_code(), grpc::NOT_FOUND);
    v1::GetAnalysisRequest analysis_request;
    analysis_request.set_id(unknown);
    v1::Analysis analysis;
    EXPECT_EQ(stub_->GetAnalysis(&c3, analysis_request, &analysis).error_code(), grpc::NOT_FOUND);
    v1::ExportAnimationRequest export_request;
    export_request.set_id(unknown);
    auto reader = stub_->ExportAnimation(&c4, export_request);
    v1::ExportAnimationResponse exported;
    while (reader->Read(&exported)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::NOT_FOUND);
    v1::CompareRequest compare;
    compare.set_first_id(stored.animation_id());
    compare.set_second_id(unknown);
    v1::CompareResponse compared;
    EXPECT_EQ(stub_->Compare(&c5, compare, &compared).error_code(), grpc::NOT_FOUND);
  }
  {
    grpc::ClientContext c1, c2;
    v1::GetAnimationRequest get;
    get.set_id(0);
    v1::Animation animation;
    EXPECT_EQ(stub_->GetAnimation(&c1, get, &animation).error_code(), grpc::INVALID_ARGUMENT);
    v1::ListAnimationsRequest list;
    list.set_page_token("not-a-token");
    v1::ListAnimationsResponse listed;
    const grpc::Status bad_token = stub_->ListAnimations(&c2, list, &listed);
    EXPECT_EQ(bad_token.error_code(), grpc::INVALID_ARGUMENT);
    EXPECT_THAT(BadRequestFieldsOf(bad_token), ::testing::ElementsAre("page_token"));
  }
  {
    // An update naming a field it cannot change, or of an unknown id, changes nothing.
    grpc::ClientContext c1, c2;
    v1::UpdateAnimationRequest update;
    update.mutable_animation()->set_id(stored.animation_id());
    update.mutable_animation()->set_frame_rate(1);
    update.mutable_update_mask()->add_paths("frame_rate");
    v1::Animation updated;
    const grpc::Status unknown_path = stub_->UpdateAnimation(&c1, update, &updated);
    EXPECT_EQ(unknown_path.error_code(), grpc::INVALID_ARGUMENT);
    EXPECT_THAT(BadRequestFieldsOf(unknown_path), ::testing::ElementsAre("update_mask.paths[0]"));
    update.mutable_animation()->set_id(unknown);
    update.mutable_update_mask()->set_paths(0, "name");
    update.mutable_animation()->set_name("x");
    EXPECT_EQ(stub_->UpdateAnimation(&c2, update, &updated).error_code(), grpc::NOT_FOUND);
  }
  EXPECT_EQ(Rows(), before);

  // The server kept serving: a good upload goes through, and then (two animations) queries
  // find an unknown id NOT_FOUND.
  v1::IngestResponse ok;
  ASSERT_THAT(IngestFrames(*stub_, "good", {}, good, &ok), IsOk());
  EXPECT_EQ(Rows().at("animations"), before.at("animations") + 1);
  v1::QueryResponse response;
  EXPECT_EQ(QueryById(*stub_, unknown, 3, &response).error_code(), grpc::NOT_FOUND);
  EXPECT_EQ(server_->Health(), 1);
}

TEST_F(GallopdTest, QueryBeforeAModelCanExistSaysWhatIsNeeded) {
  StartServer();
  v1::IngestResponse stored;
  ASSERT_THAT(IngestFrames(*stub_, "only", {}, SmallLibrary()[0].frames, &stored), IsOk());
  const std::map<std::string, int64_t> before = Rows();
  v1::QueryResponse response;
  const grpc::Status query = QueryById(*stub_, stored.animation_id(), 3, &response);
  EXPECT_EQ(query.error_code(), grpc::FAILED_PRECONDITION);
  EXPECT_EQ(query.error_message(),
            "need at least 2 stored animations to train the cluster model, have 1");
  // The same in a form a program can switch on (google.rpc.ErrorInfo).
  const google::rpc::ErrorInfo info = ErrorInfoOf(query);
  EXPECT_EQ(info.reason(), "MODEL_NOT_TRAINED");
  EXPECT_EQ(info.domain(), "gallop.v1");
  EXPECT_EQ(info.metadata().at("needed_animations"), "2");
  EXPECT_EQ(info.metadata().at("stored_animations"), "1");
  const grpc::Status upload = QueryUpload(*stub_, SmallLibrary()[1].frames, 3, &response);
  EXPECT_EQ(upload.error_code(), grpc::FAILED_PRECONDITION);

  grpc::ClientContext c1, c2, c3;
  v1::CompareRequest compare;
  compare.set_first_id(stored.animation_id());
  compare.set_second_id(stored.animation_id());
  v1::CompareResponse compared;
  EXPECT_EQ(stub_->Compare(&c1, compare, &compared).error_code(), grpc::FAILED_PRECONDITION);
  v1::Model model;
  EXPECT_EQ(stub_->GetModel(&c2, v1::GetModelRequest(), &model).error_code(), grpc::NOT_FOUND);
  auto train = stub_->TrainModel(&c3, v1::TrainModelRequest());
  v1::TrainModelProgress progress;
  while (train->Read(&progress)) {
  }
  const grpc::Status trained = train->Finish();
  EXPECT_EQ(trained.error_code(), grpc::FAILED_PRECONDITION);
  EXPECT_NE(trained.error_message().find("have 1"), std::string::npos);
  EXPECT_EQ(Rows(), before);

  // DTW needs no model.
  grpc::ClientContext c4;
  compare.set_aligner(v1::ALIGNER_DTW);
  ASSERT_THAT(stub_->Compare(&c4, compare, &compared), IsOk());
  EXPECT_EQ(compared.distance(), 0);
}

TEST_F(GallopdTest, OversizedUploadsAreResourceExhaustedAndChangeNothing) {
  const std::vector<std::string>& frames = SmallLibrary()[0].frames;  // 16 frames
  int64_t largest = 0, first_six = 0;
  for (size_t p = 0; p < frames.size(); ++p) {
    largest = std::max<int64_t>(largest, static_cast<int64_t>(frames[p].size()));
    if (p < 6) first_six += static_cast<int64_t>(frames[p].size());
  }
  StartServer();
  v1::IngestResponse stored;
  ASSERT_THAT(IngestFrames(*stub_, "small", {},
                           std::vector<std::string>(frames.begin(), frames.begin() + 4), &stored),
              IsOk());
  const std::map<std::string, int64_t> before = Rows();
  // Each limit on its own server, so no other limit is crossed first.
  struct Case {
    std::string flag_value;
    std::vector<std::string> frames;
    std::string flag;
    std::string frame;
  };
  const std::string big_frame(static_cast<size_t>(largest + 2048), 'x');
  const std::vector<Case> cases = {
      {"--max-frames=8", std::vector<std::string>(frames.begin(), frames.begin() + 9),
       "--max-frames", "frame 8"},
      {absl::StrCat("--max-upload-bytes=", first_six),
       std::vector<std::string>(frames.begin(), frames.begin() + 7), "--max-upload-bytes",
       "frame 6"},
      {absl::StrCat("--max-message-bytes=", largest + 1024),
       {frames[0], big_frame},
       "--max-message-bytes",
       "frame 1"},
      {"--max-vertices=100", frames, "--max-vertices", "frame 0"},
      {"--max-voxels=10000", frames, "--max-voxels", "frame 4"},
  };
  for (const Case& c : cases) {
    RestartServer({c.flag_value});
    v1::IngestResponse response;
    const grpc::Status status = IngestFrames(*stub_, c.flag, {}, c.frames, &response);
    EXPECT_EQ(status.error_code(), grpc::RESOURCE_EXHAUSTED) << c.flag;
    EXPECT_NE(status.error_message().find(c.flag), std::string::npos) << status.error_message();
    EXPECT_NE(status.error_message().find(c.frame), std::string::npos) << status.error_message();
    const google::rpc::ErrorInfo info = ErrorInfoOf(status);
    EXPECT_EQ(info.reason(), "LIMIT_EXCEEDED") << c.flag;
    EXPECT_EQ(info.metadata().at("flag"), c.flag);
    EXPECT_EQ(Rows(), before) << c.flag;
    // Still serving: an upload within the limit goes through the same server.
    EXPECT_EQ(server_->Health(), 1);
  }
  v1::IngestResponse ok;
  EXPECT_THAT(IngestFrames(*stub_, "within the limits", {},
                           std::vector<std::string>(frames.begin(), frames.begin() + 2), &ok),
              IsOk());
}

TEST_F(GallopdTest, EightConcurrentClientsIngestAndQueryConsistently) {
  StartServer();
  const std::vector<SyntheticUpload>& library = SmallLibrary();
  const size_t seeded = library.size() / 2;
  std::vector<int64_t> seed_ids;
  for (size_t i = 0; i < seeded; ++i) {
    v1::IngestResponse r;
    ASSERT_THAT(IngestFrames(*stub_, library[i].name, {library[i].motion}, library[i].frames, &r),
                IsOk());
    seed_ids.push_back(r.animation_id());
  }
  // Each client ingests its share of the rest (every animation twice, by two clients, to race
  // idempotency) and queries the seeded ids; the corpus doubles meanwhile, so a background
  // retrain and its switch happen under load.
  constexpr int kClients = 8;
  constexpr int kQueriesPerClient = 12;
  std::vector<std::map<std::string, int64_t>> ingested(kClients);
  std::atomic<int> failures{0};
  std::vector<std::string> errors(kClients);
  std::vector<std::thread> clients;
  for (int t = 0; t < kClients; ++t) {
    clients.emplace_back([&, t] {
      auto stub = server_->NewStub();
      for (size_t i = seeded; i < library.size(); ++i) {
        if ((i + t) % 4 != 0 && (i + t) % 4 != 1) continue;
        v1::IngestResponse r;
        const grpc::Status s =
            IngestFrames(*stub, library[i].name, {library[i].motion}, library[i].frames, &r);
        if (!s.ok()) {
          ++failures;
          errors[t] = s.error_message();
          continue;
        }
        ingested[t][library[i].name] = r.animation_id();
      }
      for (int q = 0; q < kQueriesPerClient; ++q) {
        const int64_t id = seed_ids[(q + t) % seed_ids.size()];
        v1::QueryResponse r;
        const grpc::Status s = QueryById(*stub, id, 20, &r);
        bool self_first = false;
        for (const v1::QueryResult& result : r.results()) {
          if (result.animation_id() == id) self_first = result.rho() == 1.0;
          if (result.rho() != 1.0) break;
        }
        if (!s.ok() || !RankedBySimilarity(r) || !self_first) {
          ++failures;
          errors[t] = s.ok() ? "inconsistent ranking for " + std::to_string(id) : s.error_message();
        }
      }
    });
  }
  for (std::thread& c : clients) c.join();
  EXPECT_EQ(failures.load(), 0) << [&] {
    std::string all;
    for (const std::string& e : errors) all += e + "\n";
    return all;
  }();

  // Every animation got exactly one id, whichever client uploaded it.
  std::map<std::string, std::set<int64_t>> ids_of;
  for (const auto& m : ingested) {
    for (const auto& [name, id] : m) ids_of[name].insert(id);
  }
  for (const auto& [name, ids] : ids_of) EXPECT_EQ(ids.size(), 1u) << name;
  v1::ListAnimationsResponse listed;
  grpc::ClientContext context;
  ASSERT_THAT(stub_->ListAnimations(&context, v1::ListAnimationsRequest(), &listed), IsOk());
  EXPECT_EQ(listed.total_count(), static_cast<int64_t>(library.size()));
  EXPECT_EQ(listed.animations_size(), static_cast<int>(library.size()));

  // Quiescent again: the same query twice gives the same answer.
  v1::QueryResponse a, b;
  ASSERT_THAT(QueryById(*stub_, seed_ids[0], 20, &a), IsOk());
  ASSERT_THAT(QueryById(*stub_, seed_ids[0], 20, &b), IsOk());
  a.clear_timings();
  b.clear_timings();
  EXPECT_TRUE(MessageDifferencer::Equals(a, b));
  EXPECT_EQ(a.candidates(), static_cast<int64_t>(library.size()));
}

TEST_F(GallopdTest, TrainModelStreamsProgressAndSwitchesVersion) {
  StartServer({LibrarySizeFlag()});
  const std::vector<int64_t> ids = IngestLibrary();
  v1::QueryResponse before;
  ASSERT_THAT(QueryById(*stub_, ids[0], 3, &before), IsOk());  // waits for the automatic model
  const int64_t old_version = before.model_version();
  ASSERT_GT(old_version, 0);

  std::vector<v1::TrainModelProgress> progress;
  grpc::Status status;
  for (int attempt = 0; attempt < 50; ++attempt) {
    grpc::ClientContext context;
    v1::TrainModelRequest request;
    request.set_num_clusters(6);
    request.set_seed(7);
    auto reader = stub_->TrainModel(&context, request);
    progress.clear();
    v1::TrainModelProgress p;
    while (reader->Read(&p)) progress.push_back(p);
    status = reader->Finish();
    if (status.error_code() != grpc::ABORTED) break;  // an automatic training was running
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  ASSERT_THAT(status, IsOk());
  ASSERT_FALSE(progress.empty());
  std::set<int> stages;
  for (size_t i = 0; i < progress.size(); ++i) {
    stages.insert(progress[i].stage());
    if (i > 0) {
      EXPECT_GE(progress[i].fraction(), progress[i - 1].fraction());
      EXPECT_GE(progress[i].stage(), progress[i - 1].stage());
    }
  }
  for (int s = v1::TrainModelProgress::STAGE_LOADING; s <= v1::TrainModelProgress::STAGE_DONE;
       ++s) {
    EXPECT_TRUE(stages.count(s)) << "stage " << s << " not reported";
  }
  const v1::TrainModelProgress& done = progress.back();
  EXPECT_EQ(done.stage(), v1::TrainModelProgress::STAGE_DONE);
  EXPECT_EQ(done.fraction(), 1);
  EXPECT_GT(done.model().version(), old_version);
  EXPECT_EQ(done.model().seed(), 7u);
  EXPECT_LE(done.model().num_clusters(), 6);
  EXPECT_EQ(done.model().trained_on_animations(), static_cast<int64_t>(ids.size()));

  v1::Model model;
  grpc::ClientContext context;
  ASSERT_THAT(stub_->GetModel(&context, v1::GetModelRequest(), &model), IsOk());
  EXPECT_EQ(model.version(), done.model().version());
  v1::QueryResponse after;
  ASSERT_THAT(QueryById(*stub_, ids[0], 3, &after), IsOk());
  EXPECT_EQ(after.model_version(), done.model().version());
  ExpectTargetFirstWithRhoOne(after, ids[0]);
  // Every animation was relabelled: the label rows of the new version cover the corpus.
  const std::map<std::string, int64_t> rows = Rows();
  EXPECT_EQ(rows.at("label_sequences"), static_cast<int64_t>(ids.size()) * rows.at("models"));
}

TEST_F(GallopdTest, StoredAnimationsCanBeReadComparedExportedAndDeleted) {
  StartServer({LibrarySizeFlag()});
  const std::vector<int64_t> ids = IngestLibrary();
  const SyntheticUpload& u = SmallLibrary()[2];
  const int64_t id = ids[2];

  {  // Compare with itself: rho 1 (SW), distance 0 (DTW, mDTW).
    for (v1::Aligner aligner : {v1::ALIGNER_SMITH_WATERMAN, v1::ALIGNER_DTW, v1::ALIGNER_MDTW}) {
      grpc::ClientContext context;
      v1::CompareRequest request;
      request.set_first_id(id);
      request.set_second_id(id);
      request.set_aligner(aligner);
      v1::CompareResponse response;
      ASSERT_THAT(stub_->Compare(&context, request, &response), IsOk());
      if (aligner == v1::ALIGNER_SMITH_WATERMAN) {
        EXPECT_EQ(response.rho(), 1.0);
        EXPECT_GT(response.model_version(), 0);
      } else {
        EXPECT_EQ(response.distance(), 0);
        EXPECT_EQ(response.model_version(), 0);
      }
      EXPECT_GT(response.matches_size(), 0);
    }
  }
  {  // The analysis: key frames partition the frames and carry the model's labels.
    grpc::ClientContext context;
    v1::GetAnalysisRequest request;
    request.set_id(id);
    request.set_include_node_of_triangle(true);
    v1::Analysis analysis;
    ASSERT_THAT(stub_->GetAnalysis(&context, request, &analysis), IsOk());
    EXPECT_EQ(analysis.summary().frames(), 16);
    ASSERT_EQ(analysis.key_frames_size(), analysis.summary().key_frames());
    EXPECT_EQ(analysis.key_frames(0).frames().first(), 0);
    EXPECT_EQ(analysis.key_frames(analysis.key_frames_size() - 1).frames().last(), 15);
    EXPECT_GT(analysis.model_version(), 0);
    for (const v1::KeyFrame& k : analysis.key_frames()) {
      EXPECT_GE(k.label(), 0);
      EXPECT_EQ(k.node_of_triangle_size(), u.num_triangles);
    }
    EXPECT_TRUE(analysis.options().has_theta1());
  }
  {  // Export gives the uploaded bytes back.
    grpc::ClientContext context;
    v1::ExportAnimationRequest request;
    request.set_id(id);
    auto reader = stub_->ExportAnimation(&context, request);
    v1::ExportAnimationResponse message;
    std::vector<std::string> frames;
    ASSERT_TRUE(reader->Read(&message));
    EXPECT_EQ(message.animation().name(), u.name);
    while (reader->Read(&message)) frames.push_back(message.frame());
    ASSERT_THAT(reader->Finish(), IsOk());
    EXPECT_EQ(frames, u.frames);
  }
  {  // Paged listing covers every id once, ascending.
    std::vector<int64_t> listed;
    std::string token;
    do {
      grpc::ClientContext context;
      v1::ListAnimationsRequest request;
      request.set_page_size(5);
      request.set_page_token(token);
      v1::ListAnimationsResponse page;
      ASSERT_THAT(stub_->ListAnimations(&context, request, &page), IsOk());
      EXPECT_LE(page.animations_size(), 5);
      for (const v1::Animation& a : page.animations()) listed.push_back(a.id());
      token = page.next_page_token();
    } while (!token.empty());
    EXPECT_EQ(listed, ids);
  }
  {  // Deleted: gone from queries and reads at once.
    grpc::ClientContext context;
    v1::DeleteAnimationRequest request;
    request.set_id(id);
    v1::DeleteAnimationResponse response;
    ASSERT_THAT(stub_->DeleteAnimation(&context, request, &response), IsOk());
    v1::QueryResponse query;
    ASSERT_THAT(QueryById(*stub_, ids[0], 20, &query), IsOk());
    EXPECT_EQ(query.candidates(), static_cast<int64_t>(ids.size()) - 1);
    for (const v1::QueryResult& r : query.results()) EXPECT_NE(r.animation_id(), id);
    grpc::ClientContext again;
    v1::GetAnimationRequest get;
    get.set_id(id);
    v1::Animation animation;
    EXPECT_EQ(stub_->GetAnimation(&again, get, &animation).error_code(), grpc::NOT_FOUND);
    EXPECT_EQ(Rows().at("animations"), static_cast<int64_t>(ids.size()) - 1);
  }
}

TEST_F(GallopdTest, SigtermLetsAnInFlightIngestFinishAndExitsZero) {
  StartServer();
  const SyntheticUpload& u = SmallLibrary()[3];
  grpc::ClientContext context;
  v1::IngestResponse response;
  auto writer = stub_->Ingest(&context, &response);
  v1::IngestRequest header;
  header.mutable_header()->set_name(u.name);
  header.mutable_header()->set_frame_rate(24);
  ASSERT_TRUE(writer->Write(header));
  for (size_t p = 0; p < u.frames.size() / 2; ++p) {
    v1::IngestRequest frame;
    frame.set_frame(u.frames[p]);
    ASSERT_TRUE(writer->Write(frame));
  }
  // Only a call the server has begun handling is in flight: a shutdown refuses calls that
  // have not reached it yet, which a loaded machine can delay past the writes above.
  writer->WaitForInitialMetadata();
  // The server is told to stop while the call is half sent; it must let the call finish.
  ASSERT_EQ(kill(server_->pid(), SIGTERM), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  for (size_t p = u.frames.size() / 2; p < u.frames.size(); ++p) {
    v1::IngestRequest frame;
    frame.set_frame(u.frames[p]);
    ASSERT_TRUE(writer->Write(frame));
  }
  writer->WritesDone();
  const grpc::Status status = writer->Finish();
  ASSERT_THAT(status, IsOk());
  EXPECT_EQ(server_->Stop(), 0) << server_->Log();  // already signalled; waits for the exit
  server_.reset();
  // Acknowledged means stored.
  EXPECT_EQ(Rows().at("animations"), 1);
  StartServer();
  grpc::ClientContext get_context;
  v1::GetAnimationRequest get;
  get.set_id(response.animation_id());
  v1::Animation animation;
  ASSERT_THAT(stub_->GetAnimation(&get_context, get, &animation), IsOk());
  EXPECT_EQ(animation.summary().frames(), static_cast<int>(u.frames.size()));
}

TEST_F(GallopdTest, RealAnimationsAreIngestedAndQueried) {
  GALLOP_REQUIRE_SHARED_DATA(data);
  StartServer({"--min-train-animations=3"});
  std::vector<int64_t> ids;
  const std::vector<std::string> names = {"horse-gallop", "horse-collapse", "pcow"};
  for (const std::string& name : names) {
    const absl::Time read_start = absl::Now();
    absl::StatusOr<DeformingMesh> mesh = ReadDeformingMesh(data / (name + ".obj"));
    ASSERT_THAT(mesh, IsOk());
    absl::StatusOr<std::vector<std::string>> frames = EncodeDracoFrames(*mesh);
    ASSERT_THAT(frames, IsOk());
    const absl::Time ingest_start = absl::Now();
    v1::IngestResponse response;
    const grpc::Status status = IngestFrames(*stub_, name, {"real"}, *frames, &response);
    ASSERT_THAT(status, IsOk()) << name;
    EXPECT_EQ(response.summary().frames(), mesh->num_frames());
    EXPECT_EQ(response.summary().triangles(), mesh->num_triangles());
    double total = 0;
    for (const v1::StageTiming& t : response.timings()) {
      total += t.elapsed().seconds() + t.elapsed().nanos() * 1e-9;
    }
    std::cout << "[ ingest ] " << name << ": " << response.summary().key_frames()
              << " key frames; read + encode " << absl::ToDoubleSeconds(ingest_start - read_start)
              << " s, ingest " << absl::ToDoubleSeconds(absl::Now() - ingest_start)
              << " s (server stages " << total << " s)\n";
    ids.push_back(response.animation_id());
  }
  for (size_t q = 0; q < ids.size(); ++q) {
    const absl::Time query_start = absl::Now();
    v1::QueryResponse response;
    const grpc::Status status = QueryById(*stub_, ids[q], 3, &response);
    ASSERT_THAT(status, IsOk());
    ExpectTargetFirstWithRhoOne(response, ids[q]);
    std::cout << "[ query ] " << names[q] << " ("
              << absl::ToDoubleSeconds(absl::Now() - query_start) << " s):";
    for (const v1::QueryResult& r : response.results()) {
      std::cout << " " << r.name() << " (score " << r.score() << ", rho " << r.rho() << ")";
    }
    std::cout << "\n";
    // Motion, not shape: the same horse collapsing is not what gallops most like it (the
    // bouncing cow is: under the fused default and this three-animation model, rho 0.68 against
    // 0.33 when last measured; the histograms alone prefer the collapse).
    if (names[q] == "horse-gallop") {
      ASSERT_EQ(response.results_size(), 3);
      EXPECT_EQ(response.results(1).name(), "pcow");
    }
  }
}

}  // namespace
}  // namespace gallop::testing
