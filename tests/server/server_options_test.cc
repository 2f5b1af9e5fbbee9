#include "server/server_options.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>

#include <CLI/CLI.hpp>

#include "tests/cli_parse.h"
#include "tests/test_support.h"

namespace gallop::server {
namespace {

using ::gallop::testing::IsOk;
using ::gallop::testing::StatusIs;
using ::testing::HasSubstr;

absl::Status Parse(std::vector<std::string> args, ServerOptions* options) {
  CLI::App app;
  AddServerFlags(&app, options);
  args.insert(args.begin(), "gallopd");
  if (absl::Status s = testing::ParseCommandLine(app, args); !s.ok()) return s;
  return ValidateServerOptions(*options);
}

TEST(ServerOptionsTest, DefaultsAreTheDocumentedOnes) {
  ServerOptions o;
  ASSERT_THAT(Parse({}, &o), IsOk());
  EXPECT_EQ(o.listen, "127.0.0.1:50051");
  EXPECT_EQ(o.db, "./var/gallop.db");
  EXPECT_EQ(o.retrain_factor, 2);
  EXPECT_EQ(o.min_train_animations, 2);
  EXPECT_EQ(o.max_concurrent_uploads, 32);
  EXPECT_EQ(o.max_buffered_bytes, int64_t{2} << 30);
  EXPECT_EQ(o.upload_idle_timeout_seconds, 30);
  EXPECT_EQ(o.max_server_threads, 128);
  EXPECT_EQ(o.keepalive_seconds, 120);
}

TEST(ServerOptionsTest, FlagsWinOverEnvironmentWhichWinsOverDefaults) {
  setenv("GALLOP_DB", "/tmp/from-env.db", 1);
  setenv("GALLOP_LISTEN", "0.0.0.0:7000", 1);
  ServerOptions o;
  ASSERT_THAT(Parse({"--listen", "127.0.0.1:0", "--max-frames=50"}, &o), IsOk());
  unsetenv("GALLOP_DB");
  unsetenv("GALLOP_LISTEN");
  EXPECT_EQ(o.db, "/tmp/from-env.db");
  EXPECT_EQ(o.listen, "127.0.0.1:0");
  EXPECT_EQ(o.limits.max_frames, 50);
}

TEST(ServerOptionsTest, OutOfRangeValuesNameTheFlag) {
  const struct {
    std::vector<std::string> args;
    std::string flag;
  } cases[] = {
      {{"--threads=-1"}, "--threads"},
      {{"--max-frames=1"}, "--max-frames"},
      {{"--max-vertices=2"}, "--max-vertices"},
      {{"--max-message-bytes=0"}, "--max-message-bytes"},
      {{"--max-upload-bytes=0"}, "--max-upload-bytes"},
      {{"--max-voxels=0"}, "--max-voxels"},
      {{"--max-concurrent-uploads=0"}, "--max-concurrent-uploads"},
      {{"--max-buffered-bytes=0"}, "--max-buffered-bytes"},
      {{"--upload-idle-timeout=0"}, "--upload-idle-timeout"},
      {{"--max-server-threads=3"}, "--max-server-threads"},
      {{"--keepalive-time=0.5"}, "--keepalive-time"},
      {{"--retrain-factor=1"}, "--retrain-factor"},
      {{"--retrain-factor=-2"}, "--retrain-factor"},
      {{"--min-train-animations=1"}, "--min-train-animations"},
      {{"--tls-cert=cert.pem"}, "--tls-key"},
      {{"--shutdown-grace=-1"}, "--shutdown-grace"},
      {{"--method=fastest"}, "--method"},
      {{"--method-option=no_such_key=1"}, "--method-option"},
      {{"--method-option=tau_s=7"}, "--method-option"},
      {{"--method-option=histogram_weight=2"}, "--method-option"},
  };
  for (const auto& c : cases) {
    ServerOptions o;
    const absl::Status s = Parse(c.args, &o);
    EXPECT_THAT(s, StatusIs(absl::StatusCode::kInvalidArgument)) << c.flag;
    EXPECT_THAT(s.message(), HasSubstr(c.flag));
  }
  ServerOptions off;
  EXPECT_THAT(Parse({"--retrain-factor=0"}, &off), IsOk());
}

TEST(ServerOptionsTest, MethodOptionsOverrideThePreset) {
  ServerOptions o;
  ASSERT_THAT(
      Parse({"--method=thesis", "--method-option", "tau_s=0.25", "--method-option=num_clusters=5"},
            &o),
      IsOk());
  absl::StatusOr<MethodOptions> method = ResolveMethod(o);
  ASSERT_THAT(method, IsOk());
  EXPECT_EQ(method->name, "custom");
  EXPECT_EQ(method->analysis.spatiotemporal.tau_s, 0.25);
  EXPECT_EQ(method->model.num_clusters, 5);
}

}  // namespace
}  // namespace gallop::server
