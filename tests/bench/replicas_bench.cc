// Figures of gallopd replicas on one PostgreSQL database (not run in CI; prints a table):
// 1. Ingest throughput with 1, 2 and 3 replicas on a fresh database each: the same distinct
//    synthetic uploads (16 frames) sent by two clients per replica, each client to its own
//    replica, and the server CPU (user + system, every replica summed) per ingest.
// 2. Query latency (stored id, top 10) through nginx (deploy/nginx-grpc.conf, its upstream
//    pointed at two replicas) against the same query sent to a replica directly.
// 3. Visibility delay: from the response of an ingest on replica A to the first query answer of
//    replica B that ranks the new animation (B polled back to back), p50 / p99.
// Starts its own PostgreSQL (tests/postgres_server.h) and nginx (/usr/sbin/nginx).
// Usage: replicas_bench [--uploads N] [--queries N] [--visibility N]
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "core/synthetic/library.h"
#include "tests/bench/bench_stats.h"
#include "tests/postgres_server.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using bench::Percentile;

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

// `count` distinct uploads: the small library's bodies and motions under successive seeds.
std::vector<testing::SyntheticUpload> DistinctUploads(int count) {
  std::vector<testing::SyntheticUpload> out;
  for (uint64_t seed = 1; static_cast<int>(out.size()) < count; ++seed) {
    synthetic::LibraryOptions options;
    options.frames = 16;
    options.seed = seed;
    options.bodies = {"pony", "greyhound", "giraffe"};
    options.motions = {synthetic::Motion::kWalk, synthetic::Motion::kGallop,
                       synthetic::Motion::kJump, synthetic::Motion::kHeadNod};
    for (testing::SyntheticUpload& u : testing::EncodeSyntheticLibrary(options)) {
      u.name = absl::StrCat(u.name, "-", seed);
      if (static_cast<int>(out.size()) < count) out.push_back(std::move(u));
    }
  }
  return out;
}

std::vector<std::unique_ptr<testing::GallopdProcess>> StartReplicas(const std::string& db, int n,
                                                                    int min_train) {
  std::vector<std::unique_ptr<testing::GallopdProcess>> replicas;
  for (int i = 0; i < n; ++i) {
    testing::GallopdOptions options;
    options.db = db;
    options.args = {absl::StrCat("--min-train-animations=", min_train), "--retrain-factor=0",
                    "--log-level=warn"};
    std::string error;
    auto server = testing::GallopdProcess::Start(GALLOPD_PATH, options, &error);
    if (server == nullptr) {
      std::fprintf(stderr, "gallopd did not start: %s\n", error.c_str());
      return {};
    }
    replicas.push_back(std::move(server));
  }
  return replicas;
}

void IngestThroughput(testing::PostgresServer& pg,
                      const std::vector<testing::SyntheticUpload>& uploads) {
  std::printf("ingest throughput (%zu distinct uploads, 16 frames, 2 clients per replica):\n",
              uploads.size());
  for (int n = 1; n <= 3; ++n) {
    absl::StatusOr<std::string> db = pg.CreateDatabase();
    if (!db.ok()) return;
    // No training during the run: every replica spends its CPU on ingests.
    auto replicas = StartReplicas(*db, n, 1000000);
    if (replicas.empty()) return;
    std::vector<double> cpu0;
    for (const auto& r : replicas) cpu0.push_back(r->CpuMs());
    std::atomic<size_t> next{0};
    std::atomic<int> failed{0};
    std::vector<std::thread> clients;
    const auto t0 = Clock::now();
    for (int c = 0; c < 2 * n; ++c) {
      clients.emplace_back([&, c] {
        auto stub = replicas[c % n]->NewStub();
        for (size_t i = next++; i < uploads.size(); i = next++) {
          v1::IngestResponse response;
          if (!testing::IngestFrames(*stub, uploads[i].name, {}, uploads[i].frames, &response)
                   .ok()) {
            ++failed;
          }
        }
      });
    }
    for (std::thread& t : clients) t.join();
    const double wall = Ms(Clock::now() - t0);
    double cpu = 0;
    for (int i = 0; i < n; ++i) cpu += replicas[i]->CpuMs() - cpu0[i];
    std::printf("  %d replica(s): %.2f ingests/s, server CPU %.0f ms per ingest, %d failed\n", n,
                uploads.size() / (wall / 1000), cpu / uploads.size(), failed.load());
    for (auto& r : replicas) r->Stop();
  }
}

// deploy/nginx-grpc.conf with its upstream servers, port and paths for this run.
std::string BalancerConfig(const std::vector<std::string>& upstreams, int port,
                           const std::string& dir) {
  std::ifstream in(std::string(GALLOP_SOURCE_DIR) + "/deploy/nginx-grpc.conf");
  std::stringstream text;
  text << in.rdbuf();
  std::string out;
  for (absl::string_view line : absl::StrSplit(text.str(), '\n')) {
    const std::string trimmed(absl::StripLeadingAsciiWhitespace(line));
    if (absl::StartsWith(trimmed, "server gallopd-")) continue;
    if (absl::StartsWith(trimmed, "listen 50051")) {
      absl::StrAppend(&out, "    listen 127.0.0.1:", port, " http2;\n");
    } else if (absl::StartsWith(trimmed, "client_body_temp_path")) {
      absl::StrAppend(&out, "  client_body_temp_path ", dir, "/body;\n");
    } else {
      absl::StrAppend(&out, line, "\n");
    }
    if (trimmed == "least_conn;") {
      for (const std::string& u : upstreams) absl::StrAppend(&out, "    server ", u, ";\n");
    }
  }
  absl::StrAppend(&out, "pid ", dir, "/nginx.pid;\n");
  return out;
}

void QueriesAndVisibility(testing::PostgresServer& pg,
                          const std::vector<testing::SyntheticUpload>& uploads, int queries,
                          int visibility) {
  absl::StatusOr<std::string> db = pg.CreateDatabase();
  if (!db.ok()) return;
  const int corpus = 12;
  auto replicas = StartReplicas(*db, 2, corpus);
  if (replicas.empty()) return;
  auto a = replicas[0]->NewStub();
  auto b = replicas[1]->NewStub();
  for (int i = 0; i < corpus; ++i) {
    v1::IngestResponse r;
    if (!testing::IngestFrames(*a, uploads[i].name, {}, uploads[i].frames, &r).ok()) return;
  }
  for (auto* stub : {a.get(), b.get()}) {  // both wait for the first model
    v1::QueryResponse r;
    while (!testing::QueryById(*stub, 1, 1, &r).ok())
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }

  testing::TempDir dir;
  const int port = testing::FreeLoopbackPort();
  {
    std::ofstream conf(dir.path() / "nginx.conf");
    conf << BalancerConfig({replicas[0]->address(), replicas[1]->address()}, port,
                           dir.path().string());
  }
  const std::string nginx =
      absl::StrCat("/usr/sbin/nginx -p ", dir.path().string(), " -c ",
                   (dir.path() / "nginx.conf").string(), " 2>", (dir.path() / "error.log").string(),
                   " & echo $! >", (dir.path() / "launcher.pid").string());
  if (std::system(nginx.c_str()) != 0) return;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  auto channel =
      grpc::CreateChannel(absl::StrCat("127.0.0.1:", port), grpc::InsecureChannelCredentials());
  auto balanced = v1::Motion::NewStub(channel);
  const auto latency = [&](v1::Motion::Stub& stub, const char* what) {
    std::vector<double> ms;
    v1::QueryResponse warm;
    testing::QueryById(stub, 1, 10, &warm);
    for (int q = 0; q < queries; ++q) {
      v1::QueryResponse r;
      const auto q0 = Clock::now();
      const grpc::Status status = testing::QueryById(stub, 1 + q % corpus, 10, &r);
      ms.push_back(Ms(Clock::now() - q0));
      if (!status.ok()) std::fprintf(stderr, "%s: %s\n", what, status.error_message().c_str());
    }
    std::printf("  %s: %d queries, p50 %.2f ms, p99 %.2f ms\n", what, queries, Percentile(ms, 0.5),
                Percentile(ms, 0.99));
  };
  std::printf("query by stored id, top 10, %d candidates, one client:\n", corpus);
  latency(*balanced, "through nginx (2 replicas)");
  latency(*a, "to one replica directly");

  std::vector<double> delays;
  for (int i = 0; i < visibility && corpus + i < static_cast<int>(uploads.size()); ++i) {
    const testing::SyntheticUpload& u = uploads[corpus + i];
    v1::IngestResponse stored;
    if (!testing::IngestFrames(*a, u.name, {}, u.frames, &stored).ok()) break;
    const auto t0 = Clock::now();
    while (Ms(Clock::now() - t0) < 30000) {
      v1::QueryResponse r;
      if (!testing::QueryById(*b, 1, 1000, &r).ok()) continue;
      const bool seen = std::any_of(r.results().begin(), r.results().end(), [&](const auto& x) {
        return x.animation_id() == stored.animation_id();
      });
      if (seen) break;
    }
    delays.push_back(Ms(Clock::now() - t0));
  }
  if (!delays.empty()) {
    std::printf(
        "visibility on replica B after an ingest's response from A: %zu ingests, p50 "
        "%.1f ms, p99 %.1f ms, max %.1f ms\n",
        delays.size(), Percentile(delays, 0.5), Percentile(delays, 0.99), Percentile(delays, 1));
  }
  // nginx exits on SIGQUIT (graceful) sent to its master by the pid it wrote.
  const std::string stop = absl::StrCat("kill -QUIT $(cat ", (dir.path() / "nginx.pid").string(),
                                        ") 2>/dev/null; sleep 0.5");
  (void)std::system(stop.c_str());
  a.reset();
  b.reset();
  for (auto& r : replicas) r->Stop();
}

}  // namespace
}  // namespace gallop

int main(int argc, char** argv) {
  int uploads = 36, queries = 200, visibility = 40;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--uploads") == 0) uploads = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--queries") == 0) queries = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--visibility") == 0) visibility = std::atoi(argv[i + 1]);
  }
  absl::StatusOr<gallop::testing::PostgresServer*> pg = gallop::testing::PostgresServer::Shared();
  if (!pg.ok()) {
    std::fprintf(stderr, "no PostgreSQL: %s\n", std::string(pg.status().message()).c_str());
    return 1;
  }
  const auto all = gallop::DistinctUploads(std::max(uploads, 12 + visibility));
  const std::vector<gallop::testing::SyntheticUpload> timed(all.begin(), all.begin() + uploads);
  gallop::IngestThroughput(**pg, timed);
  gallop::QueriesAndVisibility(**pg, all, queries, visibility);
  return 0;
}
