// Load and soak of gallopd over loopback (a program, not a test; not run in CI). Starts a real
// gallopd on a temporary database file, preloads the small synthetic library (12 animations)
// and waits for its first model, then runs a mixed workload from N client threads, each on its
// own connection, for a set time:
//   ingest 15% (a distinct variant of the synthetic library; once --max-stored of them are stored,
//   an ingest turn deletes one instead), query by stored id 40% (top 10), query with an uploaded
//   animation 5%, list 25% (page of 50, half of them filtered by a tag), get 15%.
// Prints a progress line every --sample-seconds (calls and errors so far, server RSS, threads,
// open file descriptors from /proc/PID), then per call kind: calls, errors by status code, p50,
// p99 and max latency of the successful calls; and the resource samples at start, end and peak.
// Every status code is counted, RESOURCE_EXHAUSTED from the server's limits included.
// Usage: soak_bench [--clients N] [--seconds S] [--sample-seconds S] [--max-stored N]
//                   [--server-arg ARG]...
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/synthetic/library.h"
#include "tests/server/gallopd_harness.h"
#include "tests/test_support.h"

namespace gallop {
namespace {

using Clock = std::chrono::steady_clock;

struct SoakOptions {
  // Concurrent clients, in [1, 1024]. Default 8.
  int clients = 8;
  // Length of the mixed workload, seconds, >= 1. Default 60.
  int seconds = 60;
  // Interval of the progress lines, seconds, >= 1. Default 5.
  int sample_seconds = 5;
  // Uploads of the workload stored at once, in [1, 300]; beyond it ingest turns delete. Default
  // 200.
  int max_stored = 200;
  // Extra gallopd flags, e.g. limits.
  std::vector<std::string> server_args;
};

enum Kind { kIngest, kDelete, kQueryId, kQueryUpload, kList, kGet, kKinds };
constexpr const char* kKindNames[kKinds] = {"ingest",       "delete", "query_id",
                                            "query_upload", "list",   "get"};

const char* CodeName(grpc::StatusCode code) {
  static constexpr const char* kNames[] = {"OK",
                                           "CANCELLED",
                                           "UNKNOWN",
                                           "INVALID_ARGUMENT",
                                           "DEADLINE_EXCEEDED",
                                           "NOT_FOUND",
                                           "ALREADY_EXISTS",
                                           "PERMISSION_DENIED",
                                           "RESOURCE_EXHAUSTED",
                                           "FAILED_PRECONDITION",
                                           "ABORTED",
                                           "OUT_OF_RANGE",
                                           "UNIMPLEMENTED",
                                           "INTERNAL",
                                           "UNAVAILABLE",
                                           "DATA_LOSS",
                                           "UNAUTHENTICATED"};
  const int c = static_cast<int>(code);
  return c >= 0 && c < 17 ? kNames[c] : "UNRECOGNISED";
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

std::chrono::system_clock::time_point Deadline() {
  return std::chrono::system_clock::now() + std::chrono::seconds(60);
}

// One distinct upload of the workload: a synthetic animation with some last frames dropped.
struct Variant {
  std::string name;
  std::vector<std::string> tags;
  std::vector<std::string> frames;
};

// The small library under kVariantSeeds variation seeds, each with 0 to 10 of its 16 frames
// dropped from the end, except the small library itself (seed 1, whole: the preload). Only the
// end is trimmed: only the first frame of an encoded sequence carries the vertex ids.
constexpr int kVariantSeeds = 3;
std::vector<Variant> MakeVariants() {
  std::vector<Variant> variants;
  for (int seed = 1; seed <= kVariantSeeds; ++seed) {
    synthetic::LibraryOptions options;
    options.frames = 16;
    options.seed = static_cast<uint64_t>(seed);
    options.bodies = {"pony", "greyhound", "giraffe"};
    options.motions = {synthetic::Motion::kWalk, synthetic::Motion::kGallop,
                       synthetic::Motion::kJump, synthetic::Motion::kHeadNod};
    for (const testing::SyntheticUpload& u : testing::EncodeSyntheticLibrary(options)) {
      for (int dropped = seed == 1 ? 1 : 0; dropped <= 10; ++dropped) {
        variants.push_back({absl::StrCat(u.name, "-", seed, "-", dropped),
                            {u.body, u.motion},
                            {u.frames.begin(), u.frames.end() - dropped}});
      }
    }
  }
  return variants;
}

// Which variants are stored (with their ids) and which are free to ingest; shared by the
// clients.
class Corpus {
 public:
  Corpus(size_t variants, std::vector<int64_t> preloaded) : preloaded_(std::move(preloaded)) {
    for (size_t v = 0; v < variants; ++v) free_.push_back(static_cast<int>(v));
  }
  const std::vector<int64_t>& preloaded() const { return preloaded_; }

  // A variant to ingest, or nullopt when `max_stored` are stored (or none is free).
  std::optional<int> TakeFree(size_t max_stored) {
    std::lock_guard<std::mutex> lock(mu_);
    if (free_.empty() || stored_.size() >= max_stored) return std::nullopt;
    const int v = free_.front();
    free_.pop_front();
    return v;
  }
  // A stored variant and its id, removed from the stored set; nullopt when none is stored.
  std::optional<std::pair<int, int64_t>> TakeStored(std::mt19937& rng) {
    std::lock_guard<std::mutex> lock(mu_);
    if (stored_.empty()) return std::nullopt;
    const size_t i = std::uniform_int_distribution<size_t>(0, stored_.size() - 1)(rng);
    std::swap(stored_[i], stored_.back());
    const auto taken = stored_.back();
    stored_.pop_back();
    return taken;
  }
  void PutStored(int variant, int64_t id) {
    std::lock_guard<std::mutex> lock(mu_);
    stored_.emplace_back(variant, id);
  }
  // Back in the free queue (also after a failed call: re-ingesting stored content is answered
  // with the existing id).
  void PutFree(int variant) {
    std::lock_guard<std::mutex> lock(mu_);
    free_.push_back(variant);
  }

 private:
  const std::vector<int64_t> preloaded_;
  std::mutex mu_;
  std::deque<int> free_;
  std::vector<std::pair<int, int64_t>> stored_;
};

// Calls and errors so far per kind, read by the progress lines while the clients run.
struct LiveCounters {
  std::array<std::atomic<int64_t>, kKinds> calls{};
  std::array<std::atomic<int64_t>, kKinds> errors{};
};

// What one client measured.
struct ClientStats {
  std::array<std::vector<double>, kKinds> ok_ms;
  std::array<std::map<grpc::StatusCode, int64_t>, kKinds> codes;
};

// A channel of its own (a local subchannel pool), so each client has its own connection rather
// than sharing the process-wide one gRPC would reuse for equal channel arguments.
std::unique_ptr<v1::Motion::Stub> ClientStub(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  return v1::Motion::NewStub(
      grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args));
}

class Client {
 public:
  Client(const std::string& address, const std::vector<Variant>& variants, Corpus& corpus,
         const SoakOptions& options, LiveCounters& live, uint32_t seed)
      : stub_(ClientStub(address)),
        variants_(variants),
        corpus_(corpus),
        options_(options),
        live_(live),
        rng_(seed) {}

  void RunUntil(Clock::time_point end) {
    while (Clock::now() < end) {
      const double r = std::uniform_real_distribution<double>(0, 1)(rng_);
      if (r < 0.15) {
        IngestOrDelete();
      } else if (r < 0.55) {
        QueryId();
      } else if (r < 0.60) {
        QueryUpload();
      } else if (r < 0.85) {
        List();
      } else {
        Get();
      }
    }
  }
  const ClientStats& stats() const { return stats_; }

 private:
  // Times `call` (which returns a grpc::Status) and records it as `kind`.
  template <typename Call>
  grpc::Status Record(Kind kind, Call call) {
    const auto t0 = Clock::now();
    const grpc::Status status = call();
    ++live_.calls[kind];
    ++stats_.codes[kind][status.error_code()];
    if (status.ok()) {
      stats_.ok_ms[kind].push_back(
          std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    } else {
      ++live_.errors[kind];
    }
    return status;
  }

  int64_t PreloadedId() {
    const std::vector<int64_t>& ids = corpus_.preloaded();
    return ids[std::uniform_int_distribution<size_t>(0, ids.size() - 1)(rng_)];
  }

  void IngestOrDelete() {
    const std::optional<int> v = corpus_.TakeFree(static_cast<size_t>(options_.max_stored));
    if (!v) return Delete();
    v1::IngestResponse response;
    const Variant& variant = variants_[*v];
    const grpc::Status status = Record(kIngest, [&] {
      return testing::IngestFrames(*stub_, variant.name, variant.tags, variant.frames, &response);
    });
    if (status.ok()) {
      corpus_.PutStored(*v, response.animation_id());
    } else {
      corpus_.PutFree(*v);
    }
  }

  void Delete() {
    const std::optional<std::pair<int, int64_t>> taken = corpus_.TakeStored(rng_);
    if (!taken) return;
    Record(kDelete, [&] {
      grpc::ClientContext context;
      context.set_deadline(Deadline());
      v1::DeleteAnimationRequest request;
      request.set_id(taken->second);
      v1::DeleteAnimationResponse response;
      return stub_->DeleteAnimation(&context, request, &response);
    });
    corpus_.PutFree(taken->first);
  }

  void QueryId() {
    v1::QueryResponse response;
    Record(kQueryId, [&] { return testing::QueryById(*stub_, PreloadedId(), 10, &response); });
  }

  void QueryUpload() {
    const Variant& v =
        variants_[std::uniform_int_distribution<size_t>(0, variants_.size() - 1)(rng_)];
    v1::QueryResponse response;
    Record(kQueryUpload, [&] { return testing::QueryUpload(*stub_, v.frames, 10, &response); });
  }

  void List() {
    static constexpr const char* kTags[] = {"pony", "greyhound", "giraffe", "gallop", "walk"};
    Record(kList, [&] {
      grpc::ClientContext context;
      context.set_deadline(Deadline());
      v1::ListAnimationsRequest request;
      request.set_page_size(50);
      if (std::uniform_int_distribution<int>(0, 1)(rng_)) {
        request.add_required_tags(kTags[std::uniform_int_distribution<int>(0, 4)(rng_)]);
      }
      v1::ListAnimationsResponse response;
      return stub_->ListAnimations(&context, request, &response);
    });
  }

  void Get() {
    Record(kGet, [&] {
      grpc::ClientContext context;
      context.set_deadline(Deadline());
      v1::GetAnimationRequest request;
      request.set_id(PreloadedId());
      v1::Animation response;
      return stub_->GetAnimation(&context, request, &response);
    });
  }

  std::unique_ptr<v1::Motion::Stub> stub_;
  const std::vector<Variant>& variants_;
  Corpus& corpus_;
  const SoakOptions& options_;
  LiveCounters& live_;
  std::mt19937 rng_;
  ClientStats stats_;
};

std::string FormatResources(const testing::GallopdProcess::Resources& r) {
  return absl::StrCat("rss ", r.rss_kb / 1024, " MB, threads ", r.threads, ", fds ", r.open_fds);
}

// Uploads the untrimmed library (tagged with body and motion) and waits for the first model;
// returns the ids, empty on failure.
std::vector<int64_t> Preload(const testing::GallopdProcess& server) {
  auto stub = server.NewStub();
  std::vector<int64_t> ids;
  for (const testing::SyntheticUpload& u : testing::SmallLibrary()) {
    v1::IngestResponse response;
    const grpc::Status status =
        testing::IngestFrames(*stub, u.name, {u.body, u.motion}, u.frames, &response);
    if (!status.ok()) {
      std::fprintf(stderr, "preload %s: %s\n", u.name.c_str(), status.error_message().c_str());
      return {};
    }
    ids.push_back(response.animation_id());
  }
  v1::QueryResponse response;
  const grpc::Status status = testing::QueryById(*stub, ids[0], 1, &response);  // waits for it
  if (!status.ok()) {
    std::fprintf(stderr, "first query: %s\n", status.error_message().c_str());
    return {};
  }
  return ids;
}

// Progress lines until `end`; returns the samples taken (the first at the start).
std::vector<testing::GallopdProcess::Resources> Sample(const testing::GallopdProcess& server,
                                                       const LiveCounters& live,
                                                       Clock::time_point start,
                                                       Clock::time_point end, int interval) {
  std::vector<testing::GallopdProcess::Resources> samples = {server.SampleResources()};
  for (auto next = start + std::chrono::seconds(interval); next <= end;
       next += std::chrono::seconds(interval)) {
    std::this_thread::sleep_until(next);
    samples.push_back(server.SampleResources());
    std::string line = absl::StrCat(
        "t=", std::chrono::duration_cast<std::chrono::seconds>(next - start).count(), "s");
    int64_t errors = 0;
    for (int k = 0; k < kKinds; ++k) {
      absl::StrAppend(&line, " ", kKindNames[k], " ", live.calls[k].load());
      errors += live.errors[k].load();
    }
    std::printf("%s | errors %lld | %s\n", line.c_str(), static_cast<long long>(errors),
                FormatResources(samples.back()).c_str());
    std::fflush(stdout);
  }
  return samples;
}

void PrintSummary(const std::vector<std::unique_ptr<Client>>& clients, double seconds,
                  const std::vector<testing::GallopdProcess::Resources>& samples) {
  std::map<grpc::StatusCode, int64_t> total_codes;
  std::printf("\n%-13s %8s %8s %9s %9s %9s  %s\n", "kind", "calls", "calls/s", "p50 ms", "p99 ms",
              "max ms", "status codes");
  for (int k = 0; k < kKinds; ++k) {
    std::vector<double> ms;
    std::map<grpc::StatusCode, int64_t> codes;
    int64_t calls = 0;
    for (const auto& c : clients) {
      ms.insert(ms.end(), c->stats().ok_ms[k].begin(), c->stats().ok_ms[k].end());
      for (const auto& [code, n] : c->stats().codes[k]) {
        codes[code] += n;
        total_codes[code] += n;
        calls += n;
      }
    }
    std::string by_code;
    for (const auto& [code, n] : codes) {
      absl::StrAppend(&by_code, by_code.empty() ? "" : ", ", CodeName(code), " ", n);
    }
    std::printf("%-13s %8lld %8.1f %9.2f %9.2f %9.2f  %s\n", kKindNames[k],
                static_cast<long long>(calls), calls / seconds, Percentile(ms, 0.5),
                Percentile(ms, 0.99), Percentile(ms, 1), by_code.c_str());
  }
  std::string all;
  for (const auto& [code, n] : total_codes) {
    absl::StrAppend(&all, all.empty() ? "" : ", ", CodeName(code), " ", n);
  }
  std::printf("all kinds: %s\n", all.c_str());
  testing::GallopdProcess::Resources peak;
  for (const auto& s : samples) {
    peak.rss_kb = std::max(peak.rss_kb, s.rss_kb);
    peak.threads = std::max(peak.threads, s.threads);
    peak.open_fds = std::max(peak.open_fds, s.open_fds);
  }
  std::printf("server at start: %s\nserver at end:   %s\nserver peak:     %s\n",
              FormatResources(samples.front()).c_str(), FormatResources(samples.back()).c_str(),
              FormatResources(peak).c_str());
}

int RunSoak(const SoakOptions& options) {
  testing::TempDir dir;
  testing::GallopdOptions server_options;
  server_options.db = (dir.path() / "soak.db").string();
  server_options.args = {absl::StrCat("--min-train-animations=", testing::SmallLibrary().size())};
  server_options.args.insert(server_options.args.end(), options.server_args.begin(),
                             options.server_args.end());
  std::string error;
  auto server = testing::GallopdProcess::Start(GALLOPD_PATH, server_options, &error);
  if (server == nullptr) {
    std::fprintf(stderr, "gallopd did not start: %s\n", error.c_str());
    return 1;
  }
  std::vector<int64_t> preloaded = Preload(*server);
  if (preloaded.empty()) return 1;
  const std::vector<Variant> variants = MakeVariants();
  Corpus corpus(variants.size(), std::move(preloaded));
  std::printf("gallopd pid %d on %s; %d clients for %d s (progress every %d s)\n", server->pid(),
              server->address().c_str(), options.clients, options.seconds, options.sample_seconds);
  std::fflush(stdout);

  LiveCounters live;
  std::vector<std::unique_ptr<Client>> clients;
  for (int c = 0; c < options.clients; ++c) {
    clients.push_back(std::make_unique<Client>(server->address(), variants, corpus, options, live,
                                               static_cast<uint32_t>(c + 1)));
  }
  const auto start = Clock::now();
  const auto end = start + std::chrono::seconds(options.seconds);
  std::vector<std::thread> threads;
  for (auto& c : clients) threads.emplace_back([&c, end] { c->RunUntil(end); });
  std::vector<testing::GallopdProcess::Resources> samples =
      Sample(*server, live, start, end, options.sample_seconds);
  for (std::thread& t : threads) t.join();
  const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
  samples.push_back(server->SampleResources());
  PrintSummary(clients, seconds, samples);
  std::printf(
      "wall time %.1f s (the last calls end after the deadline); peak RSS (VmHWM) %lld MB\n",
      seconds, static_cast<long long>(server->PeakRssKb() / 1024));
  clients.clear();
  const int exit_code = server->Stop();
  std::printf("gallopd exit code after SIGTERM: %d\n", exit_code);
  return exit_code == 0 ? 0 : 1;
}

// Parses `text` as an int in [low, high] for `flag`; prints why not and exits otherwise.
int ParseIntFlag(const char* flag, const char* text, int low, int high) {
  int value = 0;
  if (!absl::SimpleAtoi(text, &value) || value < low || value > high) {
    std::fprintf(stderr, "%s: '%s' is not an integer in [%d, %d]\n", flag, text, low, high);
    std::exit(2);
  }
  return value;
}

SoakOptions ParseFlags(int argc, char** argv) {
  SoakOptions o;
  for (int i = 1; i < argc; i += 2) {
    const char* flag = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "%s: missing value\n", flag);
      std::exit(2);
    }
    const char* value = argv[i + 1];
    if (std::strcmp(flag, "--clients") == 0) {
      o.clients = ParseIntFlag(flag, value, 1, 1024);
    } else if (std::strcmp(flag, "--seconds") == 0) {
      o.seconds = ParseIntFlag(flag, value, 1, 7 * 24 * 3600);
    } else if (std::strcmp(flag, "--sample-seconds") == 0) {
      o.sample_seconds = ParseIntFlag(flag, value, 1, 3600);
    } else if (std::strcmp(flag, "--max-stored") == 0) {
      o.max_stored = ParseIntFlag(flag, value, 1, 300);
    } else if (std::strcmp(flag, "--server-arg") == 0) {
      o.server_args.push_back(value);
    } else {
      std::fprintf(stderr,
                   "unknown flag '%s' (known: --clients, --seconds, --sample-seconds, "
                   "--max-stored, --server-arg)\n",
                   flag);
      std::exit(2);
    }
  }
  return o;
}

}  // namespace
}  // namespace gallop

int main(int argc, char** argv) { return gallop::RunSoak(gallop::ParseFlags(argc, argv)); }
