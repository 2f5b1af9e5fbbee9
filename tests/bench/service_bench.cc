// End-to-end figures of gallopd over loopback (not run in CI; prints a table):
// 1. Ingest of horse-gallop (48 frames, 16843 triangles; Sumner & Popovic 2004), lossless
//    Draco, client wall time from the first message to the response, against the in-process
//    DecodeDracoFrames() time of the same frames (the floor measured in "Core analysis").
// 2. Query latency (stored id, top 10) over the whole corpus, one client and eight concurrent
//    clients, and the server's start-up time on it. The corpus is the synthetic library and the
//    shared data's real clips, analysed and labelled by a real server, plus --corpus synthetic
//    rows with their statistics (synthetic_corpus.h); or a database bulk_corpus wrote.
// 3. Peak server memory (VmHWM of the gallopd process).
// Usage: service_bench [--corpus N] [--queries N] [--repeats N] [--method NAME] [--ingest-only]
//                      [--db postgresql://...] [--prepared-db DB].
// --method is the servers' method preset (default: gallopd's). Needs the shared data for part 1.
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/io/draco_frames.h"
#include "core/io/pc2.h"
#include "core/method.h"
#include "core/similarity/alignment.h"
#include "core/similarity/motion_model.h"
#include "storage/open_store.h"
#include "tests/bench/bench_stats.h"
#include "tests/bench/corpus_seed.h"
#include "tests/bench/synthetic_corpus.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using bench::Percentile;

using Clock = std::chrono::steady_clock;

double Ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

std::unique_ptr<testing::GallopdProcess> Start(const std::string& db,
                                               std::vector<std::string> args = {}) {
  testing::GallopdOptions options;
  options.db = db;
  options.args = std::move(args);
  std::string error;
  auto server = testing::GallopdProcess::Start(GALLOPD_PATH, options, &error);
  if (server == nullptr) std::fprintf(stderr, "gallopd did not start: %s\n", error.c_str());
  return server;
}

double SelfCpuMs() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const auto ms = [](const timeval& t) { return t.tv_sec * 1e3 + t.tv_usec / 1e3; };
  return ms(usage.ru_utime) + ms(usage.ru_stime);
}

double StageSeconds(const v1::IngestResponse& r, const std::string& stage) {
  for (const v1::StageTiming& t : r.timings()) {
    if (t.stage() == stage) return t.elapsed().seconds() + t.elapsed().nanos() * 1e-9;
  }
  return 0;
}

void IngestBench(int repeats, const std::string& method) {
  const auto dir = testing::SharedDataDir();
  if (!dir) {
    std::printf("ingest: skipped (no shared data)\n");
    return;
  }
  absl::StatusOr<DeformingMesh> horse = ReadObjPc2(*dir / "horse-gallop.obj");
  if (!horse.ok()) return;
  const std::vector<std::string> frames = *EncodeDracoFrames(*horse);
  size_t bytes = 0;
  for (const std::string& f : frames) bytes += f.size();
  std::vector<double> decode;
  const double decode_cpu_start = SelfCpuMs();
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = Clock::now();
    absl::StatusOr<DeformingMesh> decoded = DecodeDracoFrames(frames);
    decode.push_back(Ms(Clock::now() - t0));
    if (!decoded.ok()) return;
  }
  const double decode_cpu = (SelfCpuMs() - decode_cpu_start) / repeats;
  std::vector<std::string> args;
  if (!method.empty()) args.push_back("--method=" + method);
  auto server = Start(":memory:", args);
  if (server == nullptr) return;
  auto stub = server->NewStub();
  std::vector<double> e2e, server_decode, server_total;
  const double server_cpu_start = server->CpuMs();
  const double client_cpu_start = SelfCpuMs();
  for (int r = 0; r < repeats; ++r) {
    v1::IngestResponse response;
    const auto t0 = Clock::now();
    const grpc::Status status = testing::IngestFrames(*stub, "horse-gallop", {}, frames, &response);
    e2e.push_back(Ms(Clock::now() - t0));
    if (!status.ok() || response.already_existed()) {
      std::fprintf(stderr, "ingest failed: %s\n", status.error_message().c_str());
      return;
    }
    double total = 0;
    for (const v1::StageTiming& t : response.timings()) {
      total += t.elapsed().seconds() + t.elapsed().nanos() * 1e-9;
    }
    server_decode.push_back(1000 * StageSeconds(response, "decode"));
    server_total.push_back(1000 * total);
    if (r == 0) {
      std::printf("ingest stages (first run):");
      for (const v1::StageTiming& t : response.timings()) {
        std::printf(" %s %.1f ms,", t.stage().c_str(),
                    1000 * (t.elapsed().seconds() + t.elapsed().nanos() * 1e-9));
      }
      std::printf("\n");
    }
    grpc::ClientContext context;
    v1::DeleteAnimationRequest del;
    del.set_id(response.animation_id());
    v1::DeleteAnimationResponse deleted;
    stub->DeleteAnimation(&context, del, &deleted);  // so the next upload is new content
  }
  // Includes the deletes between uploads, which are small next to an ingest.
  const double server_cpu = (server->CpuMs() - server_cpu_start) / repeats;
  const double client_cpu = (SelfCpuMs() - client_cpu_start) / repeats;
  const long cores = std::max(1L, sysconf(_SC_NPROCESSORS_ONLN));
  const double floor = Percentile(decode, 0.5);
  const double end_to_end = Percentile(e2e, 0.5);
  std::printf(
      "horse-gallop: %zu frames, %.1f MB lossless Draco\n"
      "  DecodeDracoFrames in process  median %.1f ms (min %.1f)\n"
      "  server 'decode' stage         median %.1f ms\n"
      "  server stages total           median %.1f ms\n"
      "  end-to-end ingest (loopback)  median %.1f ms (min %.1f), %.2fx the decode floor "
      "(+%.0f%%)\n"
      "  peak server RSS after %d ingests: %.1f MB\n"
      "  CPU per ingest: server %.1f ms, client %.1f ms (in-process decode: %.1f ms CPU); on\n"
      "  %ld cores the server's CPU alone needs >= %.1f ms of wall time, %.2fx the floor\n",
      frames.size(), bytes / 1e6, floor, Percentile(decode, 0), Percentile(server_decode, 0.5),
      Percentile(server_total, 0.5), end_to_end, Percentile(e2e, 0), end_to_end / floor,
      100 * (end_to_end - floor) / floor, repeats, server->PeakRssKb() / 1024.0, server_cpu,
      client_cpu, decode_cpu, cores, server_cpu / static_cast<double>(cores),
      server_cpu / static_cast<double>(cores) / floor);
  // The server's own log lines for the ingests (receive time, stage detail).
  const std::string log = server->Log();
  for (size_t at = log.find(" Ingest "); at != std::string::npos;
       at = log.find(" Ingest ", at + 1)) {
    const size_t begin = log.rfind('\n', at) + 1;
    std::printf("  server log: %s\n", log.substr(begin, log.find('\n', at) - begin).c_str());
  }
  stub.reset();
  server->Stop();
}

// The query benchmark's database: `prepared` as it is (a bulk_corpus database), or a fresh one
// (`db_argument`, an empty postgresql:// database, or a new SQLite file in `dir`) seeded by a
// real server with the synthetic library and the shared data's real clips, plus `corpus`
// synthetic rows modelled on them. Empty on failure.
std::string PrepareDatabase(const std::string& prepared, const std::string& db_argument, int corpus,
                            const std::vector<std::string>& method_args,
                            const testing::TempDir& dir) {
  if (!prepared.empty()) return prepared;
  const std::string db = db_argument.empty() ? (dir.path() / "bench.db").string() : db_argument;
  if (absl::Status s =
          bench::SeedWithRealAnalyses(GALLOPD_PATH, db, method_args, testing::SharedDataDir());
      !s.ok()) {
    std::fprintf(stderr, "seed: %s\n", s.ToString().c_str());
    return "";
  }
  // Durable commits, as a server's: the time per insert printed below is a backend figure
  // (docs/benchmarks.md#storage-backends). bulk_corpus writes larger corpora without them.
  absl::StatusOr<storage::OpenedStore> opened = storage::OpenStore(db);
  if (!opened.ok()) return "";
  absl::StatusOr<bench::CorpusStatistics> stats = bench::FitCorpusStatistics(*opened->store);
  absl::StatusOr<int64_t> stored = opened->store->CountAnimations();
  if (!stats.ok() || !stored.ok()) return "";
  const auto t0 = Clock::now();
  if (absl::Status s = bench::WriteCorpus(*opened->store, *stats, /*seed=*/1, *stored, corpus);
      !s.ok() || !opened->store->Close().ok()) {
    std::fprintf(stderr, "could not synthesise the corpus: %s\n", s.ToString().c_str());
    return "";
  }
  const double seconds = Ms(Clock::now() - t0) / 1000;
  std::printf("synthesised %d animations in %.1f s (%.2f ms each)\n", corpus, seconds,
              corpus > 0 ? 1000 * seconds / corpus : 0.0);
  return db;
}

// `prepared`: an existing benchmark database; otherwise see PrepareDatabase.
void QueryBench(int corpus, int queries, const std::string& method, const std::string& db_argument,
                const std::string& prepared) {
  testing::TempDir dir;
  std::vector<std::string> method_args;
  if (!method.empty()) method_args.push_back("--method=" + method);
  const std::string db = PrepareDatabase(prepared, db_argument, corpus, method_args, dir);
  if (db.empty()) return;
  int64_t stored = 0;
  {
    absl::StatusOr<storage::OpenedStore> opened = storage::OpenStore(db);
    if (!opened.ok()) return;
    absl::StatusOr<int64_t> count = opened->store->CountAnimations();
    if (!count.ok()) return;
    stored = *count;
  }
  const auto start = Clock::now();
  method_args.push_back("--retrain-factor=0");
  auto server = Start(db, method_args);
  if (server == nullptr) return;
  std::printf("server start with %lld stored animations: %.0f ms (to SERVING)\n",
              static_cast<long long>(stored), Ms(Clock::now() - start));
  const int64_t max_id = stored;
  const auto run = [&](int clients) {
    std::vector<std::vector<double>> latencies(clients);
    std::vector<std::thread> threads;
    const auto t0 = Clock::now();
    for (int c = 0; c < clients; ++c) {
      threads.emplace_back([&, c] {
        auto stub = server->NewStub();
        std::mt19937 rng(c + 1);
        std::uniform_int_distribution<int64_t> id(1, max_id);
        v1::QueryResponse warm;
        testing::QueryById(*stub, 1, 10, &warm);
        for (int q = 0; q < queries / clients; ++q) {
          v1::QueryResponse r;
          const auto q0 = Clock::now();
          const grpc::Status status = testing::QueryById(*stub, id(rng), 10, &r);
          latencies[c].push_back(Ms(Clock::now() - q0));
          if (!status.ok()) std::fprintf(stderr, "query: %s\n", status.error_message().c_str());
        }
      });
    }
    for (std::thread& t : threads) t.join();
    const double wall = Ms(Clock::now() - t0);
    std::vector<double> all;
    for (const auto& l : latencies) all.insert(all.end(), l.begin(), l.end());
    std::printf(
        "  %d client(s): %zu queries, p50 %.2f ms, p99 %.2f ms, max %.2f ms, %.0f queries/s\n",
        clients, all.size(), Percentile(all, 0.5), Percentile(all, 0.99), Percentile(all, 1),
        all.size() / (wall / 1000));
  };
  std::printf("query by stored id, top 10, %lld candidates:\n", static_cast<long long>(max_id));
  run(1);
  run(8);
  std::printf("  peak server RSS: %.1f MB\n", server->PeakRssKb() / 1024.0);
  server->Stop();
}

}  // namespace
}  // namespace gallop

int main(int argc, char** argv) {
  int corpus = 10000, queries = 2000, repeats = 5;
  std::string method, db, prepared;
  bool ingest_only = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--ingest-only") == 0) {
      ingest_only = true;
      continue;
    }
    if (i + 1 >= argc) break;
    if (std::strcmp(argv[i], "--corpus") == 0) corpus = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--queries") == 0) queries = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--repeats") == 0) repeats = std::atoi(argv[i + 1]);
    if (std::strcmp(argv[i], "--method") == 0) method = argv[i + 1];
    if (std::strcmp(argv[i], "--db") == 0) db = argv[i + 1];
    if (std::strcmp(argv[i], "--prepared-db") == 0) prepared = argv[i + 1];
    ++i;
  }
  gallop::IngestBench(repeats, method);
  if (!ingest_only) gallop::QueryBench(corpus, queries, method, db, prepared);
  return 0;
}
