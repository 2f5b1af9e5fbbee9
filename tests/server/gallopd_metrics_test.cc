// Integration tests of --metrics-listen: a real gallopd serves a few rpcs (ingests, a query, a
// failing lookup), then its Prometheus endpoint is scraped over a plain loopback socket and
// must show the counters moved with the rpc and code labels; the exposure rule refuses a
// non-loopback metrics address, also from a --config file.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop::testing {
namespace {

using ::testing::HasSubstr;

// The port of the "metrics listening on HOST:PORT" line in the server's log, 0 when absent.
int MetricsPort(const GallopdProcess& server) {
  std::smatch match;
  const std::string log = server.Log();
  if (!std::regex_search(log, match, std::regex("metrics listening on [^ ]*:([0-9]+)"))) return 0;
  return std::stoi(match[1].str());
}

// The value of the sample line `series` (name with labels, as rendered) in `text`; -1 when
// there is no such line.
double Sample(const std::string& text, const std::string& series) {
  const std::string prefix = "\n" + series + " ";
  const size_t at = ("\n" + text).find(prefix);
  if (at == std::string::npos) return -1;
  return std::stod(text.substr(at + prefix.size() - 1));
}

TEST(GallopdMetrics, ScrapeCountsRpcsByRpcAndCodeAndServesNothingElse) {
  GallopdOptions options;
  options.args = {"--metrics-listen=127.0.0.1:0", "--min-train-animations=2"};
  std::string error;
  std::unique_ptr<GallopdProcess> server = GallopdProcess::Start(GALLOPD_PATH, options, &error);
  ASSERT_NE(server, nullptr) << error;
  const int port = MetricsPort(*server);
  ASSERT_GT(port, 0) << server->Log();

  std::unique_ptr<v1::Motion::Stub> stub = server->NewStub();
  std::vector<int64_t> ids;
  for (int i = 0; i < 2; ++i) {
    const SyntheticUpload& u = SmallLibrary()[i];
    v1::IngestResponse response;
    const grpc::Status status = IngestFrames(*stub, u.name, {u.body}, u.frames, &response);
    ASSERT_THAT(status, IsOk());
    ids.push_back(response.animation_id());
  }
  v1::QueryResponse query;
  // Waits for the first model, trained in the background once two animations are stored.
  const grpc::Status queried = QueryById(*stub, ids[0], 5, &query);
  ASSERT_THAT(queried, IsOk());
  grpc::ClientContext context;
  v1::GetAnimationRequest missing;
  missing.set_id(999999);
  v1::Animation animation;
  ASSERT_EQ(stub->GetAnimation(&context, missing, &animation).error_code(), grpc::NOT_FOUND);
  grpc::ClientContext update_context;
  v1::UpdateAnimationRequest update;
  update.mutable_animation()->set_id(ids[0]);
  update.mutable_update_mask()->add_paths("tags");
  ASSERT_THAT(stub->UpdateAnimation(&update_context, update, &animation), IsOk());

  absl::StatusOr<HttpResponse> scrape = HttpGetLoopback(port, "/metrics");
  ASSERT_THAT(scrape, IsOk());
  ASSERT_EQ(scrape->status, 200);
  const std::string& text = scrape->body;
  EXPECT_EQ(Sample(text, "gallop_rpc_requests_total{code=\"OK\",rpc=\"Ingest\"}"), 2) << text;
  EXPECT_EQ(Sample(text, "gallop_rpc_requests_total{code=\"OK\",rpc=\"Query\"}"), 1);
  EXPECT_EQ(Sample(text, "gallop_rpc_requests_total{code=\"NOT_FOUND\",rpc=\"GetAnimation\"}"), 1);
  EXPECT_EQ(Sample(text, "gallop_rpc_requests_total{code=\"OK\",rpc=\"UpdateAnimation\"}"), 1);
  EXPECT_EQ(Sample(text, "gallop_rpc_duration_seconds_count{rpc=\"Ingest\"}"), 2);
  EXPECT_EQ(Sample(text, "gallop_rpc_duration_seconds_bucket{rpc=\"Ingest\",le=\"+Inf\"}"), 2);
  // Each new ingest waits for a compute slot once and records its stages.
  EXPECT_EQ(Sample(text, "gallop_compute_slot_wait_seconds_count"), 2);
  EXPECT_EQ(Sample(text, "gallop_ingest_stage_seconds_count{stage=\"store\"}"), 2);
  EXPECT_EQ(Sample(text, "gallop_animations_stored"), 2);
  EXPECT_GE(Sample(text, "gallop_model_version"), 1);
  EXPECT_EQ(Sample(text, "gallop_compute_slots_in_use"), 0);
  EXPECT_GE(Sample(text, "gallop_compute_slots"), 1);
  EXPECT_EQ(Sample(text, "gallop_build_info{version=\"" GALLOP_PROJECT_VERSION "\"}"), 1);
  EXPECT_GT(Sample(text, "process_start_time_seconds"), 1.6e9);

  absl::StatusOr<HttpResponse> other = HttpGetLoopback(port, "/");
  ASSERT_THAT(other, IsOk());
  EXPECT_EQ(other->status, 404);
  EXPECT_EQ(server->Stop(), 0);
}

TEST(GallopdMetrics, WithoutMetricsListenNoEndpointIsStarted) {
  std::string error;
  std::unique_ptr<GallopdProcess> server = GallopdProcess::Start(GALLOPD_PATH, {}, &error);
  ASSERT_NE(server, nullptr) << error;
  EXPECT_EQ(MetricsPort(*server), 0) << server->Log();
  EXPECT_EQ(server->Stop(), 0);
}

TEST(GallopdMetrics, NonLoopbackMetricsListenExitsTwoUnlessAllowedRemote) {
  TempDir dir;
  const auto run = [&](std::vector<std::string> args) {
    args.insert(args.end(), {"--listen", "127.0.0.1:0", "--db", ":memory:"});
    return RunCommand(GALLOPD_PATH, args, dir.path(), "timeout 60");
  };
  const CommandResult refused = run({"--metrics-listen", "0.0.0.0:0"});
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_THAT(refused.err, HasSubstr("--metrics-allow-remote"));
  EXPECT_EQ(refused.out.find("listening"), std::string::npos) << refused.out;

  const std::filesystem::path config = dir.path() / "gallopd.toml";
  std::ofstream(config) << "metrics-listen = \"0.0.0.0:0\"\n";
  const CommandResult from_config = run({"--config", config.string()});
  EXPECT_EQ(from_config.exit_code, 2);
  EXPECT_THAT(from_config.err, HasSubstr("--metrics-listen 0.0.0.0:0"));
}

TEST(GallopdMetrics, AllowRemoteFromTheConfigFileServesOnAWildcardAddress) {
  TempDir dir;
  const std::filesystem::path config = dir.path() / "gallopd.toml";
  std::ofstream(config) << "metrics-listen = \"0.0.0.0:0\"\nmetrics-allow-remote = true\n";
  GallopdOptions options;
  options.args = {"--config", config.string()};
  std::string error;
  std::unique_ptr<GallopdProcess> server = GallopdProcess::Start(GALLOPD_PATH, options, &error);
  ASSERT_NE(server, nullptr) << error;
  const int port = MetricsPort(*server);
  ASSERT_GT(port, 0) << server->Log();
  // Only loopback is ever dialled; the wildcard address includes it.
  absl::StatusOr<HttpResponse> scrape = HttpGetLoopback(port, "/metrics");
  ASSERT_THAT(scrape, IsOk());
  EXPECT_EQ(scrape->status, 200);
  EXPECT_THAT(scrape->body, HasSubstr("gallop_model_version 0\n"));
  EXPECT_EQ(server->Stop(), 0);
}

}  // namespace
}  // namespace gallop::testing
