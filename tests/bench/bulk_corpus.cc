// Writes a benchmark database of many animations (a program, not a test; not run in CI):
//   bulk_corpus --db DB --count N [--method NAME] [--seed S] [--data DIR] [--no-real]
// DB is an SQLite path or a postgresql:// URI. Steps:
// 1. Unless DB already has an active model, a real gallopd (same --method) analyses, stores and
//    labels the tests' synthetic library and the real OBJ + PC2 clips of DIR (default: the
//    shared data, when present; --no-real: none) and trains its model on them.
// 2. N synthetic rows modelled on those stored analyses (tests/bench/synthetic_corpus.h) are
//    inserted through the store, with commits that do not wait for the disk (a benchmark
//    database, not a server's); indices continue after the rows already there, so running it
//    again adds N more. Progress on stderr, the rate at the end.
// Then `service_bench --prepared-db DB` measures a real gallopd on it.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "storage/open_store.h"
#include "tests/bench/corpus_seed.h"
#include "tests/bench/synthetic_corpus.h"
#include "tests/test_support.h"

namespace gallop::bench {
namespace {

using Clock = std::chrono::steady_clock;

struct Flags {
  std::string db;
  int64_t count = 0;
  std::string method;
  uint64_t seed = 1;
  std::optional<std::filesystem::path> data = testing::SharedDataDir();
};

bool ParseFlags(int argc, char** argv, Flags& flags) {
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--no-real") {
      flags.data.reset();
      continue;
    }
    if (i + 1 >= argc) return false;
    const std::string value = argv[++i];
    if (flag == "--db") {
      flags.db = value;
    } else if (flag == "--count") {
      if (!absl::SimpleAtoi(value, &flags.count) || flags.count < 0) return false;
    } else if (flag == "--method") {
      flags.method = value;
    } else if (flag == "--seed") {
      if (!absl::SimpleAtoi(value, &flags.seed)) return false;
    } else if (flag == "--data") {
      flags.data = value;
    } else {
      return false;
    }
  }
  return !flags.db.empty();
}

int Run(const Flags& flags) {
  std::vector<std::string> server_args;
  if (!flags.method.empty()) server_args.push_back("--method=" + flags.method);
  {
    absl::StatusOr<storage::OpenedStore> opened = storage::OpenStore(flags.db);
    if (!opened.ok()) return std::fprintf(stderr, "%s\n", opened.status().ToString().c_str()), 1;
    const bool has_model = opened->store->GetActiveModel().ok();
    opened->store->Close().IgnoreError();
    if (!has_model) {
      if (absl::Status s = SeedWithRealAnalyses(GALLOPD_PATH, flags.db, server_args, flags.data);
          !s.ok()) {
        return std::fprintf(stderr, "seed: %s\n", s.ToString().c_str()), 1;
      }
    }
  }
  storage::OpenStoreOptions options;
  options.durable_commits = false;
  absl::StatusOr<storage::OpenedStore> opened = storage::OpenStore(flags.db, options);
  if (!opened.ok()) return std::fprintf(stderr, "%s\n", opened.status().ToString().c_str()), 1;
  storage::Store& store = *opened->store;
  absl::StatusOr<CorpusStatistics> stats = FitCorpusStatistics(store);
  if (!stats.ok()) return std::fprintf(stderr, "%s\n", stats.status().ToString().c_str()), 1;
  absl::StatusOr<int64_t> stored = store.CountAnimations();
  if (!stored.ok()) return std::fprintf(stderr, "%s\n", stored.status().ToString().c_str()), 1;
  std::fprintf(stderr, "%lld stored, %zu real templates, K = %d; writing %lld more\n",
               static_cast<long long>(*stored), stats->templates.size(), stats->num_clusters,
               static_cast<long long>(flags.count));
  const auto start = Clock::now();
  const auto seconds = [&] { return std::chrono::duration<double>(Clock::now() - start).count(); };
  absl::Status written =
      WriteCorpus(store, *stats, flags.seed, *stored, flags.count, [&](int64_t done) {
        const double s = seconds();
        std::fprintf(stderr, "\r%lld / %lld written, %.0f /s, %.0f s left   ",
                     static_cast<long long>(done), static_cast<long long>(flags.count), done / s,
                     (flags.count - done) * s / done);
      });
  std::fprintf(stderr, "\n");
  if (!written.ok()) return std::fprintf(stderr, "%s\n", written.ToString().c_str()), 1;
  if (absl::Status s = store.Close(); !s.ok()) {
    return std::fprintf(stderr, "%s\n", s.ToString().c_str()), 1;
  }
  std::printf("%lld synthetic animations written in %.1f s (%.0f /s) to %s (%s)\n",
              static_cast<long long>(flags.count), seconds(), flags.count / seconds(),
              opened->display_name.c_str(), opened->backend.c_str());
  return 0;
}

}  // namespace
}  // namespace gallop::bench

int main(int argc, char** argv) {
  gallop::bench::Flags flags;
  if (!gallop::bench::ParseFlags(argc, argv, flags)) {
    std::fprintf(stderr,
                 "usage: bulk_corpus --db DB --count N [--method NAME] [--seed S] [--data DIR] "
                 "[--no-real]\n");
    return 2;
  }
  return gallop::bench::Run(flags);
}
