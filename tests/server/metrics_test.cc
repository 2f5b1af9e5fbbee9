// ServerMetrics' text (the exposition format prometheus-cpp's TextSerializer writes, as a
// scraper reads it), the --metrics-listen exposure rule, and MetricsEndpoint over a real
// loopback socket.
#include "server/metrics.h"

#include <gtest/gtest.h>

#include <string>

#include "server/auth_flags.h"
#include "server/metrics_endpoint.h"
#include "server/server_options.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::HttpGetLoopback;
using ::gallop::testing::HttpResponse;
using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;
using ::testing::Not;

// The lines of family `name` in `text`: from its "# HELP" line up to the next family's.
std::string FamilyText(const std::string& text, const std::string& name) {
  const size_t start = text.find("# HELP " + name + " ");
  if (start == std::string::npos) return "";
  const size_t end = text.find("# HELP ", start + 1);
  return text.substr(start, end == std::string::npos ? std::string::npos : end - start);
}

TEST(ServerMetricsTest, RendersRpcCountsByRpcAndStatusCodeSortedByLabels) {
  ServerMetrics metrics("1.2.3", 1700000000);
  metrics.ObserveRpc("Ingest", absl::StatusCode::kOk, 0.5);
  metrics.ObserveRpc("Ingest", absl::StatusCode::kOk, 0.25);
  metrics.ObserveRpc("ListAnimations", absl::StatusCode::kOk, 0.001);
  metrics.ObserveRpc("GetAnimation", absl::StatusCode::kNotFound, 0.001);
  EXPECT_EQ(FamilyText(metrics.RenderText(), "gallop_rpc_requests_total"),
            "# HELP gallop_rpc_requests_total gallop.v1.Motion rpcs finished, by rpc and status "
            "code\n"
            "# TYPE gallop_rpc_requests_total counter\n"
            "gallop_rpc_requests_total{code=\"NOT_FOUND\",rpc=\"GetAnimation\"} 1\n"
            "gallop_rpc_requests_total{code=\"OK\",rpc=\"Ingest\"} 2\n"
            "gallop_rpc_requests_total{code=\"OK\",rpc=\"ListAnimations\"} 1\n");
}

TEST(ServerMetricsTest, RendersBuildInfoAndStartTimeBeforeAnyRpc) {
  ServerMetrics metrics("1.2.3", 1700000000.5);
  const std::string text = metrics.RenderText();
  EXPECT_EQ(FamilyText(text, "gallop_build_info"),
            "# HELP gallop_build_info Always 1; the label names the gallopd version\n"
            "# TYPE gallop_build_info gauge\n"
            "gallop_build_info{version=\"1.2.3\"} 1\n");
  EXPECT_EQ(FamilyText(text, "process_start_time_seconds"),
            "# HELP process_start_time_seconds Start time of the process since the Unix epoch, "
            "in seconds\n"
            "# TYPE process_start_time_seconds gauge\n"
            "process_start_time_seconds 1700000000.5\n");
}

TEST(ServerMetricsTest, HistogramBucketsAreCumulativeWithSumAndCount) {
  ServerMetrics metrics("1", 0);
  metrics.ObserveRpc("Query", absl::StatusCode::kOk, 0.003);
  metrics.ObserveRpc("Query", absl::StatusCode::kOk, 0.2);
  metrics.ObserveRpc("Query", absl::StatusCode::kInvalidArgument, 500);
  EXPECT_EQ(FamilyText(metrics.RenderText(), "gallop_rpc_duration_seconds"),
            "# HELP gallop_rpc_duration_seconds Seconds from an rpc's start to its status, by rpc\n"
            "# TYPE gallop_rpc_duration_seconds histogram\n"
            "gallop_rpc_duration_seconds_count{rpc=\"Query\"} 3\n"
            "gallop_rpc_duration_seconds_sum{rpc=\"Query\"} 500.203\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"0.001\"} 0\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"0.0025\"} 0\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"0.005\"} 1\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"0.01\"} 1\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"0.025\"} 1\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"0.05\"} 1\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"0.1\"} 1\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"0.25\"} 2\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"0.5\"} 2\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"1\"} 2\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"2.5\"} 2\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"5\"} 2\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"10\"} 2\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"30\"} 2\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"60\"} 2\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"120\"} 2\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"300\"} 2\n"
            "gallop_rpc_duration_seconds_bucket{rpc=\"Query\",le=\"+Inf\"} 3\n");
}

TEST(ServerMetricsTest, EscapesQuotesBackslashesAndNewlinesInLabelValues) {
  ServerMetrics metrics("1", 0);
  metrics.ObserveIngestStage("a\"b\\c\nd", 0.01);
  EXPECT_THAT(FamilyText(metrics.RenderText(), "gallop_ingest_stage_seconds"),
              HasSubstr("gallop_ingest_stage_seconds_count{stage=\"a\\\"b\\\\c\\nd\"} 1\n"));
}

TEST(ServerMetricsTest, CountsSlotWaitsAndIngestStages) {
  ServerMetrics metrics("1", 0);
  metrics.ObserveSlotWait(0.0);
  metrics.ObserveSlotWait(2);
  metrics.ObserveIngestStage("decode", 0.5);
  metrics.ObserveIngestStage("store", 0.01);
  metrics.ObserveIngestStage("store", 0.02);
  const std::string text = metrics.RenderText();
  EXPECT_THAT(text, HasSubstr("gallop_compute_slot_wait_seconds_count 2\n"));
  EXPECT_THAT(text, HasSubstr("gallop_compute_slot_wait_seconds_bucket{le=\"1\"} 1\n"));
  EXPECT_THAT(text, HasSubstr("gallop_ingest_stage_seconds_count{stage=\"decode\"} 1\n"));
  EXPECT_THAT(text, HasSubstr("gallop_ingest_stage_seconds_count{stage=\"store\"} 2\n"));
}

TEST(ServerMetricsTest, ServingGaugesAppearOnlyWhileASourceIsSet) {
  ServerMetrics metrics("1", 0);
  EXPECT_THAT(metrics.RenderText(), Not(HasSubstr("gallop_model_version")));
  int scrapes = 0;
  metrics.SetServingGauges([&scrapes] {
    ++scrapes;
    return ServingGauges{
        .compute_slots_in_use = 1, .compute_slots = 4, .animations_stored = 12, .model_version = 3};
  });
  const std::string text = metrics.RenderText();
  EXPECT_EQ(scrapes, 1);
  EXPECT_EQ(FamilyText(text, "gallop_model_version"),
            "# HELP gallop_model_version Version of the active model, 0 while none is trained\n"
            "# TYPE gallop_model_version gauge\n"
            "gallop_model_version 3\n");
  EXPECT_THAT(text, HasSubstr("\ngallop_compute_slots_in_use 1\n"));
  EXPECT_THAT(text, HasSubstr("\ngallop_compute_slots 4\n"));
  EXPECT_THAT(text, HasSubstr("\ngallop_animations_stored 12\n"));
  metrics.SetServingGauges(nullptr);
  EXPECT_THAT(metrics.RenderText(), Not(HasSubstr("gallop_model_version")));
}

TEST(MetricsExposureTest, LoopbackOrAbsentMetricsListenNeedsNoFlag) {
  ServerOptions options;
  EXPECT_THAT(CheckMetricsExposure(options), IsOk());
  for (const char* address : {"127.0.0.1:9464", "localhost:9464", "[::1]:9464"}) {
    options.metrics_listen = address;
    EXPECT_THAT(CheckMetricsExposure(options), IsOk()) << address;
  }
}

TEST(MetricsExposureTest, NonLoopbackMetricsListenNeedsAllowRemote) {
  ServerOptions options;
  options.metrics_listen = "0.0.0.0:9464";
  // Protecting --listen does not protect the plain-HTTP endpoint.
  options.insecure = true;
  EXPECT_THAT(CheckMetricsExposure(options),
              StatusIs(absl::StatusCode::kFailedPrecondition, HasSubstr("--metrics-allow-remote")));
  options.metrics_allow_remote = true;
  EXPECT_THAT(CheckMetricsExposure(options), IsOk());
}

TEST(MetricsEndpointTest, ServesMetricsAtSlashMetricsAndNotFoundElsewhere) {
  const auto metrics = std::make_shared<ServerMetrics>("9.9.9", 0);
  metrics->ObserveRpc("GetModel", absl::StatusCode::kOk, 0.01);
  absl::StatusOr<std::unique_ptr<MetricsEndpoint>> endpoint =
      MetricsEndpoint::Start("127.0.0.1:0", metrics);
  ASSERT_THAT(endpoint, IsOk());
  ASSERT_GT((*endpoint)->port(), 0);
  absl::StatusOr<HttpResponse> scrape = HttpGetLoopback((*endpoint)->port(), "/metrics");
  ASSERT_THAT(scrape, IsOk());
  EXPECT_EQ(scrape->status, 200);
  EXPECT_THAT(scrape->body,
              HasSubstr("gallop_rpc_requests_total{code=\"OK\",rpc=\"GetModel\"} 1\n"));
  EXPECT_THAT(scrape->body, HasSubstr("gallop_build_info{version=\"9.9.9\"} 1\n"));
  absl::StatusOr<HttpResponse> other = HttpGetLoopback((*endpoint)->port(), "/other");
  ASSERT_THAT(other, IsOk());
  EXPECT_EQ(other->status, 404);
}

TEST(MetricsEndpointTest, APortInUseIsUnavailableNamingTheAddress) {
  const auto metrics = std::make_shared<ServerMetrics>("1", 0);
  absl::StatusOr<std::unique_ptr<MetricsEndpoint>> first =
      MetricsEndpoint::Start("127.0.0.1:0", metrics);
  ASSERT_THAT(first, IsOk());
  const std::string taken = "127.0.0.1:" + std::to_string((*first)->port());
  EXPECT_THAT(MetricsEndpoint::Start(taken, metrics),
              StatusIs(absl::StatusCode::kUnavailable, HasSubstr(taken)));
}

}  // namespace
}  // namespace gallop::server
